"""Desired orientations R_d(t) and pose trajectories (position and orientation).

A :class:`PoseTrajectory` joins a position trajectory (lissajous, line, ...)
and an orientation trajectory into the pose task's desired values
(selfmotion.tasks.pose): x_d = (x, y, z, qw, qx, qy, qz) (m, unit quaternion
scalar first) and xd_d = (vx, vy, vz, wx, wy, wz) (m/s, rad/s, world axes).

Orientation trajectories, each R_d(t) and its world angular velocity w_d(t):

* :class:`ConstantOrientation`: R_d = R0, w_d = 0;
* :class:`SlerpOrientation`: R_d = R0 exp(s(t) [r]x), r = log3(R0^T R1),
  s(t) = (1 - cos(pi t / duration)) / 2 until ``duration``, then 1: from R0 at
  rest to R1 at rest along the shortest arc; w_d = R0 r s'(t);
* :class:`AxisRotation`: R_d = exp(rate t [a]x) R0 about the world axis a
  (unit) at ``rate`` rad/s; w_d = rate a.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.scenarios.trajectory import Trajectory
from selfmotion.tasks.so3 import exp3, log3, matrix_to_quaternion, quaternion_to_matrix

__all__ = [
    "ANGULAR_SPEED_MAX",
    "AxisRotation",
    "ConstantOrientation",
    "OrientationTrajectory",
    "PoseTrajectory",
    "SlerpOrientation",
]

ANGULAR_SPEED_MAX = 2.0 * math.pi
"""The largest desired angular speed a scenario may ask for (rad/s): one turn a
second; more is almost surely degrees or Hz given as rad/s."""


class OrientationTrajectory(Protocol):
    """R_d(t) (3, 3) and w_d(t) (3,) rad/s in world axes."""

    def at(self, t: float) -> tuple[FloatArray, FloatArray]: ...

    def peak_rate(self) -> float:
        """An upper bound of |w_d(t)| (rad/s)."""
        ...


def _unit(quat: tuple[float, ...], name: str) -> FloatArray:
    return quaternion_to_matrix(np.asarray(quat, dtype=float), name)


@dataclass(frozen=True)
class ConstantOrientation:
    """R_d = the rotation of ``quaternion`` (w, x, y, z), held."""

    quaternion: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "_r", _unit(self.quaternion, "orientation quaternion"))

    def at(self, t: float) -> tuple[FloatArray, FloatArray]:
        return self._r, np.zeros(3)  # type: ignore[attr-defined]

    def peak_rate(self) -> float:
        return 0.0


@dataclass(frozen=True)
class SlerpOrientation:
    """From ``start`` to ``end`` (quaternions (w, x, y, z)) in ``duration`` s (module docstring)."""

    start: tuple[float, float, float, float]
    end: tuple[float, float, float, float]
    duration: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise SelfmotionError(
                f"orientation duration must be a positive number of s, got {self.duration!r}"
            )
        r0 = _unit(self.start, "orientation start")
        r1 = _unit(self.end, "orientation end")
        rel = log3(r0.T @ r1)
        if float(np.linalg.norm(rel)) > math.pi - 1e-6:
            raise SelfmotionError(
                "orientation start and end are 180 deg apart: the shortest arc is not unique"
            )
        object.__setattr__(self, "_r0", r0)
        object.__setattr__(self, "_rel", rel)

    def at(self, t: float) -> tuple[FloatArray, FloatArray]:
        w = math.pi / self.duration
        tc = min(max(float(t), 0.0), self.duration)
        s = 0.5 * (1.0 - math.cos(w * tc))
        sd = 0.5 * w * math.sin(w * tc) if 0.0 < t < self.duration else 0.0
        r0, rel = self._r0, self._rel  # type: ignore[attr-defined]
        return r0 @ exp3(s * rel), sd * (r0 @ rel)

    def peak_rate(self) -> float:
        return 0.5 * math.pi / self.duration * float(np.linalg.norm(self._rel))  # type: ignore[attr-defined]


@dataclass(frozen=True)
class AxisRotation:
    """exp(rate t [axis]x) R_start: a turn about a world axis at ``rate`` rad/s."""

    start: tuple[float, float, float, float]
    axis: tuple[float, float, float]
    rate: float

    def __post_init__(self) -> None:
        a = np.asarray(self.axis, dtype=float)
        if a.shape != (3,) or not np.all(np.isfinite(a)) or float(np.linalg.norm(a)) < 1e-9:
            raise SelfmotionError(
                f"orientation axis must be 3 finite numbers, not all 0, got {self.axis!r}"
            )
        if not math.isfinite(self.rate):
            raise SelfmotionError(
                f"orientation rate must be a finite number (rad/s), got {self.rate!r}"
            )
        object.__setattr__(self, "_r0", _unit(self.start, "orientation start"))
        object.__setattr__(self, "_a", a / np.linalg.norm(a))

    def at(self, t: float) -> tuple[FloatArray, FloatArray]:
        a = self._a  # type: ignore[attr-defined]
        return exp3(self.rate * float(t) * a) @ self._r0, self.rate * a  # type: ignore[attr-defined]

    def peak_rate(self) -> float:
        return abs(self.rate)


@dataclass(frozen=True)
class PoseTrajectory:
    """x_d(t) = (p_d(t), quaternion of R_d(t)), xd_d(t) = (v_d(t), w_d(t)) (module docstring)."""

    position: Trajectory
    orientation: OrientationTrajectory

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray]:
        p, v = self.position(t)
        rot, w = self.orientation.at(t)
        x = np.concatenate([np.asarray(p, dtype=float), matrix_to_quaternion(rot)])
        return x, np.concatenate([np.asarray(v, dtype=float), w])

    def sample(self, t: float | FloatArray) -> tuple[FloatArray, FloatArray]:
        """x_d (7,) and xd_d (6,) at a time, or rows at each of an array of times."""
        if np.ndim(t) == 0:
            return self(float(t))
        rows = [self(float(ti)) for ti in np.asarray(t, dtype=float)]
        return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
