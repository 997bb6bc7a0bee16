"""The compiled real-time step of a pose task against the Python controller, along a
logged pose run, and its statuses for bad targets (non-unit quaternion, NaN, an
orientation error near pi, a 4 x 4 matrix)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from selfmotion.control.build import build_controller
from selfmotion.control.realtime import RealtimeController
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.status import Status
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.generate import POSE_FAMILIES, GeneratorSettings, generate_scenario
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.run import run_scenario
from selfmotion.tasks.pose import PoseTask
from selfmotion.tasks.so3 import matrix_to_quaternion, quaternion_to_matrix


@pytest.fixture(scope="module")
def pose_scenario() -> Scenario:
    return generate_scenario(wam7(), 0, 1, GeneratorSettings(families=POSE_FAMILIES, t_final=0.2))


@pytest.mark.parametrize(
    ("method", "task"),
    [
        ("wln", PoseTask("pose")),
        ("proposed", PoseTask("pose")),
        ("wln", PoseTask("pose", frame="ee", weights=(1.0, 1.0, 2.0, 0.5, 0.5, 0.0))),
    ],
)
def test_the_compiled_pose_step_matches_the_python_controller(
    pose_scenario: Scenario, method: str, task: PoseTask
) -> None:
    scenario = pose_scenario.with_(task=task)
    log = run_scenario(scenario, method, mode="dynamic").log
    rc = RealtimeController(scenario, method)
    ctrl = build_controller(scenario, method)
    assert rc.e_rot is not None
    for k in range(log.t.size - 1):
        x_d, xd_d = scenario.trajectory(float(log.t[k]))
        tau = rc.step(float(log.t[k]), log.q[k].copy(), log.qd[k].copy(), x_d, xd_d)
        ref = ctrl.step(float(log.t[k]), log.q[k], log.qd[k], x_d, xd_d, scenario.dt)
        assert rc.status is Status.OK and ref.status is Status.OK
        scale = max(1.0, float(np.abs(ref.tau).max()))
        np.testing.assert_allclose(tau, ref.tau, atol=1e-9 * scale, rtol=0)
        np.testing.assert_allclose(rc.qd_ref, ref.qd_ref, atol=1e-11, rtol=0)
        assert ref.e_rot is not None
        np.testing.assert_allclose(rc.e_rot, ref.e_rot, atol=1e-13, rtol=0)
        np.testing.assert_allclose(rc.e, ref.e, atol=1e-13, rtol=0)


def test_bad_pose_targets_get_a_status_and_a_zero_command(pose_scenario: Scenario) -> None:
    rc = RealtimeController(pose_scenario, "wln", task="pose")
    q = pose_scenario.q0.copy()
    qd = np.zeros(q.size)
    x_d, xd_d = pose_scenario.trajectory(0.0)
    assert np.any(rc.step(0.0, q, qd, x_d, xd_d)) and rc.status is Status.OK
    for bad in (
        np.concatenate([x_d[:3], 1.01 * x_d[3:]]),  # not a unit quaternion
        np.concatenate([[np.nan], x_d[1:]]),
    ):
        out = rc.step(0.0, q, qd, bad, xd_d)
        assert rc.status is Status.INVALID_STATE and not np.any(out)
        assert "quaternion" in rc.message
    rot = pin.exp3(np.array([0.0, 0.0, np.pi - 2e-3])) @ quaternion_to_matrix(
        matrix_to_quaternion(pose_scenario.robot.kinematics(q).rotation)  # type: ignore[arg-type]
    )
    near_pi = np.concatenate([x_d[:3], matrix_to_quaternion(rot)])
    assert not np.any(rc.step(0.0, q, qd, near_pi, xd_d))
    assert rc.status is Status.INVALID_STATE
    nan_twist = xd_d.copy()
    nan_twist[4] = np.nan
    rc.step(0.0, q, qd, x_d, nan_twist)
    assert rc.status is Status.INVALID_STATE


def test_a_homogeneous_matrix_is_the_same_target(pose_scenario: Scenario) -> None:
    rc = RealtimeController(pose_scenario, "wln")
    q = pose_scenario.q0.copy()
    qd = np.zeros(q.size)
    x_d, xd_d = pose_scenario.trajectory(0.0)
    rc.reset()
    first = rc.step(0.0, q, qd, x_d, xd_d).copy()
    mat = np.eye(4)
    mat[:3, :3] = quaternion_to_matrix(x_d[3:])
    mat[:3, 3] = x_d[:3]
    rc.reset()
    np.testing.assert_allclose(rc.step(0.0, q, qd, mat, xd_d), first, atol=1e-12)
    with pytest.raises(SelfmotionError, match="length 7 \\(or a 4 x 4 matrix\\) and 6") as info:
        rc.step(0.0, q, qd, x_d[:3].copy(), xd_d)
    assert "\n" not in str(info.value)


def test_a_position_scenario_takes_task_pose(pose_scenario: Scenario) -> None:
    from selfmotion.scenarios.paper import paper_scenario

    rc = RealtimeController(paper_scenario(), "wln", task="pose")
    assert rc.task.kind == "pose"
    with pytest.raises(SelfmotionError, match="unknown task 'twist'"):
        RealtimeController(paper_scenario(), "wln", task="twist")
