"""Load a serial arm from a URDF file into a :class:`RobotModel` (through Pinocchio).

Steps: parse the file with ``pin.buildModelFromUrdf``, a ``continuous`` joint
read as a revolute joint on the working range [-2 pi, 2 pi] (``CONTINUOUS_RANGE``;
its kind stays ``"continuous"``, docs/robots.md); keep only the joints on
the kinematic chain from the base frame (default: the root) to the chosen
end-effector frame and lock every other joint (grippers, fingers, the other
arm, the head, the wheels) at the middle of its range (or 0 when it has no
range), or at the value ``lock`` gives, with ``pin.buildReducedModel``; check
that every kept joint is revolute, continuous or prismatic with finite
limits. Revolute joints about any axis (x, y, z or unaligned) are fine:
:class:`RobotModel` takes the joint axes from the angular part of the
Jacobian (zero for a prismatic joint); the tests check the manipulability
gradient by finite differences on an arm with x, y and tilted axes and on
one with a prismatic joint.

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
    "CONTINUOUS_RANGE",
    "chain_locks",
    "continuous_as_revolute",
    "load_urdf",
    "packaged_urdf",
    "panda",
    "reduce_to_chain",
]

_REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}

CONTINUOUS_RANGE = 2.0 * np.pi
"""A continuous joint's working range is [-CONTINUOUS_RANGE, CONTINUOUS_RANGE] rad."""


def load_urdf(
    path: str | Path,
    ee_frame: str | None = None,
    name: str | None = None,
    base_frame: str | None = None,
    lock: dict[str, float] | None = None,
) -> RobotModel:
    """A :class:`RobotModel` of the serial chain from ``base_frame`` to ``ee_frame``.

    Args:
        path: the URDF file (meshes are not needed: only kinematics and inertias are read).
        ee_frame: the frame whose origin is the task point x; by default the
            last frame of the file.
        name: the model's name (default: the robot name in the file).
        base_frame: the frame the chain starts from (default: the root); the
            joints between the root and it are locked too, so it is fixed in
            the root frame, the frame x is expressed in.
        lock: joint name -> value (rad, or m for a prismatic joint) for locked
            joints; the others are locked at the middle of their range (0
            when they have none).

    Raises:
        SelfmotionError: unreadable file, unknown frame, a base frame that is
            not an ancestor of the end-effector frame, an unknown joint in
            ``lock``, a joint kind other than revolute / continuous /
            prismatic, or one without finite limits on the chain.
    """
    p = Path(path)
    if not p.is_file():
        raise SelfmotionError(
            f"URDF file {p} " + ("is a folder" if p.is_dir() else "does not exist")
        )
    try:
        text = p.read_text()
        xml, continuous = continuous_as_revolute(text)
        with silenced_stderr():  # the parser prints its own lines; the message is ours
            full = pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError, OSError, UnicodeDecodeError) as exc:
        raise SelfmotionError(f"cannot read URDF {p}: {exc}") from None
    return reduce_to_chain(full, p, ee_frame, base_frame, lock, continuous, name)


def reduce_to_chain(
    full: pin.Model,
    path: Path,
    ee_frame: str | None,
    base_frame: str | None,
    lock: dict[str, float] | None,
    continuous: set[str],
    name: str | None,
) -> RobotModel:
    """The RobotModel of ``full``'s chain from ``base_frame`` to ``ee_frame`` (load_urdf)."""
    if ee_frame is None:
        ee_frame = full.frames[len(full.frames) - 1].name
    for frame in (ee_frame, base_frame):
        if frame is not None and not full.existFrame(frame):
            names = ", ".join(f.name for f in full.frames if f.name != "universe")
            raise SelfmotionError(f"{path} has no frame {frame!r}; frames: {names}")
    locks, q_ref = chain_locks(full, ee_frame, path, base_frame)
    for jname, value in (lock or {}).items():
        if not full.existJointName(jname):
            raise SelfmotionError(f"{path} has no joint {jname!r} to lock")
        jid = full.getJointId(jname)
        if jid not in locks:
            raise SelfmotionError(f"joint {jname!r} is on the chain, it cannot be locked")
        q_ref[full.joints[jid].idx_q] = float(value)
    model = pin.buildReducedModel(full, locks, q_ref) if locks else full
    kinds = _check_joints(model, path, continuous)
    if name:
        model.name = name
    return RobotModel(model, ee_frame=ee_frame, joint_kinds=kinds)


