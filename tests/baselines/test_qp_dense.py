"""core.qp_dense.qp_dense (the Goldfarb-Idnani solver of safe_qp's kernel) against
daqp through qpsolvers, and against the KKT conditions checked here in numpy.

Random problems min 1/2 x^T H x + f^T x s.t. lb <= x <= ub, G x <= h (n =
1..10, up to 2 n + 20 constraints), in three families of H (random SPD; J^T J
+ 1e-6 I with J 3 x n, safe_qp's own structure; a spectrum over 1e-4..1e2),
and degenerate ones: duplicate and parallel rows, a constraint active at the
optimum with a zero multiplier, lb_i = ub_i, infinite bounds, infeasible boxes
and contradictory rows. The multipliers the solver returns make a KKT
certificate (for a convex QP, KKT with lam >= 0 is optimality), so each
solution is checked by it independently of the solver's own arithmetic.
"""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from selfmotion.core.qp_dense import (
    QP_INFEASIBLE,
    QP_INVALID,
    QP_MAX_ITER,
    QP_SOLVED,
    max_iterations,
    qp_dense,
    qp_dense_scratch,
)
from tests.alloc import allocations_per_call

COUNT = 1500


def hessian(rng: np.random.Generator, n: int, family: int) -> np.ndarray:
    if family == 0:
        a = rng.normal(size=(n, n))
        return a @ a.T + 1e-3 * np.eye(n)
    if family == 1:
        j = rng.normal(size=(3, n))
        return j.T @ j + 1e-6 * np.eye(n)
    qm, _ = np.linalg.qr(rng.normal(size=(n, n)))
    h = qm @ np.diag(10.0 ** rng.uniform(-4, 2, n)) @ qm.T
    return 0.5 * (h + h.T)


def random_problem(rng: np.random.Generator, k: int):
    """(H, f, lb, ub, G, h): a box around a random centre and rows through points near it."""
    n = int(rng.integers(1, 11))
    h = hessian(rng, n, k % 3)
    f = rng.normal(size=n) * 10.0 ** rng.uniform(-2, 1)
    centre = 0.1 * rng.normal(size=n)
    half = rng.uniform(0.0, 0.3, n)
    half[rng.uniform(size=n) < 0.05] = 0.0  # some lb_i = ub_i
    mg = int(rng.integers(0, 2 * n + 21 - 2 * n)) if k % 4 else 0
    g = rng.normal(size=(mg, n))
    rhs = g @ centre + rng.uniform(-0.05, 0.2, mg)  # mostly feasible, some not
    return h, f, centre - half, centre + half, g, rhs


def solve(h, f, lb, ub, g, rhs, max_iter=None):
    n = f.size
    x = np.zeros(n)
    lam = np.zeros(2 * n + rhs.size)
    ws = np.full(qp_dense_scratch(n), np.nan)  # contents undefined on entry
    cap = max_iterations(n, 2 * n + rhs.size) if max_iter is None else max_iter
    status, iters = qp_dense(
        np.ascontiguousarray(h),
        f,
        lb,
        ub,
        np.ascontiguousarray(g.reshape(-1, n)),
        rhs,
        x,
        lam,
        ws,
        cap,
    )
    return status, iters, x, lam


def kkt_residual(h, f, lb, ub, g, rhs, x, lam) -> float:
    """The largest violation of the KKT conditions, scaled: feasibility, lam >= 0,
    stationarity H x + f + A^T lam = 0 and complementarity lam_i s_i = 0."""
    n = x.size
    a = np.vstack([-np.eye(n), np.eye(n), g.reshape(-1, n)])
    b = np.concatenate([-lb, ub, rhs])
    finite = np.isfinite(b)
    slack = np.where(finite, b - a @ x, 0.0)
    size = max(1.0, float(np.max(np.abs(x))))
    scale = float(np.max(np.abs(f)) + np.max(np.abs(h)) * size + np.max(np.abs(a @ a.T)) ** 0.5)
    lscale = max(1.0, float(np.max(np.abs(lam))))
    stat = h @ x + f + a.T @ lam
    worst = max(0.0, -float(np.min(slack))) / size
    worst = max(worst, -float(np.min(lam)) / lscale)
    worst = max(worst, float(np.max(np.abs(stat))) / (scale * lscale))
    worst = max(worst, float(np.max(np.abs(lam * slack))) / (lscale * size))
    assert np.all(lam[~finite] == 0.0)  # an infinite bound never binds
    return worst


def daqp(h, f, lb, ub, g, rhs):
    rows = rhs.size > 0
    return qpsolvers.solve_qp(
        h, f, G=g if rows else None, h=rhs if rows else None, lb=lb, ub=ub, solver="daqp"
    )


