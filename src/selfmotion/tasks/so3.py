"""Rotations: the SO(3) logarithm and its Jacobian, quaternions, slerp.

Conventions (docs/tasks.md):

* a quaternion is (w, x, y, z), scalar first, as MuJoCo and mink write it
  (Pinocchio's ``Quaternion(w, x, y, z)`` constructor takes the same order;
  its ``coeffs()`` is (x, y, z, w));
* ``log3(R)`` is the rotation vector r = theta a (rad) with R = exp([r]x),
  theta in [0, pi] (Pinocchio's ``log3``);
* ``jlog3(R)`` is d log3(R exp([w]x)) / dw at w = 0, the inverse of the right
  Jacobian of SO(3) (Pinocchio's ``Jlog3``), dimensionless.

Plain numpy: the task is formed once per step on the Python path. Units: rad.
"""

from __future__ import annotations

import math

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray

__all__ = [
    "QUATERNION_TOLERANCE",
    "angle_between",
    "exp3",
    "hat",
    "jlog3",
    "log3",
    "matrix_to_quaternion",
    "quaternion_to_matrix",
    "slerp",
]

QUATERNION_TOLERANCE = 1e-6
"""| |quat| - 1 | above this is not a unit quaternion (an input error, not rounding)."""

# Below this angle (rad) log3 and jlog3 use their Taylor series: theta / sin(theta)
# and the jlog3 coefficient lose digits to cancellation there.
_SMALL = 1e-4


def hat(r: FloatArray) -> FloatArray:
    """[r]x, the skew matrix with [r]x v = r x v."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def exp3(r: FloatArray) -> FloatArray:
    """exp([r]x) by Rodrigues' formula, r a rotation vector (rad)."""
    theta = float(np.linalg.norm(r))
    k = hat(np.asarray(r, dtype=float))
    if theta < _SMALL:
        # sin t / t and (1 - cos t) / t^2 to O(t^4)
        a = 1.0 - theta * theta / 6.0
        b = 0.5 - theta * theta / 24.0
    else:
        a = math.sin(theta) / theta
        b = (1.0 - math.cos(theta)) / (theta * theta)
    out: FloatArray = np.eye(3) + a * k + b * (k @ k)
    return out


def log3(rot: FloatArray) -> FloatArray:
    """The rotation vector r (rad, |r| in [0, pi]) with exp([r]x) = rot.

    Near pi the antisymmetric part vanishes, so the axis is read from the
    symmetric part (R + R^T)/2 = cos(t) I + (1 - cos t) a a^T and its sign
    from the antisymmetric part.
    """
    r = np.asarray(rot, dtype=float)
    cos_t = min(1.0, max(-1.0, 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)))
    theta = math.acos(cos_t)
    vee = 0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if theta < _SMALL:
        out: FloatArray = (1.0 + theta * theta / 6.0) * vee
        return out
    if theta < math.pi - 1e-3:
        return (theta / math.sin(theta)) * vee
    sym = 0.5 * (r + r.T) - cos_t * np.eye(3)
    i = int(np.argmax(np.diag(sym)))
    axis = sym[:, i] / math.sqrt(max(sym[i, i] * (1.0 - cos_t), 1e-300))
    axis = axis / np.linalg.norm(axis)
    if float(axis @ vee) < 0.0:
        axis = -axis
    return theta * axis


def jlog3(rot: FloatArray) -> FloatArray:
    """d log3(rot exp([w]x)) / dw at w = 0 (3, 3): I + [r]x / 2 + c [r]x^2,
    c = 1/t^2 - (1 + cos t) / (2 t sin t), r = log3(rot), t = |r|."""
    r = log3(rot)
    theta = float(np.linalg.norm(r))
    k = hat(r)
    if theta < _SMALL:
        c = 1.0 / 12.0 + theta * theta / 720.0
    else:
        c = 1.0 / (theta * theta) - (1.0 + math.cos(theta)) / (2.0 * theta * math.sin(theta))
    out: FloatArray = np.eye(3) + 0.5 * k + c * (k @ k)
    return out


def quaternion_to_matrix(quat: FloatArray, name: str = "quaternion") -> FloatArray:
    """The rotation matrix of a unit quaternion (w, x, y, z); SelfmotionError if it
    is not unit (within :data:`QUATERNION_TOLERANCE`) or not finite."""
    qv = np.asarray(quat, dtype=float)
    if qv.shape != (4,) or not np.all(np.isfinite(qv)):
        raise SelfmotionError(f"{name} must be 4 finite numbers (w, x, y, z), got {quat!r}")
    norm = float(np.linalg.norm(qv))
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        raise SelfmotionError(
            f"{name} (w, x, y, z) = {tuple(float(v) for v in qv)} has norm {norm:.6g}, "
            "not 1: give a unit quaternion"
        )
    w, x, y, z = qv / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(rot: FloatArray) -> FloatArray:
    """The unit quaternion (w, x, y, z), w >= 0, of a rotation matrix (Shepperd's method)."""
    r = np.asarray(rot, dtype=float)
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = np.array([0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s,
                      (r[1, 0] - r[0, 1]) / s])  # fmt: skip
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + r[i, i] - r[j, j] - r[k, k], 0.0))
        q = np.empty(4)
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q /= np.linalg.norm(q)
    out: FloatArray = -q if q[0] < 0.0 else q
    return out


def slerp(r0: FloatArray, r1: FloatArray, s: float) -> tuple[FloatArray, FloatArray]:
    """R(s) = R0 exp(s [log3(R0^T R1)]x) for s in [0, 1], and its world angular
    velocity per unit s, R0 log3(R0^T R1) (rad): the shortest-arc interpolation."""
    rel = log3(np.asarray(r0).T @ np.asarray(r1))
    rot: FloatArray = np.asarray(r0) @ exp3(s * rel)
    omega: FloatArray = np.asarray(r0) @ rel
    return rot, omega


def angle_between(r0: FloatArray, r1: FloatArray) -> float:
    """The angle (rad, in [0, pi]) of the rotation taking r0 to r1."""
    c = 0.5 * (float(np.trace(np.asarray(r0).T @ np.asarray(r1))) - 1.0)
    return math.acos(min(1.0, max(-1.0, c)))
