"""Allocation-free dense linear algebra for the step kernels.

Small matrices (3 x 3 task space, 7 x 7 joint space): loops are faster than
BLAS calls at this size and allocate nothing. Outputs are written into
arguments; scratch comes from a ``ws`` vector (see step.workspace).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from selfmotion.step.status import INVALID_STATE, OK, SOLVER_FAILED

# Reciprocal pivot bound below which a matrix counts as singular (kernels.SINGULAR_RCOND).
SINGULAR_RCOND = 1e-12


@njit(cache=True)
def cholesky_factor(a: np.ndarray, low: np.ndarray) -> bool:
    """Lower-triangular L with L L^T = a (a symmetric positive definite); False if it is not.

    A pivot below SINGULAR_RCOND * trace(a) / m counts as a failure, so a
    numerically singular matrix is reported rather than factored. Only the
    lower triangle of ``low`` is written.
    """
    m = a.shape[0]
    scale = 0.0
    for i in range(m):
        scale += a[i, i]
    tol = SINGULAR_RCOND * scale / m
    for j in range(m):
        s = a[j, j]
        for k in range(j):
            s -= low[j, k] * low[j, k]
        if not s > tol:
            return False
        low[j, j] = np.sqrt(s)
        for i in range(j + 1, m):
            t = a[i, j]
            for k in range(j):
                t -= low[i, k] * low[j, k]
            low[i, j] = t / low[j, j]
    return True


@njit(cache=True)
def cholesky_solve_factored(low: np.ndarray, x: np.ndarray) -> None:
    """Overwrite the columns of x (m, c) with a^-1 x, a = L L^T."""
    m = low.shape[0]
    for c in range(x.shape[1]):
        for i in range(m):
            t = x[i, c]
            for k in range(i):
                t -= low[i, k] * x[k, c]
            x[i, c] = t / low[i, i]
        for i in range(m - 1, -1, -1):
            t = x[i, c]
            for k in range(i + 1, m):
                t -= low[k, i] * x[k, c]
            x[i, c] = t / low[i, i]


@njit(cache=True)
def cholesky_solve_vec(low: np.ndarray, x: np.ndarray) -> None:
    """Overwrite the vector x (m,) with a^-1 x, a = L L^T."""
    m = low.shape[0]
    for i in range(m):
        t = x[i]
        for k in range(i):
            t -= low[i, k] * x[k]
        x[i] = t / low[i, i]
    for i in range(m - 1, -1, -1):
        t = x[i]
        for k in range(i + 1, m):
            t -= low[k, i] * x[k]
        x[i] = t / low[i, i]


@njit(cache=True)
def weighted_pinv(
    jac: np.ndarray, w: np.ndarray, pinv: np.ndarray, proj: np.ndarray, ws: np.ndarray
) -> bool:
    """J_w+ = W^-1 J^T (J W^-1 J^T)^-1 (6) into pinv (n, m), N = I - J_w+ J into proj (n, n).

    False (outputs undefined) if J W^-1 J^T is not positive definite.
    Uses 2 m^2 + m n entries of ws.
    """
    m, n = jac.shape
    a = ws[0 : m * m].reshape((m, m))
    low = ws[m * m : 2 * m * m].reshape((m, m))
    x = ws[2 * m * m : 2 * m * m + m * n].reshape((m, n))
    for i in range(m):
        for j in range(n):
            x[i, j] = jac[i, j] / w[j]  # J W^-1
    for i in range(m):
        for k in range(m):
            s = 0.0
            for j in range(n):
                s += x[i, j] * jac[k, j]
            a[i, k] = s
    if not cholesky_factor(a, low):
        return False
    cholesky_solve_factored(low, x)  # A^-1 J W^-1 = (J_w+)^T
    for j in range(n):
        for i in range(m):
            pinv[j, i] = x[i, j]
    for r in range(n):
        for c in range(n):
            s = 0.0
            for i in range(m):
                s += pinv[r, i] * jac[i, c]
            proj[r, c] = -s
        proj[r, r] += 1.0
    return True


@njit(cache=True)
def matvec(a: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = a x."""
    for i in range(a.shape[0]):
        s = 0.0
        for j in range(a.shape[1]):
            s += a[i, j] * x[j]
        out[i] = s


