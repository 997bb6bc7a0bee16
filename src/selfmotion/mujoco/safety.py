"""A safety system like the WAM's: a motor-current fault and the joint-limit stop.

The WAM stops when a motor's control current exceeds its fault level, 3.91 A
(paper, Section 5.2). Joint torques map to motor currents through the
transmission (:func:`selfmotion.robot.wam.joint_to_motor_current`):

    tau_joint = J2MP^T tau_motor,   tau_motor = Kt I   =>   I = (J2MP^T)^-1 tau_joint / Kt.

The torque checked is the one the actuators actually produced in every physics
step (``MujocoPlant.last_applied``), not the command: with the analogue
velocity loop the K r part is formed inside the plant. The joint-limit rule is
the core :class:`SafetyMonitor`'s (first crossing of Table IV, interpolated in
time). Whichever rule trips first in time stops the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.mujoco.plant import MujocoPlant
from selfmotion.robot.wam import FAULT_CURRENT_A, J2MP, MOTOR_KT
from selfmotion.sim.safety import SafetyMonitor, StopEvent

__all__ = [
    "MOTOR_FAULT",
    "SafetyStop",
    "WamSafetySystem",
    "motor_currents",
]

MOTOR_FAULT = "motor_current_fault"


@dataclass(frozen=True)
class SafetyStop(StopEvent):
    """A :class:`StopEvent` that can also name a motor (1-based), for current faults."""

    motor: int | None = None


def motor_currents(tau: FloatArray) -> FloatArray:
    """Motor currents (A) for joint torques ``tau`` of shape (..., n): (J2MP^T)^-1 tau / Kt."""
    t = np.asarray(J2MP, dtype=float).T
    tau2 = np.atleast_2d(np.asarray(tau, dtype=float))
    current = np.linalg.solve(t, tau2.T).T / np.asarray(MOTOR_KT)
    return np.asarray(current.reshape(np.shape(tau)), dtype=float)


class WamSafetySystem(SafetyMonitor):
    """The WAM's current fault plus the joint-limit stop, watching a :class:`MujocoPlant`.

    ``history_t`` / ``history_current`` record, per control step, the end time
    (s) and the signed motor current of largest magnitude over the step's
    physics steps (A, one per motor).
    """

    def __init__(
        self,
        plant: MujocoPlant,
        lower: FloatArray,
        upper: FloatArray,
        fault_current: float = FAULT_CURRENT_A,
        current_fault: bool = True,
        stop_at_joint_limit: bool = True,
        fault_filter: float = 0.0,
    ) -> None:
        super().__init__(lower, upper, None, stop_at_joint_limit)
        self.plant = plant
        self.fault_current = check_positive(fault_current, "fault current")
        self.current_fault = current_fault
        if not np.isfinite(fault_filter) or fault_filter < 0.0:
            raise SelfmotionError(
                f"fault filter time constant must be >= 0 s, got {fault_filter!r}"
            )
        self.fault_filter = float(fault_filter)
        self.history_t: list[float] = []
        self.history_current: list[FloatArray] = []
        self._filtered = np.zeros(plant.n)

    def reset(self) -> None:
        self.history_t.clear()
        self.history_current.clear()
        self._filtered = np.zeros(self.plant.n)

    def currents(self) -> tuple[FloatArray, FloatArray]:
        """(t, I): the recorded history as arrays, shapes (k,) and (k, n)."""
        n = self.plant.n
        if not self.history_t:
            return np.zeros(0), np.zeros((0, n))
        return np.array(self.history_t), np.array(self.history_current)

    def check(
        self, t0: float, q0: FloatArray, t1: float, q1: FloatArray, tau: FloatArray | None
    ) -> StopEvent | None:
        """Inspect one control step; ``tau`` (the command) is ignored in favour of
        the torque the plant applied."""
        if self.plant.diverged or not np.all(np.isfinite(q1)):
            return SafetyStop(t1, "non_finite", None, None, "the MuJoCo state blew up (NaN)")
        current = motor_currents(self.plant.last_applied)  # (substeps, n)
        peak_rows = np.argmax(np.abs(current), axis=0)
        self.history_t.append(t1)
        self.history_current.append(current[peak_rows, np.arange(current.shape[1])])
        fault = self._current_fault(t0, t1, current, self._filter(t0, t1, current))
        if not self.current_fault:
            fault = None
        limit = super().check(t0, q0, t1, q1, None)
        if limit is not None and (fault is None or limit.time < fault.time):
            return SafetyStop(limit.time, limit.reason, limit.joint, limit.value, limit.detail)
        return fault

    def _filter(self, t0: float, t1: float, current: FloatArray) -> FloatArray:
        """|I| through the fault filter, per physics step: f += h/(tau_f + h) (|I| - f)
        (backward Euler of a first-order lag; tau_f = 0 gives f = |I|)."""
        h = (t1 - t0) / current.shape[0]
        a = h / (self.fault_filter + h)
        out = np.empty_like(current)
        f = self._filtered
        for s, row in enumerate(np.abs(current)):
            f = f + a * (row - f)
            out[s] = f
        self._filtered = f
        return out

    def _current_fault(
        self, t0: float, t1: float, current: FloatArray, filtered: FloatArray
    ) -> SafetyStop | None:
        """The first physics step where a (filtered) |I| exceeds the fault level;
        ``value`` is the signed current of that motor in that step (A)."""
        over = filtered > self.fault_current
        if not over.any():
            return None
        s = int(np.flatnonzero(over.any(axis=1))[0])
        motor = int(np.argmax(np.where(over[s], filtered[s], -1.0)))
        h = (t1 - t0) / current.shape[0]
        value = float(current[s, motor])
        note = (
            f" (first-order filtered |I| {filtered[s, motor]:.3f} A, {self.fault_filter:g} s)"
            if self.fault_filter
            else ""
        )
        return SafetyStop(
            t0 + (s + 1) * h,
            MOTOR_FAULT,
            None,
            value,
            f"motor {motor + 1} current {abs(value):.3f} A > fault level "
            f"{self.fault_current:.2f} A" + note,
            motor=motor + 1,
        )