def test_qp_dense_matches_daqp_and_kkt_on_random_problems():
    rng = np.random.default_rng(22)
    solved = infeasible = 0
    iters = []
    for k in range(COUNT):
        h, f, lb, ub, g, rhs = random_problem(rng, k)
        status, it, x, lam = solve(h, f, lb, ub, g, rhs)
        ref = daqp(h, f, lb, ub, g, rhs)
        if ref is None:
            assert status == QP_INFEASIBLE, k
            infeasible += 1
            continue
        assert status == QP_SOLVED, k
        solved += 1
        iters.append(it)
        assert kkt_residual(h, f, lb, ub, g, rhs, x, lam) <= 1e-10, k
        # daqp stops at its own tolerances (primal 1e-6 by default): agree to 1e-6
        err = np.max(np.abs(x - ref)) / max(1.0, np.max(np.abs(ref)))
        assert err <= 1e-6, (k, err)
    assert solved > COUNT // 3 and infeasible > COUNT // 10  # both kinds were exercised
    assert max(iters) <= 60


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 10),
    mg=st.integers(0, 20),
    family=st.integers(0, 2),
    duplicate=st.booleans(),
)
def test_qp_dense_kkt_or_a_certified_infeasibility(seed, n, mg, family, duplicate):
    """Any problem: SOLVED with a KKT certificate exactly when daqp solves it; duplicated
    rows (copied, and copied scaled by 3) change neither the answer nor the status."""
    rng = np.random.default_rng(seed)
    h = hessian(rng, n, family)
    f = rng.normal(size=n)
    centre = 0.2 * rng.normal(size=n)
    half = rng.uniform(0.0, 0.5, n)
    g = rng.normal(size=(mg, n))
    rhs = g @ centre + rng.uniform(-0.1, 0.3, mg)
    if duplicate and mg:
        g = np.vstack([g, g, 3.0 * g])
        rhs = np.concatenate([rhs, rhs, 3.0 * rhs])
    lb, ub = centre - half, centre + half
    status, _, x, lam = solve(h, f, lb, ub, g, rhs)
    ref = daqp(h, f, lb, ub, g, rhs)
    assert status in (QP_SOLVED, QP_INFEASIBLE)
    assert (status == QP_SOLVED) == (ref is not None)
    if status == QP_SOLVED:
        assert kkt_residual(h, f, lb, ub, g, rhs, x, lam) <= 1e-10
        assert np.max(np.abs(x - ref)) <= 1e-6 * max(1.0, np.max(np.abs(ref)))


def _spd(n: int, seed: int = 0) -> np.ndarray:
    a = np.random.default_rng(seed).normal(size=(n, n))
    return a @ a.T + 0.1 * np.eye(n)


def test_unconstrained_is_the_newton_step_in_zero_iterations():
    h = _spd(7)
    f = np.arange(7.0) - 3.0
    status, iters, x, lam = solve(
        h, f, np.full(7, -np.inf), np.full(7, np.inf), np.zeros((0, 7)), np.zeros(0)
    )
    assert (status, iters) == (QP_SOLVED, 0)
    np.testing.assert_allclose(x, np.linalg.solve(h, -f), rtol=1e-12)
    assert not np.any(lam)


def test_a_row_through_the_optimum_is_met_with_zero_multiplier():
    """Weakly active: the unconstrained minimum lies on the row; no step, lam = 0."""
    h = _spd(5, 1)
    f = np.ones(5)
    xstar = np.linalg.solve(h, -f)
    g = np.vstack([np.ones(5), -np.ones(5)])
    rhs = g @ xstar  # both rows pass through x*: the optimum is on a "hyperplane pair"
    status, _, x, lam = solve(h, f, xstar - 1.0, xstar + 1.0, g, rhs)
    assert status == QP_SOLVED
    np.testing.assert_allclose(x, xstar, rtol=1e-12, atol=1e-14)
    assert np.all(np.abs(lam) <= 1e-12)
    # a bound exactly at x* too
    lb = xstar.copy()
    status, _, x, lam = solve(h, f, lb, xstar + 1.0, g, rhs)
    assert status == QP_SOLVED and kkt_residual(h, f, lb, xstar + 1.0, g, rhs, x, lam) <= 1e-12


def test_equal_bounds_and_duplicate_and_parallel_rows():
    h = _spd(6, 2)
    f = -10.0 * np.ones(6)
    lb = np.full(6, -1.0)
    ub = np.full(6, 1.0)
    lb[2] = ub[2] = 0.3  # a fixed variable
    row = np.array([1.0, 2.0, 0.0, -1.0, 0.5, 1.0])
    g = np.vstack([row, row, 2.0 * row, 0.5 * row])
    rhs = np.array([0.2, 0.2, 0.4, 0.1])  # all the same half-space
    status, _, x, lam = solve(h, f, lb, ub, g, rhs)
    assert status == QP_SOLVED
    assert x[2] == pytest.approx(0.3, abs=1e-15)
    assert kkt_residual(h, f, lb, ub, g, rhs, x, lam) <= 1e-12
    ref = daqp(h, f, lb, ub, g, rhs)
    np.testing.assert_allclose(x, ref, atol=1e-6)
    # the half-space is active and carried by exactly one copy
    assert row @ x == pytest.approx(0.2, abs=1e-12)
    assert np.count_nonzero(lam[12:]) == 1


