"""The control step of a packed controller, compiled: the one definition of its sequence.

    kinematics -> subtasks -> resolver -> reference hold -> torque law (41)

:func:`control_step` is what the compiled simulation loop, the real-time API
(selfmotion.control.realtime) and the benchmark run. The Python controller
(control/torque.py) runs the same stages around Pinocchio's kinematics and a
Python resolver object, for arms and methods that have no packed form.

Output vector ``out`` (float64, :func:`output_size`):
[tau (n) | qd_cmd (n) | w (n) | e_n (n) | x (3) | e (3) | beta (nb)].
tau is NaN in kinematic mode and zero on a step that is not OK.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import literally
from numba.extending import overload

from selfmotion.control import pack as P
from selfmotion.control import torque_map as tm
from selfmotion.control import variants as cv
from selfmotion.control.dispatch import literal_spec, resolve_stage
from selfmotion.control.pack import unpack_chain
from selfmotion.control.stages import hold_stage, torque_stage
from selfmotion.core import status as S
from selfmotion.core.jit import njit
from selfmotion.geometry import block as gb
from selfmotion.robot import chain as ch
from selfmotion.robot import chain_kinematics as ck
from selfmotion.subtasks import joint_limits as jl

__all__ = [
    "act_stage",
    "control_step",
    "control_step_on",
    "distance_stage",
    "frames_offset",
    "output_size",
    "output_views",
    "resolver_call",
    "sense_stage",
    "step_views",
    "subtasks_stage",
    "unpack_chain",
]


def output_size(n: int, n_beta: int) -> int:
    """Length of a control step's output vector."""
    return 4 * n + 6 + n_beta


