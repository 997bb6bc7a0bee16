"""Joint-limit subtasks, paper eq. (62).

beta_i = ((q_i - q_i^min)/(q_i^max - q_i^min)) ((q_i^max - q_i)/(q_i^max - q_i^min)),
positive strictly inside the limits, 1/4 at mid-range, zero at a limit
(dimensionless). d beta_i / d q_i = (q_i^max + q_i^min - 2 q_i)/(q_i^max - q_i^min)^2.

A joint without limits (a continuous joint, docs/robots.md) has no term (62): its
bounds are stored as -inf, +inf and its row is beta_i = 1/4 (the mid-range value)
with a zero gradient, so it pushes nothing and never is the smallest margin, and
the rows keep their order and number (one per joint).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import Kinematics
from selfmotion.subtasks.base import SubtaskValues

__all__ = [
    "MID_RANGE_BETA",
    "JointLimitSubtask",
    "joint_limit_beta",
    "joint_limit_term",
    "joint_limit_terms",
    "joint_limit_terms_at",
    "joint_limit_terms_into",
]


MID_RANGE_BETA = 0.25
"""beta_i of a joint without limits (module docstring): (62) at mid-range."""


def joint_limit_beta(q: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """beta_i(q) of (62) for every joint, shape (n,); 1/4 where a bound is infinite."""
    beta: FloatArray = joint_limit_terms(
        np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(lower, dtype=float),
        np.ascontiguousarray(upper, dtype=float),
    )[0]  # fmt: skip
    return beta


class JointLimitSubtask:
    """One beta_i per joint (62); the gradient matrix is diagonal.

    ``active`` (one flag per joint, default all): a joint that is not active has
    no term (62) (module docstring), for a continuous joint (``control.build``
    passes the robot's joint kinds)."""

    name = "joint_limits"

    def __init__(self, lower: FloatArray, upper: FloatArray,
                 active: Sequence[bool] | np.ndarray | None = None) -> None:  # fmt: skip
        self.lower = np.asarray(lower, dtype=float).copy()
        self.upper = np.asarray(upper, dtype=float).copy()
        self.size = int(self.lower.size)
        if active is not None:
            on = np.asarray(active, dtype=bool).reshape(-1)
            if on.size != self.size:
                raise SelfmotionError(
                    f"active must have one flag per joint ({self.size}), got {on.size}"
                )
            self.lower[~on] = -np.inf
            self.upper[~on] = np.inf

    @property
    def active(self) -> np.ndarray:
        """Whether each joint has its term (62): both of its bounds are finite."""
        on: np.ndarray = np.isfinite(self.lower) & np.isfinite(self.upper)
        return on

    def evaluate(self, q: FloatArray, kin: Kinematics) -> SubtaskValues:
        """beta (62) and d beta/dq = diag((q_max + q_min - 2 q)/span^2)."""
        beta, slope = joint_limit_terms(
            np.asarray(q, dtype=float), self.lower, self.upper
        )
        return SubtaskValues(beta=beta, gradient=np.diag(slope))

    def labels(self) -> list[str]:
        return [f"beta_{i + 1}" for i in range(self.size)]


@njit(cache=True, inline="always", error_model="numpy")
def joint_limit_term(qi: float, lw: float, up: float) -> tuple[float, float]:
    """(beta_i, d beta_i / d q_i) of (62) for one joint; (1/4, 0) without limits."""
    if not (np.isfinite(lw) and np.isfinite(up)):  # no limits: no term, zero gradient
        return MID_RANGE_BETA, 0.0
    span2 = (up - lw) ** 2
    return (qi - lw) * (up - qi) / span2, (up + lw - 2.0 * qi) / span2


@njit(cache=True, error_model="numpy")
def joint_limit_terms(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """beta_i (62) and the diagonal of d beta / d q, (q_max + q_min - 2 q) / span^2."""
    n = q.size
    beta = np.empty(n)
    slope = np.empty(n)
    for i in range(n):
        beta[i], slope[i] = joint_limit_term(q[i], lower[i], upper[i])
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
        for j in range(n):
            grad[row + i, j] = 0.0
        beta[row + i], grad[row + i, i] = joint_limit_term(q[i], lower[lo + i], upper[hi + i])
