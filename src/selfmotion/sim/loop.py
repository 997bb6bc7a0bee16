"""The closed loop: controller and plant step together and write a log.

Order of one step k (t = k dt): measure (q_k, qd_k); the controller forms its
command from them and x_d(t_k); the log records both; the plant applies the
command for dt; the safety monitor inspects the step. A run ends at t_final,
at the first safety stop, or when the controller reports a status other than
OK; the log always holds everything up to that point and ``stop`` says why.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Literal

import numpy as np

from selfmotion.control.torque import ControlOutput, TaskSpaceController
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.status import Status as Code
from selfmotion.core.validation import FloatArray
from selfmotion.methods.base import StepStatus
from selfmotion.methods.options import Engine
from selfmotion.scenarios.trajectory import Trajectory
from selfmotion.sim.log import RunLog
from selfmotion.sim.plant import Plant, PlantError
from selfmotion.sim.safety import SafetyMonitor, StopEvent, command_stop, input_stop
from selfmotion.subtasks.base import evaluate_subtasks

if TYPE_CHECKING:
    from selfmotion.scenarios.paper import Scenario

__all__ = [
    "RunResult",
    "Status",
    "simulate",
    "simulate_scenario",
]

Status = Literal["completed", "stopped"]


@dataclass
class RunResult:
    """A run's log, how it ended, and its wall time (s)."""

    log: RunLog
    status: Status
    stop: StopEvent | None
    wall_time: float


def simulate(
    controller: TaskSpaceController,
    plant: Plant,
    trajectory: Trajectory,
    q0: FloatArray,
    qd0: FloatArray,
    t_final: float,
    dt: float,
    monitor: SafetyMonitor | None = None,
    mode: str = "dynamic",
    engine: Engine = "auto",
) -> RunResult:
    """Run ``controller`` on ``plant`` from (q0, qd0) for t in [0, t_final].

    ``engine``: "python" steps the objects below; "compiled" runs the whole
    loop as one numba function (sim/compiled_loop.py; every built-in method on a
    serial revolute arm) and raises if the configuration has no compiled
    form; "auto" (default) takes the compiled loop where it applies. Both give
    the same log to round-off (tests/sim/test_compiled.py).
    """
    start = time.perf_counter()
    if engine not in ("auto", "python", "compiled"):
        raise SelfmotionError(f"unknown engine {engine!r}: use 'auto', 'python' or 'compiled'")
    from selfmotion.methods.obstacle_constraint import check_clearance_rows

    check_clearance_rows(controller.resolver, controller.subtasks)
    if engine != "python":
        from selfmotion.sim import compiled

        setup = compiled.prepare(controller, plant, monitor)
        if not isinstance(setup, str):
            clog, cstop = compiled.simulate_compiled(
                setup, controller, plant, trajectory, q0, qd0, t_final, dt, monitor
            )
            return _finish(clog, cstop, controller, mode, dt, t_final, start, "compiled")
        if engine == "compiled":
            raise SelfmotionError(f"no compiled loop for this run: {setup}")
    steps = round(t_final / dt)
    model = controller.model
    n = model.n
    n_beta = sum(s.size for s in controller.subtasks)
    log = RunLog.allocate(steps + 2, n, n_beta)
    if controller.task.has_orientation:
        log.e_rot = np.full((steps + 2, 3), np.nan)
    controller.reset()
    plant.reset(q0, qd0)
    stop: StopEvent | None = None
    rows = 0
    for k in range(steps + 1):
        t = k * dt
        q, qd = plant.q, plant.qd
        x_d, xd_d = trajectory(t)
        stop = input_stop(t, q, qd, x_d, xd_d)
        if stop is not None:
            _record_refused(log, rows, t, q, qd, x_d)
            rows += 1
            break
        if plant.needs_torque:
            out = controller.step(t, q, qd, x_d, xd_d, dt)
        else:
            out = _kinematic_output(controller, t, q, qd, x_d, xd_d, dt)
        if out.status is StepStatus.OK and not _command_finite(out, plant.needs_torque):
            controller.reset()  # no non-finite history kept (the real-time step's rule)
            out = _zero_command(out)
            stop = command_stop(t)
        _record(log, rows, t, q, qd, x_d, out)
        rows += 1
        if stop is not None:
            break
        if out.status is not StepStatus.OK:
            stop = StopEvent(t, out.status.reason, None, None, out.message)
            break
        if k == steps:
            break
        try:
            plant.apply(out, dt)
        except PlantError as exc:
            stop = StopEvent(t, Code.PLANT_NOT_PD.reason, None, None, str(exc))
            break
        if monitor is not None:
            stop = monitor.check(t, q, t + dt, plant.q, out.tau if plant.needs_torque else None)
        if stop is not None:
            _record_terminal(log, rows, t + dt, plant.q, plant.qd, trajectory, controller)
            rows += 1
            break
    log.truncate(rows)
    return _finish(log, stop, controller, mode, dt, t_final, start, "python")


