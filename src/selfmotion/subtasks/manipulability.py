"""Manipulability subtask, paper eq. (63): beta = sqrt(det(J J^T)) (m^3 for m = 3).

Gradient: with A = J J^T and B = A^-1 J,
d beta / d q_k = beta * sum_j B_j . dJ_j/dq_k. For revolute joints
dJ_j/dq_k = z_k x J_j (k <= j) and z_j x J_k (k > j), so
d beta / d q_k = beta * (z_k . S_k + J_k . P_k), S_k = sum_{j >= k} J_j x B_j,
P_k = sum_{j < k} B_j x z_j: O(n) instead of forming the (3, n, n) Hessian.
"""

from __future__ import annotations

import numpy as np

from selfmotion import kernels
from selfmotion.robot.model import Kinematics
from selfmotion.subtasks.base import SubtaskValues
from selfmotion.validation import FloatArray


def manipulability(jacobian: FloatArray) -> float:
    """beta_8 = sqrt(det(J J^T)) (63)."""
    return float(np.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0)))


class ManipulabilitySubtask:
    """beta_8 of (63) and its analytic gradient (revolute joints)."""

    name = "manipulability"
    size = 1

    def evaluate(self, q: FloatArray, kin: Kinematics) -> SubtaskValues:
        beta, grad = kernels.manipulability(kin.jacobian, kin.axes)
        return SubtaskValues(beta=np.array([beta]), gradient=grad[None, :])

    def labels(self) -> list[str]:
        return ["beta_8"]
