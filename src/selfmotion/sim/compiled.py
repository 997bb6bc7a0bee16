"""The closed loop of ``sim.loop.simulate`` compiled whole, for the APF controllers.

``simulate`` steps Python objects: a controller, a plant, a monitor. Each step
makes about fifteen calls into Pinocchio and numba, and their call overhead is
most of the ~75 microseconds a step costs. Tuning (uDEAS, thousands of 10 s
runs) and benchmarking need it faster, so for the configurations below the
whole run is one numba function built from the same kernels the Python path
calls (``selfmotion.kernels``, ``robot.chain``, ``sim.safety.check_step``):

* controller: :class:`TaskSpaceController` with an :class:`ApfResolver` whose
  weights are W = I or :class:`FuzzyWeights` (any membership family, exact or
  grid centroid), subtasks made of :class:`JointLimitSubtask` and
  :class:`ManipulabilitySubtask` blocks;
* plant: :class:`RigidBodyPlant` (any number of substeps, its own model, which
  may differ from the controller's) or :class:`KinematicPlant`;
* models: serial chains of revolute joints (``robot.chain``);
* monitor: :class:`SafetyMonitor` or none; any trajectory (sampled at the
  control instants before the run).

Anything else (baselines, a user's weight policy or subtask, MuJoCo) runs on
the Python loop. ``simulate(engine="auto")`` picks this path when it applies;
tests/sim/test_compiled.py checks that both paths give the same log to
round-off.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from selfmotion import kernels
from selfmotion.control.apf import ApfResolver, _identity_engine
from selfmotion.control.base import StepStatus
from selfmotion.control.weights import IdentityWeights
from selfmotion.errors import SelfmotionError
from selfmotion.fuzzy.weights import FuzzyWeights
from selfmotion.robot.chain import SerialChain, chain_dynamics, chain_kinematics
from selfmotion.sim.log import RunLog
from selfmotion.sim.plant import KinematicPlant, RigidBodyPlant
from selfmotion.sim.safety import RULE_NONE, SafetyMonitor, StopEvent, check_step, stop_event
from selfmotion.subtasks.joint_limits import JointLimitSubtask
from selfmotion.subtasks.manipulability import ManipulabilitySubtask
from selfmotion.validation import FloatArray

if TYPE_CHECKING:
    from selfmotion.control.torque import TaskSpaceController
    from selfmotion.scenarios.trajectory import Trajectory
    from selfmotion.sim.plant import Plant

# How the compiled run ended (the first element of _run's answer).
END_COMPLETED = 0
END_SINGULAR = 1  # the controller reported a singular Jacobian
END_NO_RULE = 2  # no fuzzy rule fired (an error, as on the Python path)
END_PLANT_PD = 3  # the plant's M + h D is not positive definite (an error)
END_SAFETY = 4  # the monitor stopped the run (rule, joint, value follow)

BLOCK_JOINT_LIMITS = 0
BLOCK_MANIPULABILITY = 1


@dataclass(frozen=True)
class _Setup:
    """Everything the compiled run needs, gathered from the Python objects."""

    ctrl: SerialChain
    plant: SerialChain
    same_model: bool
    dynamic: bool
    substeps: int
    resolver: ApfResolver
    fuzzy: tuple[Any, ...]
    adaptive: bool
    input_scale: float
    block_kind: np.ndarray
    block_lower: np.ndarray
    block_upper: np.ndarray
    n_beta: int


def prepare(
    controller: TaskSpaceController, plant: Plant, monitor: SafetyMonitor | None
) -> _Setup | str:
    """What the compiled run needs, or why this configuration has no compiled form."""
    from selfmotion.control.torque import TaskSpaceController

    if type(controller) is not TaskSpaceController:
        # a subclass or wrapper may change step(); only the Python loop calls it
        return f"the controller is a {type(controller).__name__}, not a TaskSpaceController"
    resolver = controller.resolver
    if type(resolver) is not ApfResolver:
        return f"the resolver {getattr(resolver, 'name', resolver)!r} is not an ApfResolver"
    weights = resolver.weights
    if type(weights) not in (IdentityWeights, FuzzyWeights):
        return "the weight policy is neither W = I nor FuzzyWeights"
    for s in controller.subtasks:
        if type(s) not in (JointLimitSubtask, ManipulabilitySubtask):
            return f"the subtask {getattr(s, 'name', s)!r} has no compiled form"
    if type(plant) not in (RigidBodyPlant, KinematicPlant):
        return f"the plant {type(plant).__name__} has no compiled form"
    if monitor is not None and type(monitor) is not SafetyMonitor:
        return f"the monitor {type(monitor).__name__} has no compiled form"
    dynamic = isinstance(plant, RigidBodyPlant)
    plant_model = plant.model if isinstance(plant, RigidBodyPlant) else controller.model
    try:
        # read afresh for every run (about 0.1 ms each), so never stale
        ctrl_chain = SerialChain.from_model(controller.model)
        plant_chain = (
            ctrl_chain if plant_model is controller.model else SerialChain.from_model(plant_model)
        )
    except SelfmotionError as exc:
        return str(exc)
    n = controller.model.n
    if isinstance(weights, FuzzyWeights):
        fuzzy, adaptive, scale = weights.engine.arrays, True, weights.input_scale
    else:
        fuzzy, adaptive, scale = _identity_engine().arrays, False, 1.0
    kinds, lowers, uppers = [], [], []
    for s in controller.subtasks:
        if isinstance(s, JointLimitSubtask):
            kinds.append(BLOCK_JOINT_LIMITS)
            lowers.append(s.lower)
            uppers.append(s.upper)
        else:
            kinds.append(BLOCK_MANIPULABILITY)
            lowers.append(np.zeros(n))
            uppers.append(np.zeros(n))
    return _Setup(
        ctrl=ctrl_chain,
        plant=plant_chain,
        same_model=plant_model is controller.model,
        dynamic=dynamic,
        substeps=plant.substeps if isinstance(plant, RigidBodyPlant) else 1,
        resolver=resolver,
        fuzzy=fuzzy,
        adaptive=adaptive,
        input_scale=float(scale),
        block_kind=np.array(kinds, dtype=np.int64),
        block_lower=np.array(lowers, dtype=float).reshape(len(kinds), n),
        block_upper=np.array(uppers, dtype=float).reshape(len(kinds), n),
        n_beta=sum(s.size for s in controller.subtasks),
    )


def sample_trajectory(trajectory: Trajectory, times: FloatArray) -> tuple[FloatArray, FloatArray]:
    """x_d and xd_d at every time (rows), through the trajectory's ``sample`` if it has one."""
    sample = getattr(trajectory, "sample", None)
    if sample is not None:
        xs, xds = sample(times)
        return np.ascontiguousarray(xs, dtype=float), np.ascontiguousarray(xds, dtype=float)
    rows = [trajectory(float(t)) for t in times]
    return (
        np.ascontiguousarray([r[0] for r in rows], dtype=float),
        np.ascontiguousarray([r[1] for r in rows], dtype=float),
    )


