"""lookahead on a full-pose task: the targets' layout and distance, a window plan that
turns the hand toward the desired orientation, and the setting's check."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("casadi")

from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.lookahead import LookaheadResolver, LookaheadSettings
from selfmotion.methods.lookahead.targets import TaskTargets
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.generate import POSE_FAMILIES, GeneratorSettings, generate_scenario
from selfmotion.scenarios.paper import Scenario
from selfmotion.tasks.so3 import angle_between, exp3, quaternion_to_matrix

SHORT = {"horizon": 0.6, "knots": 6, "reconfigure": False, "global_plan": False}
L = 0.01 / math.radians(1.0)  # the default orientation length (m/rad)


@pytest.fixture(scope="module")
def pose_scenario() -> Scenario:
    """pose_hold scenario 2 of seed 0 (WAM): a 15 deg, 7.5 cm step of the pose, 2.5 s."""
    s = GeneratorSettings(families=POSE_FAMILIES, t_final=2.5)
    return generate_scenario(wam7(), 0, 2, s)


def test_the_distance_of_a_pure_rotation_is_l_times_its_chord(pose_scenario: Scenario) -> None:
    aims = TaskTargets(pose_scenario.robot, pose_scenario.trajectory, L)
    hand = aims.hand(pose_scenario.q0)
    rot = hand[3:].reshape(3, 3, order="F")
    for theta in (1e-3, 0.1, 1.0, 3.0):
        turned = exp3(theta * np.array([0.0, 0.6, 0.8])) @ rot
        target = np.concatenate([hand[:3], turned.ravel(order="F")])
        # psi = |R - R_d|_F^2 / 2 = 4 sin^2(theta / 2), so d = 2 L sin(theta / 2)
        assert aims.distance(pose_scenario.q0, target) == pytest.approx(
            2.0 * L * math.sin(0.5 * theta), rel=1e-12
        )
    # and a pure translation is its length, as on a position task
    shifted = hand.copy()
    shifted[:3] += [0.03, 0.0, -0.04]
    assert aims.distance(pose_scenario.q0, shifted) == pytest.approx(0.05, rel=1e-12)
    # at(t) is x_d(t)'s position and the matrix of its quaternion, column-major
    x_d = np.asarray(pose_scenario.trajectory(0.3)[0])
    at = aims.at(0.3)
    np.testing.assert_array_equal(at[:3], x_d[:3])
    np.testing.assert_allclose(at[3:].reshape(3, 3, order="F"), quaternion_to_matrix(x_d[3:]))


def test_a_window_plan_turns_the_hand_toward_the_desired_orientation(
    pose_scenario: Scenario,
) -> None:
    s = pose_scenario
    settings = LookaheadSettings(**SHORT)  # type: ignore[arg-type]
    r = LookaheadResolver(s.robot, s.trajectory, s.t_final, settings=settings, task=s.task)
    assert r.problem.target_rows == 12
    plan = r.plan(0.0, 0.0, s.q0, s.qd0, budget=30.0)
    assert plan is not None
    rot_d = quaternion_to_matrix(np.asarray(s.trajectory(plan.end)[0])[3:])
    start_kin, end_kin = s.robot.kinematics(s.q0), s.robot.kinematics(plan.q[:, -1])
    start = math.degrees(angle_between(start_kin.rotation, rot_d))
    end = math.degrees(angle_between(end_kin.rotation, rot_d))
    assert start > 10.0 and end < 0.5 * start, (start, end)
    # with the orientation weighed at almost nothing (L = 1e-4 m/rad) the same window
    # does not turn the hand that far
    light = LookaheadSettings(**SHORT, orientation_length=1e-4)  # type: ignore[arg-type]
    position = LookaheadResolver(s.robot, s.trajectory, s.t_final, settings=light, task=s.task)
    other = position.plan(0.0, 0.0, s.q0, s.qd0, budget=30.0)
    assert other is not None
    rot_other = s.robot.kinematics(other.q[:, -1]).rotation
    assert math.degrees(angle_between(rot_other, rot_d)) > 2.0 * end


def test_the_orientation_length_is_checked() -> None:
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(SelfmotionError, match="orientation_length"):
            LookaheadSettings(orientation_length=bad)
