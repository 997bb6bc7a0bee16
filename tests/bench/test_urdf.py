"""Loading arms from URDF: the synthetic test arm and the packaged Franka Panda."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import load_urdf, packaged_urdf, panda
from selfmotion.subtasks import ManipulabilitySubtask
from tests.bench.arm_urdf import URDF
from tests.fd import assert_gradient


@pytest.fixture
def arm_file(tmp_path: Path) -> Path:
    p = tmp_path / "arm.urdf"
    p.write_text(URDF)
    return p


def test_chain_limits_and_friction_come_from_the_file(arm_file):
    robot = load_urdf(arm_file, "tool")
    assert robot.n == 4  # the prismatic finger is locked
    np.testing.assert_allclose(robot.lower, [-2.0, -1.5, -2.5, -3.0])
    np.testing.assert_allclose(robot.upper, [2.0, 1.8, 2.5, 3.0])
    np.testing.assert_allclose(robot.viscous, [0.2, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(robot.coulomb, [0.1, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(robot.model.velocityLimit, [1.5, 1.5, 2.0, 3.0])


def test_kinematics_match_pinocchio_on_the_full_model(arm_file):
    robot = load_urdf(arm_file, "tool")
    full = pin.buildModelFromUrdf(str(arm_file))
    data = full.createData()
    fid = full.getFrameId("tool")
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(robot.lower, robot.upper)
        q_full = np.concatenate([q, [0.02]])
        pin.framesForwardKinematics(full, data, q_full)
        np.testing.assert_allclose(robot.kinematics(q).x, data.oMf[fid].translation, atol=1e-12)


def test_manipulability_gradient_is_right_for_x_y_and_tilted_axes(arm_file):
    """The analytic gradient (revolute joints) against central differences."""
    robot = load_urdf(arm_file, "tool")
    sub = ManipulabilitySubtask()
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = rng.uniform(0.8 * robot.lower, 0.8 * robot.upper)
        grad = sub.evaluate(q, robot.kinematics(q)).gradient[0]
        assert_gradient(
            lambda v: sub.evaluate(v, robot.kinematics(v)).beta[0], grad, q, rtol=1e-5, atol=1e-8
        )


def test_bad_files_and_frames_are_reported(tmp_path, arm_file):
    with pytest.raises(SelfmotionError, match="does not exist"):
        load_urdf(tmp_path / "missing.urdf")
    with pytest.raises(SelfmotionError, match="no frame 'hand'"):
        load_urdf(arm_file, "hand")
    finger = load_urdf(arm_file, "finger")  # a prismatic joint ends this chain (issue 20)
    assert finger.joint_kinds[-1] == "prismatic" and finger.units[-1] == "m"
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/>")
    with pytest.raises(SelfmotionError, match="cannot read URDF"):
        load_urdf(bad)


def test_continuous_joints_get_the_working_range(tmp_path):
    """A continuous joint is handled (issue 20): one angle, on [-2 pi, 2 pi]."""
    text = URDF.replace('name="j2" type="revolute"', 'name="j2" type="continuous"')
    p = tmp_path / "cont.urdf"
    p.write_text(text)
    robot = load_urdf(p, "tool")
    assert robot.joint_kinds[1] == "continuous" and robot.model.nq == robot.n
    assert (robot.lower[1], robot.upper[1]) == pytest.approx((-2 * np.pi, 2 * np.pi))


def test_panda_from_example_robot_data():
    pytest.importorskip("cmeel")
    try:
        packaged_urdf("panda")
    except SelfmotionError:
        pytest.skip("example-robot-data is not installed")
    robot = panda()
    assert isinstance(robot, RobotModel) and robot.n == 7
    # Franka's published joint 4 range, read from the file.
    assert robot.lower[3] == pytest.approx(-3.0718) and robot.upper[3] == pytest.approx(-0.0698)
    q = 0.5 * (robot.lower + robot.upper)
    m = robot.mass_matrix(q)
    assert np.all(np.linalg.eigvalsh(m) > 0.0)
