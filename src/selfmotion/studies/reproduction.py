"""The paper's Section 5.1: the conventional and the proposed controller on one scenario.

:func:`reproduce` builds the scenario (the paper's, or a TOML file), runs both
controllers and returns their runs and the summary that ``summary.json``
holds. :mod:`selfmotion.report.reproduction` writes the figures and files.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.control.build import build_controller, paper_subtasks
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import TORQUE_LIMIT, FloatArray, check_entries
from selfmotion.methods.obstacle_constraint import ClearanceRows
from selfmotion.methods.options import ControllerOptions, Kind
from selfmotion.scenarios.paper import Scenario, paper_scenario
from selfmotion.sim.loop import RunResult
from selfmotion.sim.run import Mode, run_scenario
from selfmotion.studies.common import failed_run, summarize
from selfmotion.studies.defaults import REPRODUCTION_DT

__all__ = [
    "DEFAULT_DT",
    "KINDS",
    "PAPER_CLAIMS",
    "ReproductionResult",
    "ReproductionSettings",
    "build_scenario",
    "check_settings",
    "reproduce",
]

DEFAULT_DT = REPRODUCTION_DT
KINDS: tuple[Kind, ...] = ("conventional", "proposed")

# Section 5.1 of the paper, for the side-by-side table.
PAPER_CLAIMS: dict[str, dict[str, Any]] = {
    "conventional": {
        "status": "stopped",
        "stop_time": 0.4816,
        "stop_joint": 1,
        "note": "q1 reaches its limit -2.6 rad",
    },
    "proposed": {
        "status": "completed",
        "stop_time": None,
        "stop_joint": None,
        "note": "all beta_i > 0, tracking error converges to zero",
    },
}


@dataclass(frozen=True)
class ReproductionSettings:
    """What to run. ``scenario_file``: a TOML scenario instead of the paper's
    (then ``dt`` overrides the file's only if it differs from the default);
    ``z``, ``q0`` (rad): replace the scenario's; ``torque_limit`` (N m per
    joint): also stop a run when |tau_i| exceeds it."""

    mode: Mode = "dynamic"
    options: ControllerOptions = field(default_factory=ControllerOptions)
    scenario_file: Path | None = None
    dt: float = DEFAULT_DT
    z: tuple[float, ...] | None = None
    q0: tuple[float, ...] | None = None
    torque_limit: tuple[float, ...] | None = None


@dataclass(frozen=True)
class ReproductionResult:
    """Both runs and the content of summary.json (``summary``)."""

    settings: ReproductionSettings
    scenario: Scenario
    runs: dict[Kind, RunResult]
    summary: dict[str, Any]
    clearance: ClearanceRows | None = None
    """The obstacle rows of the logged beta for a scenario with a scene."""

    @property
    def paper(self) -> bool:
        """Whether this is the paper's scenario (so the paper's figures apply)."""
        return self.settings.scenario_file is None


def build_scenario(settings: ReproductionSettings) -> Scenario:
    """The scenario of ``settings``, validated (raises :class:`SelfmotionError`)."""
    if settings.mode not in ("dynamic", "kinematic"):
        raise SelfmotionError(f"unknown --mode {settings.mode!r}: use 'dynamic' or 'kinematic'")
    if settings.scenario_file is not None:
        from selfmotion.scenarios.files import load_scenario

        scenario = load_scenario(settings.scenario_file)
        if settings.dt != DEFAULT_DT:
            scenario = scenario.with_(dt=settings.dt)
    else:
        scenario = paper_scenario(dt=settings.dt)
    if settings.z is not None:
        scenario = scenario.with_(z=np.asarray(settings.z, dtype=float))
    if settings.q0 is not None:
        scenario = scenario.with_(q0=np.asarray(settings.q0, dtype=float))
    return scenario


def check_settings(settings: ReproductionSettings) -> tuple[Scenario, FloatArray | None]:
    """Every check that needs no run: the scenario (with --z, --q0, --dt), the torque
    limit (N m, one per joint, dynamic mode only) and the controller choices.
    Returns the scenario and the torque limit; raises :class:`SelfmotionError`."""
    scenario = build_scenario(settings)
    torque_limit = None
    if settings.torque_limit is not None:
        if settings.mode != "dynamic":
            raise SelfmotionError(
                "--torque-limit applies only to --mode dynamic: a kinematic run forms no torque"
            )
        torque_limit = check_entries(
            settings.torque_limit, scenario.robot.n, "--torque-limit", TORQUE_LIMIT
        )
    for kind in KINDS:  # a bad choice fails here, as bad input, before any run
        build_controller(scenario, kind, settings.options)
    return scenario, torque_limit


def reproduce(settings: ReproductionSettings) -> ReproductionResult:
    """Run the conventional and the proposed controller; a run that fails is a stop."""
    scenario, torque_limit = check_settings(settings)
    robot = scenario.robot
    options = settings.options
    summary: dict[str, Any] = {
        "mode": settings.mode,
        "scenario": scenario.name,
        "z": [float(v) for v in scenario.z],
        "dt": scenario.dt,
        "choices": dataclasses.asdict(options),
        "torque_limit": None if torque_limit is None else torque_limit.tolist(),
    }
    runs: dict[Kind, RunResult] = {}
    rows = None
    if scenario.scene is not None:
        from selfmotion.sim.scene_setup import scene_rows

        rows = scene_rows(scenario, paper_subtasks(scenario))
    for kind in KINDS:
        try:
            result = run_scenario(scenario, kind, settings.mode, options, torque_limit)
        except SelfmotionError as exc:  # raised while stepping: an outcome, not bad input
            result = failed_run(scenario, kind, settings.mode, exc)
        runs[kind] = result
        summary[kind] = summarize(result, robot.lower, robot.upper, rows)
    if rows is not None:
        summary["d_safe"] = rows.d_safe
        summary["paper_rows"] = rows.start  # min_beta's first entries: (62), (63)
    summary["paper"] = None if settings.scenario_file is not None else PAPER_CLAIMS
    return ReproductionResult(
        settings=settings, scenario=scenario, runs=runs, summary=summary, clearance=rows
    )
