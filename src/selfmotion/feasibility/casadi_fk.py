"""Forward kinematics x(q) of a serial revolute arm as a casadi function.

The chain is read the way the compiled kernels read it
(:meth:`selfmotion.robot.chain.SerialChain.from_model`): joint i (1-based)
has a fixed placement (R_i^p, p_i^p) in its parent joint's frame and a unit
axis u_i in its own frame. With ^0T_0 = I,

    ^0T_i = ^0T_{i-1} [R_i^p, p_i^p; 0, 1] [Rot(u_i, q_i), 0; 0, 1],

Rot(u, a) = I + sin(a) S(u) + (1 - cos(a)) S(u)^2 (Rodrigues, S(u) b = u x b),
and the task point is x(q) = R_e t_ee + p_e with (R_e, p_e) = ^0T_e of the
joint e carrying the end-effector frame and t_ee that frame's translation
in joint e's frame; its orientation R(q) = R_e R_ee (:func:`pose_expression`,
the pose oracle's). Units: rad in, m out. The Jacobian J = dx/dq (3 x n,
m/rad) is casadi's algorithmic derivative of the same expression, so the two
agree to round-off with Pinocchio (tests/feasibility/test_casadi_fk.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.feasibility._casadi import require_casadi
from selfmotion.robot.chain import SerialChain
from selfmotion.robot.model import RobotModel

__all__ = ["CasadiKinematics", "casadi_kinematics", "fk_expression", "pose_expression"]


@dataclass(frozen=True)
class CasadiKinematics:
    """casadi functions of one arm.

    fk: q (n,) -> x (3,), m; jac: q -> J (3, n), m/rad; n: joint count;
    lower, upper: joint limits (rad).
    """

    fk: Any
    jac: Any
    n: int
    lower: FloatArray
    upper: FloatArray

    def x(self, q: FloatArray) -> FloatArray:
        """x(q) evaluated numerically (m)."""
        return np.asarray(self.fk(q), dtype=float).reshape(3)

    def jacobian(self, q: FloatArray) -> FloatArray:
        """J(q) evaluated numerically, shape (3, n)."""
        return np.asarray(self.jac(q), dtype=float).reshape(3, self.n)


def _rodrigues(ca: Any, u: FloatArray, a: Any) -> Any:
    """Rot(u, a) = I + sin(a) S(u) + (1 - cos(a)) S(u)^2 as a casadi 3 x 3 expression."""
    s = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return ca.DM(np.eye(3)) + ca.sin(a) * ca.DM(s) + (1.0 - ca.cos(a)) * ca.DM(s @ s)


def _end_joint_frame(robot: RobotModel, q: Any) -> tuple[Any, Any, Any]:
    """(p_e, R_e) of ^0T_e, the joint carrying the end-effector frame, and the chain arrays."""
    ca = require_casadi()
    arrays = SerialChain.from_model(robot).arrays
    prot, ppos, axis = arrays[0], arrays[1], arrays[2]
    ee_joint = int(arrays[8])
    rot: Any = ca.DM(np.eye(3))
    pos: Any = ca.DM(np.zeros(3))
    kind = arrays[11]
    for i in range(ee_joint + 1):
        pos = pos + rot @ ca.DM(ppos[i])
        rot = rot @ ca.DM(prot[i])
        if kind[i] != 0.0:  # prismatic: slide q_i (m) along the axis
            pos = pos + rot @ ca.DM(axis[i]) * q[i]
        else:
            rot = rot @ _rodrigues(ca, axis[i], q[i])
    return pos, rot, arrays


def fk_expression(robot: RobotModel, q: Any) -> Any:
    """x(q) (3 x 1) as a casadi expression of the symbol ``q`` (SX or MX, n x 1)."""
    ca = require_casadi()
    pos, rot, arrays = _end_joint_frame(robot, q)
    return pos + rot @ ca.DM(arrays[10])


def pose_expression(robot: RobotModel, q: Any) -> tuple[Any, Any]:
    """(x(q) (3 x 1), R(q) (3 x 3)) of the end-effector frame as casadi expressions:
    x as :func:`fk_expression`, R = R_e R_ee with R_ee the frame's rotation in joint
    e's frame (world from end effector, as ``RobotModel.kinematics(q).rotation``)."""
    ca = require_casadi()
    pos, rot, arrays = _end_joint_frame(robot, q)
    return pos + rot @ ca.DM(arrays[10]), rot @ ca.DM(arrays[9])


def casadi_kinematics(robot: RobotModel) -> CasadiKinematics:
    """x(q) and J(q) of ``robot`` as casadi SX functions (see the module docstring)."""
    ca = require_casadi()
    q = ca.SX.sym("q", robot.n)
    x = fk_expression(robot, q)
    fk = ca.Function("fk", [q], [x], ["q"], ["x"])
    jac = ca.Function("fk_jacobian", [q], [ca.jacobian(x, q)], ["q"], ["J"])
    return CasadiKinematics(
        fk=fk, jac=jac, n=robot.n, lower=robot.lower.copy(), upper=robot.upper.copy()
    )
