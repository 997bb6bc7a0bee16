"""The pose task: its Jacobian against finite differences of the FK pose, the error's
rate against Jlog3, weights, masks and frames, and the statuses of bad targets."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.status import Status
from selfmotion.robot.model import RobotModel
from selfmotion.tasks import so3
from selfmotion.tasks.pose import PoseTask, pose_vector
from tests.conftest import random_configurations


def _target(wam: RobotModel, q: np.ndarray) -> np.ndarray:
    kin = wam.kinematics(q)
    assert kin.rotation is not None
    return np.concatenate([kin.x, so3.matrix_to_quaternion(kin.rotation)])


def _terms(task: PoseTask, wam: RobotModel, q: np.ndarray, x_d: np.ndarray, xd_d: np.ndarray):
    kin = wam.kinematics(q)
    assert kin.rotation is not None and kin.angular is not None
    return task.terms(kin.x, kin.rotation, kin.jacobian, kin.angular, x_d, xd_d)


def test_the_frame_jacobian_is_the_derivative_of_the_fk_pose(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    """Rows 0-2: d p / dq; rows 3-5: the world angular velocity, vee(dR/dq R^T)
    (LOCAL_WORLD_ALIGNED), both by central differences of the FK."""
    for q in random_configurations(wam, rng, 5):
        kin = wam.kinematics(q)
        assert kin.rotation is not None and kin.angular is not None
        h = 1e-6
        for j in range(wam.n):
            dq = np.zeros(wam.n)
            dq[j] = h
            kp, km = wam.kinematics(q + dq), wam.kinematics(q - dq)
            assert kp.rotation is not None and km.rotation is not None
            np.testing.assert_allclose(kin.jacobian[:, j], (kp.x - km.x) / (2 * h), atol=1e-8)
            omega = so3.log3(kp.rotation @ km.rotation.T) / (2 * h)
            np.testing.assert_allclose(kin.angular[:, j], omega, atol=1e-8)


def test_the_orientation_error_rate_is_minus_jlog3_times_the_angular_jacobian(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    """d log3(R_d R(q)^T) / dq = -Jlog3(R_d R^T) J_w, with Pinocchio's Jlog3."""
    task = PoseTask("orientation")
    q_a, q_b = random_configurations(wam, rng, 2)
    x_d = _target(wam, 0.7 * q_a + 0.3 * q_b)
    kin = wam.kinematics(q_a)
    assert kin.rotation is not None and kin.angular is not None
    r_d = so3.quaternion_to_matrix(x_d[3:])
    predicted = -pin.Jlog3(r_d @ kin.rotation.T) @ kin.angular
    h = 1e-6
    for j in range(wam.n):
        dq = np.zeros(wam.n)
        dq[j] = h
        ep = _terms(task, wam, q_a + dq, x_d, np.zeros(6)).error
        em = _terms(task, wam, q_a - dq, x_d, np.zeros(6)).error
        np.testing.assert_allclose((ep - em) / (2 * h), predicted[:, j], atol=1e-7)


def test_the_position_kind_is_the_papers_task(wam: RobotModel, rng: np.random.Generator) -> None:
    q = random_configurations(wam, rng, 1)[0]
    kin = wam.kinematics(q)
    x_d, xd_d = np.array([0.1, 0.2, 0.3]), np.array([0.01, 0.0, -0.02])
    t = _terms(PoseTask(), wam, q, x_d, xd_d)
    assert PoseTask().is_position and PoseTask().size == 3
    np.testing.assert_array_equal(t.jacobian, kin.jacobian)
    np.testing.assert_array_equal(t.error, x_d - kin.x)
    np.testing.assert_array_equal(t.velocity, xd_d)


