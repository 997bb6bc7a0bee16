"""APF signals (22), (27), the subtask input (26)/(45) and e_N (20)."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.pinv import weighted_pinv
from selfmotion.robot.model import RobotModel
from selfmotion.subtasks import JointLimitSubtask, ManipulabilitySubtask, evaluate_subtasks
from selfmotion.subtasks.apf import (
    apf_jacobians,
    auxiliary_signals,
    null_space_velocity_error,
    subtask_input,
)
from tests.conftest import random_configurations
from tests.fd import assert_gradient

KS = 5.0


def subtasks(wam: RobotModel) -> list:
    return [JointLimitSubtask(wam.lower, wam.upper), ManipulabilitySubtask()]


def test_apf_jacobian_27_against_finite_differences(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    subs = subtasks(wam)

    def y_of(q: np.ndarray) -> np.ndarray:
        return auxiliary_signals(evaluate_subtasks(subs, q, wam.kinematics(q)).beta, KS)

    for q in random_configurations(wam, rng, 5):
        values = evaluate_subtasks(subs, q, wam.kinematics(q))
        js = apf_jacobians(y_of(q), values.gradient, KS)
        assert_gradient(y_of, js, q, atol=1e-7)


def test_subtask_input_equals_the_sum_over_subtasks(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    """(45): g = -ks sum_i [J_si N]^T y_i, written as a loop; Sec. 5.1: N J_si^T y_i."""
    subs = subtasks(wam)
    for q in random_configurations(wam, rng, 5):
        values = evaluate_subtasks(subs, q, wam.kinematics(q))
        y = auxiliary_signals(values.beta, KS)
        js = apf_jacobians(y, values.gradient, KS)
        n_ = weighted_pinv(wam.jacobian(q), np.exp(rng.normal(size=7))).projector
        loop45 = -KS * sum((js[i] @ n_) * y[i] for i in range(y.size))
        loop51 = -KS * sum((n_ @ js[i]) * y[i] for i in range(y.size))
        np.testing.assert_allclose(subtask_input(y, js, n_, KS, "eq45"), loop45, atol=1e-12)
        np.testing.assert_allclose(subtask_input(y, js, n_, KS, "sec51"), loop51, atol=1e-12)


def test_with_identity_weights_g_is_the_gradient_form_28(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    subs = subtasks(wam)
    for q in random_configurations(wam, rng, 5):
        values = evaluate_subtasks(subs, q, wam.kinematics(q))
        y = auxiliary_signals(values.beta, KS)
        js = apf_jacobians(y, values.gradient, KS)
        n_ = weighted_pinv(wam.jacobian(q), np.ones(7)).projector
        form28 = n_ @ (values.gradient.T @ (KS**2 * y**2))
        np.testing.assert_allclose(subtask_input(y, js, n_, KS, "eq45"), form28, atol=1e-12)
        np.testing.assert_allclose(subtask_input(y, js, n_, KS, "sec51"), form28, atol=1e-12)


def test_eq45_makes_the_lyapunov_term_of_51_non_positive(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    """y^T JJ N g = -ks |N^T JJ^T y|^2 <= 0 for any W with (45)."""
    subs = subtasks(wam)
    for q in random_configurations(wam, rng, 20):
        values = evaluate_subtasks(subs, q, wam.kinematics(q))
        y = auxiliary_signals(values.beta, KS)
        js = apf_jacobians(y, values.gradient, KS)
        n_ = weighted_pinv(wam.jacobian(q), np.exp(rng.normal(scale=1.5, size=7))).projector
        g = subtask_input(y, js, n_, KS, "eq45")
        assert y @ js @ n_ @ g <= 1e-12


def test_null_space_error_is_the_projected_velocity_error(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    q = random_configurations(wam, rng, 1)[0]
    pw = weighted_pinv(wam.jacobian(q), np.exp(rng.normal(size=7)))
    g, qd = rng.normal(size=7), rng.normal(size=7)
    e_n = null_space_velocity_error(pw.projector, g, qd)
    np.testing.assert_allclose(e_n, pw.projector @ g - pw.projector @ qd, atol=1e-14)
    # (38): with r = J_w+ v - qd + N g, N r = e_N for any v.
    r = pw.pinv @ rng.normal(size=3) - qd + pw.projector @ g
    np.testing.assert_allclose(pw.projector @ r, e_n, atol=1e-12)


def test_unknown_projection_is_rejected() -> None:
    with pytest.raises(SelfmotionError, match="unknown projection"):
        subtask_input(np.ones(1), np.ones((1, 7)), np.eye(7), KS, "other")  # type: ignore[arg-type]
