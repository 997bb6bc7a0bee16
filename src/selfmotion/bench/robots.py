"""The arms a benchmark can run on: ``wam``, ``panda`` or a URDF file."""

from __future__ import annotations

from pathlib import Path

from selfmotion.errors import SelfmotionError
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import load_urdf, panda
from selfmotion.robot.wam import wam7

BUILTIN = ("wam", "panda")


def load_robot(spec: str, ee_frame: str | None = None) -> RobotModel:
    """``"wam"`` (the paper's arm), ``"panda"`` (example-robot-data) or a URDF path."""
    if spec == "wam":
        if ee_frame is not None:
            raise SelfmotionError("--ee-frame is only used with a URDF file")
        return wam7()
    if spec == "panda":
        if ee_frame is not None:
            raise SelfmotionError("--ee-frame is only used with a URDF file")
        return panda()
    path = Path(spec)
    if path.suffix.lower() != ".urdf" and not path.exists():
        raise SelfmotionError(
            f"--robot must be one of {', '.join(BUILTIN)} or a URDF file, got {spec!r}"
        )
    return load_urdf(path, ee_frame)
