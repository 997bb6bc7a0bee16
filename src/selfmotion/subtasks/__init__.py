"""Subtask functions beta(q) and their gradients (paper (62), (63))."""

from selfmotion.subtasks.base import Subtask, SubtaskValues, evaluate_subtasks
from selfmotion.subtasks.joint_limits import JointLimitSubtask, joint_limit_beta
from selfmotion.subtasks.manipulability import ManipulabilitySubtask, manipulability
from selfmotion.subtasks.obstacles import ObstacleSubtask, SelfCollisionSubtask

__all__ = [
    "JointLimitSubtask",
    "ManipulabilitySubtask",
    "ObstacleSubtask",
    "SelfCollisionSubtask",
    "Subtask",
    "SubtaskValues",
    "evaluate_subtasks",
    "joint_limit_beta",
    "manipulability",
]
