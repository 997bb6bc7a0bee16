"""Subtask functions beta(q) and their gradients (paper (62), (63))."""

from __future__ import annotations

from typing import TYPE_CHECKING

from selfmotion.core.lazy import lazy_exports

# `manipulability` names both a submodule and the function (63) exported here.
# Importing the submodule sets the package attribute to the module, which a lazy
# __getattr__ would never override, so this one name is bound eagerly (the
# subtasks all import numba anyway).
from selfmotion.subtasks.manipulability import manipulability

if TYPE_CHECKING:
    from selfmotion.subtasks.base import Subtask, SubtaskValues, evaluate_subtasks
    from selfmotion.subtasks.joint_limits import JointLimitSubtask, joint_limit_beta
    from selfmotion.subtasks.manipulability import ManipulabilitySubtask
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

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "JointLimitSubtask": "selfmotion.subtasks.joint_limits",
        "ManipulabilitySubtask": "selfmotion.subtasks.manipulability",
        "ObstacleSubtask": "selfmotion.subtasks.obstacles",
        "SelfCollisionSubtask": "selfmotion.subtasks.obstacles",
        "Subtask": "selfmotion.subtasks.base",
        "SubtaskValues": "selfmotion.subtasks.base",
        "evaluate_subtasks": "selfmotion.subtasks.base",
        "joint_limit_beta": "selfmotion.subtasks.joint_limits",
    },
)
