"""The controller around a method: the torque law (37)-(41), the packed compiled step,
its specialisation to a method (control.dispatch) and the real-time API."""

from __future__ import annotations

from typing import TYPE_CHECKING

from selfmotion.core.lazy import lazy_exports

if TYPE_CHECKING:
    from selfmotion.control.torque import ControlOutput, TaskSpaceController, TorqueGains
    from selfmotion.methods.apf import ApfResolver, ApfSettings
    from selfmotion.methods.base import Resolution, Resolver, ResolverInput, StepStatus
    from selfmotion.methods.weights import IdentityWeights, WeightPolicy

__all__ = [
    "ApfResolver",
    "ApfSettings",
    "ControlOutput",
    "IdentityWeights",
    "Resolution",
    "Resolver",
    "ResolverInput",
    "StepStatus",
    "TaskSpaceController",
    "TorqueGains",
    "WeightPolicy",
]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "ApfResolver": "selfmotion.methods.apf",
        "ApfSettings": "selfmotion.methods.apf",
        "ControlOutput": "selfmotion.control.torque",
        "IdentityWeights": "selfmotion.methods.weights",
        "Resolution": "selfmotion.methods.base",
        "Resolver": "selfmotion.methods.base",
        "ResolverInput": "selfmotion.methods.base",
        "StepStatus": "selfmotion.methods.base",
        "TaskSpaceController": "selfmotion.control.torque",
        "TorqueGains": "selfmotion.control.torque",
        "WeightPolicy": "selfmotion.methods.weights",
    },
)
