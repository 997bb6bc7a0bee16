"""Baseline redundancy-resolution methods, all behind the Resolver protocol
(selfmotion.control.base), and the registry that names them."""

from selfmotion.baselines.dls import DlsResolver, DlsSettings
from selfmotion.baselines.gradient_projection import (
    GradientProjectionResolver,
    GradientProjectionSettings,
)
from selfmotion.baselines.qp import QpResolver, QpSettings
from selfmotion.baselines.task_priority import TaskPriorityResolver, TaskPrioritySettings
from selfmotion.baselines.wln import WlnResolver, WlnSettings
from selfmotion.baselines.wln_nullspace import WlnNullspaceResolver, WlnNullspaceSettings

__all__ = [
    "DlsResolver",
    "DlsSettings",
    "GradientProjectionResolver",
    "GradientProjectionSettings",
    "QpResolver",
    "QpSettings",
    "TaskPriorityResolver",
    "TaskPrioritySettings",
    "WlnNullspaceResolver",
    "WlnNullspaceSettings",
    "WlnResolver",
    "WlnSettings",
]
