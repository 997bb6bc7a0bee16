"""The controller around a method: the torque law (37)-(41), the packed compiled step,
its specialisation to a method (control.dispatch) and the real-time API."""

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
