"""``fuzzy_limits_hand``: ``fuzzy_limits`` with the hand-chosen z, for docs/fuzzy.md's
"what the tuning bought" comparison.

:func:`register_hand` adds the entry to the method registry of this process;
``selfmotion tables fuzzy-limits-benchmark`` calls it and then runs the
``benchmark`` command, whose local engine forks its workers, so they see the
entry (docs/benchmark.md). The entry is not registered by default: it is a
study's comparison, not a method a user would pick.
"""

from __future__ import annotations

from selfmotion.methods import registry
from selfmotion.methods.base import Resolver
from selfmotion.methods.fuzzy_limits import HAND_Z, FuzzyLimitsResolver, FuzzyLimitsSettings
from selfmotion.scenarios.paper import Scenario

__all__ = ["HAND_NAME", "hand_resolver", "register_hand"]

HAND_NAME = "fuzzy_limits_hand"


def hand_resolver(scenario: Scenario) -> Resolver:
    """``fuzzy_limits`` on ``scenario`` with z = ``HAND_Z`` (methods.fuzzy_limits)."""
    settings = FuzzyLimitsSettings(
        alpha=tuple(float(a) for a in scenario.alpha),
        ks=scenario.ks,
        z=tuple(float(v) for v in HAND_Z),
    )
    return FuzzyLimitsResolver(scenario.robot.lower, scenario.robot.upper, settings)


def register_hand() -> str:
    """Register :func:`hand_resolver` as ``fuzzy_limits_hand`` (again: replaced); its name."""
    registry.register(HAND_NAME, hand_resolver, "fuzzy_limits with the hand-chosen z", replace=True)
    return HAND_NAME
