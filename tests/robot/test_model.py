"""The WAM model: kinematics, Jacobians and dynamics against independent references."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.robot import wam as wam_data
from selfmotion.robot.model import RobotModel
from selfmotion.robot.wam import wam7
from tests.conftest import random_configurations
from tests.fd import assert_gradient, central_difference, directional_difference

GRAVITY = np.array([0.0, 0.0, -9.81])


def dh_transforms(q: np.ndarray) -> list[np.ndarray]:
    """Independent forward kinematics: T_0i for i = 1..7 from the DH table (numpy only)."""
    out = []
    t = np.eye(4)
    for i in range(7):
        ct, st = np.cos(q[i]), np.sin(q[i])
        ca, sa = np.cos(wam_data.DH_ALPHA[i]), np.sin(wam_data.DH_ALPHA[i])
        a, d = wam_data.DH_A[i], wam_data.DH_D[i]
        ti = np.array(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0.0, sa, ca, d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        t = t @ ti
        out.append(t)
    return out


def com_positions(q: np.ndarray) -> np.ndarray:
    return np.array(
        [(t @ np.append(wam_data.LINK_COM[i], 1.0))[:3] for i, t in enumerate(dh_transforms(q))]
    )


def test_end_effector_at_zero_is_091_m_above_the_shoulder(wam: RobotModel) -> None:
    np.testing.assert_allclose(wam.forward_kinematics(np.zeros(7)), [0.0, 0.0, 0.91], atol=1e-12)


def test_end_effector_at_paper_start(wam: RobotModel) -> None:
    q0 = np.array([-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5])
    np.testing.assert_allclose(wam.forward_kinematics(q0), [-0.1164, 0.3936, 0.0521], atol=1e-4)


def test_kinematics_matches_independent_dh_chain(wam: RobotModel, rng: np.random.Generator) -> None:
    for q in random_configurations(wam, rng, 20):
        np.testing.assert_allclose(wam.kinematics(q).x, dh_transforms(q)[-1][:3, 3], atol=1e-12)
        # The joint axes are the z axes of DH frames 0..6.
        axes = np.column_stack([np.array([0, 0, 1.0])] + [t[:3, 2] for t in dh_transforms(q)[:-1]])
        np.testing.assert_allclose(wam.kinematics(q).axes, axes, atol=1e-12)


def test_jacobian_against_finite_differences(wam: RobotModel, rng: np.random.Generator) -> None:
    for q in random_configurations(wam, rng, 20):
        assert_gradient(wam.forward_kinematics, wam.jacobian(q), q, atol=1e-8)


def test_jacobian_hessian_against_finite_differences(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    for q in random_configurations(wam, rng, 10):
        hess = wam.jacobian_hessian(wam.kinematics(q))
        assert_gradient(wam.jacobian, hess, q, atol=1e-7)  # hess[i, j, k] = dJ_ij / dq_k
        # Along a motion, H qd is dJ/dt.
        qd = rng.normal(size=7)
        np.testing.assert_allclose(hess @ qd, wam.jacobian_derivative(q, qd), atol=1e-10)


def test_jacobian_time_derivative_against_finite_differences(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    for q in random_configurations(wam, rng, 10):
        qd = rng.normal(size=7)
        fd = directional_difference(wam.jacobian, q, qd)
        np.testing.assert_allclose(wam.jacobian_derivative(q, qd), fd, atol=1e-7)


def test_mass_matrix_symmetric_positive_definite_with_rotor_inertia(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    bare = wam7(rotor_inertia=False)
    for q in random_configurations(wam, rng, 20):
        mass = wam.mass_matrix(q)
        np.testing.assert_allclose(mass, mass.T, atol=1e-14)
        assert np.linalg.eigvalsh(mass).min() > 0.0
        np.testing.assert_allclose(
            mass - bare.mass_matrix(q), np.diag(wam_data.ROTOR_INERTIA), atol=1e-14
        )
    # design.md: with the rotor the wrist's M_77 is about 4e-4 kg m^2.
    assert wam.mass_matrix(np.zeros(7))[6, 6] == pytest.approx(3.96e-4, rel=0.01)


def test_mdot_minus_two_coriolis_is_skew(wam: RobotModel, rng: np.random.Generator) -> None:
    for q in random_configurations(wam, rng, 10):
        qd = rng.normal(size=7)
        mdot = directional_difference(wam.mass_matrix, q, qd)
        s = mdot - 2.0 * wam.coriolis_matrix(q, qd)
        np.testing.assert_allclose(s, -s.T, atol=1e-7)


def test_coriolis_matrix_reproduces_bias_forces(wam: RobotModel, rng: np.random.Generator) -> None:
    for q in random_configurations(wam, rng, 10):
        qd = rng.normal(size=7)
        np.testing.assert_allclose(
            wam.coriolis_matrix(q, qd) @ qd + wam.gravity(q), wam.bias(q, qd), atol=1e-10
        )


def test_gravity_against_jacobian_transpose_sum(wam: RobotModel, rng: np.random.Generator) -> None:
    """G = -sum_i J_ci^T m_i g with COM Jacobians from the independent DH chain."""
    masses = np.asarray(wam_data.LINK_MASS)
    for q in random_configurations(wam, rng, 10):
        jc = central_difference(com_positions, q)  # jc[i, :, k] = d p_ci / d q_k
        expected = np.array(
            [-(masses[:, None] * jc[..., k]) @ GRAVITY for k in range(7)]
        ).sum(axis=1)
        np.testing.assert_allclose(wam.gravity(q), expected, atol=1e-6)


def test_gravity_at_reference_poses(wam: RobotModel) -> None:
    """Values of the reference sheet (wam7_parameters.json, sanity_check)."""
    q0 = np.array([-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5])
    np.testing.assert_allclose(
        wam.gravity(q0), [0.0, 17.7224, 4.1954, -1.0011, -0.0041, -0.0092, 0.0], atol=1e-3
    )
    q = np.zeros(7)
    q[1] = np.pi / 2
    np.testing.assert_allclose(
        wam.gravity(q), [0.0, -27.9588, -0.0604, -5.056, -0.0624, -0.139, 0.0001], atol=1e-3
    )


def test_friction_and_forward_dynamics_are_consistent(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    for q in random_configurations(wam, rng, 5):
        qd, tau = rng.normal(size=7), rng.normal(size=7)
        np.testing.assert_allclose(wam.friction(qd), np.asarray(wam_data.VISCOUS_FRICTION) * qd)
        qdd = wam.forward_dynamics(q, qd, tau)
        residual = wam.mass_matrix(q) @ qdd + wam.bias(q, qd) + wam.friction(qd) - tau
        np.testing.assert_allclose(residual, 0.0, atol=1e-10)


def test_limits_are_table_iv_with_rows_put_right(wam: RobotModel) -> None:
    np.testing.assert_allclose(wam.lower, [-2.6, -2.0, -2.8, -0.9, -4.8, -1.6, -2.2])
    np.testing.assert_allclose(wam.upper, [2.6, 2.0, 2.8, 3.1, 1.3, 1.6, 2.2])


@pytest.mark.parametrize(
    ("q", "message"),
    [
        ([np.nan, 0, 0, 0, 0, 0, 0], "NaN"),
        ([-2.7, 0, 0, 0, 0, 0, 0], "q0[1] = -2.7000 rad is outside"),
        ([0, 0, 0], "7 entries"),
    ],
)
def test_check_configuration_rejects_bad_input(
    wam: RobotModel, q: list[float], message: str
) -> None:
    with pytest.raises(SelfmotionError, match=message.replace("[", r"\[").replace("]", r"\]")):
        wam.check_configuration(q, "q0")


def test_unknown_end_effector_frame_is_an_error() -> None:
    with pytest.raises(SelfmotionError, match="no frame named 'tool'"):
        RobotModel(wam7().model, ee_frame="tool")
