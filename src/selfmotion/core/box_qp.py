"""The box-constrained QP solver of the QP resolver, allocation-free.

:func:`box_qp`: min 1/2 x^T H x + f^T x s.t. lb <= x <= ub, H symmetric
positive definite, by a primal active-set method on the bounds (Nocedal and
Wright, Algorithm 16.3), exact: each iteration solves the free set's
equality-constrained problem by Cholesky (selfmotion.core.cholesky). It
agrees with daqp through qpsolvers (tests/baselines/test_box_qp.py,
benchmarks/bench_box_qp.py). Returns a status of selfmotion.core.status.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.cholesky import cholesky_factor, cholesky_solve_vec
from selfmotion.core.jit import njit
from selfmotion.core.status import INVALID_STATE, OK, SOLVER_FAILED

__all__ = ["box_qp"]


@njit(cache=True, error_model="numpy")
def box_qp(
    h: np.ndarray,
    f: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    x: np.ndarray,
    state: np.ndarray,
    warm: bool,
    ws: np.ndarray,
    max_iter: int,
) -> tuple[int, int]:
    """min 1/2 x^T H x + f^T x s.t. lb <= x <= ub, H (n, n) symmetric positive definite.

    Primal active-set method (Nocedal and Wright, Algorithm 16.3, for bounds):
    the working set fixes some variables at a bound (state_i = -1 at lb_i,
    +1 at ub_i, 0 free). Each iteration solves the equality-constrained
    problem on the free set exactly (Cholesky of H_FF); if that point leaves
    the box, it steps to the first bound it meets and fixes that variable,
    else it frees the fixed variable whose multiplier (H x + f)_i has the
    wrong sign by the most, or stops when none has (KKT holds). The final x
    is the free-set solve of the final working set, so it does not depend on
    the path (or on a warm start).

    warm: start from the working set in ``state`` (the previous step's; its
    free variables start at clip(0, lb, ub)), else from x = clip(0, lb, ub)
    with the clipped variables fixed. On exit
    x (n,) is the solution and state its active set. Returns (status,
    iterations): OK; INVALID_STATE (before solving) if some lb_i > ub_i or a
    bound is NaN; SOLVER_FAILED if H_FF is not positive definite or after
    max_iter iterations. Uses 2 n^2 + 3 n entries of ws.
    """
    n = f.size
    for i in range(n):
        if not lb[i] <= ub[i]:
            return INVALID_STATE, 0
    hff = ws[0 : n * n]
    lff = ws[n * n : 2 * n * n]
    rhs = ws[2 * n * n : 2 * n * n + n]
    xs = ws[2 * n * n + n : 2 * n * n + 2 * n]
    idx = ws[2 * n * n + 2 * n : 2 * n * n + 3 * n]
    for i in range(n):
        if warm and state[i] < 0.0:
            x[i] = lb[i]
        elif warm and state[i] > 0.0:
            x[i] = ub[i]
        elif warm:  # free: any point of the box will do as the start
            x[i] = min(max(0.0, lb[i]), ub[i])
        else:
            state[i] = 0.0
            if lb[i] > 0.0 or lb[i] == ub[i]:
                x[i] = lb[i]
                state[i] = -1.0
            elif ub[i] < 0.0:
                x[i] = ub[i]
                state[i] = 1.0
            else:
                x[i] = 0.0
    eps = 2.220446049250313e-16
    for it in range(1, max_iter + 1):
        nf = 0
        for i in range(n):
            if state[i] == 0.0:
                idx[nf] = i
                nf += 1
        if nf > 0:
            a = hff[0 : nf * nf].reshape((nf, nf))
            low = lff[0 : nf * nf].reshape((nf, nf))
            for r in range(nf):
                i = int(idx[r])
                s = -f[i]
                for j in range(n):
                    if state[j] != 0.0:
                        s -= h[i, j] * x[j]
                rhs[r] = s
                for c in range(nf):
                    a[r, c] = h[i, int(idx[c])]
            if not cholesky_factor(a, low):
                return SOLVER_FAILED, it
            cholesky_solve_vec(low, rhs[0:nf])
        # Largest step t in (0, 1] toward the free-set solution that stays in the box.
        t = 1.0
        block = -1
        side = 0.0
        for r in range(nf):
            i = int(idx[r])
            xs[i] = rhs[r]
            if xs[i] < lb[i]:
                ti = (lb[i] - x[i]) / (xs[i] - x[i])
                if ti < t:
                    t, block, side = ti, i, -1.0
            elif xs[i] > ub[i]:
                ti = (ub[i] - x[i]) / (xs[i] - x[i])
                if ti < t:
                    t, block, side = ti, i, 1.0
        if block >= 0:
            if t < 0.0:
                t = 0.0
            for r in range(nf):
                i = int(idx[r])
                xi = x[i] + t * (xs[i] - x[i])
                x[i] = min(max(xi, lb[i]), ub[i])
            x[block] = lb[block] if side < 0.0 else ub[block]
            state[block] = side
            continue
        for r in range(nf):
            i = int(idx[r])
            x[i] = xs[i]
        # Multipliers of the fixed variables: g_i = (H x + f)_i must be >= 0 at lb, <= 0 at ub.
        worst = -1
        viol = 0.0
        for i in range(n):
            if state[i] == 0.0:
                continue
            g = f[i]
            scale = abs(f[i])
            for j in range(n):
                g += h[i, j] * x[j]
                scale += abs(h[i, j] * x[j])
            d = g * state[i] - 8.0 * n * eps * scale
            if d > viol:
                viol = d
                worst = i
        if worst < 0:
            return OK, it
        state[worst] = 0.0
    return SOLVER_FAILED, max_iter
