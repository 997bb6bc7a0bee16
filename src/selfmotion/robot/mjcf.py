"""Load a serial arm from a MuJoCo model (MJCF) into a :class:`RobotModel`.

Pinocchio's MJCF parser (``pin.buildModelFromMJCF``) reads the bodies,
hinge / slide joints (axis, range, armature, damping, frictionloss),
inertials and sites (as frames); it is faithful on the project's own WAM
MJCF (selfmotion.mujoco.mjcf): forward kinematics, Jacobian and mass matrix
equal MuJoCo's to round-off (tests/robot/test_mjcf_load.py). A hinge without
a range (``limited="false"``) is a continuous joint: Pinocchio gives it
infinite limits, and it gets the working range [-2 pi, 2 pi] of a URDF
continuous joint (selfmotion.robot.urdf.CONTINUOUS_RANGE). Then the chain
from ``base_frame`` to ``ee_frame`` is kept and every other joint locked, as
for a URDF (selfmotion.robot.urdf.reduce_to_chain). Units m, rad, kg.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import silenced_stderr
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import CONTINUOUS_RANGE, reduce_to_chain

__all__ = ["load_mjcf"]

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}


def load_mjcf(
    path: str | Path,
    ee_frame: str | None = None,
    name: str | None = None,
    base_frame: str | None = None,
    lock: dict[str, float] | None = None,
) -> RobotModel:
    """A :class:`RobotModel` of the chain from ``base_frame`` to ``ee_frame`` (a body or
    site name) of the MJCF file at ``path``; arguments as selfmotion.robot.urdf.load_urdf."""
    p = Path(path)
    if not p.is_file():
        raise SelfmotionError(
            f"MJCF file {p} " + ("is a folder" if p.is_dir() else "does not exist")
        )
    try:
        with silenced_stderr():
            full = pin.buildModelFromMJCF(str(p))
    except (RuntimeError, ValueError) as exc:
        raise SelfmotionError(f"cannot read MJCF {p}: {str(exc).splitlines()[0]}") from None
    continuous: set[str] = set()
    lo, hi = full.lowerPositionLimit.copy(), full.upperPositionLimit.copy()
    for j in range(1, full.njoints):
        joint = full.joints[j]
        if joint.shortname() in _REVOLUTE and joint.nq == 1:
            a = joint.idx_q
            if not (np.isfinite(lo[a]) and np.isfinite(hi[a]) and abs(hi[a]) < 1e10):
                lo[a], hi[a] = -CONTINUOUS_RANGE, CONTINUOUS_RANGE
                continuous.add(full.names[j])
    full.lowerPositionLimit, full.upperPositionLimit = lo, hi
    if ee_frame is None:
        ee_frame = full.frames[len(full.frames) - 1].name
    return reduce_to_chain(full, p, ee_frame, base_frame, lock, continuous, name or full.name)
