"""Redundancy-resolution methods, one module each, all behind the Resolver protocol
(selfmotion.methods.base), the kernel contract (methods.kernel) and the registry
that names them (methods.registry)."""

from selfmotion.methods.dls import DlsResolver, DlsSettings
from selfmotion.methods.gradient_projection import (
    GradientProjectionResolver,
    GradientProjectionSettings,
)
from selfmotion.methods.qp import QpResolver, QpSettings
from selfmotion.methods.safe_qp import SafeQpResolver, SafeQpSettings
from selfmotion.methods.safety_layer import SafeResolver, SafetyLayerSettings
from selfmotion.methods.sns import SnsResolver, SnsSettings
from selfmotion.methods.task_priority import TaskPriorityResolver, TaskPrioritySettings
from selfmotion.methods.wln import WlnResolver, WlnSettings
from selfmotion.methods.wln_nullspace import WlnNullspaceResolver, WlnNullspaceSettings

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
