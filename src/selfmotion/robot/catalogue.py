"""One name-to-arm catalogue: the built-in arms by name, or a URDF file.

Everything that turns a user's arm name into a :class:`RobotModel` goes
through :func:`load_arm`: ``selfmotion benchmark --robot``, the ``[robot]``
table of scenario files (``selfmotion.scenarios.files``) and the examples.

- ``"wam"``: the paper's 7-DOF Barrett WAM, from DH parameters (``robot/wam.py``).
- ``"panda"``: the 7-DOF Franka Emika Panda, from the URDF that the
  ``example-robot-data`` package ships (``pip install 'selfmotion[arms]'``).
- anything else: a path to a URDF file; ``ee_frame`` names the task frame
  (default: the last frame of the chain).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import load_urdf, packaged_urdf, panda
from selfmotion.robot.wam import wam7

__all__ = [
    "BUILTIN",
    "builtin_names",
    "is_builtin",
    "load_arm",
    "urdf_path",
]

_BUILDERS: dict[str, Callable[[], RobotModel]] = {"wam": wam7, "panda": panda}

BUILTIN: tuple[str, ...] = tuple(_BUILDERS)
"""The names :func:`load_arm` knows without a file."""


def builtin_names() -> tuple[str, ...]:
    """The names of the built-in arms, e.g. ``("wam", "panda")``."""
    return BUILTIN


def urdf_path(name: str) -> Path:
    """The URDF file behind a built-in arm (the WAM has none: it is built from DH)."""
    if name == "wam":
        raise SelfmotionError("the WAM is built from DH parameters and has no URDF file")
    if name not in _BUILDERS:
        raise SelfmotionError(f"unknown arm {name!r}; built-in: {', '.join(BUILTIN)}")
    return packaged_urdf(name)[0]


def is_builtin(spec: str) -> bool:
    return spec in _BUILDERS


def load_arm(spec: str | Path, ee_frame: str | None = None) -> RobotModel:
    """A built-in arm by name (``"wam"``, ``"panda"``) or a URDF file by path.

    ``ee_frame`` is only meaningful with a URDF file; an unknown name that is
    neither a ``.urdf`` path nor an existing file is refused with the list of
    built-in names. A :class:`~pathlib.Path` is always read as a URDF file.
    """
    if isinstance(spec, Path):
        return load_urdf(spec, ee_frame)
    if spec in _BUILDERS:
        if ee_frame is not None:
            raise SelfmotionError("--ee-frame is only used with a URDF file")
        return _BUILDERS[spec]()
    path = Path(spec)
    if path.suffix.lower() != ".urdf" and not path.exists():
        raise SelfmotionError(
            f"--robot must be one of {', '.join(BUILTIN)} or a URDF file, got {spec!r}"
        )
    return load_urdf(path, ee_frame)
