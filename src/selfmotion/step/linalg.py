"""Allocation-free dense linear algebra for the step kernels.

Small matrices (3 x 3 task space, 7 x 7 joint space): loops are faster than
BLAS calls at this size and allocate nothing. Outputs are written into
arguments; scratch comes from a ``ws`` vector (see step.workspace).
"""

from __future__ import annotations

import numpy as np
from numba import njit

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
def weighted_pinv_blas(
    jac: np.ndarray, w: np.ndarray, pinv: np.ndarray, proj: np.ndarray, ws: np.ndarray
) -> bool:
    """:func:`weighted_pinv` with the products through BLAS, bit for bit kernels.weighted_pinv.

    The same operations as the allocating ``kernels.weighted_pinv`` (J W^-1 J^T
    and J_w+ J by dgemm via ``np.dot(a, b, out)``, the Cholesky steps of this
    module), so a kernel built on it reproduces logs frozen from that one;
    the loop version differs from it in the last bits, which a closed loop
    can grow past 1e-12. Uses 2 m^2 + m n entries of ws; jac must be
    C-contiguous.
    """
    m, n = jac.shape
    a = ws[0 : m * m].reshape((m, m))
    low = ws[m * m : 2 * m * m].reshape((m, m))
    x = ws[2 * m * m : 2 * m * m + m * n].reshape((m, n))
    for i in range(m):
        for j in range(n):
            x[i, j] = jac[i, j] / w[j]  # J W^-1
    np.dot(x, jac.T, a)
    if not cholesky_factor(a, low):
        return False
    cholesky_solve_factored(low, x)  # A^-1 J W^-1 = (J_w+)^T
    for j in range(n):
        for i in range(m):
            pinv[j, i] = x[i, j]
    np.dot(pinv, jac, proj)
    for r in range(n):
        for c in range(n):
            proj[r, c] = -proj[r, c]
        proj[r, r] += 1.0
    return True
