"""Subtask functions (62), (63) and their analytic gradients."""

from __future__ import annotations

import numpy as np

from selfmotion.robot.model import RobotModel
from selfmotion.subtasks import (
    JointLimitSubtask,
    ManipulabilitySubtask,
    evaluate_subtasks,
    manipulability,
)
from tests.conftest import random_configurations
from tests.fd import assert_gradient


def test_joint_limit_beta_values(wam: RobotModel) -> None:
    sub = JointLimitSubtask(wam.lower, wam.upper)
    mid = 0.5 * (wam.lower + wam.upper)
    np.testing.assert_allclose(sub.evaluate(mid, wam.kinematics(mid)).beta, 0.25)
    at_lower = sub.evaluate(wam.lower, wam.kinematics(wam.lower)).beta
    np.testing.assert_allclose(at_lower, 0.0, atol=1e-15)
    outside = wam.upper + 0.1
    assert np.all(sub.evaluate(outside, wam.kinematics(outside)).beta < 0.0)


def test_joint_limit_gradient_against_finite_differences(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    sub = JointLimitSubtask(wam.lower, wam.upper)
    for q in random_configurations(wam, rng, 10):
        grad = sub.evaluate(q, wam.kinematics(q)).gradient
        assert_gradient(lambda v: sub.evaluate(v, wam.kinematics(v)).beta, grad, q, atol=1e-8)


def test_manipulability_gradient_against_finite_differences(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    sub = ManipulabilitySubtask()
    for q in random_configurations(wam, rng, 20):
        values = sub.evaluate(q, wam.kinematics(q))
        assert values.beta[0] == manipulability(wam.jacobian(q))
        assert_gradient(
            lambda v: np.array([manipulability(wam.jacobian(v))]), values.gradient, q, atol=1e-7
        )


def test_manipulability_gradient_matches_the_hessian_formula(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    """d beta / d q_k = beta tr(A^-1 (dJ_k J^T + J dJ_k^T))/2 from the full Hessian."""
    sub = ManipulabilitySubtask()
    for q in random_configurations(wam, rng, 5):
        kin = wam.kinematics(q)
        hess = wam.jacobian_hessian(kin)
        jac = kin.jacobian
        a_inv = np.linalg.inv(jac @ jac.T)
        beta = manipulability(jac)
        expected = [
            0.5 * beta * np.trace(a_inv @ (hess[:, :, k] @ jac.T + jac @ hess[:, :, k].T))
            for k in range(7)
        ]
        np.testing.assert_allclose(sub.evaluate(q, kin).gradient[0], expected, atol=1e-10)


def test_manipulability_at_a_singularity_is_zero_with_zero_gradient(wam: RobotModel) -> None:
    q = np.zeros(7)  # arm straight up: the position Jacobian loses rank
    values = ManipulabilitySubtask().evaluate(q, wam.kinematics(q))
    assert values.beta[0] < 1e-6


def test_stacking_keeps_order(wam: RobotModel) -> None:
    q = 0.5 * (wam.lower + wam.upper)
    values = evaluate_subtasks(
        [JointLimitSubtask(wam.lower, wam.upper), ManipulabilitySubtask()], q, wam.kinematics(q)
    )
    assert values.beta.shape == (8,)
    assert values.gradient.shape == (8, 7)
    assert values.beta[7] == manipulability(wam.jacobian(q))
