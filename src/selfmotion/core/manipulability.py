"""The gradient of the manipulability beta_8 (63), allocation-free, for the compiled methods.

:func:`manipulability_gradient`: beta_8 = sqrt(det J J^T) (m^3) of the
position Jacobian J (3, n) and its gradient (m^3/rad), bitwise the allocating
``selfmotion.subtasks.manipulability.manipulability_compiled`` (the subtask,
whose derivation it follows): det by LAPACK getrf (selfmotion.core.lapack),
the solve with J J^T by Cholesky (selfmotion.core.cholesky).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from selfmotion.core.cholesky import cholesky_factor, cholesky_solve_factored
from selfmotion.core.lapack import determinant

__all__ = ["manipulability_gradient"]


@njit(cache=True, error_model="numpy")
def manipulability_gradient(
    jac: np.ndarray, axes: np.ndarray, grad: np.ndarray, ws: np.ndarray
) -> float:
    """beta_8 = sqrt(det J J^T) (63), m^3, returned; its gradient (m^3/rad) into grad (n,).

    The allocation-free form of ``kernels.manipulability``, bitwise (revolute joints,
    J (3, n), axes (3, n) the joint axes in the world frame):
    d beta/d q_k = beta (z_k . S_k + J_k . P_k), S_k = sum_{j>=k} J_j x B_j,
    P_k = sum_{j<k} B_j x z_j, B = (J J^T)^-1 J. NaN (and a NaN gradient) for
    a non-finite J; 0 and a zero gradient if det J J^T <= 0; beta and a zero
    gradient if J J^T fails cholesky_factor. Uses 28 + 6 n entries of ws.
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
    np.dot(jac, jac.T, a)
    det = determinant(a, ws[18 + 6 * n :])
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