@njit(cache=True, inline="always", error_model="numpy")
def output_views(
    out: np.ndarray, n: int, nb: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(tau, qd_cmd, w, e_n, x, e, beta): the parts of the output vector (module docstring)."""
    return (
        out[0:n],
        out[n : 2 * n],
        out[2 * n : 3 * n],
        out[3 * n : 4 * n],
        out[4 * n : 4 * n + 3],
        out[4 * n + 3 : 4 * n + 6],
        out[4 * n + 6 : 4 * n + 6 + nb],
    )


@njit(cache=True, inline="always", error_model="numpy")
def frames_offset(n: int, nb: int) -> int:
    """Where in ws :func:`control_step_on` leaves the chain frames at q (chain kernels' layout):
    after jac, axes (3 n each), grad (nb n), qd_ref, qdd_ref, y_phi (n each) and v (3)."""
    return 9 * n + nb * n + 3


def distance_stage(
    spec: str,
    fp: np.ndarray,
    off: int,
    n: int,
    ws: np.ndarray,
    frames: np.ndarray,
    beta: np.ndarray,
    grad: np.ndarray,
    row: int,
) -> int:
    """A distance block's rows of beta and grad from ``row`` on (geometry.block's
    distance block at ``fp[off:]``); the number of rows. Compiled in only when
    ``spec`` says the subtasks have a distance block (control.dispatch)."""
    raise NotImplementedError("compiled code only")


@overload(distance_stage, prefer_literal=True, jit_options={"error_model": "numpy"})
def _distance_stage(spec, fp, off, n, ws, frames, beta, grad, row):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if not s.distance:

        def none(spec, fp, off, n, ws, frames, beta, grad, row):  # type: ignore[no-untyped-def]
            return 0

        return none

    def impl(spec, fp, off, n, ws, frames, beta, grad, row):  # type: ignore[no-untyped-def]
        jo = gb.FRAME_STRIDE * (n + 1)
        gb.chain_frames_to_block(frames, n, ws, 0, ws, jo)
        # int(0): numba types a bare 0 as a literal and would compile the distance kernels
        # a second time (the Python and monitor callers pass an int64)
        fo = int(0)  # noqa: UP018, RUF046
        gb.distance_block_into(fp, off, ws, fo, ws, jo, beta, grad, row, ws, jo + 6 * n)
        return int(fp[off + gb.B_B])

    return impl


@njit(cache=True, inline="always", error_model="numpy")
def subtasks_stage(
    spec: str,
    fp: np.ndarray,
    ip: np.ndarray,
    q: np.ndarray,
    jac: np.ndarray,
    axes: np.ndarray,
    beta: np.ndarray,
    grad: np.ndarray,
    ws: np.ndarray,
    frames: np.ndarray,
) -> None:
    """Stack the blocks' beta and gradient in order (subtasks.base.evaluate_subtasks):
    joint limits (62) n rows, manipulability (63) one row, a distance block
    (obstacles, self-collision) one row per body pair. ``frames`` is the chain
    workspace with the joint frames at q (robot.chain.chain_frames_into), which
    the distance blocks read."""
    n = q.size
    bo = ip[P.I_BOUNDS]
    nblocks = ip[P.I_NBLOCKS]
    row = 0
    for b in range(nblocks):
        kind = ip[P.HEADER + b]
        if kind == P.BLOCK_JOINT_LIMITS:
            lo = bo + 2 * b * n
            jl.joint_limit_terms_at(q, fp, lo, fp, lo + n, beta, grad, row)
            row += n
        elif kind == P.BLOCK_MANIPULABILITY:
            # int(): one compile, not one for the literal row 0 and one for the others
            cv.manipulability_stage(spec, jac, axes, beta, grad, int(row), ws)
            row += 1
        else:
            row += distance_stage(spec, fp, ip[P.HEADER + nblocks + b], n, ws, frames, beta,
                                  grad, row)  # fmt: skip


@njit(cache=True, error_model="numpy")
def control_step(
    spec: str,
    fp: np.ndarray,
    ip: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    out: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    x_d: np.ndarray,
    xd_d: np.ndarray,
    dt: float,
    dynamic: bool,
) -> int:
    """One control step at the measured (q, qd) and the task (x_d, xd_d); a core.status code.

    mem is the controller's memory (control.pack), updated in place; ws is scratch
    (core.workspace); out receives the step's signals (module docstring).
    """
    literally(spec)
    chain = unpack_chain(fp, ip[P.I_CHAIN], ip[P.I_EE_JOINT], ip[P.I_N])
    return control_step_on(spec, 0, chain, fp, ip, mem, ws, out, q, qd, x_d, xd_d, dt, dynamic)


@njit(cache=True, inline="always", error_model="numpy")
def step_views(ws: np.ndarray, n: int, nb: int) -> tuple[
    np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
    np.ndarray, np.ndarray,
]:  # fmt: skip
    """(jac, axes, grad, qd_ref, qdd_ref, y_phi, v, cws, rest): the control step's arrays
    in its scratch ws. The chain frames (cws) stay there for the dynamics, and the
    compiled loop's plant finds them through the same :func:`frames_offset`."""
    o = 0
    jac = ws[o : o + 3 * n].reshape((3, n))
    o += 3 * n
    axes = ws[o : o + 3 * n].reshape((3, n))
    o += 3 * n
    grad = ws[o : o + nb * n].reshape((nb, n))
    o += nb * n
    qd_ref = ws[o : o + n]
    o += n
    qdd_ref = ws[o : o + n]
    o += n
    y_phi = ws[o : o + n]
    o += n
    v = ws[o : o + 3]
    o = frames_offset(n, nb)
    cws = ws[o : o + ck.chain_workspace_size(n)]
    o += ck.chain_workspace_size(n)
    return jac, axes, grad, qd_ref, qdd_ref, y_phi, v, cws, ws[o:]


@njit(cache=True, inline="always", error_model="numpy")
def sense_stage(
    spec: str,
    chain: ch.ChainArrays,
    fp: np.ndarray,
    ip: np.ndarray,
    ws: np.ndarray,
    out: np.ndarray,
    q: np.ndarray,
    x_d: np.ndarray,
    xd_d: np.ndarray,
) -> None:
    """The step before the resolver: x, J and the frames at q (1), (2), e = x_d - x (34),
    the task velocity v = xd_d + alpha e (m/s), beta and its gradient (62), (63)."""
    n = ip[P.I_N]
    nb = ip[P.I_NB]
    _tau, _qd_cmd, _w, _e_n, x, e, beta = output_views(out, n, nb)
    jac, axes, grad, _qd_ref, _qdd_ref, _y_phi, v, cws, rest = step_views(ws, n, nb)
    ck.chain_kinematics_into(chain, q, x, jac, axes, cws)
    alpha = ip[P.I_ALPHA]
    for r in range(3):
        e[r] = x_d[r] - x[r]
        v[r] = xd_d[r] + fp[alpha + r] * e[r]
    subtasks_stage(spec, fp, ip, q, jac, axes, beta, grad, rest, cws)


@njit(cache=True, inline="always", error_model="numpy")
def act_stage(
    spec: str,
    code: int,
    chain: ch.ChainArrays,
    fp: np.ndarray,
    ip: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    out: np.ndarray,
    qd: np.ndarray,
    dt: float,
    dynamic: bool,
) -> None:
    """The step after the resolver (status ``code``): the reference hold, then in dynamic
    mode the torque law (41) with Y phi from the recursive dynamics at the frames."""
    n = ip[P.I_N]
    nb = ip[P.I_NB]
    tau, qd_cmd, _w, e_n, _x, e, _beta = output_views(out, n, nb)
    jac, _axes, _grad, qd_ref, qdd_ref, y_phi, _v, cws, rest = step_views(ws, n, nb)
    # a pose task: its rows J_t, e_t in (41) (tasks.compiled)
    jac, _v, e, rest = cv.task_operands_stage(spec, fp, ip, rest, n, jac, _v, e)
    ok = code == S.OK
    if not ok:
        for i in range(n):
            qd_ref[i] = 0.0
            e_n[i] = 0.0
    hold_stage(qd_ref, ok, mem[0 : n + 1], dt, ip[P.I_MIDPOINT] != 0, qd_cmd, qdd_ref)
    if not dynamic:
        for i in range(n):
            tau[i] = np.nan
        return
    if not ok:
        for i in range(n):
            tau[i] = 0.0
        return
    if ip[P.I_FEEDFORWARD] == 0:
        for i in range(n):
            qdd_ref[i] = 0.0
    cv.inverse_dynamics_stage(spec, chain, qd, qd_cmd, qdd_ref, y_phi, cws)
    fo = ip[P.I_FRICTION]
    go = ip[P.I_GAIN]
    torque_stage(
        y_phi, fp[fo : fo + n], fp[fo + n : fo + 2 * n], fp[go : go + n], qd_cmd, qd, jac, e, tau
    )


@njit(cache=True, inline="always", error_model="numpy")
def resolver_call(
    spec: str,
    kernel: Any,
    fp: np.ndarray,
    ip: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    out: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    dt: float,
    dynamic: bool,
) -> int:
    """The method's kernel (control.dispatch.resolve_stage) on the step's arrays; a kernel
    that takes the torque map (the spec's r1) finds it at the head of its ws."""
    n = ip[P.I_N]
    nb = ip[P.I_NB]
    _tau, _qd_cmd, w, e_n, _x, _e, beta = output_views(out, n, nb)
    jac, axes, grad, qd_ref, _qdd_ref, _y_phi, v, _cws, rest = step_views(ws, n, nb)
    # a pose task: the resolver sees its rows J_t, v_t
    jac, v, _e, rest = cv.task_operands_stage(spec, fp, ip, rest, n, jac, v, _e)
    tm.torque_map_stage(spec, fp, ip, mem, qd, jac, _e, qd_ref, _qdd_ref, _y_phi, _cws, rest,
                        dt, dynamic)  # fmt: skip
    p = fp[ip[P.I_P_OFF] : ip[P.I_P_OFF] + ip[P.I_P_LEN]]
    return resolve_stage(
        spec, kernel, p, mem[n + 1 :], rest, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n
    )


# Inlined into its callers (control_step, the compiled loop): a numba call
# passes and reference-counts each array argument, and this one has the
# chain's ten arrays and nine more (~0.17 us a call, measured in the loop).
@njit(cache=True, inline="always", error_model="numpy")
def control_step_on(
    spec: str,
    kernel: Any,
    chain: ch.ChainArrays,
    fp: np.ndarray,
    ip: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    out: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    x_d: np.ndarray,
    xd_d: np.ndarray,
    dt: float,
    dynamic: bool,
) -> int:
    """:func:`control_step` on the controller's chain already unpacked (the compiled loop):
    sense, resolve, act.

    ``kernel`` is the method's kernel as a first-class function when ``spec`` is
    generic (control.dispatch), else unused (the spec names the kernel)."""
    sense_stage(spec, chain, fp, ip, ws, out, q, x_d, xd_d)
    code = resolver_call(spec, kernel, fp, ip, mem, ws, out, q, qd, dt, dynamic)
    act_stage(spec, code, chain, fp, ip, mem, ws, out, qd, dt, dynamic)
    return code
