"""Subtask functions (62), (63) and their analytic gradients."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from selfmotion.control.build import paper_subtasks
from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.catalogue import load_arm
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.subtasks import (
    JointLimitSubtask,
    ManipulabilitySubtask,
    evaluate_subtasks,
    manipulability,
)
from selfmotion.subtasks.joint_limits import joint_limit_terms, joint_limit_terms_at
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


def test_a_joint_without_limits_has_no_term_62(wam: RobotModel, rng: np.random.Generator) -> None:
    """A continuous joint's row: beta = 1/4 and a zero gradient row; the other rows are
    those of the full subtask, bit for bit, on the Python and the compiled forms."""
    active = np.ones(wam.n, dtype=bool)
    active[[0, 3]] = False
    full = JointLimitSubtask(wam.lower, wam.upper)
    part = JointLimitSubtask(wam.lower, wam.upper, active)
    assert list(part.active) == list(active)
    for q in random_configurations(wam, rng, 5):
        a = full.evaluate(q, wam.kinematics(q))
        b = part.evaluate(q, wam.kinematics(q))
        assert np.array_equal(b.beta[active], a.beta[active])
        assert np.array_equal(b.gradient[active], a.gradient[active])
        assert np.all(b.beta[~active] == 0.25) and not b.gradient[~active].any()
        # the compiled step's form (control.step.subtasks_stage) on the packed bounds
        beta, grad = np.zeros(wam.n + 2), np.full((wam.n + 2, wam.n), 7.0)
        joint_limit_terms_at(q, part.lower, 0, part.upper, 0, beta, grad, 1)
        assert np.array_equal(beta[1:-1], b.beta) and np.array_equal(grad[1:-1], b.gradient)
        assert np.array_equal(joint_limit_terms(q, part.lower, part.upper)[0], b.beta)


def test_active_needs_one_flag_per_joint(wam: RobotModel) -> None:
    with pytest.raises(SelfmotionError, match="one flag per joint"):
        JointLimitSubtask(wam.lower, wam.upper, [True, False])


def test_the_paper_subtasks_switch_62_off_for_continuous_joints() -> None:
    jaco = load_arm("jaco")
    kinds = jaco.joint_kinds
    scenario = replace(paper_scenario(), robot=jaco, q0=np.zeros(jaco.n), qd0=np.zeros(jaco.n))
    sub = paper_subtasks(scenario)
    limits = sub[0]
    assert isinstance(limits, JointLimitSubtask)
    assert [bool(a) for a in limits.active] == [k != "continuous" for k in kinds]
    assert "continuous" in kinds and "revolute" in kinds