def simulate_compiled(
    setup: _Setup,
    controller: TaskSpaceController,
    plant: Plant,
    trajectory: Trajectory,
    q0: FloatArray,
    qd0: FloatArray,
    t_final: float,
    dt: float,
    monitor: SafetyMonitor | None,
    mode: str,
) -> tuple[RunLog, StopEvent | None]:
    """The run of ``simulate``, compiled, with the ``setup`` :func:`prepare` made.

    Returns the truncated log and the stop event (None if the run completed).
    On return the plant holds the final state and the controller the state it
    would hold after the Python loop (previous W and qd_ref).
    """
    steps = round(t_final / dt)
    n = controller.model.n
    # one instant past t_final, for the terminal row of a stop in the last step
    xs_d, xds_d = sample_trajectory(trajectory, np.arange(steps + 2, dtype=float) * dt)
    log = RunLog.allocate(steps + 2, n, setup.n_beta)
    controller.reset()
    plant.reset(q0, qd0)
    apf = setup.resolver.settings
    gains = controller.gains
    mon = monitor
    torque_limit = (
        mon.torque_limit if mon is not None and mon.torque_limit is not None else np.zeros(n)
    )
    out = _run(
        setup.ctrl.arrays,
        setup.ctrl.viscous,
        setup.ctrl.coulomb,
        setup.plant.arrays,
        setup.plant.viscous,
        setup.plant.coulomb,
        setup.same_model,
        setup.dynamic,
        setup.substeps,
        np.array(plant.q, dtype=float),
        np.array(plant.qd, dtype=float),
        xs_d,
        xds_d,
        dt,
        steps,
        np.asarray(apf.alpha, dtype=float) * np.ones(3),
        float(apf.ks),
        apf.projection == "eq45",
        int(apf.w_iterations),
        setup.input_scale,
        setup.fuzzy,
        setup.adaptive,
        np.asarray(controller._k, dtype=float),
        bool(gains.feedforward_acceleration),
        gains.reference_hold == "midpoint",
        setup.block_kind,
        setup.block_lower,
        setup.block_upper,
        mon is not None,
        mon.lower if mon is not None else np.zeros(n),
        mon.upper if mon is not None else np.zeros(n),
        torque_limit,
        mon is not None and mon.torque_limit is not None,
        mon is not None and mon.stop_at_joint_limit,
        log.t,
        log.q,
        log.qd,
        log.qd_ref,
        log.tau,
        log.w,
        log.beta,
        log.x,
        log.x_d,
        log.e,
        log.e_n,
    )
    rows, end, rule, joint, value, t_stop, q_end, qd_end, w_prev, has_w, qr_prev, has_qr = out
    plant.q = q_end
    plant.qd = qd_end
    setup.resolver._w_prev = w_prev if has_w else None
    controller._qd_ref_prev = qr_prev if has_qr else None
    log.truncate(int(rows))
    if end == END_NO_RULE:
        raise SelfmotionError("no fuzzy rule fired: the input sets do not cover the input")
    if end == END_PLANT_PD:
        raise SelfmotionError(
            "the plant's M + h D is not positive definite: check the model's inertias"
        )
    stop: StopEvent | None = None
    if end == END_SINGULAR:
        stop = StopEvent(
            float(t_stop),
            StepStatus.SINGULAR.value,
            None,
            None,
            "the Jacobian is singular: J W^-1 J^T is not positive definite",
        )
    elif end == END_SAFETY and mon is not None:
        stop = stop_event(
            int(rule),
            int(joint),
            float(value),
            float(t_stop),
            float(t_stop) + dt,
            mon.lower,
            mon.upper,
            torque_limit,
        )
    return log, stop


