"""The compiled form of the safety layer (methods/safety_layer.py): safe_wln, safe_proposed.

A layer kernel runs the inner method's kernel (methods.kernel contract) and
then :func:`safety_project`, the compiled form of ``SafeResolver.project``:
at the measured state, the box lb(q) <= qd <= ub(q) of
:meth:`selfmotion.methods.joint_bounds.JointBounds.box` (compiled:
``joint_bounds.joint_box_into``, bit for bit the numpy box) with the rate
window around the layer's previous output kept in memory (the measured qd
after ``reset``), and

    qd = qd_in                                  if qd_in is in the box (and G qd_in <= h)
    qd = argmin 1/2 qd^T H qd + f^T qd          otherwise,
         H = J^T J + mu I,  f = -H qd_in,  s.t. lb <= qd <= ub  (and G qd <= h)

solved by the dual active-set solver :func:`selfmotion.core.qp_dense.qp_dense`
(Goldfarb-Idnani) in place of daqp through qpsolvers (the Python form's),
then clipped into the box. Obstacles: the damper rows of
obstacle_constraint.damper_rows (G = -L grad beta_k, h = xi (d_k - d_s) /
(d_i - d_s) for the pairs with d_k = d_safe + L beta_k < d_i) with
solve_with_damper's stages (as given, h clipped at 0, the slack problem over
(qd, s), H_s = rho I, rho = SLACK_WEIGHT max diag H). When no stage has a
solution the command is qd_in clipped into the box (safety before the task),
as in the Python form; a non-OK inner answer is passed through unchanged and
the rate window keeps the last output.

Parameters p = [HEAD scalars (mu, margin, a, rate_limit, rate, max_iter,
clearance, start, stop, d_safe, L, d_s, d_i, xi: the order of
safe_qp_kernel.resolve_safe_qp's head) | q_min (n) | q_max (n) | qd_max (n) |
the inner kernel's p]; memory = [has_previous, previous output (n), stage,
iterations | the inner kernel's memory]. stage: -1 when no QP with damper
rows was solved this step (the Python form's ``last_stage`` is then left as
it was), else 0 exact, 1 clipped, 2 slack, 3 failed.

One kernel per inner kernel (a spec names its kernel by module and name,
control.dispatch): :func:`resolve_safe_wln` around methods.wln.resolve_wln,
:func:`resolve_safe_apf` around methods.apf_kernel.resolve_apf (safe_proposed,
and the layer around any APF resolver). :data:`LAYER_KERNELS` maps an inner
kernel to its layer kernel.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.core.qp_dense import QP_SOLVED, qp_dense
from selfmotion.core.status import OK, SINGULAR
from selfmotion.methods.apf_kernel import resolve_apf
from selfmotion.methods.joint_bounds import joint_box_into
from selfmotion.methods.obstacle_constraint import SLACK_WEIGHT
from selfmotion.methods.safe_qp_kernel import stage_size, stage_views
from selfmotion.methods.wln import resolve_wln

__all__ = [
    "HEAD",
    "LAYER_KERNELS",
    "NO_STAGE",
    "layer_memory_size",
    "layer_scratch",
    "resolve_safe_apf",
    "resolve_safe_wln",
    "safety_project",
]

# Length of the scalar head of p (module docstring).
HEAD = 14
# mem's stage entry when no QP with damper rows was solved this step.
NO_STAGE = -1.0


def layer_memory_size(n: int) -> int:
    """The layer's own memory: [has_previous, previous output (n), stage, iterations]."""
    return n + 3


def layer_scratch(n: int, rows: int) -> int:
    """Entries of ws :func:`safety_project` needs for n joints and ``rows`` damper rows."""
    v = n + rows  # the slack stage's variables
    views = v * v + 6 * v + 3 * rows + rows * v + rows * n + n * n + 5 * n
    return views + 2 * v * v + 11 * v + 2


