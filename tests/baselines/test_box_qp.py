"""core.box_qp.box_qp (the QP resolver's solver) against daqp through qpsolvers.

1,200 random problems min 1/2 x^T H x + f^T x s.t. lb <= x <= ub, n = 1..10,
in three families of H (random SPD; J^T J + 1e-6 I with J 3 x n, the QP
resolver's own structure; a spectrum spread over 1e-4..1e2), with boxes that
make many bounds active and some with lb_i = ub_i. The solution must agree
with daqp's to 1e-9 of max(1, |x|) and satisfy the KKT conditions directly.
benchmarks/bench_box_qp.py times both on the same problems.
"""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from selfmotion.core.box_qp import box_qp
from selfmotion.core.status import INVALID_STATE, OK
from selfmotion.core.workspace import workspace
from tests.alloc import allocations_per_call

COUNT = 1200
MAX_ITER = 110


def random_problem(rng: np.random.Generator, k: int):
    """(H, f, lb, ub) of problem family k % 3."""
    n = int(rng.integers(1, 11))
    family = k % 3
    if family == 0:
        a = rng.normal(size=(n, n))
        h = a @ a.T + 1e-3 * np.eye(n)
    elif family == 1:
        j = rng.normal(size=(3, n))
        h = j.T @ j + 1e-6 * np.eye(n)
    else:
        qm, _ = np.linalg.qr(rng.normal(size=(n, n)))
        h = qm @ np.diag(10.0 ** rng.uniform(-4, 2, n)) @ qm.T
        h = 0.5 * (h + h.T)
    f = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 1)
    centre = 0.1 * rng.normal(size=n)
    half = rng.uniform(0.0, 0.2, n)
    half[rng.uniform(size=n) < 0.05] = 0.0  # some lb_i = ub_i
    return h, f, centre - half, centre + half


def kkt_residual(h, f, lb, ub, x) -> float:
    """Largest violation of feasibility and of the sign conditions on g = H x + f, scaled.

    A variable within 1e-9 max(1, |x|) of a bound counts as at that bound
    (a tolerance for solvers that meet bounds only to their tolerance);
    g is scaled by |f| + |H| max(1, |x|).
    """
    g = h @ x + f
    size = max(1.0, np.max(np.abs(x)))
    scale = np.max(np.abs(f)) + np.max(np.abs(h)) * size
    worst = max(np.max(lb - x), np.max(x - ub), 0.0) / size
    at_lb = x <= lb + 1e-9 * size
    at_ub = x >= ub - 1e-9 * size
    free = ~at_lb & ~at_ub
    worst = max(worst, np.max(np.abs(g[free]), initial=0.0) / scale)
    worst = max(worst, np.max(-g[at_lb & ~at_ub], initial=0.0) / scale)
    worst = max(worst, np.max(g[at_ub & ~at_lb], initial=0.0) / scale)
    return float(worst)


def solve(h, f, lb, ub, warm_state=None):
    n = f.size
    x = np.zeros(n)
    state = np.zeros(n) if warm_state is None else warm_state.copy()
    status, iters = box_qp(
        h, f, lb, ub, x, state, warm_state is not None, workspace(n, 0), MAX_ITER
    )
    return status, iters, x, state


def test_box_qp_matches_daqp_and_kkt():
    rng = np.random.default_rng(7)
    iters = []
    active = 0
    for k in range(COUNT):
        h, f, lb, ub = random_problem(rng, k)
        status, it, x, state = solve(h, f, lb, ub)
        assert status == OK, k
        iters.append(it)
        active += int(np.count_nonzero(state))
        ref = qpsolvers.solve_qp(h, f, lb=lb, ub=ub, solver="daqp")
        assert ref is not None
        err = np.max(np.abs(x - ref)) / max(1.0, np.max(np.abs(ref)))
        assert err <= 1e-9, (k, err)
        assert kkt_residual(h, f, lb, ub, x) <= 1e-12, k
        assert np.all(x >= lb) and np.all(x <= ub)  # exactly feasible
        # warm start from the optimal active set: the same x, in one iteration
        s2, it2, x2, _ = solve(h, f, lb, ub, state)
        assert s2 == OK and it2 == 1
        np.testing.assert_array_equal(x2, x)
    assert active > COUNT  # many bounds were active
    assert max(iters) <= 25


def test_box_qp_reports_an_infeasible_box_before_solving():
    rng = np.random.default_rng(8)
    h, f, lb, ub = random_problem(rng, 0)
    lb, ub = lb.copy(), ub.copy()
    lb[-1] = ub[-1] + 1e-9
    status, iters, x, _ = solve(h, f, lb, ub)
    assert (status, iters) == (INVALID_STATE, 0)
    np.testing.assert_array_equal(x, 0.0)
    lb[-1] = np.nan
    assert solve(h, f, lb, ub)[0] == INVALID_STATE


def test_box_qp_allocates_nothing():
    rng = np.random.default_rng(9)
    h, f, lb, ub = random_problem(rng, 1)
    n = f.size
    args = (h, f, lb, ub, np.zeros(n), np.zeros(n), False, workspace(n, 0), MAX_ITER)
    assert allocations_per_call(box_qp, *args) == 0


@pytest.mark.parametrize("n", [1, 7])
def test_box_qp_unconstrained_is_the_newton_step(n):
    rng = np.random.default_rng(n)
    a = rng.normal(size=(n, n))
    h = a @ a.T + np.eye(n)
    f = rng.normal(size=n)
    status, iters, x, state = solve(h, f, np.full(n, -1e9), np.full(n, 1e9))
    assert (status, iters) == (OK, 1) and not np.any(state)
    np.testing.assert_allclose(x, np.linalg.solve(h, -f), rtol=1e-12, atol=1e-14)
