"""Joint kinds (revolute, continuous, prismatic) and sub-chains against Pinocchio.

The reference is Pinocchio on the URDF as it is: continuous joints as
(cos q, sin q) (nq != nv), the full tree with every other joint in place.
The RobotModel (continuous joints made revolute, the chain reduced) and the
compiled chain kernels must agree with it to 1e-10.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.chain import SerialChain
from selfmotion.robot.chain_dynamics import (
    chain_bias_into,
    chain_inverse_dynamics_into,
    chain_mass_into,
)
from selfmotion.robot.chain_kinematics import chain_kinematics_into, chain_workspace_size
from selfmotion.robot.chain_reference import chain_kinematics
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import load_urdf
from selfmotion.subtasks.manipulability import manipulability_compiled

URDF = Path(__file__).parent / "data" / "two_branch.urdf"
TOL = 1e-10


def _full() -> pin.Model:
    return pin.buildModelFromUrdf(str(URDF))


def _full_q(full: pin.Model, robot: RobotModel, q: np.ndarray, locked: np.ndarray) -> np.ndarray:
    """The full model's configuration: the chain's joints at q (angles to (cos, sin)),
    every other joint at its value in ``locked``."""
    qf = locked.copy()
    for i in range(robot.n):
        jid = full.getJointId(robot.model.names[i + 1])
        joint = full.joints[jid]
        if joint.nq == 2:
            qf[joint.idx_q : joint.idx_q + 2] = np.cos(q[i]), np.sin(q[i])
        else:
            qf[joint.idx_q] = q[i]
    return qf


def _locked_reference(full: pin.Model) -> np.ndarray:
    """What load_urdf locks the other joints at: mid-range, (1, 0) for (cos, sin)."""
    q = pin.neutral(full)
    for j in range(1, full.njoints):
        joint = full.joints[j]
        if joint.nq == 1:
            lo, hi = full.lowerPositionLimit[joint.idx_q], full.upperPositionLimit[joint.idx_q]
            q[joint.idx_q] = 0.5 * (lo + hi)
    return q


def _states(robot: RobotModel, rng: np.random.Generator, count: int):  # type: ignore[no-untyped-def]
    for _ in range(count):
        q = rng.uniform(robot.lower, robot.upper)
        yield q, rng.normal(size=robot.n), rng.normal(size=robot.n), rng.normal(size=robot.n)


def _velocity_map(full: pin.Model, robot: RobotModel) -> list[int]:
    return [full.joints[full.getJointId(robot.model.names[i + 1])].idx_v for i in range(robot.n)]


@pytest.mark.parametrize("base", [None, "torso", "l2"])
def test_kinds_and_sub_chain_match_full_pinocchio_model(base: str | None) -> None:
    """FK, J, M and the non-linear effects of the reduced, converted model and of the
    compiled kernels equal the full URDF model's (continuous as cos/sin)."""
    robot = load_urdf(URDF, "tool", base_frame=base)
    full = _full()
    data = full.createData()
    locked = _locked_reference(full)
    vmap = _velocity_map(full, robot)
    chain = SerialChain.from_model(robot)
    ws = np.full(chain_workspace_size(robot.n) + 64, np.nan)
    n = robot.n
    x, jac, axes = np.empty(3), np.empty((3, n)), np.empty((3, n))
    mass, tau, bias = np.empty((n, n)), np.empty(n), np.empty(n)
    fid = full.getFrameId("tool")
    rng = np.random.default_rng(5)
    for q, qd, qd_r, qdd_r in _states(robot, rng, 15):
        qf = _full_q(full, robot, q, locked)
        vf = np.zeros(full.nv)
        vf[vmap] = qd
        pin.computeJointJacobians(full, data, qf)
        pin.updateFramePlacements(full, data)
        x_ref = data.oMf[fid].translation
        j6 = pin.getFrameJacobian(full, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, vmap]
        m_ref = pin.crba(full, data, qf)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        m_ref = m_ref[np.ix_(vmap, vmap)]
        # h of the chain: the locked joints do not move, so only the chain's rates enter
        h_ref = pin.nonLinearEffects(full, data, qf, vf)[vmap]
        # the Pinocchio model the RobotModel holds
        kin = robot.kinematics(q)
        np.testing.assert_allclose(kin.x, x_ref, atol=TOL)
        np.testing.assert_allclose(kin.jacobian, j6[:3], atol=TOL)
        np.testing.assert_allclose(kin.axes, j6[3:], atol=TOL)
        np.testing.assert_allclose(robot.mass_matrix(q), m_ref, atol=TOL)
        np.testing.assert_allclose(robot.bias(q, qd), h_ref, atol=TOL)
        # the compiled kernels
        chain_kinematics_into(chain.arrays, q, x, jac, axes, ws)
        np.testing.assert_allclose(x, x_ref, atol=TOL)
        np.testing.assert_allclose(jac, j6[:3], atol=TOL)
        np.testing.assert_allclose(axes, j6[3:], atol=TOL)
        x0, jac0, axes0 = chain_kinematics(chain.arrays, q)
        np.testing.assert_array_equal(x, x0)
        np.testing.assert_array_equal(jac, jac0)
        np.testing.assert_array_equal(axes, axes0)
        chain_mass_into(chain.arrays, q, mass, ws)
        np.testing.assert_allclose(mass, m_ref, atol=TOL)
        chain_bias_into(chain.arrays, q, qd, bias, ws)
        np.testing.assert_allclose(bias, h_ref, atol=TOL)
        # M qdd_r + C(q, qd) qd_r + G, C Pinocchio's Christoffel matrix
        chain_inverse_dynamics_into(chain.arrays, q, qd, qd_r, qdd_r, tau, ws)
        tau_ref = (
            robot.mass_matrix(q) @ qdd_r
            + robot.coriolis_matrix(q, qd) @ qd_r
            + robot.gravity(q)
        )
        np.testing.assert_allclose(tau, tau_ref, atol=TOL)