@njit(cache=True)
def matvec_t(a: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = a^T x."""
    for j in range(a.shape[1]):
        out[j] = 0.0
    for i in range(a.shape[0]):
        xi = x[i]
        for j in range(a.shape[1]):
            out[j] += a[i, j] * xi


@njit(cache=True)
def damped_solve(
    jac: np.ndarray, damping: float, v: np.ndarray, out: np.ndarray, ws: np.ndarray
) -> bool:
    """out = J^T (J J^T + damping^2 I)^-1 v (n,), the damped least-squares inverse applied to v.

    J is (m, n), v (m,); damping = 0 gives the Moore-Penrose inverse of a
    full-row-rank J. False (out undefined) if J J^T + damping^2 I is not
    positive definite (cholesky_factor's test). Uses 2 m^2 + m entries of ws.
    """
    m, n = jac.shape
    a = ws[0 : m * m].reshape((m, m))
    low = ws[m * m : 2 * m * m].reshape((m, m))
    y = ws[2 * m * m : 2 * m * m + m]
    d2 = damping * damping
    for i in range(m):
        for k in range(m):
            s = 0.0
            for j in range(n):
                s += jac[i, j] * jac[k, j]
            a[i, k] = s
        a[i, i] += d2
    if not cholesky_factor(a, low):
        return False
    for i in range(m):
        y[i] = v[i]
    cholesky_solve_vec(low, y)
    matvec_t(jac, y, out)
    return True


@njit(cache=True)
def smallest_singular_value(jac: np.ndarray, ws: np.ndarray) -> float:
    """sigma_min of J (m, n), m <= n, by one-sided (Hestenes) Jacobi on the rows of J.

    The rows are rotated pairwise until they are orthogonal to 1e-15; the
    singular values are then their norms. Unlike the eigenvalues of J J^T,
    this keeps the absolute accuracy of an SVD (about eps sigma_max) for
    small sigma_min instead of eps sigma_max^2 / sigma_min. NaN if J has a
    non-finite entry. Uses m n entries of ws.
    """
    m, n = jac.shape
    b = ws[0 : m * n].reshape((m, n))
    for i in range(m):
        for j in range(n):
            if not np.isfinite(jac[i, j]):
                return np.nan
            b[i, j] = jac[i, j]
    for _sweep in range(60):
        rotated = False
        for r in range(m - 1):
            for s in range(r + 1, m):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for j in range(n):
                    alpha += b[r, j] * b[r, j]
                    beta += b[s, j] * b[s, j]
                    gamma += b[r, j] * b[s, j]
                if gamma == 0.0 or abs(gamma) <= 1e-15 * np.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = 1.0 / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                if zeta < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(1.0 + t * t)
                sn = c * t
                for j in range(n):
                    x = b[r, j]
                    y = b[s, j]
                    b[r, j] = c * x - sn * y
                    b[s, j] = sn * x + c * y
        if not rotated:
            break
    smin = np.inf
    for i in range(m):
        s2 = 0.0
        for j in range(n):
            s2 += b[i, j] * b[i, j]
        s = np.sqrt(s2)
        if s < smin:
            smin = s
    return smin


@njit(cache=True)
def determinant(a: np.ndarray, ws: np.ndarray) -> float:
    """det(a) of a square a (m, m) by LU with partial pivoting (as LAPACK getrf). Uses m^2 of ws."""
    m = a.shape[0]
    u = ws[0 : m * m].reshape((m, m))
    for i in range(m):
        for j in range(m):
            u[i, j] = a[i, j]
    det = 1.0
    for k in range(m):
        p = k
        big = abs(u[k, k])
        for i in range(k + 1, m):
            if abs(u[i, k]) > big:
                big = abs(u[i, k])
                p = i
        if p != k:
            for j in range(m):
                t = u[k, j]
                u[k, j] = u[p, j]
                u[p, j] = t
            det = -det
        piv = u[k, k]
        if piv == 0.0:
            return 0.0
        inv = 1.0 / piv
        for i in range(k + 1, m):
            f = u[i, k] * inv
            for j in range(k + 1, m):
                u[i, j] -= f * u[k, j]
    for k in range(m):
        det *= u[k, k]
    return det


@njit(cache=True)
def manipulability_gradient(
    jac: np.ndarray, axes: np.ndarray, grad: np.ndarray, ws: np.ndarray
) -> float:
    """beta_8 = sqrt(det J J^T) (63), m^3, returned; its gradient (m^3/rad) into grad (n,).

    The allocation-free form of ``kernels.manipulability`` (revolute joints,
    J (3, n), axes (3, n) the joint axes in the world frame):
    d beta/d q_k = beta (z_k . S_k + J_k . P_k), S_k = sum_{j>=k} J_j x B_j,
    P_k = sum_{j<k} B_j x z_j, B = (J J^T)^-1 J. NaN (and a NaN gradient) for
    a non-finite J; 0 and a zero gradient if det J J^T <= 0; beta and a zero
    gradient if J J^T fails cholesky_factor. Uses 18 + 6 n entries of ws.
    """
    n = jac.shape[1]
    for i in range(3):
        for j in range(n):
            if not np.isfinite(jac[i, j]):
                for k in range(n):
                    grad[k] = np.nan
                return np.nan
    a = ws[0:9].reshape((3, 3))
    low = ws[9:18].reshape((3, 3))
    b = ws[18 : 18 + 3 * n].reshape((3, n))
    s_k = ws[18 + 3 * n : 18 + 6 * n].reshape((3, n))
    for i in range(3):
        for k in range(3):
            s = 0.0
            for j in range(n):
                s += jac[i, j] * jac[k, j]
            a[i, k] = s
    det = determinant(a, low)
    for k in range(n):
        grad[k] = 0.0
    if not det > 0.0:
        return 0.0
    beta = np.sqrt(det)
    if not cholesky_factor(a, low):
        return beta
    for i in range(3):
        for j in range(n):
            b[i, j] = jac[i, j]
    cholesky_solve_factored(low, b)
    s0 = s1 = s2 = 0.0
    for k in range(n - 1, -1, -1):  # suffix sums of J_j x B_j
        s0 += jac[1, k] * b[2, k] - jac[2, k] * b[1, k]
        s1 += jac[2, k] * b[0, k] - jac[0, k] * b[2, k]
        s2 += jac[0, k] * b[1, k] - jac[1, k] * b[0, k]
        s_k[0, k], s_k[1, k], s_k[2, k] = s0, s1, s2
    p0 = p1 = p2 = 0.0  # prefix sums of B_j x z_j
    for k in range(n):
        zs = axes[0, k] * s_k[0, k] + axes[1, k] * s_k[1, k] + axes[2, k] * s_k[2, k]
        jp = jac[0, k] * p0 + jac[1, k] * p1 + jac[2, k] * p2
        grad[k] = beta * (zs + jp)
        p0 += b[1, k] * axes[2, k] - b[2, k] * axes[1, k]
        p1 += b[2, k] * axes[0, k] - b[0, k] * axes[2, k]
        p2 += b[0, k] * axes[1, k] - b[1, k] * axes[0, k]
    return beta


@njit(cache=True)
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
