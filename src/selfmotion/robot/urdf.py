"""Load a serial arm from a URDF file into a :class:`RobotModel` (through Pinocchio).

Steps: parse the file with ``pin.buildModelFromUrdf``; keep only the joints on
the kinematic chain from the root to the chosen end-effector frame and lock
every other joint (grippers, fingers) at the middle of its range (or 0 when it
has no range) with ``pin.buildReducedModel``; check that every kept joint is a
revolute joint with finite limits (continuous and prismatic joints are
refused: the analytic Jacobian derivatives of :class:`RobotModel` and of the
manipulability subtask (63) assume revolute joints). Revolute joints about
any axis (x, y, z or unaligned) are fine: :class:`RobotModel` takes the joint
axes from the angular part of the Jacobian; the tests check the
manipulability gradient by finite differences on an arm with x, y and tilted
axes.

Joint limits, velocity limits, viscous damping and Coulomb friction come from
the file (``<limit>``, ``<dynamics damping friction>``). Units: m, rad, kg.
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import silenced_stderr
from selfmotion.robot.model import RobotModel

__all__ = [
    "chain_locks",
    "load_urdf",
    "packaged_urdf",
    "panda",
]

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}


def load_urdf(path: str | Path, ee_frame: str | None = None, name: str | None = None) -> RobotModel:
    """A :class:`RobotModel` of the serial chain from the root to ``ee_frame``.

    Args:
        path: the URDF file (meshes are not needed: only kinematics and inertias are read).
        ee_frame: the frame whose origin is the task point x; by default the
            last frame of the file.
        name: the model's name (default: the robot name in the file).

    Raises:
        SelfmotionError: unreadable file, unknown frame, a non-revolute or
            unlimited joint on the chain.
    """
    p = Path(path)
    if not p.is_file():
        raise SelfmotionError(
            f"URDF file {p} " + ("is a folder" if p.is_dir() else "does not exist")
        )
    try:
        with silenced_stderr():  # the parser prints its own lines; the message is ours
            full = pin.buildModelFromUrdf(str(p))
    except (RuntimeError, ValueError) as exc:
        raise SelfmotionError(f"cannot read URDF {p}: {exc}") from None
    if ee_frame is None:
        ee_frame = full.frames[len(full.frames) - 1].name
    if not full.existFrame(ee_frame):
        names = ", ".join(f.name for f in full.frames if f.name != "universe")
        raise SelfmotionError(f"URDF {p} has no frame {ee_frame!r}; frames: {names}")
    model = _chain_to(full, ee_frame, p)
    _check_joints(model, p)
    if name:
        model.name = name
    return RobotModel(model, ee_frame=ee_frame)


def _chain_to(full: pin.Model, ee_frame: str, path: Path) -> pin.Model:
    """Lock every joint that is not an ancestor of ``ee_frame``."""
    lock, q_ref = chain_locks(full, ee_frame, path)
    if not lock:
        return full
    reduced: pin.Model = pin.buildReducedModel(full, lock, q_ref)
    return reduced


def chain_locks(full: pin.Model, ee_frame: str, path: Path) -> tuple[list[int], np.ndarray]:
    """(joints to lock, reference configuration) that reduce ``full`` to the chain
    from the root to ``ee_frame`` (also used to reduce the collision geometry)."""
    jid = full.frames[full.getFrameId(ee_frame)].parentJoint
    chain: set[int] = set()
    while jid > 0:
        chain.add(jid)
        jid = full.parents[jid]
    if not chain:
        raise SelfmotionError(f"frame {ee_frame!r} in {path} is not moved by any joint")
    lock = [j for j in range(1, full.njoints) if j not in chain]
    q_ref = pin.neutral(full)
    lo, hi = full.lowerPositionLimit, full.upperPositionLimit
    finite = np.isfinite(lo) & np.isfinite(hi) & (np.abs(lo) < 1e10) & (np.abs(hi) < 1e10)
    q_ref[finite] = 0.5 * (lo[finite] + hi[finite])
    return lock, q_ref


def _check_joints(model: pin.Model, path: Path) -> None:
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        jname = model.names[j]
        if kind not in _REVOLUTE:
            raise SelfmotionError(
                f"joint {jname!r} in {path} is {kind}: only revolute joints with limits are "
                "handled (continuous and prismatic joints are not)"
            )
        lo = float(model.lowerPositionLimit[joint.idx_q])
        hi = float(model.upperPositionLimit[joint.idx_q])
        if not (np.isfinite(lo) and np.isfinite(hi) and abs(lo) < 1e10 and hi > lo):
            raise SelfmotionError(f"joint {jname!r} in {path} has no finite limits [{lo}, {hi}]")


def packaged_urdf(robot: str) -> tuple[Path, str]:
    """(URDF path, end-effector frame) of an arm shipped by an installed package.

    Known: ``"panda"`` (Franka Emika Panda, from the ``example-robot-data``
    package; end-effector frame ``panda_hand_tcp``).
    """
    if robot != "panda":
        raise SelfmotionError(f"unknown packaged robot {robot!r}; known: panda")
    rel = "share/example-robot-data/robots/panda_description/urdf/panda.urdf"
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise SelfmotionError(
            "the Panda description comes from the 'example-robot-data' package, which is "
            "not installed (pip install example-robot-data)"
        ) from None
    for f in dist.files or []:
        if str(f).endswith(rel):
            return Path(str(dist.locate_file(f))), "panda_hand_tcp"
    raise SelfmotionError("example-robot-data is installed but ships no panda.urdf")


def panda() -> RobotModel:
    """The 7-DOF Franka Emika Panda (fingers locked), task point at ``panda_hand_tcp``."""
    path, frame = packaged_urdf("panda")
    return load_urdf(path, frame, name="panda")
