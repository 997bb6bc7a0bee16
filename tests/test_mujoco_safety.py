"""The WAM safety system: motor-current fault, filtered fault, joint-limit stop."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.mujoco.mjcf import build_wam7_model
from selfmotion.mujoco.plant import MujocoPlant
from selfmotion.mujoco.safety import MOTOR_FAULT, WamSafetySystem, motor_currents
from selfmotion.robot.wam import (
    FAULT_CURRENT_A,
    J2MP,
    LOWER,
    MOTOR_KT,
    UPPER,
    joint_to_motor_current,
)

SUBSTEPS = 4
DT = 2e-3


@pytest.fixture
def plant() -> MujocoPlant:
    p = MujocoPlant(build_wam7_model(), substeps=SUBSTEPS)
    p.reset(np.zeros(7), np.zeros(7))
    return p


def _joint_torque_for_motor_current(motor: int, current: float) -> np.ndarray:
    """Joint torques that put ``current`` (A) on ``motor`` (0-based) and 0 A elsewhere."""
    tau_motor = np.zeros(7)
    tau_motor[motor] = current * MOTOR_KT[motor]
    return np.asarray(J2MP).T @ tau_motor


def test_motor_currents_match_the_transmission(rng: np.random.Generator) -> None:
    tau = rng.normal(scale=20.0, size=(5, 7))
    current = motor_currents(tau)
    for row, cur in zip(tau, current, strict=True):
        np.testing.assert_allclose(cur, joint_to_motor_current(row), rtol=1e-12)
        # tau_joint = J2MP^T Kt I
        np.testing.assert_allclose(np.asarray(J2MP).T @ (np.asarray(MOTOR_KT) * cur), row)
    np.testing.assert_allclose(motor_currents(tau[0]), current[0])


def test_instantaneous_fault_names_motor_and_substep(plant: MujocoPlant) -> None:
    monitor = WamSafetySystem(plant, np.array(LOWER), np.array(UPPER))
    below = _joint_torque_for_motor_current(2, 0.99 * FAULT_CURRENT_A)
    above = _joint_torque_for_motor_current(2, -1.01 * FAULT_CURRENT_A)
    plant.last_applied = np.array([below, below, above, below])
    q = np.zeros(7)
    stop = monitor.check(0.1, q, 0.1 + DT, q, None)
    assert stop is not None and stop.reason == MOTOR_FAULT
    assert stop.motor == 3 and stop.joint is None  # type: ignore[attr-defined]
    assert stop.time == pytest.approx(0.1 + 3 * DT / SUBSTEPS)
    assert stop.value == pytest.approx(-1.01 * FAULT_CURRENT_A)
    t, current = monitor.currents()
    np.testing.assert_allclose(t, [0.1 + DT])
    assert current[0, 2] == pytest.approx(-1.01 * FAULT_CURRENT_A)


def test_currents_below_the_level_pass(plant: MujocoPlant) -> None:
    monitor = WamSafetySystem(plant, np.array(LOWER), np.array(UPPER))
    plant.last_applied = np.tile(_joint_torque_for_motor_current(0, 3.9), (SUBSTEPS, 1))
    assert monitor.check(0.0, np.zeros(7), DT, np.zeros(7), None) is None


def test_filtered_fault_trips_when_the_lag_crosses_the_level(plant: MujocoPlant) -> None:
    tau_f = 0.02
    monitor = WamSafetySystem(plant, np.array(LOWER), np.array(UPPER), fault_filter=tau_f)
    level_x2 = 2.0 * FAULT_CURRENT_A
    plant.last_applied = np.tile(_joint_torque_for_motor_current(4, level_x2), (SUBSTEPS, 1))
    h = DT / SUBSTEPS
    a = h / (tau_f + h)
    # f_k = I (1 - (1 - a)^k) first exceeds I / 2 at this physics step
    k_expected = int(np.ceil(np.log(0.5) / np.log(1.0 - a)))
    stop, k, t = None, 0, 0.0
    while stop is None:
        stop = monitor.check(t, np.zeros(7), t + DT, np.zeros(7), None)
        t += DT
        k += 1
    assert stop.reason == MOTOR_FAULT and stop.motor == 5  # type: ignore[attr-defined]
    assert stop.time == pytest.approx(k_expected * h)
    assert stop.time > 0.5 * tau_f  # the instantaneous rule would trip at once


def test_filtered_fault_ignores_a_short_pulse(plant: MujocoPlant) -> None:
    monitor = WamSafetySystem(plant, np.array(LOWER), np.array(UPPER), fault_filter=0.05)
    pulse = _joint_torque_for_motor_current(0, 3.0 * FAULT_CURRENT_A)
    plant.last_applied = np.tile(pulse, (SUBSTEPS, 1))
    assert monitor.check(0.0, np.zeros(7), DT, np.zeros(7), None) is None
    plant.last_applied = np.zeros((SUBSTEPS, 7))
    for k in range(1, 50):
        assert monitor.check(k * DT, np.zeros(7), (k + 1) * DT, np.zeros(7), None) is None


def test_joint_limit_stop_and_the_earlier_rule_wins(plant: MujocoPlant) -> None:
    lower, upper = np.array(LOWER), np.array(UPPER)
    monitor = WamSafetySystem(plant, lower, upper)
    q0 = np.zeros(7)
    q1 = q0.copy()
    q1[0] = lower[0] - 0.1 * (0.0 - lower[0])  # crosses at 1/1.1 of the step
    plant.last_applied = np.zeros((SUBSTEPS, 7))
    stop = monitor.check(0.0, q0, DT, q1, None)
    assert stop is not None and stop.reason == "joint_limit" and stop.joint == 1
    assert stop.time == pytest.approx(DT / 1.1)
    # an over-current in the first physics step comes before the crossing
    plant.last_applied[0] = _joint_torque_for_motor_current(3, 5.0)
    stop = monitor.check(0.0, q0, DT, q1, None)
    assert stop is not None and stop.reason == MOTOR_FAULT and stop.motor == 4  # type: ignore[attr-defined]
    # with both rules off nothing stops the run
    quiet = WamSafetySystem(plant, lower, upper, current_fault=False, stop_at_joint_limit=False)
    assert quiet.check(0.0, q0, DT, q1, None) is None


def test_blow_up_is_reported(plant: MujocoPlant) -> None:
    monitor = WamSafetySystem(plant, np.array(LOWER), np.array(UPPER))
    q1 = np.full(7, np.nan)
    stop = monitor.check(0.0, np.zeros(7), DT, q1, None)
    assert stop is not None and stop.reason == "non_finite"


def test_bad_settings_are_rejected(plant: MujocoPlant) -> None:
    with pytest.raises(SelfmotionError):
        WamSafetySystem(plant, np.array(LOWER), np.array(UPPER), fault_current=0.0)
    with pytest.raises(SelfmotionError):
        WamSafetySystem(plant, np.array(LOWER), np.array(UPPER), fault_filter=-1.0)
