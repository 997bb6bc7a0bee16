"""Robot models: kinematics and dynamics on Pinocchio, and the WAM's data."""

from selfmotion.robot.dh import DHLink, build_dh_model
from selfmotion.robot.model import Kinematics, RobotModel
from selfmotion.robot.wam import wam7

__all__ = ["DHLink", "Kinematics", "RobotModel", "build_dh_model", "wam7"]
