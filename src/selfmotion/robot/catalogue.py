"""One name-to-arm catalogue: the built-in arms by name, or a URDF / MJCF file.

Everything that turns a user's arm name into a :class:`RobotModel` goes
through :func:`load_arm`: ``selfmotion benchmark --robot``, the ``[robot]``
table of scenario files (``selfmotion.scenarios.files``) and the examples.

- ``"wam"``: the paper's 7-DOF Barrett WAM, from DH parameters (``robot/wam.py``).
- the arms of the ``example-robot-data`` package (``pip install
  'selfmotion[arms]'``), each with its end-effector frame (``CATALOGUE``):
  ``panda``, ``ur5``, ``ur10``, ``jaco`` (Kinova Jaco 2, 6 joints, three of
  them continuous), ``tiago`` (TIAGo's prismatic torso lift and 7-joint arm,
  the head and wheels locked);
- anything else: a path to a URDF file (``.urdf``) or a MuJoCo model
  (``.xml``); ``ee_frame`` names the task frame (default: the last frame),
  ``base_frame`` the frame the chain starts from (default: the root), and
  every joint off that chain is locked (selfmotion.robot.urdf).

``selfmotion robots`` lists the names (:func:`describe`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import load_urdf
from selfmotion.robot.wam import wam7

__all__ = [
    "BUILTIN",
    "CATALOGUE",
    "CatalogueArm",
    "builtin_names",
    "describe",
    "is_builtin",
    "load_arm",
    "urdf_path",
]


@dataclass(frozen=True)
class CatalogueArm:
    """An arm of the example-robot-data package: its URDF (path inside the
    package's share folder), end-effector frame, base frame (None: the root)."""

    urdf: str
    ee_frame: str
    base_frame: str | None
    description: str


_ERD = "share/example-robot-data/robots/"
CATALOGUE: dict[str, CatalogueArm] = {
    "panda": CatalogueArm(
        "panda_description/urdf/panda.urdf", "panda_hand_tcp", None,
        "Franka Emika Panda, fingers locked",
    ),
    "ur5": CatalogueArm(
        "ur_description/urdf/ur5_robot.urdf", "tool0", None, "Universal Robots UR5",
    ),
    "ur10": CatalogueArm(
        "ur_description/urdf/ur10_robot.urdf", "tool0", None, "Universal Robots UR10",
    ),
    "jaco": CatalogueArm(
        "kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", None,
        "Kinova Jaco 2 (j2s6s200), continuous joints 1, 4, 6",
    ),
    "tiago": CatalogueArm(
        "tiago_description/robots/tiago_no_hand.urdf", "arm_tool_link", None,
        "PAL TIAGo torso lift (prismatic) and arm; head and wheels locked",
    ),
}  # fmt: skip
"""The example-robot-data arms :func:`load_arm` knows by name."""

_BUILDERS: dict[str, Callable[[], RobotModel]] = {"wam": wam7}

BUILTIN: tuple[str, ...] = ("wam", *CATALOGUE)
"""The names :func:`load_arm` knows without a file."""


def builtin_names() -> tuple[str, ...]:
    """The names of the built-in arms, e.g. ``("wam", "panda", ...)``."""
    return BUILTIN


def urdf_path(name: str) -> Path:
    """The URDF file behind a built-in arm (the WAM has none: it is built from DH)."""
    if name == "wam":
        raise SelfmotionError("the WAM is built from DH parameters and has no URDF file")
    if name not in CATALOGUE:
        raise SelfmotionError(f"unknown arm {name!r}; built-in: {', '.join(BUILTIN)}")
    rel = _ERD + CATALOGUE[name].urdf
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise SelfmotionError(
            f"the {name} description comes from the 'example-robot-data' package, which is "
            "not installed (pip install 'selfmotion[arms]')"
        ) from None
    for f in dist.files or []:
        if str(f).endswith(rel):
            return Path(str(dist.locate_file(f)))
    raise SelfmotionError(f"example-robot-data is installed but ships no {rel}")


def is_builtin(spec: str) -> bool:
    return spec in BUILTIN


def _catalogue_arm(name: str) -> RobotModel:
    arm = CATALOGUE[name]
    return load_urdf(urdf_path(name), arm.ee_frame, name=name, base_frame=arm.base_frame)


def load_arm(
    spec: str | Path,
    ee_frame: str | None = None,
    base_frame: str | None = None,
) -> RobotModel:
    """A built-in arm by name or a URDF / MJCF file by path (module docstring).

    ``ee_frame`` and ``base_frame`` are only meaningful with a file; an
    unknown name that is neither a ``.urdf`` / ``.xml`` path nor an existing
    file is refused with the list of built-in names. A
    :class:`~pathlib.Path` is always read as a file.
    """
    if isinstance(spec, Path):
        return _load_file(spec, ee_frame, base_frame)
    if spec in BUILTIN:
        if ee_frame is not None or base_frame is not None:
            raise SelfmotionError("--ee-frame and --base-frame are only used with a robot file")
        return _BUILDERS[spec]() if spec in _BUILDERS else _catalogue_arm(spec)
    path = Path(spec)
    if path.suffix.lower() not in (".urdf", ".xml") and not path.exists():
        raise SelfmotionError(
            f"--robot must be one of {', '.join(BUILTIN)} or a URDF / MJCF file, got {spec!r}"
        )
    return _load_file(path, ee_frame, base_frame)


def _load_file(path: Path, ee_frame: str | None, base_frame: str | None) -> RobotModel:
    if path.suffix.lower() == ".xml":
        from selfmotion.robot.mjcf import load_mjcf

        return load_mjcf(path, ee_frame, base_frame=base_frame)
    return load_urdf(path, ee_frame, base_frame=base_frame)


def describe(name: str) -> dict[str, object]:
    """name, joints, kinds (one letter per joint: r revolute, c continuous, p prismatic),
    ee frame and description of a built-in arm (loads it)."""
    robot = load_arm(name)
    letters = {"revolute": "r", "continuous": "c", "prismatic": "p"}
    info = CATALOGUE.get(name)
    return {
        "name": name,
        "joints": robot.n,
        "kinds": "".join(letters[k] for k in robot.joint_kinds),
        "ee_frame": robot.ee_frame,
        "description": info.description if info else "Barrett WAM 7-DOF, DH (the paper's arm)",
    }
