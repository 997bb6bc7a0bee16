"""What the lookahead planner aims at (selfmotion.methods.lookahead): the task's
position, or on a pose task the full pose.

A position target is x_d (3,) (m). A pose target is 12 rows, p_d (m) then R_d
column by column, as the pose oracle's transcription takes it
(selfmotion.feasibility.pose_targets; x_d = (p, quaternion (w, x, y, z)) on the
scenario's trajectory). The distance of the hand at q from a target is

    d = sqrt(|x(q) - p_d|^2 + L^2 psi(R(q), R_d)),   psi = |R - R_d|_F^2 / 2 (rad^2)

(m; L = tol / theta_tol, m/rad, :func:`selfmotion.feasibility.casadi_orientation.
orientation_length`: 0.573 m/rad for 1 cm and 1 deg), the square root of the
windows' per-knot cost, so the planner's thresholds in metres (``stuck_error``, the
global plan's reach) keep their meaning: an orientation error theta alone counts as
L theta to first order. Without an orientation, d = |x(q) - x_d|."""

from __future__ import annotations

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.trajectory import Trajectory
from selfmotion.tasks.so3 import matrix_to_quaternion, quaternion_to_matrix

__all__ = ["TaskTargets"]


class TaskTargets:
    """The planner's targets on ``trajectory`` for ``robot``; ``length`` L (m/rad) on a
    pose task, None on a position task (module docstring)."""

    def __init__(self, robot: RobotModel, trajectory: Trajectory, length: float | None) -> None:
        self.robot, self.trajectory, self.length = robot, trajectory, length
        self.pose = length is not None
        self.rows = 12 if self.pose else 3

    def at(self, t: float) -> FloatArray:
        """The target of x_d(t): (3,) position, or (12,) p_d and R_d column-major."""
        return self.of(np.asarray(self.trajectory(float(t))[0], dtype=float))

    def of(self, x_d: FloatArray) -> FloatArray:
        """The target of a desired x_d as the trajectory gives it (3 or 7 rows)."""
        if not self.pose:
            return x_d
        rot = quaternion_to_matrix(x_d[3:7], "x_d's quaternion")
        return np.concatenate([x_d[:3], rot.ravel(order="F")])

    def hand(self, q: FloatArray) -> FloatArray:
        """The hand at q in the target's layout."""
        if not self.pose:
            out: FloatArray = np.asarray(self.robot.forward_kinematics(q), dtype=float)
            return out
        kin = self.robot.kinematics(q)
        assert kin.rotation is not None
        return np.concatenate([kin.x, kin.rotation.ravel(order="F")])

    def hand_pose(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """On a pose task, the hand at q from one kinematics pass: in the target's layout
        (12,), and as x_d is given, (p, quaternion (w, x, y, z)) (7,)."""
        kin = self.robot.kinematics(q)
        assert kin.rotation is not None
        hand = np.concatenate([kin.x, kin.rotation.ravel(order="F")])
        return hand, np.concatenate([kin.x, matrix_to_quaternion(kin.rotation)])

    def gap(self, a: FloatArray, b: FloatArray) -> float:
        """d between two targets (m, module docstring)."""
        dp = float(np.sum((a[:3] - b[:3]) ** 2))
        if not self.pose:
            return float(np.sqrt(dp))
        assert self.length is not None
        psi = 0.5 * float(np.sum((a[3:] - b[3:]) ** 2))
        return float(np.sqrt(dp + self.length**2 * psi))

    def distance(self, q: FloatArray, target: FloatArray) -> float:
        """d of the hand at q from ``target`` (m)."""
        return self.gap(self.hand(q), target)
