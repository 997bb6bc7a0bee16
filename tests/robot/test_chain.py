"""The compiled chain kernels against Pinocchio and against their own properties."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.chain import SerialChain
from selfmotion.robot.chain_dynamics import (
    chain_bias_from_frames,
    chain_bias_into,
    chain_inverse_dynamics_from_frames,
    chain_inverse_dynamics_into,
    chain_mass_from_frames,
    chain_mass_into,
)
from selfmotion.robot.chain_kinematics import (
    FRAMES_PER_JOINT,
    chain_frames_into,
    chain_kinematics_from_frames,
    chain_kinematics_into,
    chain_workspace_size,
)
from selfmotion.robot.chain_reference import chain_dynamics, chain_kinematics
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import panda
from tests.alloc import allocations_per_call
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


def test_a_prismatic_joint_is_packed_with_its_kind() -> None:
    """Prismatic joints are handled since issue 20 (tests/robot/test_robot_kinds.py
    checks them against Pinocchio); the kind code is ChainArrays[11]."""
    robot = _model_with([("RZ", 0), ("PZ", 1)])
    np.testing.assert_array_equal(SerialChain.from_model(robot).arrays[11], [0.0, 1.0])


def test_a_branching_tree_is_refused() -> None:
    robot = _model_with([("RZ", 0), ("RZ", 1), ("RZ", 1)])
    with pytest.raises(SelfmotionError, match="serial chain"):
        SerialChain.from_model(robot)


# ---------------------------------------------------- allocation-free kernels
RTOL = 1e-11  # max |error| / max |reference| over the entries


def _rel(value: np.ndarray, reference: np.ndarray) -> float:
    return float(np.abs(value - reference).max() / np.abs(reference).max())


def _dirty_workspace(n: int) -> np.ndarray:
    """A workspace whose contents are garbage, as the kernels must assume."""
    return np.full(chain_workspace_size(n), np.nan)


def _states(arm: RobotModel, rng: np.random.Generator, count: int) -> list[tuple[np.ndarray, ...]]:
    """(q, qd, qd_r, qdd_r) at random, velocities of a few rad/s."""
    return [
        (
            q,
            rng.normal(scale=2.0, size=arm.n),
            rng.normal(scale=2.0, size=arm.n),
            rng.normal(scale=5.0, size=arm.n),
        )
        for q in random_configurations(arm, rng, count)
    ]


def test_kinematics_into_is_chain_kinematics_bit_for_bit(
    arm: RobotModel, rng: np.random.Generator
) -> None:
    chain = SerialChain.from_model(arm)
    ws = _dirty_workspace(arm.n)
    x, jac, axes = np.full(3, np.nan), np.full((3, arm.n), np.nan), np.full((3, arm.n), np.nan)
    for q in random_configurations(arm, rng, 20):
        chain_kinematics_into(chain.arrays, q, x, jac, axes, ws)
        x0, jac0, axes0 = chain_kinematics(chain.arrays, q)
        np.testing.assert_array_equal(x, x0)
        np.testing.assert_array_equal(jac, jac0)
        np.testing.assert_array_equal(axes, axes0)
        kin = arm.kinematics(q)
        np.testing.assert_allclose(x, kin.x, atol=1e-13)
        np.testing.assert_allclose(jac, kin.jacobian, atol=1e-13)


def test_inverse_dynamics_is_m_qdd_r_plus_vm_qd_r_plus_g(
    arm: RobotModel, rng: np.random.Generator
) -> None:
    """The O(n) recursion gives the Christoffel Vm(q, qd) applied to a second velocity."""
    chain = SerialChain.from_model(arm)
    ws = _dirty_workspace(arm.n)
    tau = np.full(arm.n, np.nan)
    for q, qd, qd_r, qdd_r in _states(arm, rng, 20):
        chain_inverse_dynamics_into(chain.arrays, q, qd, qd_r, qdd_r, tau, ws)
        mass, cor, grav = chain_dynamics(chain.arrays, q, qd)
        assert _rel(tau, mass @ qdd_r + cor @ qd_r + grav) < RTOL
        pin_tau = arm.mass_matrix(q) @ qdd_r + arm.coriolis_matrix(q, qd) @ qd_r + arm.gravity(q)
        assert _rel(tau, pin_tau) < RTOL
        # the Coriolis part alone (no gravity, no acceleration) is Christoffel too
        no_gravity = (*chain.arrays[:7], np.zeros(3), *chain.arrays[8:])
        chain_inverse_dynamics_into(no_gravity, q, qd, qd_r, np.zeros(arm.n), tau, ws)
        assert _rel(tau, cor @ qd_r) < RTOL


def test_inverse_dynamics_with_qd_r_equal_qd_is_rnea(
    arm: RobotModel, rng: np.random.Generator
) -> None:
    chain = SerialChain.from_model(arm)
    ws = _dirty_workspace(arm.n)
    tau = np.empty(arm.n)
    for q, qd, _, qdd in _states(arm, rng, 20):
        chain_inverse_dynamics_into(chain.arrays, q, qd, qd, qdd, tau, ws)
        # Pinocchio's RNEA includes the rotor inertia (armature) term
        assert _rel(tau, pin.rnea(arm.model, arm.data, q, qd, qdd)) < RTOL


def test_mass_and_bias_match_chain_dynamics_and_pinocchio(
    arm: RobotModel, rng: np.random.Generator
) -> None:
    chain = SerialChain.from_model(arm)
    ws = _dirty_workspace(arm.n)
    mass = np.full((arm.n, arm.n), np.nan)
    bias = np.full(arm.n, np.nan)
    for q, qd, _, _ in _states(arm, rng, 20):
        chain_mass_into(chain.arrays, q, mass, ws)
        chain_bias_into(chain.arrays, q, qd, bias, ws)
        big_m, cor, grav = chain_dynamics(chain.arrays, q, qd)
        assert _rel(mass, big_m) < RTOL
        assert _rel(mass, arm.mass_matrix(q)) < RTOL
        np.testing.assert_array_equal(mass, mass.T)
        assert _rel(bias, cor @ qd + grav) < RTOL
        assert _rel(bias, arm.bias(q, qd)) < RTOL


def test_one_forward_pass_serves_every_dynamics_kernel(
    arm: RobotModel, rng: np.random.Generator
) -> None:
    """After chain_kinematics_into, the *_from_frames kernels at that q give the *_into results
    (bit for bit) and leave the frames in ws untouched, in any order."""
    chain = SerialChain.from_model(arm)
    n = arm.n
    ws = _dirty_workspace(n)
    fresh = _dirty_workspace(n)
    x, jac, axes = np.empty(3), np.empty((3, n)), np.empty((3, n))
    tau, bias, mass = np.empty(n), np.empty(n), np.empty((n, n))
    for q, qd, qd_r, qdd_r in _states(arm, rng, 5):
        chain_kinematics_into(chain.arrays, q, x, jac, axes, ws)
        frames = ws[: FRAMES_PER_JOINT * n].copy()
        chain_frames_into(chain.arrays, q, fresh)
        np.testing.assert_array_equal(fresh[: FRAMES_PER_JOINT * n], frames)
        for _ in range(2):
            chain_bias_from_frames(chain.arrays, qd, bias, ws)
            chain_mass_from_frames(chain.arrays, mass, ws)
            chain_inverse_dynamics_from_frames(chain.arrays, qd, qd_r, qdd_r, tau, ws)
            np.testing.assert_array_equal(ws[: FRAMES_PER_JOINT * n], frames)
        expected = np.empty(n)
        chain_inverse_dynamics_into(chain.arrays, q, qd, qd_r, qdd_r, expected, fresh)
        np.testing.assert_array_equal(tau, expected)
        chain_bias_into(chain.arrays, q, qd, expected, fresh)
        np.testing.assert_array_equal(bias, expected)
        expected_mass = np.empty((n, n))
        chain_mass_into(chain.arrays, q, expected_mass, fresh)
        np.testing.assert_array_equal(mass, expected_mass)
        x2, jac2, axes2 = np.empty(3), np.empty((3, n)), np.empty((3, n))
        chain_kinematics_from_frames(chain.arrays, x2, jac2, axes2, ws)
        np.testing.assert_array_equal(x2, x)
        np.testing.assert_array_equal(jac2, jac)


@pytest.mark.slow
def test_the_step_kernels_allocate_nothing(arm: RobotModel, rng: np.random.Generator) -> None:
    chain = SerialChain.from_model(arm)
    n = arm.n
    ws = np.zeros(chain_workspace_size(n))
    q, qd, qd_r, qdd_r = _states(arm, rng, 1)[0]
    x, jac, axes = np.empty(3), np.empty((3, n)), np.empty((3, n))
    tau, mass = np.empty(n), np.empty((n, n))
    a = chain.arrays
    calls = [
        (chain_frames_into, (a, q, ws)),
        (chain_kinematics_into, (a, q, x, jac, axes, ws)),
        (chain_kinematics_from_frames, (a, x, jac, axes, ws)),
        (chain_inverse_dynamics_into, (a, q, qd, qd_r, qdd_r, tau, ws)),
        (chain_inverse_dynamics_from_frames, (a, qd, qd_r, qdd_r, tau, ws)),
        (chain_mass_into, (a, q, mass, ws)),
        (chain_mass_from_frames, (a, mass, ws)),
        (chain_bias_into, (a, q, qd, tau, ws)),
        (chain_bias_from_frames, (a, qd, tau, ws)),
    ]
    for kernel, args in calls:
        assert allocations_per_call(kernel, *args) == 0, kernel.__name__
    assert allocations_per_call(chain_dynamics, a, q, qd) > 0  # the counter does count


def _generic_arm(rng: np.random.Generator) -> RobotModel:
    """Four revolute joints with unaligned axes, rotated placements, off-axis centres of mass,
    full inertia tensors, rotor inertia, and the end-effector frame on the third joint."""
    model = pin.Model()
    jid = 0
    for k in range(4):
        axis = rng.normal(size=3)
        joint = pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis))
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.2, size=3))
        jid = model.addJoint(jid, joint, placement, f"j{k}")
        a = rng.normal(size=(3, 3))
        inertia = pin.Inertia(
            rng.uniform(0.5, 3.0),
            rng.normal(scale=0.1, size=3),
            0.05 * (a @ a.T) + 0.01 * np.eye(3),
        )
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    model.lowerPositionLimit[:] = -3.0
    model.upperPositionLimit[:] = 3.0
    model.armature[:] = rng.uniform(0.0, 0.2, size=4)
    ee = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.1, size=3))
    model.addFrame(pin.Frame("ee", 3, 0, ee, pin.FrameType.OP_FRAME))
    return RobotModel(model)


def test_a_generic_chain_with_the_end_effector_before_the_last_joint(
    rng: np.random.Generator,
) -> None:
    arm = _generic_arm(rng)
    chain = SerialChain.from_model(arm)
    assert chain.arrays[8] == 2
    n = arm.n
    ws = _dirty_workspace(n)
    x, jac, axes = np.empty(3), np.full((3, n), np.nan), np.full((3, n), np.nan)
    tau, bias, mass = np.empty(n), np.empty(n), np.empty((n, n))
    for q, qd, qd_r, qdd_r in _states(arm, rng, 10):
        chain_kinematics_into(chain.arrays, q, x, jac, axes, ws)
        kin = arm.kinematics(q)
        np.testing.assert_allclose(x, kin.x, atol=1e-13)
        np.testing.assert_allclose(jac, kin.jacobian, atol=1e-13)
        np.testing.assert_array_equal(jac[:, 3], 0.0)
        np.testing.assert_array_equal(axes[:, 3], 0.0)
        chain_inverse_dynamics_from_frames(chain.arrays, qd, qd_r, qdd_r, tau, ws)
        pin_tau = arm.mass_matrix(q) @ qdd_r + arm.coriolis_matrix(q, qd) @ qd_r + arm.gravity(q)
        assert _rel(tau, pin_tau) < RTOL
        chain_mass_from_frames(chain.arrays, mass, ws)
        assert _rel(mass, arm.mass_matrix(q)) < RTOL
        chain_bias_from_frames(chain.arrays, qd, bias, ws)
        assert _rel(bias, arm.bias(q, qd)) < RTOL
