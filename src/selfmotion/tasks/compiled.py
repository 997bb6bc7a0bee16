"""The pose task of selfmotion.tasks.pose in compiled form, for the real-time step.

:func:`pose_task_into` forms, from the chain frames at q, the task rows the
resolver and the torque law see: J_t (m, n), v_t = xd_t + alpha e_t (m,) and
e_t (m,), plus the world orientation error log3(R_d R^T) (3,), into one
region of the step's scratch (:func:`task_region_size` floats, layout on
:func:`task_region_views`). The task's settings are packed by
:func:`pack_task` into fp. Same operations as PoseTask.terms (loops instead
of BLAS products in the ee frame: equal to round-off), same statuses:
INVALID_STATE for a non-finite target, a non-unit quaternion or an error
within NEAR_PI of pi, with zero rows.

The angular rows of the frame Jacobian are the chain's world joint axes z_j
for the joints up to the end effector's (revolute joints, the only kind the
packed chain has).
"""

from __future__ import annotations

import math

import numpy as np

from selfmotion.core import status as S
from selfmotion.core.jit import njit
from selfmotion.robot.chain import ChainArrays
from selfmotion.tasks.pose import NEAR_PI, PoseTask
from selfmotion.tasks.so3 import QUATERNION_TOLERANCE

__all__ = [
    "TASK_PARAMS",
    "pack_task",
    "pose_task_into",
    "task_operands",
    "task_region_size",
    "task_region_views",
]

TASK_PARAMS = 14
"""Floats of a packed task: [ee frame (0/1), m, row index (6), row weight (6)]."""

_SMALL = 1e-4  # as selfmotion.tasks.so3


def pack_task(task: PoseTask) -> np.ndarray:
    """The fp block of ``task`` (TASK_PARAMS floats)."""
    out = np.zeros(TASK_PARAMS)
    out[0] = 1.0 if task.frame == "ee" else 0.0
    out[1] = task.size
    out[2 : 2 + task.size] = task._select
    out[8 : 8 + task.size] = task._scale
    return out


@njit(cache=True, inline="always", error_model="numpy")
def task_region_size(n: int) -> int:
    """Floats of the task region: J_t (6 n), v_t, e_t (6 each), e_rot, then scratch."""
    return 12 * n + 48


