"""Weighted pseudo-inverse (6): the identities that hold for any W > 0, and W = I."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.pinv import SingularJacobianError, weighted_pinv
from selfmotion.robot.model import RobotModel
from tests.conftest import random_configurations


def cases(wam: RobotModel, rng: np.random.Generator, count: int = 25):
    for q in random_configurations(wam, rng, count):
        yield wam.jacobian(q), np.exp(rng.uniform(-2.0, 2.0, size=7))


def test_identities_of_the_weighted_pseudo_inverse(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    for jac, w in cases(wam, rng):
        pw = weighted_pinv(jac, w)
        jp, n_ = pw.pinv, pw.projector
        np.testing.assert_allclose(jac @ jp, np.eye(3), atol=1e-10)  # (8)
        np.testing.assert_allclose(jac @ jp @ jac, jac, atol=1e-10)  # (9)
        np.testing.assert_allclose(jp @ jac @ jp, jp, atol=1e-9)  # (9)
        np.testing.assert_allclose(n_ @ n_, n_, atol=1e-10)  # (11)
        np.testing.assert_allclose(jac @ n_, 0.0, atol=1e-10)  # (12)
        np.testing.assert_allclose(n_ @ jp, 0.0, atol=1e-10)  # (14)
        wn = np.diag(w) @ n_
        np.testing.assert_allclose(wn, wn.T, atol=1e-9)  # W N symmetric


def test_symmetry_properties_10_and_13_fail_for_non_uniform_weights(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    """The paper's (10) and (13) need W = I: a non-uniform W breaks them."""
    jac, _ = next(cases(wam, rng))
    w = np.array([1.0, 5.0, 0.2, 1.0, 3.0, 0.5, 1.0])
    n_ = weighted_pinv(jac, w).projector
    assert np.abs(n_ - n_.T).max() > 1e-3


def test_identity_weights_give_the_moore_penrose_inverse(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    for jac, _ in cases(wam, rng, 10):
        pw = weighted_pinv(jac, np.ones(7))
        np.testing.assert_allclose(pw.pinv, np.linalg.pinv(jac), atol=1e-10)
        np.testing.assert_allclose(pw.projector, pw.projector.T, atol=1e-12)  # (13)
        jpj = pw.pinv @ jac
        np.testing.assert_allclose(jpj, jpj.T, atol=1e-12)  # (10)


def _slsqp_least_norm(jac: np.ndarray, w: np.ndarray, xd: np.ndarray):
    return scipy.optimize.minimize(
        lambda v: 0.5 * v @ (w * v),
        np.zeros(7),
        jac=lambda v: w * v,
        constraints=[{"type": "eq", "fun": lambda v: jac @ v - xd, "jac": lambda v: jac}],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )


def test_pinv_solves_the_weighted_least_norm_problem_7(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    """Compare with scipy's SLSQP on min 1/2 qd^T W qd s.t. J qd = xd."""
    for jac, w in cases(wam, rng, 5):
        xd = rng.normal(size=3)
        sol = _slsqp_least_norm(jac, w, xd)
        np.testing.assert_allclose(weighted_pinv(jac, w).pinv @ xd, sol.x, atol=1e-6)


def test_uniform_scaling_of_w_leaves_pinv_and_projector_unchanged(
    wam: RobotModel, rng: np.random.Generator
) -> None:
    for jac, w in cases(wam, rng, 5):
        a, b = weighted_pinv(jac, w), weighted_pinv(jac, 3.7 * w)
        np.testing.assert_allclose(a.pinv, b.pinv, atol=1e-12)
        np.testing.assert_allclose(a.projector, b.projector, atol=1e-12)


def test_singular_jacobian_is_reported() -> None:
    jac = np.zeros((3, 7))
    jac[0, 0] = 1.0
    jac[1, 1] = 1.0  # rank 2
    with pytest.raises(SingularJacobianError, match="singular"):
        weighted_pinv(jac, np.ones(7))


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan])
def test_non_positive_weights_are_rejected(bad: float) -> None:
    w = np.ones(7)
    w[2] = bad
    with pytest.raises(SelfmotionError, match="positive"):
        weighted_pinv(np.eye(3, 7), w)


def test_null_apply_equals_the_formed_projector(rng: np.random.Generator) -> None:
    """core.pinv.null_apply_at (N x and N^T x without forming N, the compiled APF's
    loop path) against N = I - J_w+ J formed by weighted_pinv_at, on random J, W, x."""
    from selfmotion.core import pinv as wp

    for _ in range(50):
        jac = rng.normal(size=(3, 7))
        w = np.exp(rng.normal(size=7))
        x = rng.normal(size=7)
        pinv = np.empty(21)
        proj = np.empty(49)
        ws = np.empty(64)
        assert wp.weighted_pinv_at(jac, w, pinv, 0, proj, 0, ws, 0)
        only = np.empty(21)
        assert wp.weighted_pinv_only_at(jac, w, only, 0, ws, 0)
        np.testing.assert_array_equal(only, pinv)
        n_ = proj.reshape(7, 7)
        for transpose, ref in ((False, n_ @ x), (True, n_.T @ x)):
            out = np.empty(7)
            wp.null_apply_at(jac, pinv, 0, x, 0, out, 0, transpose)
            np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12 * (1 + np.abs(x).max()))
            inplace = x.copy()  # out may be x
            wp.null_apply_at(jac, pinv, 0, inplace, 0, inplace, 0, transpose)
            np.testing.assert_array_equal(inplace, out)
