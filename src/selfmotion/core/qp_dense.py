"""A small dense QP solver for the step kernels, allocation-free: the dual
active-set method of Goldfarb and Idnani (1983).

:func:`qp_dense` solves

    minimise   1/2 x^T H x + f^T x
    subject to lb <= x <= ub          (n bounds each side; +-inf for none)
               G x <= h               (mg general rows)

for H (n, n) symmetric positive definite. Each constraint i is written as
n_i^T x >= b_i (a lower bound: n_i = e_j, b_i = lb_j; an upper bound:
n_i = -e_j, b_i = -ub_j; a row of G: n_i = -G_k, b_i = -h_k), with the
slack s_i(x) = n_i^T x - b_i. With H = L L^T (Cholesky) and the active
normals N (n, q) (linearly independent), L^-1 N = Q [R; 0] (Householder, Q
orthogonal, R upper triangular) and, for the constraint p being added,
d = Q^T L^-1 n_p = (d1, d2) (q and n - q entries):

    z = L^-T Q [0; d2]       primal step direction, z^T n_p = |d2|^2,
                             n_j^T z = 0 for the active j
    r = R^-1 d1              the active multipliers' rate of change

From the unconstrained minimum x = -H^-1 f (all multipliers u = 0), the
method repeatedly takes the most violated constraint p (s_p / |n_p| below
-FEAS_TOL max(1, |b_p| / |n_p|)) and moves along (z, -r, +1 for u_p) by

    t = min(t1, t2),   t1 = min_{r_j > 0} u_j / r_j   (a multiplier reaches 0),
                       t2 = -s_p(x) / |d2|^2         (p becomes active),

adding p (t = t2) or dropping the constraint j that reached u_j = 0 (t = t1)
and repeating with the same p. n_p is taken as dependent on N (z = 0, t2 =
inf) when |d2| <= DEP_TOL |d|. If t1 = t2 = inf no step can satisfy p with
the others: the problem is infeasible. Every iterate is dual feasible (u >=
0) and satisfies the active constraints with equality; on exit with SOLVED
every constraint holds to its FEAS_TOL and

    H x + f = sum_active u_i n_i,   u_i >= 0        (KKT).

Each iteration (one add or one drop) rebuilds the QR of L^-1 N from scratch,
O(n^2 q) flops: for n <= ~10 this is cheaper to get right than the update by
Givens rotations of the original paper, and as accurate.

Status (the first entry of the returned tuple): QP_SOLVED; QP_INFEASIBLE
(no x meets all constraints, e.g. lb_j > ub_j or contradictory G rows);
QP_MAX_ITER (after ``max_iter`` adds + drops; :func:`max_iterations` is the
cap the kernels use); QP_INVALID (a non-finite H, f, G, h, a NaN bound, or H
not numerically positive definite). Only SOLVED leaves a meaningful x.

Reference: D. Goldfarb and A. Idnani, "A numerically stable dual method for
solving strictly convex quadratic programs", Math. Programming 27, 1-33,
1983. Tested against daqp through qpsolvers and by the KKT conditions
(tests/core/test_qp_dense.py).
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.active_set_qr import (
    constraint_normal,
    constraint_slack,
    qr_active,
    solve_active,
)
from selfmotion.core.jit import njit

__all__ = [
    "DEP_TOL",
    "FEAS_TOL",
    "QP_INFEASIBLE",
    "QP_INVALID",
    "QP_MAX_ITER",
    "QP_SOLVED",
    "max_iterations",
    "qp_dense",
    "qp_dense_scratch",
]

QP_SOLVED = 0
QP_INFEASIBLE = 1
QP_MAX_ITER = 2
QP_INVALID = 3

# A constraint counts as violated when its slack, per unit normal, is below
# -FEAS_TOL max(1, |b| / |n|): far above the rounding of an active row
# (~1e-16 of the data), far below any tolerance of the callers (daqp's primal
# tolerance is 1e-6).
FEAS_TOL = 1e-10
# n_p counts as a combination of the active normals when the part of L^-1 n_p
# outside their span is below DEP_TOL of its length (a duplicate row: ~1e-16).
DEP_TOL = 1e-9
# Pivot of the Cholesky factor below this fraction of the largest diagonal
# entry of H: H is not positive definite for the solver (QP_INVALID).
PD_RCOND = 1e-14


def max_iterations(n: int, n_constraints: int) -> int:
    """The iteration cap the kernels pass: 4 (n + constraints) + 20 adds + drops.

    Goldfarb-Idnani adds each constraint of the final active set once and
    drops a constraint only after adding one, typically q to 2 q iterations
    for q active constraints (q <= n)."""
    return 4 * (n + n_constraints) + 20


def qp_dense_scratch(n: int) -> int:
    """Entries of ``ws`` :func:`qp_dense` uses for n variables."""
    return 2 * n * n + 11 * n + 2


@njit(cache=True, error_model="numpy")
def qp_dense(
    h: np.ndarray,
    f: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    g: np.ndarray,
    gh: np.ndarray,
    x: np.ndarray,
    lam: np.ndarray,
    ws: np.ndarray,
    max_iter: int,
) -> tuple[int, int]:
    """min 1/2 x^T H x + f^T x s.t. lb <= x <= ub, G x <= gh (module docstring).

    h (n, n) symmetric positive definite, f, lb, ub (n,), g (mg, n), gh (mg,)
    (mg may be 0). On exit x (n,) is the solution and lam (2 n + mg,) the
    multipliers, >= 0, in the order [lower bounds, upper bounds, rows of G]
    (H x + f + sum lam_i a_i = 0 with a_i the constraint's row in the "<="
    form). Returns (status, iterations); uses :func:`qp_dense_scratch` (n)
    entries of ws. Allocates nothing.
    """
    n = f.size
    mg = gh.size
    nc = 2 * n + mg
    for i in range(nc):
        lam[i] = 0.0
    for i in range(n):
        x[i] = 0.0
    ok = True
    for i in range(n):
        ok = ok and np.isfinite(f[i]) and not np.isnan(lb[i]) and not np.isnan(ub[i])
        for j in range(n):
            ok = ok and np.isfinite(h[i, j])
    for k in range(mg):
        ok = ok and np.isfinite(gh[k])
        for j in range(n):
            ok = ok and np.isfinite(g[k, j])
    if not ok:
        return QP_INVALID, 0
    low = ws[0 : n * n]
    m = ws[n * n : 2 * n * n]
    o = 2 * n * n
    beta = ws[o : o + n]
    rdiag = ws[o + n : o + 2 * n]
    w = ws[o + 2 * n : o + 3 * n]
    d = ws[o + 3 * n : o + 4 * n]
    z = ws[o + 4 * n : o + 5 * n]
    r = ws[o + 5 * n : o + 6 * n]
    u = ws[o + 6 * n : o + 7 * n]
    act = ws[o + 7 * n : o + 8 * n]
    y = ws[o + 8 * n : o + 9 * n + 2]
    cl = ws[o + 9 * n + 2 : o + 10 * n + 2]
    yq = ws[o + 10 * n + 2 : o + 11 * n + 2]
    # H = L L^T
    big = 0.0
    for i in range(n):
        big = max(big, abs(h[i, i]))
    for jc in range(n):
        s = h[jc, jc]
        for k in range(jc):
            s -= low[jc * n + k] * low[jc * n + k]
        if not s > PD_RCOND * big:
            return QP_INVALID, 0
        low[jc * n + jc] = np.sqrt(s)
        for i in range(jc + 1, n):
            t = h[i, jc]
            for k in range(jc):
                t -= low[i * n + k] * low[jc * n + k]
            low[i * n + jc] = t / low[jc * n + jc]
    # the unconstrained minimum x = -H^-1 f
    for i in range(n):
        t = -f[i]
        for k in range(i):
            t -= low[i * n + k] * x[k]
        x[i] = t / low[i * n + i]
    for i in range(n - 1, -1, -1):
        t = x[i]
        for k in range(i + 1, n):
            t -= low[k * n + i] * x[k]
        x[i] = t / low[i * n + i]
    # c = L^-1 f, for the re-solve on an active set (solve_active)
    for i in range(n):
        t = f[i]
        for k in range(i):
            t -= low[i * n + k] * cl[k]
        cl[i] = t / low[i * n + i]
    q = 0
    iters = 0
    while True:
        # the most violated constraint (per unit normal), skipping the active ones
        p = -1
        worst = 0.0
        for i in range(nc):
            active = False
            for j in range(q):
                if int(act[j]) == i:
                    active = True
            if active:
                continue
            s, nn, b = constraint_slack(i, n, lb, ub, g, gh, x)
            if nn == 0.0:  # a zero row of G: 0 <= h_k or never
                if s < -FEAS_TOL * max(1.0, abs(b)):
                    return QP_INFEASIBLE, iters
                continue
            v = s / nn
            if v < -FEAS_TOL * max(1.0, abs(b) / nn) and v < worst:
                worst = v
                p = i
        if p < 0:
            for j in range(q):
                lam[int(act[j])] = u[j]
            return QP_SOLVED, iters
        up = 0.0  # u_p
        while True:
            iters += 1
            if iters > max_iter:
                return QP_MAX_ITER, iters - 1
            constraint_normal(p, n, g, y, 0)
            # w = L^-1 n_p; d = Q^T w
            wn = 0.0
            for i in range(n):
                t = y[i]
                for k in range(i):
                    t -= low[i * n + k] * w[k]
                w[i] = t / low[i * n + i]
                wn += w[i] * w[i]
                d[i] = w[i]
            for c in range(q):
                t = 0.0
                for i in range(c, n):
                    t += m[i * n + c] * d[i]
                t *= beta[c]
                for i in range(c, n):
                    d[i] -= t * m[i * n + c]
            # r = R^-1 d1
            for i in range(q - 1, -1, -1):
                t = d[i]
                for j in range(i + 1, q):
                    t -= m[i * n + j] * r[j]
                r[i] = t / rdiag[i]
            # z = L^-T Q [0; d2]
            zz = 0.0
            for i in range(n):
                if i < q:
                    y[i] = 0.0
                else:
                    y[i] = d[i]
                    zz += d[i] * d[i]
            for c in range(q - 1, -1, -1):
                t = 0.0
                for i in range(c, n):
                    t += m[i * n + c] * y[i]
                t *= beta[c]
                for i in range(c, n):
                    y[i] -= t * m[i * n + c]
            for i in range(n - 1, -1, -1):
                t = y[i]
                for k in range(i + 1, n):
                    t -= low[k * n + i] * z[k]
                z[i] = t / low[i * n + i]
            dependent = not zz > DEP_TOL * DEP_TOL * wn
            t1 = np.inf
            kdrop = -1
            for j in range(q):
                if r[j] > 0.0:
                    ratio = u[j] / r[j]
                    if ratio < t1:
                        t1 = ratio
                        kdrop = j
            s, _, _ = constraint_slack(p, n, lb, ub, g, gh, x)
            t2 = np.inf if dependent else -s / zz
            if t2 < 0.0:  # p became satisfied by rounding on the way
                t2 = 0.0
            if kdrop < 0 and dependent:
                return QP_INFEASIBLE, iters
            t = t1 if t1 < t2 else t2
            if not dependent:
                for i in range(n):
                    x[i] += t * z[i]
            for j in range(q):
                u[j] -= t * r[j]
            up += t
            if not dependent and t2 <= t1:  # full step: p joins the active set
                act[q] = p
                u[q] = up
                q += 1
                qr_active(n, q, g, act, low, m, beta, rdiag)
                solve_active(n, q, lb, ub, g, gh, act, low, m, beta, rdiag, cl, x, u, yq)
                break
            # partial step: drop the constraint whose multiplier reached 0
            for j in range(kdrop, q - 1):
                act[j] = act[j + 1]
                u[j] = u[j + 1]
            q -= 1
            qr_active(n, q, g, act, low, m, beta, rdiag)
