"""The task of a step: a position, an orientation or both (m = 3, 3 or 6).

The full task is the end-effector pose. Its error, Jacobian and velocity, in
the world frame (the LOCAL_WORLD_ALIGNED frame of Pinocchio: axes of the world,
origin at the end effector):

    e = [p_d - p ; log3(R_d R^T)]         (m ; rad), the (34) of a pose
    J = [J_p ; J_w]                       (6, n): the frame Jacobian, m/rad and rad/rad
    xd = [v_d ; w_d]                      (m/s ; rad/s), the desired twist

log3(R_d R^T) is the rotation vector taking the current orientation to the
desired one in world axes; its rate is -jlog3(R_d R^T) J_w qd when R_d is
held (selfmotion.tasks.so3), so qd with J_w qd = w_d + alpha e_o drives it to
zero at the rate alpha to first order, as the position rows do.

A :class:`PoseTask` picks the rows: ``kind`` "position" (rows 0-2, the paper's
task and the default), "orientation" (rows 3-5) or "pose" (all six);
``frame`` "world" or "ee": the axes the rows are expressed in (the ee frame
rotates e, J and xd by R^T, row-block by row-block; the desired twist is
always given in world axes); ``weights``: one entry per row of the kind, a
row scaled by its weight and dropped when it is 0 (a mask). The resolver sees
the selected, weighted rows only: J_t = S J, e_t = S e, xd_t = S xd.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.status import Status
from selfmotion.core.validation import FloatArray
from selfmotion.tasks.so3 import (
    QUATERNION_TOLERANCE,
    log3,
    matrix_to_quaternion,
    quaternion_to_matrix,
)

__all__ = [
    "NEAR_PI",
    "PoseTask",
    "TaskFrame",
    "TaskKind",
    "TaskTerms",
    "pose_vector",
]

TaskKind = Literal["position", "orientation", "pose"]
TaskFrame = Literal["world", "ee"]

NEAR_PI = 1e-2
"""An orientation error within this of pi (rad, 0.57 deg) gets INVALID_STATE: the
axis of log3 flips there, so the direction of the correction is undefined."""

_ROWS = {"position": (0, 1, 2), "orientation": (3, 4, 5), "pose": (0, 1, 2, 3, 4, 5)}


@dataclass(frozen=True)
class TaskTerms:
    """One step's task: J_t (m, n), e_t (m,), xd_t (m,) (module docstring), the
    world position error (3,) m, the world orientation error log3(R_d R^T)
    (3,) rad, and a status (OK, or INVALID_STATE with ``message``)."""

    jacobian: FloatArray
    error: FloatArray
    velocity: FloatArray
    position_error: FloatArray
    orientation_error: FloatArray
    status: Status = Status.OK
    message: str = ""


@dataclass(frozen=True)
class PoseTask:
    """Which rows of the pose task a controller tracks (module docstring).

    The default, PoseTask(), is the paper's position task in world axes: it
    takes x_d (3,) m and xd_d (3,) m/s and runs today's code unchanged. Any
    other kind takes x_d = (x, y, z, qw, qx, qy, qz) (m, unit quaternion
    scalar first) and xd_d = (vx, vy, vz, wx, wy, wz) (m/s, rad/s, world axes).
    """

    kind: TaskKind = "position"
    frame: TaskFrame = "world"
    weights: tuple[float, ...] | None = None
    _select: tuple[int, ...] = field(init=False, repr=False, compare=False)
    _scale: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.kind not in _ROWS:
            raise SelfmotionError(
                f"unknown task {self.kind!r}: use 'position', 'orientation' or 'pose'"
            )
        if self.frame not in ("world", "ee"):
            raise SelfmotionError(f"unknown task frame {self.frame!r}: use 'world' or 'ee'")
        rows = _ROWS[self.kind]
        w = (1.0,) * len(rows) if self.weights is None else tuple(self.weights)
        if len(w) != len(rows) or not all(
            isinstance(v, int | float) and math.isfinite(v) and v >= 0.0 for v in w
        ):
            raise SelfmotionError(
                f"task weights must be {len(rows)} finite numbers >= 0 for a {self.kind} task "
                f"(0 masks an axis out), got {self.weights!r}"
            )
        if not any(v > 0.0 for v in w):
            raise SelfmotionError("task weights are all 0: nothing left to track")
        object.__setattr__(self, "weights", None if self.weights is None else w)
        object.__setattr__(self, "_select", tuple(r for r, v in zip(rows, w, strict=True) if v))
        object.__setattr__(self, "_scale", tuple(float(v) for v in w if v))

    @property
    def is_position(self) -> bool:
        """The paper's task (all three position rows, world axes, unit weights): the
        controllers then run their original code, bit for bit."""
        return self.kind == "position" and self.frame == "world" and set(self._scale) == {1.0}

    @property
    def size(self) -> int:
        """m, the number of rows the resolver sees."""
        return len(self._select)

    @property
    def has_orientation(self) -> bool:
        return self.kind != "position"

    @property
    def rows(self) -> tuple[int, ...]:
        """The rows of the full pose (0-2 position, 3-5 orientation) this kind tracks,
        before weights mask any out; ``weights`` is given per row of this tuple."""
        return _ROWS[self.kind]

    @property
    def target_size(self) -> tuple[int, int]:
        """The lengths of x_d and xd_d this task takes: (3, 3) or (7, 6)."""
        return (3, 3) if self.kind == "position" else (7, 6)

    def terms(
        self,
        position: FloatArray,
        rotation: FloatArray,
        jac_p: FloatArray,
        jac_w: FloatArray,
        x_d: FloatArray,
        xd_d: FloatArray,
    ) -> TaskTerms:
        """The task at the pose (position (3,) m, rotation (3, 3)) with frame Jacobian
        rows jac_p, jac_w (3, n each, LOCAL_WORLD_ALIGNED), towards x_d, xd_d (class
        docstring). A NaN, a non-unit quaternion or an error within NEAR_PI of pi
        gives status INVALID_STATE and zero terms."""
        n = jac_p.shape[1]
        xd_size, xdd_size = self.target_size
        x_d = np.asarray(x_d, dtype=float).reshape(-1)
        xd_d = np.asarray(xd_d, dtype=float).reshape(-1)
        if x_d.size != xd_size or xd_d.size != xdd_size:
            raise SelfmotionError(
                f"a {self.kind} task needs x_d of length {xd_size} and xd_d of length "
                f"{xdd_size}, got {x_d.size} and {xd_d.size}"
            )
        e = np.zeros(6)
        e[:3] = x_d[:3] - position
        bad = ""
        if not (np.all(np.isfinite(x_d)) and np.all(np.isfinite(xd_d))):
            bad = "the desired pose or twist is not finite"
        elif self.kind != "position":
            quat = x_d[3:7]
            norm = float(np.linalg.norm(quat))
            if abs(norm - 1.0) > QUATERNION_TOLERANCE:
                bad = f"the desired quaternion has norm {norm:.6g}, not 1"
            else:
                r_d = quaternion_to_matrix(quat / norm)
                e[3:] = log3(r_d @ np.asarray(rotation).T)
                angle = float(np.linalg.norm(e[3:]))
                if angle > math.pi - NEAR_PI:
                    bad = (
                        f"the orientation error is {math.degrees(angle):.2f} deg, within "
                        f"{math.degrees(NEAR_PI):.2f} deg of 180: its axis is undefined"
                    )
        if bad:
            m = self.size
            return TaskTerms(np.zeros((m, n)), np.zeros(m), np.zeros(m), e[:3].copy(),
                             e[3:].copy(), Status.INVALID_STATE, bad)  # fmt: skip
        jac = np.vstack([jac_p, jac_w])
        vel = np.zeros(6)
        vel[: xd_d.size] = xd_d if self.kind != "position" else xd_d[:3]
        if self.frame == "ee":
            rt = np.asarray(rotation).T
            jac = np.vstack([rt @ jac_p, rt @ jac_w])
            e = np.concatenate([rt @ e[:3], rt @ e[3:]])
            vel = np.concatenate([rt @ vel[:3], rt @ vel[3:]])
            pos_err, rot_err = np.asarray(rotation) @ e[:3], np.asarray(rotation) @ e[3:]
        else:
            pos_err, rot_err = e[:3].copy(), e[3:].copy()
        sel = list(self._select)
        scale = np.asarray(self._scale)
        return TaskTerms(
            jacobian=np.ascontiguousarray(scale[:, None] * jac[sel]),
            error=scale * e[sel],
            velocity=scale * vel[sel],
            position_error=pos_err,
            orientation_error=rot_err,
        )


def pose_vector(pose: FloatArray, name: str = "x_d") -> FloatArray:
    """A desired pose as the 7-vector (x, y, z, qw, qx, qy, qz): from that 7-vector
    or from a 4 x 4 homogeneous matrix (its rotation block must be a rotation)."""
    arr = np.asarray(pose, dtype=float)
    if arr.shape == (7,):
        return arr
    if arr.shape == (4, 4):
        rot = arr[:3, :3]
        if not np.all(np.isfinite(arr)) or not np.allclose(rot.T @ rot, np.eye(3), atol=1e-6) \
                or np.linalg.det(rot) < 0.0:  # fmt: skip
            raise SelfmotionError(f"{name}: the 4 x 4 matrix's rotation block is not a rotation")
        return np.concatenate([arr[:3, 3], matrix_to_quaternion(rot)])
    raise SelfmotionError(
        f"{name} must be a pose (x, y, z, qw, qx, qy, qz) or a 4 x 4 matrix, got shape {arr.shape}"
    )