def _finish(
    log: RunLog,
    stop: StopEvent | None,
    controller: TaskSpaceController,
    mode: str,
    dt: float,
    t_final: float,
    start: float,
    engine: str,
) -> RunResult:
    log.meta.update(
        controller=controller.name,
        mode=mode,
        dt=dt,
        t_final=t_final,
        stop=None if stop is None else stop.to_dict(),
        n=controller.model.n,
        engine=engine,
    )
    status: Status = "completed" if stop is None else "stopped"
    return RunResult(log=log, status=status, stop=stop, wall_time=time.perf_counter() - start)


def simulate_scenario(
    scenario: Scenario,
    controller: TaskSpaceController,
    plant: Plant,
    monitor: SafetyMonitor | None = None,
    mode: str = "dynamic",
    engine: Engine = "auto",
) -> RunResult:
    """:func:`simulate` with the scenario's trajectory, start, horizon and control period."""
    return simulate(
        controller,
        plant,
        scenario.trajectory,
        scenario.q0,
        scenario.qd0,
        scenario.t_final,
        scenario.dt,
        monitor,
        mode,
        engine,
    )


def _kinematic_output(
    controller: TaskSpaceController,
    t: float,
    q: FloatArray,
    qd: FloatArray,
    x_d: FloatArray,
    xd_d: FloatArray,
    dt: float,
) -> ControlOutput:
    n = q.size
    ref = controller.reference(t, q, qd, x_d, xd_d, dt)
    return ref.output(np.full(n, np.nan), np.zeros(n))


def _record(
    log: RunLog,
    k: int,
    t: float,
    q: FloatArray,
    qd: FloatArray,
    x_d: FloatArray,
    out: ControlOutput,
) -> None:
    log.t[k] = t
    log.q[k] = q
    log.qd[k] = qd
    log.qd_ref[k] = out.qd_ref
    log.tau[k] = out.tau
    log.w[k] = out.w
    log.beta[k] = out.subtasks.beta
    log.x[k] = out.x
    log.x_d[k] = x_d[:3]  # the position part of a pose target
    log.e[k] = out.e
    log.e_n[k] = out.e_n
    if log.e_rot is not None and out.e_rot is not None:
        log.e_rot[k] = out.e_rot


def _command_finite(out: ControlOutput, dynamic: bool) -> bool:
    """The step's command (qd_ref, and tau in dynamic mode) is finite."""
    return bool(np.isfinite(out.qd_ref).all() and (not dynamic or np.isfinite(out.tau).all()))


def _zero_command(out: ControlOutput) -> ControlOutput:
    """``out`` with a zero command (tau, qd_ref, W, e_N) and status NON_FINITE; x, e and
    beta as the step computed them."""
    z = np.zeros_like(out.qd_ref)
    message = "the command came out non-finite"
    return replace(out, tau=z, qd_ref=z, w=z, e_n=z, status=StepStatus.NON_FINITE,
                   message=message)  # fmt: skip


def _record_refused(
    log: RunLog, k: int, t: float, q: FloatArray, qd: FloatArray, x_d: FloatArray
) -> None:
    """A step refused for a non-finite input (sim.safety.input_stop): no command (zeros),
    nothing sensed (NaN x, e, beta)."""
    log.t[k] = t
    log.q[k] = q
    log.qd[k] = qd
    log.qd_ref[k] = 0.0
    log.tau[k] = 0.0
    log.w[k] = 0.0
    log.e_n[k] = 0.0
    log.beta[k] = np.nan
    log.x[k] = np.nan
    log.x_d[k] = np.asarray(x_d, dtype=float)[:3]
    log.e[k] = np.nan


def _record_terminal(
    log: RunLog,
    k: int,
    t: float,
    q: FloatArray,
    qd: FloatArray,
    trajectory: Trajectory,
    controller: TaskSpaceController,
) -> None:
    """The state where the run stopped (no command is formed from it)."""
    kin = controller.model.kinematics(q)
    x_d, xd_d = trajectory(t)
    log.t[k] = t
    log.q[k] = q
    log.qd[k] = qd
    log.beta[k] = evaluate_subtasks(controller.subtasks, q, kin).beta
    log.x[k] = kin.x
    log.x_d[k] = x_d[:3]
    log.e[k] = x_d[:3] - kin.x
    if log.e_rot is not None:
        assert kin.rotation is not None and kin.angular is not None
        terms = controller.task.terms(kin.x, kin.rotation, kin.jacobian, kin.angular, x_d, xd_d)
        log.e_rot[k] = terms.orientation_error
