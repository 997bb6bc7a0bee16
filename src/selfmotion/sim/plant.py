"""Plants: what the controller's command does to the arm over one control period.

* :class:`RigidBodyPlant` integrates (3) on a Pinocchio model. The velocity
  feedback K r of (41) is stiff at the WAM's wrist (M_77 ~ 4e-4 kg m^2 against
  K = 40 N m s/rad: explicit Euler needs dt < 2 M_77/K ~ 2e-5 s), so the plant
  applies the command's velocity gain and its own viscous friction implicitly
  (linearly implicit Euler): with D = K + B,
  (M + h D) qd+ = (M + h D) qd + h (tau - Vm qd - G - F(qd)),  q+ = q + h qd+.
  The torque actually applied is tau - K (qd+ - qd), i.e. the law (41) with r
  evaluated at the end of the step, as an analogue velocity loop would. The
  control period is split into ``substeps`` plant steps with tau held.
* :class:`KinematicPlant` sets qd = qd_ref and q+ = q + dt qd_ref (the paper's
  velocity-domain view, Section 3).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from selfmotion.control import stages
from selfmotion.control.torque import ControlOutput
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import RobotModel

__all__ = [
    "KinematicPlant",
    "Plant",
    "PlantError",
    "RigidBodyPlant",
]


class PlantError(SelfmotionError):
    """The plant cannot take the step (its M + h D is not positive definite)."""


class Plant(Protocol):
    """Something the loop can drive: holds (q, qd) and applies a command."""

    needs_torque: bool
    q: FloatArray
    qd: FloatArray

    def reset(self, q0: FloatArray, qd0: FloatArray) -> None: ...

    def apply(self, command: ControlOutput, dt: float) -> None: ...


class RigidBodyPlant:
    """Rigid-body dynamics (3) of ``model``, with the stiff feedback implicit."""

    needs_torque = True

    def __init__(self, model: RobotModel, substeps: int = 1) -> None:
        if substeps < 1:
            raise ValueError("substeps must be >= 1")
        self.model = model
        self.substeps = substeps
        self.q = np.zeros(model.n)
        self.qd = np.zeros(model.n)
        self.applied_tau = np.zeros(model.n)

    def reset(self, q0: FloatArray, qd0: FloatArray) -> None:
        self.q = np.array(q0, dtype=float)
        self.qd = np.array(qd0, dtype=float)

    def apply(self, command: ControlOutput, dt: float) -> None:
        h = dt / self.substeps
        m = self.model
        gain = np.ascontiguousarray(command.velocity_gain, dtype=float)
        tau = np.ascontiguousarray(command.tau, dtype=float)
        qd_meas = self.qd.copy()  # the velocity the controller measured
        q = self.q.copy()
        qd = self.qd.copy()
        ws = np.empty(2 * m.n * m.n + m.n)
        for _ in range(self.substeps):
            # tau held, K r re-evaluated implicitly at the end of each substep
            ok = stages.plant_substep(
                m.mass_matrix(q),
                m.bias(q, qd),
                m.viscous,
                m.coulomb,
                tau,
                gain,
                qd_meas,
                h,
                q,
                qd,
                ws,
            )
            if not ok:
                raise PlantError(
                    "the plant's M + h D is not positive definite: check the model's inertias"
                )
        self.applied_tau = tau - gain * (qd - qd_meas)
        self.q = q
        self.qd = qd


class KinematicPlant:
    """qd = qd_ref, q+ = q + dt qd_ref: the resolved rates are followed exactly."""

    needs_torque = False

    def __init__(self, n: int) -> None:
        self.q = np.zeros(n)
        self.qd = np.zeros(n)

    def reset(self, q0: FloatArray, qd0: FloatArray) -> None:
        self.q = np.array(q0, dtype=float)
        self.qd = np.array(qd0, dtype=float)

    def apply(self, command: ControlOutput, dt: float) -> None:
        self.qd = np.array(command.qd_ref, dtype=float)
        self.q = self.q + dt * self.qd
