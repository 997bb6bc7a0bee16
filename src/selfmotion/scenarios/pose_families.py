"""Seeded pose scenarios: targets drawn as the FK of in-limit configurations, so reachable.

Two families, drawn like the position families of selfmotion.scenarios.generate
(scenario i from ``np.random.default_rng([seed, i])``), with the pose task
(selfmotion.tasks.pose, all six rows, world axes):

* ``pose_hold``: hold the pose f(q_t) of a configuration q_t drawn within
  ``pose_step`` (rad per joint) of the start q0, both inside the inner
  fraction of the joint ranges: a step of the pose, up to a few tens of
  degrees and centimetres, closed from rest;
* ``pose_path``: the pose f(q(s(t))) along the joint-space segment
  q(s) = q_a + s (q_b - q_a), s(t) = (1 - cos(2 pi t / period)) / 2 (there
  and back), with twist J(q(s)) (q_b - q_a) s'(t); the start q0 lies within
  ``start_error_max``-sized joint offsets of q_a, so there is an error to close.

Both are feasible by construction: q_t, or q(s(t)), is a limit-respecting
joint trajectory that meets the target (at the speed the period sets).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.families import POSE_FAMILIES
from selfmotion.scenarios.orientation import ConstantOrientation, PoseTrajectory
from selfmotion.scenarios.trajectory import Trajectory
from selfmotion.tasks.so3 import matrix_to_quaternion

__all__ = ["POSE_FAMILIES", "ConfigurationPath", "HeldPoint", "draw_pose"]


# Joint offsets (rad): the step of pose_hold and the segment of pose_path
# (uniform per joint in [-x, x]); the start offset of pose_path from q_a.
_STEP = 0.3
_SEGMENT = 0.4
_START = 0.05


@dataclass(frozen=True)
class HeldPoint:
    """x_d = ``point`` (m) held, xd_d = 0."""

    point: tuple[float, float, float]

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray]:
        return np.array(self.point, dtype=float), np.zeros(3)


class ConfigurationPath:
    """The pose x_d(t) = f(q(s(t))) and twist of the joint segment q_a -> q_b (module
    docstring), evaluated with ``robot``'s kinematics (the frame Jacobian)."""

    def __init__(self, robot: RobotModel, q_a: FloatArray, q_b: FloatArray, period: float) -> None:
        self.robot = robot
        self.q_a = np.array(q_a, dtype=float)
        self.q_b = np.array(q_b, dtype=float)
        self.period = float(period)

    def __repr__(self) -> str:  # a stable text for cache keys
        return (
            f"ConfigurationPath({self.robot.name!r}, q_a={self.q_a.tolist()}, "
            f"q_b={self.q_b.tolist()}, period={self.period!r})"
        )

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray]:
        w = 2.0 * np.pi / self.period
        s = 0.5 * (1.0 - np.cos(w * t))
        sd = 0.5 * w * np.sin(w * t)
        dq = self.q_b - self.q_a
        kin = self.robot.kinematics(self.q_a + s * dq)
        assert kin.rotation is not None and kin.angular is not None
        x = np.concatenate([kin.x, matrix_to_quaternion(kin.rotation)])
        return x, np.concatenate([kin.jacobian @ dq, kin.angular @ dq]) * sd

    def sample(self, t: float | FloatArray) -> tuple[FloatArray, FloatArray]:
        """x_d (7,), xd_d (6,) at a time, or rows at each of an array of times."""
        if np.ndim(t) == 0:
            return self(float(t))
        rows = [self(float(ti)) for ti in np.asarray(t, dtype=float)]
        return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])

    @property
    def position(self) -> Trajectory:
        """The position part, (x_d[:3], xd_d[:3]) (the reach checks read it)."""
        return lambda t: tuple(v[:3] for v in self(t))  # type: ignore[return-value]


def _inside(robot: RobotModel, q: FloatArray, inner: float) -> FloatArray:
    mid = 0.5 * (robot.lower + robot.upper)
    half = 0.5 * inner * (robot.upper - robot.lower)
    out: FloatArray = np.clip(q, mid - half, mid + half)
    return out


def draw_pose(
    robot: RobotModel,
    family: str,
    rng: np.random.Generator,
    q0: FloatArray,
    period: float,
    inner: float,
) -> tuple[FloatArray, Trajectory]:
    """(q0, trajectory) of a pose family (module docstring), q0 an inner configuration."""
    n = robot.n
    if family == "pose_hold":
        q_t = _inside(robot, q0 + rng.uniform(-_STEP, _STEP, n), inner)
        kin = robot.kinematics(q_t)
        assert kin.rotation is not None
        quat = matrix_to_quaternion(kin.rotation)
        return q0, PoseTrajectory(
            HeldPoint((float(kin.x[0]), float(kin.x[1]), float(kin.x[2]))),
            ConstantOrientation((float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3]))),
        )
    q_a = q0
    q_b = _inside(robot, q_a + rng.uniform(-_SEGMENT, _SEGMENT, n), inner)
    start = _inside(robot, q_a + rng.uniform(-_START, _START, n), inner)
    return start, ConfigurationPath(robot, q_a, q_b, period)