def test_weights_masks_and_the_ee_frame(wam: RobotModel, rng: np.random.Generator) -> None:
    q_a, q_b = random_configurations(wam, rng, 2)
    x_d, xd_d = _target(wam, q_b), rng.normal(size=6)
    full = _terms(PoseTask("pose"), wam, q_a, x_d, xd_d)
    assert full.jacobian.shape == (6, wam.n)
    # a mask drops rows, a weight scales them
    masked = _terms(PoseTask("pose", weights=(1, 1, 1, 0, 0, 2.0)), wam, q_a, x_d, xd_d)
    np.testing.assert_array_equal(masked.jacobian[:3], full.jacobian[:3])
    np.testing.assert_array_equal(masked.jacobian[3], 2.0 * full.jacobian[5])
    np.testing.assert_array_equal(masked.error[3], 2.0 * full.error[5])
    # the ee frame: the same rows seen in the end effector's axes
    kin = wam.kinematics(q_a)
    assert kin.rotation is not None
    local = _terms(PoseTask("pose", frame="ee"), wam, q_a, x_d, xd_d)
    rt = kin.rotation.T
    np.testing.assert_allclose(local.jacobian[:3], rt @ full.jacobian[:3], atol=1e-15)
    np.testing.assert_allclose(local.error[3:], rt @ full.error[3:], atol=1e-15)
    np.testing.assert_allclose(local.orientation_error, full.orientation_error, atol=1e-15)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda x: np.concatenate([x[:3], 1.5 * x[3:]]), "norm 1.5, not 1"),
        (lambda x: np.concatenate([[np.nan], x[1:]]), "not finite"),
    ],
)
def test_bad_targets_get_a_status_not_a_command(wam: RobotModel, change, match: str) -> None:
    q = np.full(wam.n, 0.3)
    t = _terms(PoseTask("pose"), wam, q, change(_target(wam, q)), np.zeros(6))
    assert t.status is Status.INVALID_STATE and match in t.message
    assert not np.any(t.jacobian) and not np.any(t.velocity)


def test_an_error_near_pi_gets_a_status(wam: RobotModel) -> None:
    q = np.full(wam.n, 0.3)
    kin = wam.kinematics(q)
    assert kin.rotation is not None
    flipped = pin.exp3(np.array([0.0, 0.0, np.pi - 1e-3])) @ kin.rotation
    x_d = np.concatenate([kin.x, so3.matrix_to_quaternion(flipped)])
    t = _terms(PoseTask("pose"), wam, q, x_d, np.zeros(6))
    assert t.status is Status.INVALID_STATE and "of 180" in t.message
    fine = pin.exp3(np.array([0.0, 0.0, 3.0])) @ kin.rotation
    x_d = np.concatenate([kin.x, so3.matrix_to_quaternion(fine)])
    assert _terms(PoseTask("pose"), wam, q, x_d, np.zeros(6)).status is Status.OK


def test_bad_task_settings_are_one_line_errors() -> None:
    for kwargs, match in [
        ({"kind": "twist"}, "unknown task 'twist'"),
        ({"kind": "pose", "frame": "tool"}, "unknown task frame"),
        ({"kind": "pose", "weights": (1.0, 1.0)}, "6 finite numbers"),
        ({"kind": "position", "weights": (0.0, 0.0, 0.0)}, "all 0"),
        ({"kind": "orientation", "weights": (1.0, -1.0, 1.0)}, ">= 0"),
    ]:
        with pytest.raises(SelfmotionError, match=match) as info:
            PoseTask(**kwargs)
        assert "\n" not in str(info.value)


def test_pose_vector_takes_a_homogeneous_matrix(rng: np.random.Generator) -> None:
    rot = pin.exp3(rng.normal(size=3))
    mat = np.eye(4)
    mat[:3, :3], mat[:3, 3] = rot, [0.1, -0.2, 0.3]
    vec = pose_vector(mat)
    np.testing.assert_allclose(vec[:3], [0.1, -0.2, 0.3])
    np.testing.assert_allclose(so3.quaternion_to_matrix(vec[3:]), rot, atol=1e-14)
    mat[:3, :3] *= 2.0
    with pytest.raises(SelfmotionError, match="not a rotation"):
        pose_vector(mat)
    with pytest.raises(SelfmotionError, match="4 x 4 matrix"):
        pose_vector(np.zeros(5))
