"""Redundancy-resolution methods, one module each, all behind the Resolver protocol
(selfmotion.methods.base), the kernel contract (methods.kernel) and the registry
that names them (methods.registry)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from selfmotion.core.lazy import lazy_exports

if TYPE_CHECKING:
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
    from selfmotion.methods.torque_qp import TorqueQpResolver, TorqueQpSettings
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
    "TorqueQpResolver",
    "TorqueQpSettings",
    "WlnNullspaceResolver",
    "WlnNullspaceSettings",
    "WlnResolver",
    "WlnSettings",
]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "DlsResolver": "selfmotion.methods.dls",
        "DlsSettings": "selfmotion.methods.dls",
        "GradientProjectionResolver": "selfmotion.methods.gradient_projection",
        "GradientProjectionSettings": "selfmotion.methods.gradient_projection",
        "QpResolver": "selfmotion.methods.qp",
        "QpSettings": "selfmotion.methods.qp",
        "SafeQpResolver": "selfmotion.methods.safe_qp",
        "SafeQpSettings": "selfmotion.methods.safe_qp",
        "SafeResolver": "selfmotion.methods.safety_layer",
        "SafetyLayerSettings": "selfmotion.methods.safety_layer",
        "SnsResolver": "selfmotion.methods.sns",
        "SnsSettings": "selfmotion.methods.sns",
        "TaskPriorityResolver": "selfmotion.methods.task_priority",
        "TaskPrioritySettings": "selfmotion.methods.task_priority",
        "TorqueQpResolver": "selfmotion.methods.torque_qp",
        "TorqueQpSettings": "selfmotion.methods.torque_qp",
        "WlnNullspaceResolver": "selfmotion.methods.wln_nullspace",
        "WlnNullspaceSettings": "selfmotion.methods.wln_nullspace",
        "WlnResolver": "selfmotion.methods.wln",
        "WlnSettings": "selfmotion.methods.wln",
    },
)
