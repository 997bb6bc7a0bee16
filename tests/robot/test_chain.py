"""The compiled chain kernels against Pinocchio and against their own properties."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from selfmotion.errors import SelfmotionError
from selfmotion.robot.chain import SerialChain, chain_dynamics, chain_kinematics
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import panda
from tests.conftest import random_configurations


@pytest.fixture(scope="module", params=["wam", "panda"])
def arm(request: pytest.FixtureRequest, wam: RobotModel) -> RobotModel:
    return wam if request.param == "wam" else panda()


def test_kinematics_match_pinocchio(arm: RobotModel, rng: np.random.Generator) -> None:
    chain = SerialChain.from_model(arm)
    for q in random_configurations(arm, rng, 20):
        x, jac, axes = chain_kinematics(chain.arrays, q)
        kin = arm.kinematics(q)
        np.testing.assert_allclose(x, kin.x, atol=1e-13)
        np.testing.assert_allclose(jac, kin.jacobian, atol=1e-13)
        np.testing.assert_allclose(axes, kin.axes, atol=1e-13)


def test_dynamics_match_pinocchio(arm: RobotModel, rng: np.random.Generator) -> None:
    chain = SerialChain.from_model(arm)
    for q in random_configurations(arm, rng, 20):
        qd = rng.normal(scale=2.0, size=arm.n)
        mass, cor, grav = chain_dynamics(chain.arrays, q, qd)
        np.testing.assert_allclose(mass, arm.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(cor, arm.coriolis_matrix(q, qd), atol=1e-12)
        np.testing.assert_allclose(grav, arm.gravity(q), atol=1e-11)
        # RNEA is an independent route to Vm qd + G
        np.testing.assert_allclose(cor @ qd + grav, arm.bias(q, qd), atol=1e-11)


def test_mdot_minus_2vm_is_skew_and_m_is_positive_definite(
    arm: RobotModel, rng: np.random.Generator
) -> None:
    chain = SerialChain.from_model(arm)
    h = 1e-6
    for q in random_configurations(arm, rng, 5):
        qd = rng.normal(size=arm.n)
        mass, cor, _ = chain_dynamics(chain.arrays, q, qd)
        mdot = (
            chain_dynamics(chain.arrays, q + h * qd, qd)[0]
            - chain_dynamics(chain.arrays, q - h * qd, qd)[0]
        ) / (2 * h)
        s = mdot - 2.0 * cor
        assert np.abs(s + s.T).max() < 1e-7 * max(1.0, np.abs(s).max())
        assert np.linalg.eigvalsh(mass).min() > 0.0


def test_jacobian_is_the_derivative_of_the_position(
    arm: RobotModel, rng: np.random.Generator
) -> None:
    chain = SerialChain.from_model(arm)
    q = random_configurations(arm, rng, 1)[0]
    _, jac, _ = chain_kinematics(chain.arrays, q)
    h = 1e-6
    for j in range(arm.n):
        e = np.zeros(arm.n)
        e[j] = h
        fd = (
            chain_kinematics(chain.arrays, q + e)[0] - chain_kinematics(chain.arrays, q - e)[0]
        ) / (2 * h)
        np.testing.assert_allclose(jac[:, j], fd, atol=1e-8)


def _model_with(joints: list[tuple[str, int]]) -> RobotModel:
    model = pin.Model()
    parent = 0
    for kind, parent_index in joints:
        joint = pin.JointModelPZ() if kind == "PZ" else pin.JointModelRZ()
        parent = parent_index
        jid = model.addJoint(parent, joint, pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.1])), kind)
        model.appendBodyToJoint(jid, pin.Inertia.FromSphere(1.0, 0.05), pin.SE3.Identity())
        model.lowerPositionLimit[jid - 1] = -1.0
        model.upperPositionLimit[jid - 1] = 1.0
    model.addFrame(pin.Frame("ee", jid, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    return RobotModel(model)


def test_a_prismatic_joint_is_refused_with_its_name() -> None:
    robot = _model_with([("RZ", 0), ("PZ", 1)])
    with pytest.raises(SelfmotionError, match="revolute joints only: joint 'PZ' is a JointModelPZ"):
        SerialChain.from_model(robot)


def test_a_branching_tree_is_refused() -> None:
    robot = _model_with([("RZ", 0), ("RZ", 1), ("RZ", 1)])
    with pytest.raises(SelfmotionError, match="serial chain"):
        SerialChain.from_model(robot)