@njit(cache=True, error_model="numpy")
def safety_project(
    p: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    jac: np.ndarray,
    beta: np.ndarray,
    grad: np.ndarray,
    dt: float,
    qd_ref: np.ndarray,
) -> int:
    """qd_ref (rad/s): the inner's command on entry, the layer's on exit (module docstring).

    p, mem: the layer's parts (module docstring; mem of layer_memory_size).
    OK; SINGULAR with qd_ref = 0 only when ws is shorter than layer_scratch
    (the step's workspace never is).
    """
    m, n = jac.shape
    mu = p[0]
    max_iter = int(p[5])
    lower = p[HEAD : HEAD + n]
    upper = p[HEAD + n : HEAD + 2 * n]
    vmax = p[HEAD + 2 * n : HEAD + 3 * n]
    previous = mem[1 : 1 + n] if mem[0] != 0.0 else qd
    rows = 0
    start = int(p[7])
    stop = min(int(p[8]), beta.size)  # never read past beta (check_clearance_rows reports it)
    d_safe, scale, d_s, d_i, xi = p[9], p[10], p[11], p[12], p[13]
    if p[6] != 0.0:
        for k in range(start, stop):
            if d_safe + scale * beta[k] < d_i:
                rows += 1
    nv = n + rows
    need = stage_size(n, nv, rows) + 2 * n
    if ws.size < need + 2 * nv * nv + 11 * nv + 2:
        for i in range(n):
            qd_ref[i] = 0.0
        return SINGULAR
    o = 0
    hs, fs, lbs, ubs, xs, lam, gs, g, hv, hc, hmat, f, lb, ub, o = stage_views(ws, o, n, nv, rows)
    x = ws[o : o + n]
    o += n
    qin = ws[o : o + n]
    o += n
    rest = ws[o:]
    for i in range(n):
        qin[i] = qd_ref[i]
    joint_box_into(q, lower, upper, vmax, p[1], p[2], dt, p[3] != 0.0, p[4], previous, lb, ub)
    inside = True
    for i in range(n):
        if not (qin[i] >= lb[i] and qin[i] <= ub[i]):
            inside = False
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
        if inside:
            for k in range(rows):
                s = 0.0
                for j in range(n):
                    s += g[k, j] * qin[j]
                if not s <= hv[k]:
                    inside = False
    mem[1 + n] = NO_STAGE
    mem[2 + n] = 0.0
    if inside:  # the layer is the identity: no QP
        for i in range(n):
            x[i] = qin[i]
    else:
        for i in range(n):
            for j in range(n):
                s = 0.0
                for k in range(m):
                    s += jac[k, i] * jac[k, j]
                hmat[i, j] = s
            hmat[i, i] += mu
        for i in range(n):
            s = 0.0
            for j in range(n):
                s += hmat[i, j] * qin[j]
            f[i] = -s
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
        finite = status == QP_SOLVED
        if finite:  # the Python form takes a solution only if it is finite
            for i in range(n):
                if not np.isfinite(x[i]):
                    finite = False
        if not finite:  # no stage solved: the inner's command, clipped below
            stage = 3
            for i in range(n):
                x[i] = qin[i]
        if rows > 0:
            mem[1 + n] = stage
        mem[2 + n] = iters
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


@njit(cache=True, error_model="numpy")
def resolve_safe_wln(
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
    """safe_wln: resolve_wln's qd_ref (rad/s) through :func:`safety_project` (module doc)."""
    n = q.size
    status = resolve_wln(
        p[HEAD + 3 * n :], mem[n + 3 :], ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n
    )
    if status != OK:
        return status
    return safety_project(p, mem[: n + 3], ws, q, qd, jac, beta, grad, dt, qd_ref)


@njit(cache=True, error_model="numpy")
def resolve_safe_apf(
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
    """safe_proposed (the layer around an APF resolver): resolve_apf's qd_ref (rad/s)
    through :func:`safety_project` (module docstring)."""
    n = q.size
    status = resolve_apf(
        p[HEAD + 3 * n :], mem[n + 3 :], ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n
    )
    if status != OK:
        return status
    return safety_project(p, mem[: n + 3], ws, q, qd, jac, beta, grad, dt, qd_ref)


# An inner kernel -> the layer kernel around it (SafeResolver.kernel_spec).
LAYER_KERNELS = {resolve_wln: resolve_safe_wln, resolve_apf: resolve_safe_apf}