@pytest.mark.parametrize(
    "case",
    ["box", "rows", "zero_row", "row_against_box"],
)
def test_infeasible_problems_are_reported(case):
    n = 4
    h = _spd(n, 3)
    f = np.ones(n)
    lb, ub = np.full(n, -1.0), np.full(n, 1.0)
    g, rhs = np.zeros((0, n)), np.zeros(0)
    if case == "box":
        lb[1] = ub[1] + 1e-3
    elif case == "rows":  # x_0 + x_1 <= -0.5 and x_0 + x_1 >= 0.5
        g = np.array([[1.0, 1.0, 0.0, 0.0], [-1.0, -1.0, 0.0, 0.0]])
        rhs = np.array([-0.5, -0.5])
    elif case == "zero_row":  # 0 x <= -1
        g, rhs = np.zeros((1, n)), np.array([-1.0])
    else:  # sum x >= 5 in the unit box
        g, rhs = -np.ones((1, n)), np.array([-5.0])
    status, _, _, _ = solve(h, f, lb, ub, g, rhs)
    assert status == QP_INFEASIBLE
    assert daqp(h, f, lb, ub, g, rhs) is None


def test_a_box_empty_by_less_than_daqps_tolerance_is_infeasible_here():
    """daqp accepts lb_1 = ub_1 + 1e-6 (its primal tolerance) and returns x_1 at a
    bound; qp_dense reports it infeasible (FEAS_TOL 1e-10): the one place where the
    two may give a different status (docs/safe_qp_compiled.md)."""
    h = _spd(4, 3)
    lb, ub = np.full(4, -1.0), np.full(4, 1.0)
    lb[1] = ub[1] + 1e-6
    assert solve(h, np.ones(4), lb, ub, np.zeros((0, 4)), np.zeros(0))[0] == QP_INFEASIBLE
    assert daqp(h, np.ones(4), lb, ub, np.zeros((0, 4)), np.zeros(0)) is not None
    lb[1] = ub[1] + 1e-11  # within FEAS_TOL: solved, x_1 on the two bounds to 1e-11
    status, _, x, _ = solve(h, np.ones(4), lb, ub, np.zeros((0, 4)), np.zeros(0))
    assert status == QP_SOLVED and abs(x[1] - ub[1]) <= 2e-11


def test_a_zero_row_that_holds_is_ignored():
    h = _spd(3, 4)
    box = (np.full(3, -1.0), np.full(3, 1.0))
    status, _, x, lam = solve(h, np.ones(3), *box, np.zeros((1, 3)), np.array([0.0]))
    assert status == QP_SOLVED and lam[-1] == 0.0
    # the same x as without the row
    np.testing.assert_array_equal(x, solve(h, np.ones(3), *box, np.zeros((0, 3)), np.zeros(0))[2])


def test_iteration_cap_and_invalid_input_end_with_a_status():
    h = _spd(6, 5)
    f = 100.0 * np.ones(6)  # the minimum is far outside the box: many bounds to add
    lb, ub = np.full(6, -0.1), np.full(6, 0.1)
    g, rhs = np.zeros((0, 6)), np.zeros(0)
    status, iters, _, _ = solve(h, f, lb, ub, g, rhs)
    assert status == QP_SOLVED and iters >= 3
    assert solve(h, f, lb, ub, g, rhs, max_iter=2)[:2] == (QP_MAX_ITER, 2)
    bad = h.copy()
    bad[0, 0] = np.nan
    assert solve(bad, f, lb, ub, g, rhs)[0] == QP_INVALID
    lb_nan = lb.copy()
    lb_nan[0] = np.nan
    assert solve(h, f, lb_nan, ub, g, rhs)[0] == QP_INVALID
    assert solve(-np.eye(6), f, lb, ub, g, rhs)[0] == QP_INVALID  # not positive definite


def test_qp_dense_allocates_nothing():
    rng = np.random.default_rng(9)
    h, f, lb, ub, g, rhs = random_problem(rng, 1)
    n = f.size
    args = (
        h,
        f,
        lb,
        ub,
        g,
        rhs,
        np.zeros(n),
        np.zeros(2 * n + rhs.size),
        np.zeros(qp_dense_scratch(n)),
        100,
    )
    assert allocations_per_call(qp_dense, *args) == 0
