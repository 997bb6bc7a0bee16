"""The compiled form of torque_qp (methods/torque_qp.py): safe_qp with the torque rows.

:func:`resolve_torque_qp` solves, at the measured state, the QP of
methods/torque_qp.py in the variable x = qd_ref (rad/s)

    minimise   1/2 x^T H x + f^T x,   H = J^T J + mu I,  f = -J^T v
    subject to lb <= x <= ub                           (the safe box, command-narrowed)
               -1 <= (R/c) (A x + b) <= 1              (2 k torque rows)
               G_d x <= h_d                            (the obstacle damper rows, if any)

with tau = A x + b the torque law (41) of this step, which the compiled step
forms before the kernel (control/torque_map.py, ``torque_map_stage``) and
hands at the head of ws (methods.kernel: [valid | hold_gain | A | b |
hold_offset]); with valid = 0 (kinematic mode: no torque) the step is
safe_qp's kernel itself on safe_qp's part of p and mem, as the Python form
is safe_qp's step. The box is safe_qp's (``joint_bounds.joint_box_into``)
narrowed so that the held command |hold_gain x + hold_offset| stays within
``velocity_fraction`` of the velocity limit, the position bound winning where
the two do not meet (TorqueQpResolver._command_box).

The Python form's stages, in its order, each by core.qp_dense.qp_dense
(Goldfarb-Idnani) in place of daqp: 0 ``exact`` (the box with the rate
window, every row as given), 1 ``clipped`` (damper rows only: h_d clipped at
0), 2 ``free_rate`` (the position box without the rate window, h_d clipped),
3 ``slack`` (the position box, every general row softened by s >= 0 at
(rho/2)|s|^2, rho = SLACK_WEIGHT max diag H), 4 ``failed`` (SOLVER_FAILED,
qd_ref = 0, the rate window keeps the last command). A stage counts as solved
when qp_dense says so and its x is finite; the answer is clipped into the
stage's box, as the Python form clips daqp's. A non-finite state, Jacobian,
task velocity or map gives NON_FINITE (the Python form's status).

p = [safe_qp's p (safe_qp_kernel.HEAD + 3 n) | k, velocity_fraction, max_iter |
R/c (k x n, row-major)]; mem = [safe_qp's memory (n + 3: has_previous,
previous command, stage, iterations) | the count of steps per stage (5)].
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.core.qp_dense import QP_SOLVED, qp_dense
from selfmotion.core.status import NON_FINITE, OK, SOLVER_FAILED
from selfmotion.methods.joint_bounds import joint_box_into
from selfmotion.methods.kernel import TM_A, TM_GAIN, TM_VALID, torque_map_size
from selfmotion.methods.obstacle_constraint import SLACK_WEIGHT
from selfmotion.methods.safe_qp_kernel import HEAD, resolve_safe_qp, stage_size, stage_views
from selfmotion.methods.safe_qp_kernel import memory_size as safe_memory_size

__all__ = ["FAILED", "memory_size", "resolve_torque_qp", "torque_qp_scratch"]

# The stage code of a step with no solution (STAGES of methods/torque_qp.py: exact,
# clipped, free_rate, slack, failed).
FAILED = 4


def memory_size(n: int) -> int:
    """safe_qp's memory (n + 3), then the count of steps per stage (5)."""
    return safe_memory_size(n) + FAILED + 1


def torque_qp_scratch(n: int, k: int, damper: int) -> int:
    """Entries of ws :func:`resolve_torque_qp` uses for n joints, k torque rows and at
    most ``damper`` damper rows: the map, the kernel's arrays, qp_dense's scratch
    (the kernel checks the same sum; a test checks that the two agree)."""
    rows = 2 * k + damper
    v = n + rows  # the slack stage's variables
    views = v * v + 6 * v + 3 * rows + rows * v + rows * n + n * n + 6 * n
    return torque_map_size(n) + views + 2 * v * v + 11 * v + 2


