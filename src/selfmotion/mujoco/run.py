"""One closed-loop run of a controller on the MuJoCo WAM with its safety system."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from selfmotion.control.build import build_controller
from selfmotion.control.torque import ControlOutput, TaskSpaceController
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.methods.base import StepStatus
from selfmotion.methods.options import ControllerOptions, Kind
from selfmotion.mujoco.mjcf import PlantDifferences, build_wam7_model
from selfmotion.mujoco.plant import EncoderModel, MujocoPlant, VelocityLoop
from selfmotion.mujoco.safety import WamSafetySystem
from selfmotion.robot.wam import FAULT_CURRENT_A, FAULT_FILTER_S
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.log import RunLog
from selfmotion.sim.loop import RunResult, simulate_scenario
from selfmotion.subtasks.base import SubtaskValues

__all__ = [
    "DEFAULT_FAULT_FILTER",
    "ExperimentConfig",
    "ExperimentRun",
    "capped_gain_controller",
    "capped_gains",
    "motors_off",
    "run_on_mujoco",
]

# Our default for the fault rule's filter (docs/experiment.md): the literal,
# instantaneous 3.91 A rule trips in the first physics step for both
# controllers, which the real arm evidently did not; 50 ms treats the level as
# a (thermal) limit on a filtered current. fault_filter=0 is the literal rule.
DEFAULT_FAULT_FILTER = FAULT_FILTER_S  # 0.05 s, robot/wam.py


@dataclass(frozen=True)
class ExperimentConfig:
    """The MuJoCo stand-in for the real arm (units: s, A, N m, kg).

    dt of the scenario is the control period (2 ms = 500 Hz for the experiment);
    ``substeps`` physics steps per period. See :class:`MujocoPlant`,
    :class:`PlantDifferences`, :class:`EncoderModel`, :class:`WamSafetySystem`.
    """

    differences: PlantDifferences = field(default_factory=PlantDifferences)
    encoder: EncoderModel = field(default_factory=EncoderModel)
    velocity_loop: VelocityLoop = "analog"
    substeps: int = 4
    fault_current: float = FAULT_CURRENT_A
    fault_filter: float = DEFAULT_FAULT_FILTER
    current_fault: bool = True
    stop_at_joint_limit: bool = True
    gain_cap: float | None = None

    def to_dict(self) -> dict[str, Any]:
        d = self.differences
        return {
            "velocity_loop": self.velocity_loop,
            "substeps": self.substeps,
            "coulomb_Nm": list(d.coulomb),
            "payload_kg": d.payload_mass,
            "payload_com_m": list(d.payload_com),
            "link_mass_scale": list(d.link_mass_scale),
            "encoder_counts": self.encoder.counts,
            "velocity_cutoff_rad_s": self.encoder.cutoff,
            "fault_current_A": self.fault_current,
            "fault_filter_s": self.fault_filter,
            "current_fault": self.current_fault,
            "joint_limit_stop": self.stop_at_joint_limit,
            "gain_cap": self.gain_cap,
        }


@dataclass
class ExperimentRun:
    """A run's result and the motor currents the safety system saw.

    current_t (s), current (A, per control step the signed current of largest
    magnitude over its physics steps, one column per motor). ``coast``: after a
    safety stop, the arm with its motors off (zero torque) for ``coast_time``
    (true q, qd; as the paper's arm "continued only by gravitational force"),
    or None.
    """

    result: RunResult
    current_t: FloatArray
    current: FloatArray
    coast: RunLog | None = None

    def first_overcurrent(self, level: float = FAULT_CURRENT_A) -> dict[str, Any] | None:
        """When the *instantaneous* |I| first exceeded ``level`` (A), or None: the
        time the literal rule would have tripped (resolution: one control step)."""
        over = np.abs(self.current) > level
        rows = np.flatnonzero(over.any(axis=1))
        if rows.size == 0:
            return None
        k = int(rows[0])
        motor = int(np.argmax(np.where(over[k], np.abs(self.current[k]), -1.0)))
        return {"time": float(self.current_t[k]), "motor": motor + 1,
                "value": float(self.current[k, motor])}  # fmt: skip


def capped_gains(scenario: Scenario, cap: float) -> FloatArray:
    """K_i = min(K, cap M_ii(q0) / dt) (N m s/rad): the per-joint velocity gain a
    loop closed every dt can take (a ZOH'd K r is stable for dt K_i / M_ii < 2)."""
    check_positive(cap, "gain cap")
    mass = scenario.robot.mass_matrix(scenario.q0)
    return np.asarray(np.minimum(scenario.k_gain, cap * np.diag(mass) / scenario.dt), dtype=float)


def capped_gain_controller(
    controller: TaskSpaceController, scenario: Scenario, cap: float
) -> TaskSpaceController:
    """The same controller with K of (41) capped per joint by :func:`capped_gains`
    (this changes the paper's K = 40 I at the wrist; docs/experiment.md)."""
    gains = replace(controller.gains, k=tuple(float(v) for v in capped_gains(scenario, cap)))
    return TaskSpaceController(
        controller.model, controller.resolver, controller.subtasks, gains, name=controller.name
    )


def motors_off(plant: MujocoPlant, t0: float, duration: float, dt: float) -> RunLog:
    """Zero torque and no servo for ``duration`` s from the plant's state: the arm
    moves under gravity, friction and its joint stops only. Logs true q, qd."""
    steps = max(round(duration / dt), 0)
    n = plant.n
    log = RunLog.allocate(steps + 1, n, 0)
    idle = ControlOutput(
        tau=np.zeros(n),
        velocity_gain=np.zeros(n),
        qd_ref=np.zeros(n),
        x=np.full(3, np.nan),
        e=np.full(3, np.nan),
        w=np.full(n, np.nan),
        e_n=np.full(n, np.nan),
        subtasks=SubtaskValues(beta=np.zeros(0), gradient=np.zeros((0, n))),
        status=StepStatus.OK,
    )
    for k in range(steps + 1):
        log.t[k] = t0 + k * dt
        log.q[k] = plant.true_q
        log.qd[k] = plant.true_qd
        if k < steps:
            plant.apply(idle, dt)
            if plant.diverged:
                log.truncate(k + 1)
                break
    log.meta.update(mode="mujoco", dt=dt, t_final=t0 + duration, stop=None, n=n)
    return log


def run_on_mujoco(
    scenario: Scenario,
    kind: Kind,
    options: ControllerOptions | None = None,
    config: ExperimentConfig | None = None,
    coast_time: float = 0.0,
    joint_stop_timeconst: float | None = None,
) -> ExperimentRun:
    """The paper's controller ``kind`` (nominal Pinocchio model) on the MuJoCo arm;
    after a safety stop (other than a blow-up), ``coast_time`` s with motors off.

    ``joint_stop_timeconst`` (s): the time constant of MuJoCo's joint-limit
    constraint (``jnt_solref[:, 0]``; None keeps MuJoCo's default, 20 ms), for
    the joint-stop stiffness rows of docs/experiment.md."""
    cfg = config or ExperimentConfig()
    if cfg.substeps < 1:
        raise SelfmotionError(f"substeps must be >= 1, got {cfg.substeps}")
    controller = build_controller(scenario, kind, options)
    if cfg.gain_cap is not None:
        controller = capped_gain_controller(controller, scenario, cfg.gain_cap)
    model = build_wam7_model(cfg.differences, timestep=scenario.dt / cfg.substeps)
    if joint_stop_timeconst is not None:
        model.jnt_solref[:, 0] = joint_stop_timeconst
    plant = MujocoPlant(model, cfg.substeps, cfg.encoder, cfg.velocity_loop)
    robot = scenario.robot
    monitor = WamSafetySystem(
        plant,
        robot.lower,
        robot.upper,
        fault_current=cfg.fault_current,
        current_fault=cfg.current_fault,
        stop_at_joint_limit=cfg.stop_at_joint_limit,
        fault_filter=cfg.fault_filter,
    )
    loop = options.loop if options is not None else "auto"
    result = simulate_scenario(scenario, controller, plant, monitor, "mujoco", loop)
    result.log.meta["plant"] = cfg.to_dict()
    t, current = monitor.currents()
    coast = None
    stop = result.stop
    if coast_time > 0.0 and stop is not None and stop.reason != "non_finite":
        coast = motors_off(plant, float(result.log.t[-1]), coast_time, scenario.dt)
        coast.meta["controller"] = f"{kind}, motors off"
    return ExperimentRun(result=result, current_t=t, current=current, coast=coast)