def test_kinds_units_and_limits() -> None:
    robot = load_urdf(URDF, "tool")
    assert robot.joint_kinds == (
        "prismatic", "continuous", "revolute", "prismatic", "revolute", "continuous", "revolute"
    )  # fmt: skip
    assert robot.units == ("m", "rad", "rad", "m", "rad", "rad", "rad")
    assert robot.lower[0] == 0.0 and robot.upper[0] == 0.35  # metres, from the file
    assert robot.upper[1] == pytest.approx(2 * np.pi)  # continuous: the working range
    q = 0.5 * (robot.lower + robot.upper)
    q[0] = 0.5
    with pytest.raises(SelfmotionError, match=r"q\[1\] = 0.5000 m is outside .* m$"):
        robot.check_configuration(q)


def test_continuous_joint_is_periodic() -> None:
    """A continuous joint's angle and the angle plus 2 pi give the same arm."""
    robot = load_urdf(URDF, "tool")
    q = 0.5 * (robot.lower + robot.upper)
    q[1] = 4.0
    x = robot.forward_kinematics(q)
    q[1] -= 2 * np.pi
    np.testing.assert_allclose(robot.forward_kinematics(q), x, atol=1e-12)


def test_jacobian_hessian_and_manipulability_gradient_with_prismatic_joints() -> None:
    """dJ_j/dq_k = w_k x J_j (k <= j), w_j x J_k (k > j) holds with w = 0 for prismatic
    joints: finite differences of J, and of beta_8's gradient."""
    robot = load_urdf(URDF, "tool")
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(5):
        q = rng.uniform(robot.lower * 0.8, robot.upper * 0.8)
        hess = robot.jacobian_hessian(robot.kinematics(q))
        kin = robot.kinematics(q)
        _, grad = manipulability_compiled(kin.jacobian, kin.axes)
        for k in range(robot.n):
            e = np.zeros(robot.n)
            e[k] = h
            fd = (robot.jacobian(q + e) - robot.jacobian(q - e)) / (2 * h)
            np.testing.assert_allclose(hess[:, :, k], fd, atol=1e-7)
            kp, km = robot.kinematics(q + e), robot.kinematics(q - e)
            bp = manipulability_compiled(kp.jacobian, kp.axes)[0]
            bm = manipulability_compiled(km.jacobian, km.axes)[0]
            assert grad[k] == pytest.approx((bp - bm) / (2 * h), abs=1e-7)


def test_sub_chain_locks_the_rest_at_given_values() -> None:
    """The reduced model's FK equals the full model's with the locked joints at their values."""
    lock = {"lift": 0.2, "h1": 0.3, "h2": -0.2}
    robot = load_urdf(URDF, "tool", base_frame="torso", lock=lock)
    assert robot.n == 6
    full = _full()
    data = full.createData()
    locked = _locked_reference(full)
    for name, value in lock.items():
        locked[full.joints[full.getJointId(name)].idx_q] = value
    rng = np.random.default_rng(9)
    fid = full.getFrameId("tool")
    for _ in range(10):
        q = rng.uniform(robot.lower, robot.upper)
        pin.framesForwardKinematics(full, data, _full_q(full, robot, q, locked))
        np.testing.assert_allclose(robot.forward_kinematics(q), data.oMf[fid].translation, atol=TOL)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"ee_frame": "nope"}, r"has no frame 'nope'; frames: "),
        ({"ee_frame": "tool", "base_frame": "nope"}, r"has no frame 'nope'"),
        ({"ee_frame": "tool", "base_frame": "head1"}, r"base frame 'head1' is not an ancestor"),
        ({"ee_frame": "tool", "base_frame": "tool"}, r"is not moved by any joint"),
        ({"ee_frame": "tool", "lock": {"zz": 0.0}}, r"has no joint 'zz' to lock"),
        ({"ee_frame": "tool", "lock": {"j2": 0.0}}, r"'j2' is on the chain"),
    ],
)
def test_bad_frames_are_one_line_errors(kwargs: dict, message: str) -> None:  # type: ignore[type-arg]
    with pytest.raises(SelfmotionError, match=message) as info:
        load_urdf(URDF, **kwargs)
    assert "\n" not in str(info.value)