@njit(cache=True, inline="always", error_model="numpy")
def _command_box(lb: np.ndarray, ub: np.ndarray, vmax: np.ndarray, frac: float, gain: float,
                 off: np.ndarray) -> None:  # fmt: skip
    """lb, ub narrowed so that |gain x + off| <= frac vmax; where the two do not meet the
    box is kept (TorqueQpResolver._command_box, the same operations)."""
    for i in range(lb.size):
        v = frac * vmax[i]
        lo = max(lb[i], (-v - off[i]) / gain)
        hi = min(ub[i], (v - off[i]) / gain)
        if not lo > hi:
            lb[i] = lo
            ub[i] = hi


@njit(cache=True, inline="always", error_model="numpy")
def _solved(status: int, x: np.ndarray) -> bool:
    """A stage has an answer: qp_dense solved it and every entry is finite."""
    if status != QP_SOLVED:
        return False
    for i in range(x.size):
        if not np.isfinite(x[i]):
            return False
    return True


@njit(cache=True, error_model="numpy")
def resolve_torque_qp(
    p: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    jac: np.ndarray,
    axes: np.ndarray,
    beta: np.ndarray,
    grad: np.ndarray,
    v: np.ndarray,
    dt: float,
    qd_ref: np.ndarray,
    w: np.ndarray,
    e_n: np.ndarray,
) -> int:
    """qd_ref (rad/s) = torque_qp's command (module docstring); w = ones, e_n = zeros.

    OK; SOLVER_FAILED (qd_ref = 0) when no stage has a solution or ws is shorter
    than torque_qp_scratch (which pack_controller checks); NON_FINITE for a
    non-finite input.
    """
    m, n = jac.shape
    sp = HEAD + 3 * n
    ms = n + 3  # safe_qp's memory
    tm = n * n + 2 * n + 2  # methods.kernel.torque_map_size
    if ws[TM_VALID] == 0.0:  # kinematic mode: no torque, safe_qp's step
        return resolve_safe_qp(p[:sp], mem[:ms], ws[tm:], q, qd, jac, axes, beta, grad, v, dt,
                               qd_ref, w, e_n)  # fmt: skip
    for i in range(n):
        w[i] = 1.0
        e_n[i] = 0.0
        qd_ref[i] = 0.0
    k = int(p[sp])
    frac = p[sp + 1]
    max_iter = int(p[sp + 2])
    rmat = p[sp + 3 : sp + 3 + k * n].reshape((k, n))
    gain = ws[TM_GAIN]
    amat = ws[TM_A : TM_A + n * n].reshape((n, n))
    bvec = ws[TM_A + n * n : TM_A + n * n + n]
    off = ws[TM_A + n * n + n : tm]
    finite = np.isfinite(gain)
    for i in range(n):
        finite = finite and np.isfinite(q[i]) and np.isfinite(qd[i]) and np.isfinite(bvec[i])
        for j in range(n):
            finite = finite and np.isfinite(amat[i, j])
    for r in range(m):
        finite = finite and np.isfinite(v[r])
        for j in range(n):
            finite = finite and np.isfinite(jac[r, j])
    if not finite:
        return NON_FINITE
    lower = p[HEAD : HEAD + n]
    upper = p[HEAD + n : HEAD + 2 * n]
    vmax = p[HEAD + 2 * n : HEAD + 3 * n]
    previous = mem[1 : 1 + n] if mem[0] != 0.0 else qd
    # the damper rows (safe_qp's), after the 2 k torque rows
    nd = 0
    start = int(p[7])
    stop = min(int(p[8]), beta.size)  # never read past beta (check_clearance_rows reports it)
    d_safe, scale, d_s, d_i, xi = p[9], p[10], p[11], p[12], p[13]
    if p[6] != 0.0:
        for kk in range(start, stop):
            if d_safe + scale * beta[kk] < d_i:
                nd += 1
    rows = 2 * k + nd
    nv = n + rows
    # the views below, then qp_dense_scratch(nv): never read or write past ws
    need = stage_size(n, nv, rows) + 3 * n
    if ws.size < tm + need + 2 * nv * nv + 11 * nv + 2:
        mem[1 + n] = FAILED
        mem[ms + FAILED] += 1.0
        return SOLVER_FAILED
    o = tm
    hs, fs, lbs, ubs, xs, lam, gs, g, hv, hc, hmat, f, lb, ub, o = stage_views(ws, o, n, nv, rows)
    plb = ws[o : o + n]
    o += n
    pub = ws[o : o + n]
    o += n
    x = ws[o : o + n]
    o += n
    rest = ws[o:]
    joint_box_into(q, lower, upper, vmax, p[1], p[2], dt, p[3] != 0.0, p[4], previous, lb, ub)
    joint_box_into(q, lower, upper, vmax, p[1], p[2], dt, False, p[4], previous, plb, pub)
    _command_box(lb, ub, vmax, frac, gain, off)
    _command_box(plb, pub, vmax, frac, gain, off)
    for i in range(n):
        for j in range(n):
            s = 0.0
            for r in range(m):
                s += jac[r, i] * jac[r, j]
            hmat[i, j] = s
        hmat[i, i] += p[0]
        s = 0.0
        for r in range(m):
            s -= jac[r, i] * v[r]
        f[i] = s
    # the torque rows: R A x <= 1 - R b and -R A x <= 1 + R b (rows and slacks per limit)
    for r in range(k):
        for j in range(n):
            s = 0.0
            for i in range(n):
                s += rmat[r, i] * amat[i, j]
            g[r, j] = s
            g[k + r, j] = -s
        s = 0.0
        for i in range(n):
            s += rmat[r, i] * bvec[i]
        hv[r] = 1.0 - s
        hv[k + r] = 1.0 + s
        hc[r] = hv[r]
        hc[k + r] = hv[k + r]
    r = 2 * k
    if nd > 0:
        span = d_i - d_s
        for kk in range(start, stop):
            d = d_safe + scale * beta[kk]
            if d < d_i:
                for j in range(n):
                    g[r, j] = -(scale * grad[kk, j])
                hv[r] = xi * (d - d_s) / span
                hc[r] = hv[r] if hv[r] > 0.0 else 0.0
                r += 1
    stage = 0
    status, iters = qp_dense(hmat, f, lb, ub, g, hv, x, lam, rest, max_iter)
    ok = _solved(status, x)
    if not ok and nd > 0:
        stage = 1
        status, iters = qp_dense(hmat, f, lb, ub, g, hc, x, lam, rest, max_iter)
        ok = _solved(status, x)
    if not ok:  # the rate window gives way: the position box
        stage = 2
        for i in range(n):
            lb[i] = plb[i]
            ub[i] = pub[i]
        status, iters = qp_dense(hmat, f, lb, ub, g, hc, x, lam, rest, max_iter)
        ok = _solved(status, x)
    if not ok:
        stage = 3
        rho = 0.0
        for i in range(n):
            rho = max(rho, hmat[i, i])
        rho *= SLACK_WEIGHT
        for i in range(nv):
            for j in range(nv):
                hs[i, j] = hmat[i, j] if i < n and j < n else 0.0
            if i >= n:
                hs[i, i] = rho
            fs[i] = f[i] if i < n else 0.0
            lbs[i] = lb[i] if i < n else 0.0
            ubs[i] = ub[i] if i < n else np.inf
        for kk in range(rows):
            for j in range(nv):
                gs[kk, j] = g[kk, j] if j < n else 0.0
            gs[kk, n + kk] = -1.0
        status, iters = qp_dense(hs, fs, lbs, ubs, gs, hc, xs, lam, rest, max_iter)
        for i in range(n):
            x[i] = xs[i]
        ok = _solved(status, x)
    mem[2 + n] = iters
    if not ok:
        mem[1 + n] = FAILED
        mem[ms + FAILED] += 1.0
        return SOLVER_FAILED
    mem[1 + n] = stage
    mem[ms + stage] += 1.0
    for i in range(n):
        xi_ = x[i]
        if xi_ < lb[i]:
            xi_ = lb[i]
        if xi_ > ub[i]:
            xi_ = ub[i]
        qd_ref[i] = xi_
    mem[0] = 1.0
    for i in range(n):
        mem[1 + i] = qd_ref[i]
    return OK
