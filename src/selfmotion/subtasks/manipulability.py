"""Manipulability subtask, paper eq. (63): beta = sqrt(det(J J^T)) (m^3 for m = 3).

Gradient: with A = J J^T and B = A^-1 J,
d beta / d q_k = beta * sum_j B_j . dJ_j/dq_k. For revolute joints
dJ_j/dq_k = z_k x J_j (k <= j) and z_j x J_k (k > j), so
d beta / d q_k = beta * (z_k . S_k + J_k . P_k), S_k = sum_{j >= k} J_j x B_j,
P_k = sum_{j < k} B_j x z_j: O(n) instead of forming the (3, n, n) Hessian.
"""

from __future__ import annotations

import numpy as np

from selfmotion.linalg import NotPositiveDefiniteError, spd_solve
from selfmotion.pinv import det_small
from selfmotion.robot.model import Kinematics
from selfmotion.subtasks.base import SubtaskValues
from selfmotion.validation import FloatArray


def manipulability(jacobian: FloatArray) -> float:
    """beta_8 = sqrt(det(J J^T)) (63)."""
    return float(np.sqrt(max(det_small(jacobian @ jacobian.T), 0.0)))


def cross_columns(u: FloatArray, v: FloatArray) -> FloatArray:
    """Column-wise cross products u_j x v_j of two (3, n) arrays.

    Written out because numpy.cross spends most of its time reshaping.
    """
    return np.array(
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    )


class ManipulabilitySubtask:
    """beta_8 of (63) and its analytic gradient (revolute joints)."""

    name = "manipulability"
    size = 1

    def evaluate(self, q: FloatArray, kin: Kinematics) -> SubtaskValues:
        jac, z = kin.jacobian, kin.axes
        a = jac @ jac.T
        det = det_small(a)
        beta = float(np.sqrt(max(det, 0.0)))
        if det <= 0.0:
            return SubtaskValues(beta=np.array([beta]), gradient=np.zeros((1, jac.shape[1])))
        try:
            b = spd_solve(a, jac)
        except NotPositiveDefiniteError:
            return SubtaskValues(beta=np.array([beta]), gradient=np.zeros((1, jac.shape[1])))
        c = cross_columns(jac, b)  # (3, n): J_j x B_j
        suffix = np.cumsum(c[:, ::-1], axis=1)[:, ::-1]  # S_k
        d = cross_columns(b, z)  # (3, n): B_j x z_j
        prefix = np.zeros_like(d)
        np.cumsum(d[:, :-1], axis=1, out=prefix[:, 1:])  # P_k
        grad = beta * ((z * suffix).sum(axis=0) + (jac * prefix).sum(axis=0))
        return SubtaskValues(beta=np.array([beta]), gradient=grad[None, :])

    def labels(self) -> list[str]:
        return ["beta_8"]
