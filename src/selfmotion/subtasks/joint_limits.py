"""Joint-limit subtasks, paper eq. (62).

beta_i = ((q_i - q_i^min)/(q_i^max - q_i^min)) ((q_i^max - q_i)/(q_i^max - q_i^min)),
positive strictly inside the limits, 1/4 at mid-range, zero at a limit
(dimensionless). d beta_i / d q_i = (q_i^max + q_i^min - 2 q_i)/(q_i^max - q_i^min)^2.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import Kinematics
from selfmotion.subtasks.base import SubtaskValues

__all__ = [
    "JointLimitSubtask",
    "joint_limit_beta",
    "joint_limit_terms",
    "joint_limit_terms_at",
    "joint_limit_terms_into",
]


def joint_limit_beta(q: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """beta_i(q) of (62) for every joint, shape (n,)."""
    span = upper - lower
    return (q - lower) * (upper - q) / span**2


class JointLimitSubtask:
    """One beta_i per joint (62); the gradient matrix is diagonal."""

    name = "joint_limits"

    def __init__(self, lower: FloatArray, upper: FloatArray) -> None:
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.size = int(self.lower.size)

    def evaluate(self, q: FloatArray, kin: Kinematics) -> SubtaskValues:
        """beta (62) and d beta/dq = diag((q_max + q_min - 2 q)/span^2)."""
        beta, slope = joint_limit_terms(
            np.asarray(q, dtype=float), self.lower, self.upper
        )
        return SubtaskValues(beta=beta, gradient=np.diag(slope))

    def labels(self) -> list[str]:
        return [f"beta_{i + 1}" for i in range(self.size)]


@njit(cache=True, error_model="numpy")
def joint_limit_terms(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """beta_i (62) and the diagonal of d beta / d q, (q_max + q_min - 2 q) / span^2."""
    n = q.size
    beta = np.empty(n)
    slope = np.empty(n)
    for i in range(n):
        span2 = (upper[i] - lower[i]) ** 2
        beta[i] = (q[i] - lower[i]) * (upper[i] - q[i]) / span2
        slope[i] = (upper[i] + lower[i] - 2.0 * q[i]) / span2
    return beta, slope


@njit(cache=True, inline="always", error_model="numpy")
def joint_limit_terms_into(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, beta: np.ndarray, grad: np.ndarray
) -> None:
    """``joint_limit_terms`` into beta (n,) and the gradient rows grad (n, n) (diagonal)."""
    joint_limit_terms_at(q, lower, 0, upper, 0, beta, grad, 0)


@njit(cache=True, inline="always", error_model="numpy")
def joint_limit_terms_at(
    q: np.ndarray, lower: np.ndarray, lo: int, upper: np.ndarray, hi: int, beta: np.ndarray,
    grad: np.ndarray, row: int,
) -> None:  # fmt: skip
    """``joint_limit_terms`` with the bounds at lower[lo:], upper[hi:] into beta[row : row + n]
    and the rows row .. row + n - 1 of grad (no array views)."""
    n = q.size
    for i in range(n):
        qi = q[i]
        lw = lower[lo + i]
        up = upper[hi + i]
        span2 = (up - lw) ** 2
        beta[row + i] = (qi - lw) * (up - qi) / span2
        for j in range(n):
            grad[row + i, j] = 0.0
        grad[row + i, i] = (up + lw - 2.0 * qi) / span2
