"""``selfmotion benchmark`` with two extra entries for the fuzzy_limits comparison.

    python benchmarks/fuzzy_limits_eval.py [benchmark arguments ...]

Registers ``fuzzy_limits_hand`` (fuzzy_limits with the hand-chosen z,
``methods.fuzzy_limits.HAND_Z``) in this process and then runs the
``benchmark`` command with the given arguments; the local engine forks its
workers, so they see the entry (docs/benchmark.md). Used for the table of
docs/fuzzy.md, "fuzzy_limits": what the tuning bought.
"""

from __future__ import annotations

import sys

from selfmotion.cli import main
from selfmotion.methods import registry
from selfmotion.methods.base import Resolver
from selfmotion.methods.fuzzy_limits import HAND_Z, FuzzyLimitsResolver, FuzzyLimitsSettings
from selfmotion.scenarios.paper import Scenario


def _hand(s: Scenario) -> Resolver:
    settings = FuzzyLimitsSettings(
        alpha=tuple(float(a) for a in s.alpha), ks=s.ks, z=tuple(float(v) for v in HAND_Z)
    )
    return FuzzyLimitsResolver(s.robot.lower, s.robot.upper, settings)


if __name__ == "__main__":
    registry.register("fuzzy_limits_hand", _hand, "fuzzy_limits with the hand-chosen z")
    raise SystemExit(main(["benchmark", *sys.argv[1:]]))
