"""The resolver interface every redundancy-resolution method implements.

A resolver turns the state and the task into a joint-velocity reference
qd_ref (rad/s). The task-space torque law (control/torque.py) and the
kinematic plant both consume qd_ref, so every method runs in both modes.

A resolver that keeps torque limits (methods/torque_qp.py) declares
``needs_torque_map = True``; in dynamic mode the torque controller then hands
it, in ``ResolverInput.torque``, the torque law (41) of this step as an affine
map of the step's qd_ref (:class:`TorqueMap`, control/torque_map.py). Every
other resolver gets ``torque = None`` and the controller computes nothing more.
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
    "TorqueMap",
]

# One code set for steps, stops and runs (selfmotion.core.status); the old name stays.
StepStatus = Status


@dataclass(frozen=True)
class TorqueMap:
    """The torque law (41) of one control step as a function of its qd_ref.

    tau = a @ qd_ref + b (N m), a (n, n) in N m s/rad, b (n,) in N m, exact for
    the measured state, the task error and the controller's previous reference
    (control/torque_map.py; tests/control/test_torque_map.py checks it against
    TaskSpaceController.step to 1e-9). The command the hold sends over the
    period is qd_cmd = hold_gain qd_ref + hold_offset (rad/s; offset None: 0).
    """

    a: FloatArray
    b: FloatArray
    hold_gain: float = 1.0
    hold_offset: FloatArray | None = None


@dataclass(frozen=True)
class ResolverInput:
    """What a resolver sees at one control step.

    q, qd: measured joint position (rad) and velocity (rad/s); kin: forward
    kinematics at q; x_d, xd_d: desired position (m) and velocity (m/s); e =
    x_d - x (34); subtasks: the subtask functions at q; dt: control period (s);
    torque: the step's :class:`TorqueMap` for a resolver that asks for it
    (``needs_torque_map``) in dynamic mode, else None.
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
    torque: TorqueMap | None = None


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
