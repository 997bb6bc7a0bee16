"""selfmotion.robot.current_box: a per-joint torque box inside the WAM's motor-current rule."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from selfmotion.robot import wam
from selfmotion.robot.current_box import current_box, current_safe_effort
from selfmotion.robot.limits import arm_limits
from selfmotion.robot.model import RobotModel


def test_every_torque_in_the_box_keeps_every_current_under_the_fault() -> None:
    a, limit = wam.current_map(), np.full(7, wam.FAULT_CURRENT_A)
    box = current_box(a, limit)
    rng = np.random.default_rng(21)
    corners = rng.choice([-1.0, 1.0], size=(4000, 7)) * box  # the box's worst points
    inside = rng.uniform(-1.0, 1.0, size=(4000, 7)) * box
    for tau in (corners, inside):
        assert np.all(np.abs(tau @ a.T) <= limit * (1 + 1e-12))
    # and it is not loose: at the corner of equal signs some motor reaches its limit
    assert np.isclose(np.max(np.abs(np.abs(a) @ box) / limit), 1.0)


def test_joints_with_a_motor_of_their_own_keep_their_fault_torque() -> None:
    box = current_box(wam.current_map(), np.full(7, wam.FAULT_CURRENT_A))
    alone = wam.fault_torques()
    for j in (0, 3, 6):  # J1, J4, J7
        assert np.isclose(box[j], alone[j])
    for j in (1, 2, 4, 5):  # the differential pairs get half of a motor each
        assert np.isclose(box[j], alone[j] / 2.0)


def test_an_arm_without_a_current_rule_keeps_its_effort_limits(wam: RobotModel) -> None:
    limits = arm_limits(wam)
    assert np.all(current_safe_effort(limits) <= limits.effort)
    plain = replace(limits, current_map=None, current=None)
    assert np.array_equal(current_safe_effort(plain), limits.effort)
