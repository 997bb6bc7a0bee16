"""Joint-limit subtasks, paper eq. (62).

beta_i = ((q_i - q_i^min)/(q_i^max - q_i^min)) ((q_i^max - q_i)/(q_i^max - q_i^min)),
positive strictly inside the limits, 1/4 at mid-range, zero at a limit
(dimensionless). d beta_i / d q_i = (q_i^max + q_i^min - 2 q_i)/(q_i^max - q_i^min)^2.
"""

from __future__ import annotations

import numpy as np

from selfmotion import kernels
from selfmotion.robot.model import Kinematics
from selfmotion.subtasks.base import SubtaskValues
from selfmotion.validation import FloatArray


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
        beta, slope = kernels.joint_limit_terms(
            np.asarray(q, dtype=float), self.lower, self.upper
        )
        return SubtaskValues(beta=beta, gradient=np.diag(slope))

    def labels(self) -> list[str]:
        return [f"beta_{i + 1}" for i in range(self.size)]
