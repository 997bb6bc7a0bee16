"""The compiled form of safe_qp (methods/safe_qp.py): the safe box and the QP in one kernel.

:func:`resolve_safe_qp` computes, at the measured state, the box of
:meth:`selfmotion.methods.joint_bounds.JointBounds.box` (compiled:
``joint_bounds.joint_box_into``) with the rate window around the previous
command kept in the kernel's memory (the measured qd after ``reset``, as the
Python form), and solves

    minimise   1/2 qd^T H qd + f^T qd,   H = J^T J + mu I,  f = -J^T v
    subject to lb(q) <= qd <= ub(q)                (and G qd <= h, below)

by the dual active-set solver :func:`selfmotion.core.qp_dense.qp_dense`
(Goldfarb-Idnani) in place of daqp through qpsolvers (the Python form's). The
answer is clipped into the box, as the Python form clips daqp's.

Obstacles: with clearance rows in the parameters, the damper rows of
obstacle_constraint.damper_rows, G = -L grad beta_k, h = xi (d_k - d_s) /
(d_i - d_s) for every pair with d_k = d_safe + L beta_k < d_i, join the box,
with solve_with_damper's stages: as given, h clipped at 0, then the slack
problem over (qd, s) with H_s = rho I, rho = SLACK_WEIGHT max diag H,
G qd - s <= max(h, 0), 0 <= s. The stage used is kept in mem (0 exact,
1 clipped, 2 slack, 3 failed).

Status semantics are the Python form's: a step whose QP has no solution
(every stage infeasible, the iteration cap, a non-finite state) returns
SINGULAR with qd_ref = 0, and the rate window keeps the last good command.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.core.qp_dense import QP_SOLVED, qp_dense, qp_dense_scratch
from selfmotion.core.status import OK, SINGULAR
from selfmotion.methods.joint_bounds import joint_box_into
from selfmotion.methods.obstacle_constraint import SLACK_WEIGHT

__all__ = [
    "HEAD",
    "STAGES",
    "memory_size",
    "resolve_safe_qp",
    "safe_qp_scratch",
    "stage_size",
    "stage_views",
]

# Length of the scalar head of p (resolve_safe_qp's docstring).
HEAD = 14
# The stage codes kept in mem (solve_with_damper's names).
STAGES = ("exact", "clipped", "slack", "failed")


def memory_size(n: int) -> int:
    """[has_previous, previous command (n), stage, iterations of the last solve]."""
    return n + 3


def safe_qp_scratch(n: int, rows: int) -> int:
    """Entries of ws :func:`resolve_safe_qp` needs for n joints and ``rows`` damper rows."""
    v = n + rows  # the slack stage's variables
    return stage_size(n, v, rows) + n + qp_dense_scratch(v)


@njit(cache=True, inline="always", error_model="numpy")
def stage_views(ws: np.ndarray, o: int, n: int, nv: int, rows: int) -> tuple[
    np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
    np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int,
]:  # fmt: skip
    """The slack and main QP stages' arrays in ws from offset o, for n joints, nv = n +
    rows variables of the slack stage and ``rows`` clearance rows: (hs (nv, nv), fs, lbs,
    ubs, xs (nv,), lam (2 nv + rows,), gs (rows, nv), g (rows, n), hv, hc (rows,), hmat
    (n, n), f, lb, ub (n,), the offset after them), :func:`stage_size` floats. The
    kernels that run the two stages (safe_qp, the safety layer, torque_qp) carve their
    own vectors after them."""
    hs = ws[o : o + nv * nv].reshape((nv, nv))
    o += nv * nv
    fs = ws[o : o + nv]
    o += nv
    lbs = ws[o : o + nv]
    o += nv
    ubs = ws[o : o + nv]
    o += nv
    xs = ws[o : o + nv]
    o += nv
    lam = ws[o : o + 2 * nv + rows]
    o += 2 * nv + rows
    gs = ws[o : o + rows * nv].reshape((rows, nv))
    o += rows * nv
    g = ws[o : o + rows * n].reshape((rows, n))
    o += rows * n
    hv = ws[o : o + rows]
    o += rows
    hc = ws[o : o + rows]
    o += rows
    hmat = ws[o : o + n * n].reshape((n, n))
    o += n * n
    f = ws[o : o + n]
    o += n
    lb = ws[o : o + n]
    o += n
    ub = ws[o : o + n]
    o += n
    return hs, fs, lbs, ubs, xs, lam, gs, g, hv, hc, hmat, f, lb, ub, o


@njit(cache=True, inline="always", error_model="numpy")
def stage_size(n: int, nv: int, rows: int) -> int:
    """Floats of :func:`stage_views`."""
    return nv * nv + 6 * nv + 3 * rows + rows * nv + rows * n + n * n + 3 * n


@njit(cache=True, error_model="numpy")
def resolve_safe_qp(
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
    """qd_ref (rad/s) = the safe QP's solution (module docstring).

    p = [mu (m^2), margin (rad), a (rad/s^2), rate_limit (0/1), rate (rad/s^2),
    max_iter, clearance (0/1), start, stop, d_safe (m), L (m), d_s (m), d_i (m),
    xi (m/s), q_min (n), q_max (n), qd_max (n)]; mem = memory_size's layout.
    w = ones, e_n = zeros. SINGULAR (qd_ref = 0) when the QP has no solution (or ws is
    shorter than safe_qp_scratch, which the step's workspace never is).
    """
    m, n = jac.shape
    for i in range(n):
        w[i] = 1.0
        e_n[i] = 0.0
        qd_ref[i] = 0.0
    mu = p[0]
    max_iter = int(p[5])
    lower = p[HEAD : HEAD + n]
    upper = p[HEAD + n : HEAD + 2 * n]
    vmax = p[HEAD + 2 * n : HEAD + 3 * n]
    previous = mem[1 : 1 + n] if mem[0] != 0.0 else qd
    # rows of the damper (0 without clearance)
    rows = 0
    start = int(p[7])
    stop = min(int(p[8]), beta.size)  # never read past beta (check_clearance_rows reports it)
    d_safe, scale, d_s, d_i, xi = p[9], p[10], p[11], p[12], p[13]
    if p[6] != 0.0:
        for k in range(start, stop):
            if d_safe + scale * beta[k] < d_i:
                rows += 1
    nv = n + rows  # variables of the slack stage
    # the views below, then qp_dense_scratch(nv): never read or write past ws
    need = stage_size(n, nv, rows) + n
    if ws.size < need + 2 * nv * nv + 11 * nv + 2:
        mem[1 + n] = 3
        return SINGULAR
    o = 0
    hs, fs, lbs, ubs, xs, lam, gs, g, hv, hc, hmat, f, lb, ub, o = stage_views(ws, o, n, nv, rows)
    x = ws[o : o + n]
    o += n
    rest = ws[o:]
    joint_box_into(q, lower, upper, vmax, p[1], p[2], dt, p[3] != 0.0, p[4], previous, lb, ub)
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(m):
                s += jac[k, i] * jac[k, j]
            hmat[i, j] = s
        hmat[i, i] += mu
        s = 0.0
        for k in range(m):
            s -= jac[k, i] * v[k]
        f[i] = s
    r = 0
    if rows > 0:
        span = d_i - d_s
        for k in range(start, stop):
            d = d_safe + scale * beta[k]
            if d < d_i:
                for j in range(n):
                    g[r, j] = -(scale * grad[k, j])
                hv[r] = xi * (d - d_s) / span
                hc[r] = hv[r] if hv[r] > 0.0 else 0.0
                r += 1
    stage = 0
    status, iters = qp_dense(hmat, f, lb, ub, g, hv, x, lam, rest, max_iter)
    if status != QP_SOLVED and rows > 0:
        stage = 1
        status, iters = qp_dense(hmat, f, lb, ub, g, hc, x, lam, rest, max_iter)
        if status != QP_SOLVED:
            stage = 2
            big = 0.0
            for i in range(n):
                big = max(big, hmat[i, i])
            rho = SLACK_WEIGHT * big
            for i in range(nv):
                for j in range(nv):
                    hs[i, j] = hmat[i, j] if i < n and j < n else 0.0
                if i >= n:
                    hs[i, i] = rho
                fs[i] = f[i] if i < n else 0.0
                lbs[i] = lb[i] if i < n else 0.0
                ubs[i] = ub[i] if i < n else np.inf
            for k in range(rows):
                for j in range(nv):
                    gs[k, j] = g[k, j] if j < n else 0.0
                gs[k, n + k] = -1.0
            status, iters = qp_dense(hs, fs, lbs, ubs, gs, hc, xs, lam, rest, max_iter)
            for i in range(n):
                x[i] = xs[i]
    mem[1 + n] = stage if status == QP_SOLVED else 3
    mem[2 + n] = iters
    if status != QP_SOLVED:
        return SINGULAR
    for i in range(n):
        if not np.isfinite(x[i]):
            return SINGULAR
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
