"""Manipulability subtask, paper eq. (63): beta = sqrt(det(J J^T)) (m^3 for m = 3).

Gradient: with A = J J^T and B = A^-1 J,
d beta / d q_k = beta * sum_j B_j . dJ_j/dq_k. For revolute joints
dJ_j/dq_k = z_k x J_j (k <= j) and z_j x J_k (k > j), so
d beta / d q_k = beta * (z_k . S_k + J_k . P_k), S_k = sum_{j >= k} J_j x B_j,
P_k = sum_{j < k} B_j x z_j: O(n) instead of forming the (3, n, n) Hessian.

The one home of (63): the numpy form (:func:`manipulability`), the compiled
reference (:func:`manipulability_compiled`), the step's allocation-free row
(:func:`manipulability_into`) and the compiled methods' allocation-free form
(:func:`manipulability_gradient`, det by LAPACK getrf, bitwise
``manipulability_compiled``), each tested against the others.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core import cholesky
from selfmotion.core.cholesky import cholesky_factor, cholesky_solve_factored
from selfmotion.core.jit import njit
from selfmotion.core.lapack import determinant
from selfmotion.core.pinv import cholesky_solve
from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import Kinematics
from selfmotion.subtasks.base import SubtaskValues

__all__ = [
    "ManipulabilitySubtask",
    "manipulability",
    "manipulability_compiled",
    "manipulability_gradient",
    "manipulability_into",
]


def manipulability(jacobian: FloatArray) -> float:
    """beta_8 = sqrt(det(J J^T)) (63)."""
    return float(np.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0)))


class ManipulabilitySubtask:
    """beta_8 of (63) and its analytic gradient (revolute joints)."""

    name = "manipulability"
    size = 1

    def evaluate(self, q: FloatArray, kin: Kinematics) -> SubtaskValues:
        beta, grad = manipulability_compiled(kin.jacobian, kin.axes)
        return SubtaskValues(beta=np.array([beta]), gradient=grad[None, :])

    def labels(self) -> list[str]:
        return ["beta_8"]


@njit(cache=True, error_model="numpy")
def manipulability_compiled(jac: np.ndarray, axes: np.ndarray) -> tuple[float, np.ndarray]:
    """beta_8 = sqrt(det J J^T) (63) and its gradient for revolute joints.

    d beta/d q_k = beta (z_k . S_k + J_k . P_k), S_k = sum_{j>=k} J_j x B_j,
    P_k = sum_{j<k} B_j x z_j, B = (J J^T)^-1 J.
    """
    n = jac.shape[1]
    for v in jac.flat:
        if not np.isfinite(v):  # a NaN state (the run is stopping): no value, no crash
            return np.nan, np.full(n, np.nan)
    a = jac @ jac.T
    det = np.linalg.det(a)
    grad = np.zeros(n)
    if not det > 0.0:
        return 0.0, grad
    beta = np.sqrt(det)
    b, ok = cholesky_solve(a, jac)
    if not ok:
        return beta, grad
    s_k = np.zeros((3, n))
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
    return beta, grad


# Not inlined: the step compiles it into each of its variants (control.variants), and
# a call costs no measurable time (paired A/B of the real-time step, 2026-12-24)
@njit(cache=True, error_model="numpy")
def manipulability_into(
    jac: np.ndarray, axes: np.ndarray, beta: np.ndarray, grad: np.ndarray, row: int, ws: np.ndarray
) -> None:
    """``manipulability`` (63) into beta[row] and grad[row, :]; uses 9 + 3 + 6 n entries of ws.

    NaN and a NaN gradient for a non-finite J; 0 and a zero gradient for
    det J J^T <= 0; the value with a zero gradient if J J^T does not factor.
    """
    n = jac.shape[1]
    finite = True
    for i in range(3):
        for j in range(n):
            if not np.isfinite(jac[i, j]):
                finite = False
    if not finite:
        beta[row] = np.nan
        for k in range(n):
            grad[row, k] = np.nan
        return
    for k in range(n):
        grad[row, k] = 0.0
    a = 0  # offsets in ws: J J^T (3, 3), 9 unused, B (3, n), the S_k (3, n)
    b = 18
    s_k = 18 + 3 * n
    for i in range(3):
        for k in range(3):
            s = 0.0
            for j in range(n):
                s += jac[i, j] * jac[k, j]
            ws[a + 3 * i + k] = s
    det = (
        ws[a] * (ws[a + 4] * ws[a + 8] - ws[a + 5] * ws[a + 7])
        - ws[a + 1] * (ws[a + 3] * ws[a + 8] - ws[a + 5] * ws[a + 6])
        + ws[a + 2] * (ws[a + 3] * ws[a + 7] - ws[a + 4] * ws[a + 6])
    )
    if not det > 0.0:
        beta[row] = 0.0
        return
    bv = np.sqrt(det)
    beta[row] = bv
    for i in range(3):
        for j in range(n):
            ws[b + i * n + j] = jac[i, j]
    # B = (J J^T)^-1 J: cholesky_factor_at + cholesky_solve_factored_at, in scalars
    if not cholesky.cholesky3_solve_at(ws, a, ws, b, n):
        return
    s0 = s1 = s2 = 0.0
    for k in range(n - 1, -1, -1):  # suffix sums of J_j x B_j
        s0 += jac[1, k] * ws[b + 2 * n + k] - jac[2, k] * ws[b + n + k]
        s1 += jac[2, k] * ws[b + k] - jac[0, k] * ws[b + 2 * n + k]
        s2 += jac[0, k] * ws[b + n + k] - jac[1, k] * ws[b + k]
        ws[s_k + k], ws[s_k + n + k], ws[s_k + 2 * n + k] = s0, s1, s2
    p0 = p1 = p2 = 0.0  # prefix sums of B_j x z_j
    for k in range(n):
        zs = (
            axes[0, k] * ws[s_k + k]
            + axes[1, k] * ws[s_k + n + k]
            + axes[2, k] * ws[s_k + 2 * n + k]
        )
        jp = jac[0, k] * p0 + jac[1, k] * p1 + jac[2, k] * p2
        grad[row, k] = bv * (zs + jp)
        b0, b1, b2 = ws[b + k], ws[b + n + k], ws[b + 2 * n + k]
        p0 += b1 * axes[2, k] - b2 * axes[1, k]
        p1 += b2 * axes[0, k] - b0 * axes[2, k]
        p2 += b0 * axes[1, k] - b1 * axes[0, k]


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
