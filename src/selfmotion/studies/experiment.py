"""The paper's Section 5.2 on the MuJoCo WAM with its safety system (docs/experiment.md).

:func:`experiment` runs the paper's controllers on the MuJoCo arm described by
:class:`ExperimentSettings` and returns the runs (logs, motor currents, the
coast after a stop) and the summary that ``summary.json`` holds.
``selfmotion experiment`` writes them with :mod:`selfmotion.report.experiment`;
``selfmotion tables experiment`` (:mod:`selfmotion.studies.experiment_table`)
runs one configuration per row of docs/experiment.md's tables through the
same function.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from selfmotion.control.build import build_controller
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import check_positive
from selfmotion.methods.options import ControllerOptions, Kind
from selfmotion.scenarios.paper import Scenario, paper_scenario
from selfmotion.studies.common import failed_run, summarize

if TYPE_CHECKING:  # MuJoCo is imported only when the study runs
    from selfmotion.mujoco.plant import VelocityLoop
    from selfmotion.mujoco.run import ExperimentConfig, ExperimentRun

__all__ = [
    "KINDS",
    "PAPER_CLAIMS",
    "ExperimentResult",
    "ExperimentSettings",
    "check_settings",
    "experiment",
    "experiment_config",
    "experiment_scenario",
]

KINDS: tuple[Kind, ...] = ("conventional", "proposed")

# Section 5.2 of the paper, for the side-by-side table.
PAPER_CLAIMS: dict[str, dict[str, Any]] = {
    "conventional": {
        "status": "stopped",
        "stop_time": 0.512,
        "stop_reason": "motor current fault (3.91 A)",
        "stop_joint": 1,
        "note": "tried to cross the q1 limit; the WAM's safety system stopped it at the 3.91 A "
        "fault level; the arm then moved under gravity only",
    },
    "proposed": {
        "status": "completed",
        "stop_time": None,
        "stop_reason": None,
        "stop_joint": None,
        "note": "all joints within limits, all beta_i > 0, tracking error converges to zero",
    },
}


@dataclass(frozen=True)
class ExperimentSettings:
    """One configuration of the MuJoCo experiment (the flags of ``selfmotion experiment``).

    dt: control period (s); t_final (s); z: z1..z6 (None: the paper's);
    substeps: physics steps per period; velocity_loop: "analog" or "digital";
    gain_cap: cap K of (41) at F M_ii(q0) / dt; payload (kg); coulomb_fraction
    (of the motors' continuous torque); fault_filter (s); current_fault,
    joint_limit_stop: the two safety rules; coast: after a safety stop,
    seconds with motors off; joint_stop_timeconst: MuJoCo's joint-limit
    constraint time constant (s, ``jnt_solref[:, 0]``; None: MuJoCo's
    default; not a CLI flag); kinds: the controllers to run.
    """

    options: ControllerOptions = field(default_factory=ControllerOptions)
    dt: float = 2e-3
    t_final: float = 10.0
    z: tuple[float, ...] | None = None
    substeps: int = 4
    velocity_loop: VelocityLoop = "analog"
    gain_cap: float | None = None
    payload: float = 0.3
    coulomb_fraction: float = 0.03
    fault_filter: float = 0.05
    current_fault: bool = True
    joint_limit_stop: bool = True
    coast: float = 1.0
    joint_stop_timeconst: float | None = None
    kinds: tuple[Kind, ...] = KINDS


@dataclass(frozen=True)
class ExperimentResult:
    """The runs (one :class:`ExperimentRun` per controller) and summary.json's content
    (without "render": rendering is the report's job)."""

    settings: ExperimentSettings
    scenario: Scenario
    config: ExperimentConfig
    runs: dict[Kind, ExperimentRun]
    summary: dict[str, Any]


def experiment_config(settings: ExperimentSettings) -> ExperimentConfig:
    """The MuJoCo arm of ``settings``; raises :class:`SelfmotionError` on bad values."""
    from selfmotion.mujoco.mjcf import PlantDifferences, default_coulomb
    from selfmotion.mujoco.run import ExperimentConfig

    if settings.substeps < 1:
        raise SelfmotionError("--substeps must be >= 1")
    if not settings.fault_filter >= 0.0:
        raise SelfmotionError("--fault-filter must be >= 0 s")
    if settings.gain_cap is not None and not settings.gain_cap > 0.0:
        raise SelfmotionError("--gain-cap must be > 0")
    differences = PlantDifferences(
        coulomb=default_coulomb(settings.coulomb_fraction), payload_mass=settings.payload
    ).validated(7)
    return ExperimentConfig(
        differences=differences,
        velocity_loop=settings.velocity_loop,
        substeps=settings.substeps,
        fault_filter=settings.fault_filter,
        current_fault=settings.current_fault,
        stop_at_joint_limit=settings.joint_limit_stop,
        gain_cap=settings.gain_cap,
    )


def experiment_scenario(settings: ExperimentSettings) -> Scenario:
    """The paper's scenario at the experiment's control period and horizon."""
    check_positive(settings.dt, "--dt")
    check_positive(settings.t_final, "--t-final")
    scenario = paper_scenario(dt=settings.dt).with_(t_final=settings.t_final)
    if settings.z is not None:
        scenario = scenario.with_(z=np.asarray(settings.z, dtype=float))
    return scenario


def _failed(scenario: Scenario, kind: Kind, exc: SelfmotionError) -> ExperimentRun:
    from selfmotion.mujoco.run import ExperimentRun

    n = scenario.robot.n
    return ExperimentRun(
        result=failed_run(scenario, kind, "mujoco", exc),
        current_t=np.zeros(0),
        current=np.zeros((0, n)),
    )


def check_settings(settings: ExperimentSettings) -> tuple[Scenario, ExperimentConfig]:
    """Every check that needs no run (the scenario, the MuJoCo arm, --coast, the
    controller choices); returns the scenario and the arm's configuration."""
    scenario = experiment_scenario(settings)
    config = experiment_config(settings)
    if not settings.coast >= 0.0:
        raise SelfmotionError("--coast must be >= 0 s")
    for kind in settings.kinds:  # a bad choice fails here, as bad input, before any run
        build_controller(scenario, kind, settings.options)
    return scenario, config


def experiment(settings: ExperimentSettings) -> ExperimentResult:
    """Each controller of ``settings.kinds`` on the MuJoCo arm; a run that raises
    while stepping is a stop with reason "run_error" (bad settings raise first)."""
    from selfmotion.mujoco.run import capped_gains, run_on_mujoco

    scenario, config = check_settings(settings)
    options = settings.options
    robot = scenario.robot
    summary: dict[str, Any] = {
        "mode": "mujoco",
        "scenario": scenario.name,
        "z": [float(v) for v in scenario.z],
        "dt": scenario.dt,
        "t_final": scenario.t_final,
        "choices": {
            "projection": options.projection,
            "membership": options.membership,
            "w_iterations": options.w_iterations,
            "feedforward_acceleration": options.feedforward_acceleration,
            "reference_hold": options.reference_hold,
            "fuzzy_input_scale": options.fuzzy_input_scale,
        },
        "plant": config.to_dict(),
        "coast_after_stop_s": settings.coast,
        "velocity_gain_K": [
            float(v)
            for v in (
                capped_gains(scenario, config.gain_cap)
                if config.gain_cap is not None
                else np.full(robot.n, scenario.k_gain)
            )
        ],
    }
    runs: dict[Kind, ExperimentRun] = {}
    for kind in settings.kinds:
        try:
            run = run_on_mujoco(
                scenario, kind, options, config, settings.coast, settings.joint_stop_timeconst
            )
        except SelfmotionError as exc:  # raised while stepping: an outcome, not bad input
            run = _failed(scenario, kind, exc)
        runs[kind] = run
        result = run.result
        s = summarize(result, robot.lower, robot.upper)
        s["fault"] = None if result.stop is None else result.stop.to_dict()
        s["peak_current"] = (
            [float(v) for v in abs(run.current).max(axis=0)]
            if len(run.current)
            else [0.0] * robot.n
        )
        s["first_overcurrent"] = run.first_overcurrent(config.fault_current)
        summary[kind] = s
    summary["paper"] = PAPER_CLAIMS
    return ExperimentResult(
        settings=settings, scenario=scenario, config=config, runs=runs, summary=summary
    )