@njit(cache=True)
def _subtasks(
    q: np.ndarray,
    jac: np.ndarray,
    axes: np.ndarray,
    kinds: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    beta: np.ndarray,
    grad: np.ndarray,
) -> None:
    """Stack the blocks' beta and gradient in order (subtasks.base.evaluate_subtasks)."""
    n = q.size
    row = 0
    grad[:, :] = 0.0
    for b in range(kinds.size):
        if kinds[b] == 0:
            bj, slope = kernels.joint_limit_terms(q, lower[b], upper[b])
            for i in range(n):
                beta[row + i] = bj[i]
                grad[row + i, i] = slope[i]
            row += n
        else:
            bm, gm = kernels.manipulability(jac, axes)
            beta[row] = bm
            grad[row, :] = gm
            row += 1


@njit(cache=True)
def _run(
    ctrl: tuple,
    ctrl_viscous: np.ndarray,
    ctrl_coulomb: np.ndarray,
    plant: tuple,
    plant_viscous: np.ndarray,
    plant_coulomb: np.ndarray,
    same_model: bool,
    dynamic: bool,
    substeps: int,
    q0: np.ndarray,
    qd0: np.ndarray,
    xs_d: np.ndarray,
    xds_d: np.ndarray,
    dt: float,
    steps: int,
    alpha: np.ndarray,
    ks: float,
    transpose: bool,
    iterations: int,
    input_scale: float,
    fuzzy: tuple,
    adaptive: bool,
    gain: np.ndarray,
    feedforward: bool,
    midpoint: bool,
    kinds: np.ndarray,
    block_lower: np.ndarray,
    block_upper: np.ndarray,
    has_monitor: bool,
    mon_lower: np.ndarray,
    mon_upper: np.ndarray,
    torque_limit: np.ndarray,
    check_torque: bool,
    stop_at_joint_limit: bool,
    log_t: np.ndarray,
    log_q: np.ndarray,
    log_qd: np.ndarray,
    log_qd_ref: np.ndarray,
    log_tau: np.ndarray,
    log_w: np.ndarray,
    log_beta: np.ndarray,
    log_x: np.ndarray,
    log_x_d: np.ndarray,
    log_e: np.ndarray,
    log_e_n: np.ndarray,
) -> tuple:
    """sim.loop.simulate with TaskSpaceController(ApfResolver) on the chain kernels.

    Step order, hold, plant and monitor are those of the Python loop; see the
    docstrings of sim.loop, control.torque, control.apf and sim.plant.
    """
    n = q0.size
    n_beta = log_beta.shape[1]
    q = q0.copy()
    qd = qd0.copy()
    beta = np.zeros(n_beta)
    grad = np.zeros((n_beta, n))
    w_prev = np.ones(n)
    has_w = False
    qr_prev = np.zeros(n)
    has_qr = False
    rows = 0
    end = 0
    rule = RULE_NONE
    joint = -1
    value = 0.0
    t_stop = 0.0
    damping = gain + plant_viscous
    big_m = np.zeros((n, n))
    big_c = np.zeros((n, n))
    grav = np.zeros(n)
    for k in range(steps + 1):
        t = k * dt
        x_d = xs_d[k]
        xd_d = xds_d[k]
        # ---- controller: reference (control/torque.py, control/apf.py)
        x, jac, axes = chain_kinematics(ctrl, q)
        e = x_d - x
        _subtasks(q, jac, axes, kinds, block_lower, block_upper, beta, grad)
        y = kernels.auxiliary_signals(beta, ks)
        w_start = w_prev if has_w else np.ones(n)
        qd_ref, w_new, e_n, status = kernels.apf_resolve(
            jac,
            grad,
            y,
            qd,
            xd_d + alpha * e,
            ks,
            transpose,
            w_start,
            iterations,
            input_scale,
            fuzzy,
            adaptive,
        )
        if status == 2:
            end = 2
            break
        ok = status == 0
        if ok:
            w_used = w_new
        else:
            qd_ref = np.zeros(n)
            w_used = w_start
            e_n = np.zeros(n)
        qd_cmd, qdd_ref = kernels.reference_command(qd_ref, qr_prev, ok and has_qr, dt, midpoint)
        if ok:
            w_prev = w_new
            has_w = True
            qr_prev = qd_ref
            has_qr = True
        # ---- torque (41)
        if dynamic:
            if ok:
                big_m, big_c, grav = chain_dynamics(ctrl, q, qd)
                fric = kernels.friction(ctrl_viscous, ctrl_coulomb, qd)
                qdd_ff = qdd_ref if feedforward else np.zeros(n)
                tau = kernels.torque_law(big_m, big_c, grav, fric, gain, qdd_ff, qd_cmd, qd, jac, e)
            else:
                tau = np.zeros(n)
        else:
            tau = np.full(n, np.nan)
        # ---- log (sim/loop.py _record)
        log_t[rows] = t
        log_q[rows] = q
        log_qd[rows] = qd
        log_qd_ref[rows] = qd_cmd
        log_tau[rows] = tau
        log_w[rows] = w_used
        log_beta[rows] = beta
        log_x[rows] = x
        log_x_d[rows] = x_d
        log_e[rows] = e
        log_e_n[rows] = e_n
        rows += 1
        if not ok:
            end = 1
            t_stop = t
            break
        if k == steps:
            break
        # ---- plant (sim/plant.py)
        q_before = q.copy()
        if dynamic:
            h = dt / substeps
            qd_meas = qd.copy()
            for sub in range(substeps):
                tau_s = tau - gain * (qd - qd_meas)
                if same_model and sub == 0:
                    bias = big_c @ qd + grav
                    mass_p = big_m
                else:
                    mass_p, cp, gp = chain_dynamics(plant, q, qd)
                    bias = cp @ qd + gp
                rhs = tau_s - bias - kernels.friction(plant_viscous, plant_coulomb, qd)
                dqd, pd = kernels.implicit_velocity_step(mass_p, rhs, damping, h)
                if not pd:
                    end = 3
                    break
                qd = qd + dqd
                q = q + h * qd
            if end == 3:
                break
        else:
            qd = qd_cmd.copy()
            q = q + dt * qd
        # ---- monitor (sim/safety.py)
        if has_monitor:
            rule, joint, value = check_step(
                q_before,
                q,
                tau,
                mon_lower,
                mon_upper,
                torque_limit,
                check_torque and dynamic,
                stop_at_joint_limit,
            )
            if rule != RULE_NONE:
                end = 4
                t_stop = t
                # terminal row (sim/loop.py _record_terminal)
                x1, jac1, axes1 = chain_kinematics(ctrl, q)
                _subtasks(q, jac1, axes1, kinds, block_lower, block_upper, beta, grad)
                log_t[rows] = t + dt
                log_q[rows] = q
                log_qd[rows] = qd
                log_beta[rows] = beta
                log_x[rows] = x1
                log_x_d[rows] = xs_d[k + 1]
                log_e[rows] = xs_d[k + 1] - x1
                rows += 1
                break
    return rows, end, rule, joint, value, t_stop, q, qd, w_prev, has_w, qr_prev, has_qr
