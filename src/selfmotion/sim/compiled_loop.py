"""The compiled simulation loop: a short loop over the step's stages.

Per control step k (t = k dt), as the Python loop (sim/loop.py): the control
step at the measured state, the log row, then ``substeps`` implicit plant
substeps (control.stages.plant_substep) on the plant's own model (or
q += dt qd_cmd in kinematic mode), then the safety rules
(sim.safety.check_step). A run ends at t_final, at the first step that is not
OK, or at the first safety stop, whose terminal row records the state reached
(x, e and beta from the step's sense stage alone).

The control step is the real-time API's (control.realtime_step: the same
stages as control.step.control_step, with its input and output checks), passed
in as a first-class function. So the loop itself is compiled only per plant and
monitor variant, and the step once per set of controller flags for the loop and
the real-time API alike, instead of once more inside every loop variant (about
45 s of compile each, docs/simulation.md, "What a cold compile costs"). Where
the checks differ from the bare step: a step whose command comes out non-finite
stops the run with NON_FINITE at that step (zero command logged), and a
non-finite state with no monitor to stop it ends the run with INVALID_STATE at
the next step, instead of integrating NaN.

The safety monitor rides in two vectors, monitor and monitor_flags
(sim.monitor_kernels: their layout, and the contact rule's distances).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from numba import literally, types

from selfmotion.control import pack as P
from selfmotion.control import variants as cv
from selfmotion.control.dispatch import make_spec
from selfmotion.control.realtime_step import BUFFER_FIELDS, SENSE_ONLY, STEP, buffer_views
from selfmotion.control.stages import plant_substep
from selfmotion.control.step import frames_offset, output_views, unpack_chain
from selfmotion.core import status as S
from selfmotion.core.jit import njit
from selfmotion.geometry import block as gb
from selfmotion.robot import chain_kinematics as ck
from selfmotion.sim.monitor_kernels import (
    M_BLOCK,
    M_CONTACT,
    M_HAS,
    M_JOINT,
    M_TORQUE,
    contact_distances,
)
from selfmotion.sim.safety import (
    RULE_LOWER,
    RULE_NON_FINITE,
    RULE_NONE,
    RULE_TORQUE,
    RULE_UPPER,
    check_step,
    contact_rule,
)

__all__ = [
    "LOOP_SIGNATURE",
    "loop_for",
    "run_loop",
    "specialised_loop",
]

@njit(cache=True, inline="always", error_model="numpy")
def _inputs_finite(q: np.ndarray, qd: np.ndarray, x_d: np.ndarray, xd_d: np.ndarray) -> bool:
    """Every entry of the step's inputs is finite (sim.safety.input_stop; a pose target's
    quaternion included)."""
    for v in (q, qd, x_d, xd_d):
        for i in range(v.size):
            if not np.isfinite(v[i]):
                return False
    return True


@njit(cache=True, inline="always", error_model="numpy")
def _sense(
    step: Any, buf: np.ndarray, ip: np.ndarray, q: np.ndarray, qd: np.ndarray,
    x_d: np.ndarray, xd_d: np.ndarray,
) -> int:  # fmt: skip
    """The step's sense stage alone (x, e, beta and a pose task's e_rot at q; no command,
    the memory untouched): its status."""
    b = ip.size - BUFFER_FIELDS + SENSE_ONLY
    ip[b] = 1
    code = step(buf, ip, q, qd, x_d, xd_d)
    ip[b] = 0
    return code


@njit(cache=True, inline="always", error_model="numpy")
def _unsensed(x: np.ndarray, e: np.ndarray, beta: np.ndarray, e_rot: np.ndarray) -> None:
    """x, e, beta and e_rot NaN: a row where nothing was sensed (a non-finite input or
    state), as the Python loop logs it."""
    for v in (x, e, beta, e_rot):
        for i in range(v.size):
            v[i] = np.nan


@njit(cache=True, error_model="numpy")
def run_loop(
    spec: str,
    step: Any,
    buf: np.ndarray,
    ip: np.ndarray,
    plant_fp: np.ndarray,
    plant_ee: int,
    plant_friction: np.ndarray,
    substeps: int,
    shared_frames: bool,
    q: np.ndarray,
    qd: np.ndarray,
    xs_d: np.ndarray,
    xds_d: np.ndarray,
    steps: int,
    monitor: np.ndarray,
    monitor_flags: np.ndarray,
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
    log_e_rot: np.ndarray,
) -> tuple[int, int, int, float, float, float]:
    """Run the loop; q and qd hold the final state on return, the buffer the
    controller's memory.

    step: the real-time step of the run's method (control.realtime_step.realtime_step,
    a first-class function, so the control step is compiled once per set of spec
    flags, for this loop and the real-time API alike), its sense stage alone for the
    terminal row (ip's SENSE_ONLY field); buf, ip: its buffer
    (control.realtime_step.buffer_layout: the packed controller, memory, scratch,
    output, dt, kinematic or dynamic, the kernel's addresses). ``spec`` carries
    the plant's and the monitor's flags only (a prismatic joint in the plant's
    chain, the contact rule).

    A pose task (the packed controller's ``ip[I_TASK]`` != 0) takes rows of 7
    (position, quaternion w x y z) in xs_d and of 6 (m/s, rad/s) in xds_d; the log
    keeps the position part in log_x_d, and the orientation error log3(R_d R^T)
    (rad) of every row in log_e_rot (untouched for a position task).

    shared_frames: the plant's chain is the controller's (the same packed
    floats), so the plant's first substep, at the q the control step just
    saw, takes M(q) and the bias from the frames the control step left in its
    scratch instead of computing them again (the same numbers).

    monitor, monitor_flags: the module docstring. Returns (rows, code, joint,
    value, t_stop, distance): code is a core.status code (OK = completed),
    joint 0-based (-1 if none; the monitored pair for a COLLISION), value the
    check_step value (fraction of the step for a joint-limit crossing or a
    contact, tau_i for a torque limit), distance the touching pair's distance
    at the end of the step (m, COLLISION only).
    """
    literally(spec)
    n = q.size
    nb = ip[P.I_NB]
    fp, _mem, ws, out, dt, dynamic = buffer_views(buf, ip)
    tau, qd_cmd, w, e_n, x, e, beta = output_views(out, n, nb)
    q_before = np.empty(n)
    qd_meas = np.empty(n)
    no_qd = np.zeros(n)
    bias = np.empty(n)
    plant_ws = np.empty(2 * n * n + n)
    chain_ws = np.empty(ck.chain_workspace_size(n))
    ctrl_ws = ws[frames_offset(n, nb) : frames_offset(n, nb) + ck.chain_workspace_size(n)]
    big_m = np.empty((n, n))
    plant = unpack_chain(plant_fp, 0, plant_ee, n)
    gain = fp[ip[P.I_GAIN] : ip[P.I_GAIN] + n]
    viscous = plant_friction[0:n]
    coulomb = plant_friction[n : 2 * n]
    lower = monitor[0:n]
    upper = monitor[n : 2 * n]
    torque_limit = monitor[2 * n : 3 * n]
    rows = 0
    code = S.OK
    joint = -1
    value = 0.0
    t_stop = 0.0
    distance = 0.0
    contact = monitor_flags[M_HAS] != 0 and monitor_flags[M_CONTACT] != 0
    nk = 0
    mws_size = 0
    if contact:
        bo = monitor_flags[M_BLOCK]
        nk = int(monitor[bo + gb.B_K])
        ng = int(monitor[bo + gb.B_G])
        mws_size = ck.chain_workspace_size(n) + gb.FRAME_STRIDE * (n + 1) + 6 * n
        mws_size += gb.block_scratch_size(ng, nk, nk)
    margin = monitor[3 * n] if contact else 0.0
    mws = np.empty(mws_size)
    d_prev = np.empty(nk)
    d_cur = np.empty(nk)
    if contact:
        contact_distances(spec, monitor, monitor_flags, q, mws, d_prev)
    pose = ip[P.I_TASK] != 0
    # the task region's orientation error (control.realtime_step: the sense stage's
    # rest region, tasks.compiled.task_region_views)
    eo = frames_offset(n, nb) + ck.chain_workspace_size(n) + 6 * n + 12
    e_rot = ws[eo : eo + 3]
    h = dt / substeps
    for k in range(steps + 1):
        t = k * dt
        if not _inputs_finite(q, qd, xs_d[k], xds_d[k]):
            # sim.safety.input_stop: no command (zeros), nothing sensed (NaN)
            code = S.INVALID_STATE
            for i in range(out.size):
                out[i] = 0.0
            _unsensed(x, e, beta, e_rot)
        else:
            code = step(buf, ip, q, qd, xs_d[k], xds_d[k])
            if code == S.NON_FINITE:
                # the step zeroed its output for a non-finite command: x, e, beta again
                _sense(step, buf, ip, q, no_qd, xs_d[k], xds_d[k])
        # the log row element by element: a row view (log_q[rows] = q) costs
        # numba more than the copy itself at this size
        log_t[rows] = t
        for i in range(n):
            log_q[rows, i] = q[i]
            log_qd[rows, i] = qd[i]
            log_qd_ref[rows, i] = qd_cmd[i]
            log_tau[rows, i] = tau[i]
            log_w[rows, i] = w[i]
            log_e_n[rows, i] = e_n[i]
        for b in range(nb):
            log_beta[rows, b] = beta[b]
        for r in range(3):
            log_x[rows, r] = x[r]
            log_x_d[rows, r] = xs_d[k, r]
            log_e[rows, r] = e[r]
            if pose:
                log_e_rot[rows, r] = e_rot[r]
        rows += 1
        if code != S.OK:
            t_stop = t
            break
        if k == steps:
            break
        for i in range(n):
            q_before[i] = q[i]
        if dynamic:
            for i in range(n):
                qd_meas[i] = qd[i]
            for sub in range(substeps):
                if sub == 0 and shared_frames:
                    cv.mass_from_frames_stage(spec, plant, big_m, ctrl_ws)
                    cv.bias_stage(spec, plant, qd, bias, ctrl_ws)
                else:
                    cv.mass_stage(spec, plant, q, big_m, chain_ws)
                    cv.bias_stage(spec, plant, qd, bias, chain_ws)
                if not plant_substep(
                    big_m, bias, viscous, coulomb, tau, gain, qd_meas, h, q, qd, plant_ws
                ):
                    code = S.PLANT_NOT_PD
                    break
            if code != S.OK:
                t_stop = t
                break
        else:
            for i in range(n):
                qd[i] = qd_cmd[i]
                q[i] += dt * qd[i]
        if monitor_flags[M_HAS] != 0:
            rule, joint, value = check_step(
                q_before,
                q,
                tau,
                lower,
                upper,
                torque_limit,
                monitor_flags[M_TORQUE] != 0 and dynamic,
                monitor_flags[M_JOINT] != 0,
            )
            if contact and rule != RULE_NON_FINITE:
                # CollisionMonitor.check: the contact wins if it comes strictly first
                contact_distances(spec, monitor, monitor_flags, q, mws, d_cur)
                hit, frac = contact_rule(d_prev, d_cur, margin)
                core_frac = value if (rule == RULE_LOWER or rule == RULE_UPPER) else 0.0
                if hit >= 0 and (rule == RULE_NONE or frac < core_frac):
                    rule, joint, value = S.COLLISION, hit, frac
                    distance = d_cur[hit]
                for i in range(nk):
                    d_prev[i] = d_cur[i]
            if rule != RULE_NONE:
                if rule == RULE_NON_FINITE:
                    code = S.NON_FINITE
                elif rule == RULE_TORQUE:
                    code = S.TORQUE_LIMIT
                elif rule == RULE_LOWER:
                    code = S.JOINT_LIMIT_LOWER
                elif rule == RULE_UPPER:
                    code = S.JOINT_LIMIT_UPPER
                else:
                    code = S.COLLISION
                t_stop = t
                # the terminal row: x, e, beta at the state reached (the sense stage
                # alone; the velocity is not used there, and a non-finite q gives NaN)
                if _sense(step, buf, ip, q, no_qd, xs_d[k + 1], xds_d[k + 1]) != S.OK:
                    _unsensed(x, e, beta, e_rot)
                log_t[rows] = t + dt
                log_q[rows] = q
                log_qd[rows] = qd
                log_beta[rows] = beta
                for r in range(3):
                    log_x[rows, r] = x[r]
                    log_x_d[rows, r] = xs_d[k + 1, r]
                    log_e[rows, r] = e[r]
                    if pose:
                        log_e_rot[rows, r] = e_rot[r]
                rows += 1
                break
    return rows, code, joint, value, t_stop, distance


_V = types.float64[::1]
_M = types.float64[:, ::1]
_I = types.int64[::1]
LOOP_SIGNATURE = types.Tuple(
    (types.int64, types.int64, types.int64, types.float64, types.float64, types.float64)
)(
    STEP, _V, _I,  # step, buf, ip
    _V, types.int64, _V, types.int64, types.boolean,  # the plant
    _V, _V, _M, _M, types.int64,  # q, qd, xs_d, xds_d, steps
    _V, _I,  # monitor, monitor_flags
    _V, _M, _M, _M, _M, _M, _M, _M, _M, _M, _M, _M,  # the log: t, q, ..., e_n, e_rot
)  # fmt: skip
"""run_loop's arguments after the spec: the step first (control.realtime_step.STEP)."""


@functools.cache
def specialised_loop(contact: bool, prismatic: bool = True) -> Any:
    """:func:`run_loop` for runs with or without the contact rule and a prismatic joint in
    the plant's chain: a compiled function of the control step (a first-class
    function, control.realtime_step) and run_loop's other arguments. Every method
    and every set of controller flags shares it, so it is compiled once (per
    variant) and cached on disk; the control step is the real-time step's, compiled
    once per set of spec flags, and a method's own kernel when a run first uses it."""
    # only the plant's and the monitor's stages read the spec here
    spec = make_spec(None, False, contact, False, prismatic, False, False)

    @njit(cache=True, error_model="numpy")
    def run(  # type: ignore[no-untyped-def]
        step, buf, ip, plant_fp, plant_ee, plant_friction, substeps, shared_frames, q,
        qd, xs_d, xds_d, steps, monitor, monitor_flags, log_t, log_q, log_qd, log_qd_ref,
        log_tau, log_w, log_beta, log_x, log_x_d, log_e, log_e_n, log_e_rot,
    ):
        return run_loop(
            spec, step, buf, ip, plant_fp, plant_ee, plant_friction, substeps,
            shared_frames, q, qd, xs_d, xds_d, steps, monitor, monitor_flags, log_t, log_q,
            log_qd, log_qd_ref, log_tau, log_w, log_beta, log_x, log_x_d, log_e, log_e_n,
            log_e_rot,
        )  # fmt: skip

    return run


@functools.cache
def loop_for(contact: bool, prismatic: bool = True) -> Any:
    """:func:`specialised_loop` compiled (or loaded from the cache) for
    :data:`LOOP_SIGNATURE` and closed to other signatures, so the step argument is
    always a first-class function (one machine code for every method)."""
    run = specialised_loop(contact, prismatic)
    run.compile(LOOP_SIGNATURE)
    run.disable_compile()
    return run
