"""The ``[task]`` and ``[orientation]`` tables of a scenario file (docs/usage.md).

    [task]                      # optional; kind "pose" when [orientation] is given
    kind = "pose"               # "position" (default), "orientation" or "pose"
    frame = "world"             # or "ee": the axes the weights act in
    weights = [1, 1, 1, 1, 1, 0]  # one per row of the kind; 0 masks a row out

    [orientation]
    type = "constant"           # quaternion = [w, x, y, z]  or  rpy = [r, p, y] (rad)
    type = "slerp"              # start, end (quaternions) or start_rpy, end_rpy; duration (s)
    type = "axis"               # start (or start_rpy), axis = [x, y, z] (world), rate (rad/s)

Checks: unknown keys, missing keys, wrong lengths, NaN, a non-unit quaternion,
rpy beyond 2 pi (degrees given as rad), a slerp between orientations 180 deg
apart, a rate over ANGULAR_SPEED_MAX, an [orientation] without a task that
uses it and the reverse. Every message names the file and the key.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.scenarios.orientation import (
    ANGULAR_SPEED_MAX,
    AxisRotation,
    ConstantOrientation,
    OrientationTrajectory,
    SlerpOrientation,
)
from selfmotion.tasks.pose import PoseTask
from selfmotion.tasks.so3 import exp3, matrix_to_quaternion, quaternion_to_matrix

if TYPE_CHECKING:
    from selfmotion.scenarios.files import _Reader

__all__ = ["ORIENTATION_KEYS", "TASK_KEYS", "read_orientation", "read_task"]

TASK_KEYS = {"kind", "frame", "weights"}
_KINDS = {
    "constant": {"type", "quaternion", "rpy"},
    "slerp": {"type", "start", "end", "start_rpy", "end_rpy", "duration"},
    "axis": {"type", "start", "start_rpy", "axis", "rate"},
}
ORIENTATION_KEYS = set().union(*_KINDS.values())

Quat = tuple[float, float, float, float]


def _quat(r: _Reader, key: str, rpy_key: str) -> Quat:
    """The unit quaternion (w, x, y, z) of ``key`` or of the roll-pitch-yaw ``rpy_key``."""
    if r.has(key) == r.has(rpy_key):
        raise r.error(f"give exactly one of {r.key(key)} (w, x, y, z) and {r.key(rpy_key)} (rad)")
    if r.has(key):
        q = r.vector(key, 4)
        try:
            quaternion_to_matrix(q, r.key(key))
        except SelfmotionError as exc:
            raise r.error(str(exc)) from None
        q = q / np.linalg.norm(q)
    else:
        rpy = r.vector(rpy_key, 3)
        if np.any(np.abs(rpy) > 2.0 * math.pi):
            raise r.error(
                f"{r.key(rpy_key)} = {rpy.tolist()} has angles beyond 2 pi: rpy is in rad"
            )
        # R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention
        rot = exp3(np.array([0.0, 0.0, rpy[2]])) @ exp3(np.array([0.0, rpy[1], 0.0])) \
            @ exp3(np.array([rpy[0], 0.0, 0.0]))  # fmt: skip
        q = matrix_to_quaternion(rot)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def read_orientation(r: _Reader) -> OrientationTrajectory:
    """The orientation trajectory of an ``[orientation]`` table (module docstring)."""
    kind = r.text("type")
    if kind not in _KINDS:
        raise r.error(f"orientation.type must be 'constant', 'slerp' or 'axis', got {kind!r}")
    unknown = sorted(set(r.table) - _KINDS[kind])
    if unknown:
        raise r.error(
            f"unknown key {unknown[0]!r} in [orientation] of type {kind!r}; allowed: "
            f"{', '.join(sorted(_KINDS[kind]))}"
        )
    try:
        if kind == "constant":
            return ConstantOrientation(_quat(r, "quaternion", "rpy"))
        start = _quat(r, "start", "start_rpy")
        if kind == "slerp":
            slerp = SlerpOrientation(start, _quat(r, "end", "end_rpy"), r.number("duration"))
            rate = slerp.peak_rate()
            if rate > ANGULAR_SPEED_MAX:
                raise r.error(
                    f"orientation.duration = {slerp.duration:g} s asks for {rate:.3g} rad/s; at "
                    f"most {ANGULAR_SPEED_MAX:.3g} rad/s is allowed"
                )
            return slerp
        rate = r.number("rate", positive=False)
        if abs(rate) > ANGULAR_SPEED_MAX:
            raise r.error(
                f"orientation.rate = {rate:g} rad/s is over {ANGULAR_SPEED_MAX:.3g} rad/s: "
                "the rate is in rad/s (not deg/s)"
            )
        return AxisRotation(start, _triple(r.vector("axis", 3)), rate)
    except SelfmotionError as exc:
        if str(exc).startswith(str(r.path)):
            raise
        raise r.error(f"orientation: {exc}") from None


def _triple(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def read_task(r: _Reader | None, has_orientation: bool, error: Any) -> PoseTask:
    """The PoseTask of a ``[task]`` table (None: absent), given whether the file has an
    ``[orientation]`` table; ``error(message)`` makes the file's one-line error."""
    if r is None:
        return PoseTask("pose") if has_orientation else PoseTask()
    kind = r.text("kind", "pose" if has_orientation else "position")
    frame = r.text("frame", "world")
    weights = None
    if r.has("weights"):
        size = 3 if kind in ("position", "orientation") else 6
        weights = tuple(float(v) for v in r.vector("weights", size))
    try:
        task = PoseTask(kind, frame, weights)  # type: ignore[arg-type]
    except SelfmotionError as exc:
        raise r.error(f"task: {exc}") from None
    if task.has_orientation and not has_orientation:
        raise error(f"task.kind = {kind!r} needs an [orientation] table (the desired R_d(t))")
    if has_orientation and not task.has_orientation:
        raise error("the [orientation] table needs task.kind 'orientation' or 'pose'")
    return task