@njit(cache=True, inline="always", error_model="numpy")
def task_region_views(
    region: np.ndarray, n: int, m: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(J_t (m, n), v_t (m,), e_t (m,), e_rot (3,)) in the region."""
    return (
        region[0 : m * n].reshape((m, n)),
        region[6 * n : 6 * n + m],
        region[6 * n + 6 : 6 * n + 6 + m],
        region[6 * n + 12 : 6 * n + 15],
    )


@njit(cache=True, error_model="numpy")
def pose_task_into(
    fp: np.ndarray,
    to: int,
    alpha: np.ndarray,
    chain: ChainArrays,
    frames: np.ndarray,
    x: np.ndarray,
    jac: np.ndarray,
    axes: np.ndarray,
    x_d: np.ndarray,
    xd_d: np.ndarray,
    region: np.ndarray,
) -> int:
    """The task rows into ``region`` (module docstring); a core.status code.

    fp[to:] the packed task; alpha (3,) the per-axis task gain (1/s), applied to
    a row by its axis; frames the chain frames at q; x, jac, axes the position,
    position Jacobian and joint axes at q; x_d = (p, qw, qx, qy, qz),
    xd_d = (v, w) in world axes.
    """
    n = jac.shape[1]
    m = int(fp[to + 1])
    jt, vt, et, erot = task_region_views(region, n, m)
    o = 6 * n + 15
    rot = region[o : o + 9]  # R (row-major)
    rd = region[o + 9 : o + 18]  # R_d
    e6 = region[o + 18 : o + 24]
    w6 = region[o + 24 : o + 30]
    bad = False
    for i in range(7):
        if not np.isfinite(x_d[i]):
            bad = True
    for i in range(6):
        if not np.isfinite(xd_d[i]):
            bad = True
    qw, qx, qy, qz = x_d[3], x_d[4], x_d[5], x_d[6]
    norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    if bad or abs(norm - 1.0) > QUATERNION_TOLERANCE:
        return _invalid(jt, vt, et, erot)
    qw, qx, qy, qz = qw / norm, qx / norm, qy / norm, qz / norm
    rd[0] = 1 - 2 * (qy * qy + qz * qz)
    rd[1] = 2 * (qx * qy - qw * qz)
    rd[2] = 2 * (qx * qz + qw * qy)
    rd[3] = 2 * (qx * qy + qw * qz)
    rd[4] = 1 - 2 * (qx * qx + qz * qz)
    rd[5] = 2 * (qy * qz - qw * qx)
    rd[6] = 2 * (qx * qz - qw * qy)
    rd[7] = 2 * (qy * qz + qw * qx)
    rd[8] = 1 - 2 * (qx * qx + qy * qy)
    # R = R_joint(k) R_ee (the end-effector frame), from the frames at q
    k = chain[8]
    ee_rot = chain[9]
    for r in range(3):
        for c in range(3):
            s = 0.0
            for j in range(3):
                s += frames[9 * k + 3 * r + j] * ee_rot[j, c]
            rot[3 * r + c] = s
    # E = R_d R^T; e_o = log3(E)
    e00 = e01 = e02 = e10 = e11 = e12 = e20 = e21 = e22 = 0.0
    for j in range(3):
        e00 += rd[j] * rot[j]
        e01 += rd[j] * rot[3 + j]
        e02 += rd[j] * rot[6 + j]
        e10 += rd[3 + j] * rot[j]
        e11 += rd[3 + j] * rot[3 + j]
        e12 += rd[3 + j] * rot[6 + j]
        e20 += rd[6 + j] * rot[j]
        e21 += rd[6 + j] * rot[3 + j]
        e22 += rd[6 + j] * rot[6 + j]
    cos_t = min(1.0, max(-1.0, 0.5 * (e00 + e11 + e22 - 1.0)))
    theta = math.acos(cos_t)
    if theta > math.pi - NEAR_PI:
        return _invalid(jt, vt, et, erot)
    f = 1.0 + theta * theta / 6.0 if theta < _SMALL else theta / math.sin(theta)
    erot[0] = f * 0.5 * (e21 - e12)
    erot[1] = f * 0.5 * (e02 - e20)
    erot[2] = f * 0.5 * (e10 - e01)
    for r in range(3):
        e6[r] = x_d[r] - x[r]
        e6[3 + r] = erot[r]
        w6[r] = xd_d[r]
        w6[3 + r] = xd_d[3 + r]
    ee = fp[to] != 0.0
    for i in range(m):
        row = int(fp[to + 2 + i])
        w = fp[to + 8 + i]
        b = 3 * (row // 3)  # the row's block: position 0, orientation 3
        a = row - b
        if ee:  # R^T of the block: row a of R^T is column a of R
            ev = rot[a] * e6[b] + rot[3 + a] * e6[b + 1] + rot[6 + a] * e6[b + 2]
            vv = rot[a] * w6[b] + rot[3 + a] * w6[b + 1] + rot[6 + a] * w6[b + 2]
        else:
            ev = e6[row]
            vv = w6[row]
        et[i] = w * ev
        vt[i] = w * vv + alpha[a] * et[i]
        for j in range(n):
            src = jac if b == 0 else axes
            if ee:
                jv = rot[a] * src[0, j] + rot[3 + a] * src[1, j] + rot[6 + a] * src[2, j]
            else:
                jv = src[a, j]
            jt[i, j] = w * jv
    return S.OK


@njit(cache=True, inline="always", error_model="numpy")
def _invalid(jt: np.ndarray, vt: np.ndarray, et: np.ndarray, erot: np.ndarray) -> int:
    for i in range(vt.size):
        vt[i] = 0.0
        et[i] = 0.0
        for j in range(jt.shape[1]):
            jt[i, j] = 0.0
    for r in range(3):
        erot[r] = 0.0
    return S.INVALID_STATE


@njit(cache=True, inline="always", error_model="numpy")
def task_operands(
    fp: np.ndarray, to: int, rest: np.ndarray, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(J_t, v_t, e_t, the scratch after the region) of a pose task whose region is
    at the head of the step's scratch ``rest`` (control.step)."""
    m = int(fp[to + 1])
    size = task_region_size(n)
    jt, vt, et, _erot = task_region_views(rest[0:size], n, m)
    return jt, vt, et, rest[size:]
