"""The resolver interface every redundancy-resolution method implements.

A resolver turns the state and the task into a joint-velocity reference
qd_ref (rad/s). The task-space torque law (control/torque.py) and the
kinematic plant both consume qd_ref, so every method runs in both modes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from selfmotion.core.status import Status
from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import Kinematics
from selfmotion.subtasks.base import SubtaskValues

__all__ = [
    "Resolution",
    "Resolver",
    "ResolverInput",
    "StepStatus",
]

# One code set for steps, stops and runs (selfmotion.core.status); the old name stays.
StepStatus = Status


@dataclass(frozen=True)
class ResolverInput:
    """What a resolver sees at one control step.

    q, qd: measured joint position (rad) and velocity (rad/s); kin: forward
    kinematics at q; x_d, xd_d: desired position (m) and velocity (m/s); e =
    x_d - x (34); subtasks: the subtask functions at q; dt: control period (s).
    """

    t: float
    q: FloatArray
    qd: FloatArray
    kin: Kinematics
    x_d: FloatArray
    xd_d: FloatArray
    e: FloatArray
    subtasks: SubtaskValues
    dt: float


@dataclass(frozen=True)
class Resolution:
    """A resolver's answer.

    qd_ref: joint-velocity reference, rad/s. w: the diagonal of the weight
    matrix W used (ones for unweighted methods), which also weights the cost
    (33). e_n: null-space velocity error (20) where the method defines one,
    else zeros. status: OK, or why no reference could be formed.
    """

    qd_ref: FloatArray
    w: FloatArray
    e_n: FloatArray
    status: StepStatus = StepStatus.OK
    message: str = ""


class Resolver(Protocol):
    """A redundancy-resolution method at the velocity level."""

    name: str

    def reset(self) -> None:
        """Forget any memory (previous weights, previous gradients)."""
        ...

    def resolve(self, inp: ResolverInput) -> Resolution:
        """qd_ref for this step."""
        ...
