"""Robot models: kinematics and dynamics on Pinocchio, and the WAM's data."""

from __future__ import annotations

from typing import TYPE_CHECKING

from selfmotion.core.lazy import lazy_exports

if TYPE_CHECKING:
    from selfmotion.robot.dh import DHLink, build_dh_model
    from selfmotion.robot.model import Kinematics, RobotModel
    from selfmotion.robot.wam import wam7

__all__ = ["DHLink", "Kinematics", "RobotModel", "build_dh_model", "wam7"]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "DHLink": "selfmotion.robot.dh",
        "Kinematics": "selfmotion.robot.model",
        "RobotModel": "selfmotion.robot.model",
        "build_dh_model": "selfmotion.robot.dh",
        "wam7": "selfmotion.robot.wam",
    },
)