def continuous_as_revolute(text: str) -> tuple[str, set[str]]:
    """The URDF text with every ``continuous`` joint made ``revolute`` on
    [-CONTINUOUS_RANGE, CONTINUOUS_RANGE] (its effort and velocity limits kept),
    and the names of those joints.

    Pinocchio would represent a continuous joint by (cos q, sin q) (nq != nv);
    a revolute joint about the same axis has the same kinematics and dynamics
    at angle q, with one coordinate.
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise SelfmotionError(f"not an XML file: {exc}") from None
    names: set[str] = set()
    for joint in root.iter("joint"):
        if joint.get("type") != "continuous":
            continue
        joint.set("type", "revolute")
        names.add(str(joint.get("name")))
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit", {"effort": "0", "velocity": "0"})
        limit.set("lower", repr(-CONTINUOUS_RANGE))
        limit.set("upper", repr(CONTINUOUS_RANGE))
    if not names:
        return text, names
    return ET.tostring(root, encoding="unicode"), names


def chain_locks(
    full: pin.Model, ee_frame: str, path: Path, base_frame: str | None = None
) -> tuple[list[int], np.ndarray]:
    """(joints to lock, reference configuration) that reduce ``full`` to the chain
    from ``base_frame`` (default: the root) to ``ee_frame`` (also used to reduce
    the collision geometry)."""
    jid = full.frames[full.getFrameId(ee_frame)].parentJoint
    chain: list[int] = []
    while jid > 0:
        chain.append(jid)
        jid = full.parents[jid]
    if base_frame is not None:
        base_joint = full.frames[full.getFrameId(base_frame)].parentJoint
        if base_joint != 0 and base_joint not in chain:
            raise SelfmotionError(
                f"base frame {base_frame!r} is not an ancestor of {ee_frame!r} in {path}"
            )
        if base_joint != 0:
            chain = chain[: chain.index(base_joint)]
    if not chain:
        raise SelfmotionError(f"frame {ee_frame!r} in {path} is not moved by any joint")
    kept = set(chain)
    lock = [j for j in range(1, full.njoints) if j not in kept]
    q_ref = pin.neutral(full)
    lo, hi = full.lowerPositionLimit, full.upperPositionLimit
    finite = np.isfinite(lo) & np.isfinite(hi) & (np.abs(lo) < 1e10) & (np.abs(hi) < 1e10)
    for j in range(1, full.njoints):  # (cos, sin) joints stay at their neutral (1, 0)
        if full.joints[j].nq != full.joints[j].nv:
            finite[full.joints[j].idx_q : full.joints[j].idx_q + full.joints[j].nq] = False
    q_ref[finite] = 0.5 * (lo[finite] + hi[finite])
    return lock, q_ref


def _check_joints(model: pin.Model, path: Path, continuous: set[str]) -> tuple[str, ...]:
    """Each kept joint's kind; raise for any other kind or for missing limits."""
    kinds = []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        jname = model.names[j]
        if kind in _PRISMATIC:
            kinds.append("prismatic")
        elif kind in _REVOLUTE:
            kinds.append("continuous" if jname in continuous else "revolute")
        else:
            raise SelfmotionError(
                f"joint {jname!r} in {path} is {kind}: only revolute, continuous and "
                "prismatic joints are handled"
            )
        lo = float(model.lowerPositionLimit[joint.idx_q])
        hi = float(model.upperPositionLimit[joint.idx_q])
        if not (np.isfinite(lo) and np.isfinite(hi) and abs(lo) < 1e10 and hi > lo):
            unit = "m" if kinds[-1] == "prismatic" else "rad"
            raise SelfmotionError(
                f"joint {jname!r} in {path} has no finite limits [{lo}, {hi}] {unit}"
            )
    return tuple(kinds)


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
