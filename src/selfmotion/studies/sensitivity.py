"""Which documented choice decides the paper's Section 5.1 outcome?

Each variant changes one choice from the defaults (docs/reproduction.md) and
runs both controllers on the paper's scenario. The table reports, per
controller, whether the run completed, when it stopped, how close q_1 came to
its limit, the final tracking error and the cost C (33).
:func:`sensitivity` runs the variants and returns the rows;
:mod:`selfmotion.report.sensitivity` writes them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.options import ControllerOptions, Kind
from selfmotion.robot.limits import limit_margin
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.paper import Scenario, paper_scenario
from selfmotion.sim.run import Mode, run_scenario

__all__ = [
    "SensitivityResult",
    "SensitivitySettings",
    "Variant",
    "default_variants",
    "run_variant",
    "sensitivity",
]


@dataclass(frozen=True)
class Variant:
    """One row: a name, what it changes, and how."""

    name: str
    change: str
    scenario: Callable[[Scenario], Scenario] = lambda s: s
    options: ControllerOptions = field(default_factory=ControllerOptions)
    mode: Mode = "dynamic"


def _start_on_reference(s: Scenario) -> Scenario:
    """qd(0) = q_r(0) of the conventional controller instead of rest."""
    from selfmotion.control.build import build_controller

    c = build_controller(s, "conventional")
    x_d, xd_d = s.trajectory(0.0)
    ref = c.reference(0.0, s.q0, np.zeros(s.robot.n), x_d, xd_d, s.dt)
    return s.with_(qd0=ref.res.qd_ref)


def default_variants() -> list[Variant]:
    d = ControllerOptions()
    return [
        Variant("default", "as documented (eq45, triangular, 1 pass, midpoint hold, dt 1 ms)"),
        Variant("kinematic", "kinematic mode: qd = q_r", mode="kinematic"),
        Variant(
            "sec51",
            "g = -ks N JJ^T y (Section 5.1) instead of N^T (45)",
            options=replace(d, projection="sec51"),
        ),
        Variant(
            "gaussian", "Gaussian membership functions", options=replace(d, membership="gaussian")
        ),
        Variant(
            "w_iter3", "3 passes of the W <-> e_N fixed point", options=replace(d, w_iterations=3)
        ),
        Variant("zoh", "plain zero-order hold of q_r", options=replace(d, reference_hold="zoh")),
        Variant(
            "no_ff", "no M qdd_r feed-forward", options=replace(d, feedforward_acceleration=False)
        ),
        Variant("dt_0.5ms", "control period 0.5 ms", scenario=lambda s: paper_scenario(dt=5e-4)),
        Variant("qd0_ref", "start on the reference, qd(0) = q_r(0)", scenario=_start_on_reference),
        Variant(
            "no_rotor",
            "no rotor inertia (links only)",
            scenario=lambda s: s.with_(robot=wam7(rotor_inertia=False)),
        ),
        Variant(
            "deg_s", "fuzzy inputs read in deg/s", options=replace(d, fuzzy_input_scale=180 / np.pi)
        ),
        Variant("K_4", "K = 4 I instead of 40 I", scenario=lambda s: s.with_(k_gain=4.0)),
    ]


@dataclass(frozen=True)
class SensitivitySettings:
    """Which variants to run (by name; empty: all of :func:`default_variants`) and
    the base scenario (None: the paper's)."""

    variants: tuple[str, ...] = ()
    base: Scenario | None = None


@dataclass(frozen=True)
class SensitivityResult:
    """One row per variant, as sensitivity.json holds them."""

    rows: list[dict[str, Any]]


def sensitivity(
    settings: SensitivitySettings, progress: Callable[[Variant], None] | None = None
) -> SensitivityResult:
    """Both controllers under each variant; ``progress(variant)`` after each."""
    variants = default_variants()
    if settings.variants:
        known = {v.name: v for v in variants}
        unknown = [n for n in settings.variants if n not in known]
        if unknown:
            raise SelfmotionError(f"unknown variant {unknown[0]!r}; known: {', '.join(known)}")
        variants = [known[n] for n in settings.variants]
    rows = []
    for variant in variants:
        rows.append(run_variant(variant, settings.base))
        if progress is not None:
            progress(variant)
    return SensitivityResult(rows=rows)


def run_variant(variant: Variant, base: Scenario | None = None) -> dict[str, Any]:
    """Both controllers under one variant; one dict per controller."""
    scenario = variant.scenario(base or paper_scenario())
    row: dict[str, Any] = {"variant": variant.name, "change": variant.change}
    kinds: tuple[Kind, ...] = ("conventional", "proposed")
    for kind in kinds:
        res = run_scenario(scenario, kind, variant.mode, variant.options)
        log = res.log
        margin = limit_margin(log.q, scenario.robot.lower, scenario.robot.upper)
        row[kind] = {
            "status": res.status,
            "stop_time": None if res.stop is None else res.stop.time,
            "stop_joint": None if res.stop is None else res.stop.joint,
            "min_margin_q1": float(np.nanmin(margin[:, 0])),
            "min_beta": float(np.nanmin(log.beta)),
            "final_error": float(np.linalg.norm(log.e[-1])),
            "cost_C": log.cost(),
            "w_spread": float(np.nanmax(log.w.max(axis=1) / log.w.min(axis=1))),
        }
    return row
