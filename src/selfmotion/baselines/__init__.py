"""Baseline redundancy-resolution methods, all behind the Resolver protocol
(selfmotion.control.base), and the registry that names them."""

from selfmotion.baselines.dls import DlsResolver, DlsSettings
from selfmotion.baselines.gradient_projection import (
    GradientProjectionResolver,
    GradientProjectionSettings,
)
from selfmotion.baselines.qp import QpResolver, QpSettings
from selfmotion.baselines.safe_qp import SafeQpResolver, SafeQpSettings
from selfmotion.baselines.safety_layer import SafeResolver, SafetyLayerSettings
from selfmotion.baselines.sns import SnsResolver, SnsSettings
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
    "SafeQpResolver",
    "SafeQpSettings",
    "SafeResolver",
    "SafetyLayerSettings",
    "SnsResolver",
    "SnsSettings",
    "TaskPriorityResolver",
    "TaskPrioritySettings",
    "WlnNullspaceResolver",
    "WlnNullspaceSettings",
    "WlnResolver",
    "WlnSettings",
]
