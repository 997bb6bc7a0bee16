"""uDEAS: encoding, determinism, budget, and accuracy on standard functions."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from fractions import Fraction

import numpy as np
import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.tune.functions import SPHERE_CENTRE, rastrigin, rosenbrock, sphere
from selfmotion.tune.udeas import UdeasSettings, candidate_key, decode, minimize


def batch(f: Callable[[FloatArray], float], log: list[FloatArray] | None = None):
    def run(xs: Sequence[FloatArray]) -> list[float]:
        if log is not None:
            log.extend(np.array(x) for x in xs)
        return [f(x) for x in xs]

    return run


def test_children_bracket_parent_and_bounds_are_reached() -> None:
    lb, ub = np.array([-1.0]), np.array([3.0])
    for m in range(1, 8):
        for n in range(1 << m):
            parent = decode(((n,), (m,)), lb, ub)[0]
            low = decode(((2 * n,), (m + 1,)), lb, ub)[0]
            high = decode(((2 * n + 1,), (m + 1,)), lb, ub)[0]
            assert low <= parent <= high
            assert low < high
        assert decode(((0,), (m,)), lb, ub)[0] == lb[0]
        assert decode((((1 << m) - 1,), (m,)), lb, ub)[0] == ub[0]


def test_key_is_the_exact_value() -> None:
    # 1/3 == 5/15: the same point at lengths 2 and 4 is one candidate.
    assert candidate_key(((1,), (2,))) == candidate_key(((5,), (4,)))
    assert candidate_key(((1,), (2,))) != candidate_key(((6,), (4,)))
    for (n, d) in candidate_key(((12, 7), (5, 3))):
        assert Fraction(n, d).denominator == d


def test_same_seed_same_result_and_concurrency_does_not_matter() -> None:
    lb, ub = np.full(3, -2.0), np.full(3, 2.0)
    s = UdeasSettings(restarts=4, max_length=10, seed=7)
    a = minimize(batch(rosenbrock), lb, ub, s)
    b = minimize(batch(rosenbrock), lb, ub, s)
    c = minimize(batch(rosenbrock), lb, ub, UdeasSettings(restarts=4, max_length=10, seed=7,
                                                          concurrent_restarts=1))
    assert np.array_equal(a.x, b.x) and a.f == b.f and a.evaluations == b.evaluations
    assert np.array_equal(a.x, c.x) and a.f == c.f and a.evaluations == c.evaluations
    d = minimize(batch(rosenbrock), lb, ub, UdeasSettings(restarts=4, max_length=10, seed=8))
    assert [r.best_f for r in d.restarts] != [r.best_f for r in a.restarts]


def test_every_point_is_evaluated_once_and_inside_the_box() -> None:
    seen: list[FloatArray] = []
    lb, ub = np.full(2, -5.12), np.full(2, 5.12)
    r = minimize(batch(rastrigin, seen), lb, ub, UdeasSettings(restarts=20, max_length=12))
    keys = {tuple(x) for x in seen}
    assert len(keys) == len(seen) == r.evaluations
    pts = np.array(seen)
    assert np.all(pts >= lb) and np.all(pts <= ub)
    assert r.requests > r.evaluations  # restarts meet on shared points: cache hits


def test_budget_is_respected_exactly() -> None:
    seen: list[FloatArray] = []
    r = minimize(batch(sphere, seen), np.full(4, -5.0), np.full(4, 5.0),
                 UdeasSettings(restarts=3, budget=57))
    assert r.status == "budget" and r.evaluations == 57 == len(seen)
    assert r.f == min(sphere(x) for x in seen)
    assert any(rec.status == "budget" for rec in r.restarts)


def test_history_is_monotone_and_ends_at_the_best() -> None:
    r = minimize(batch(rosenbrock), np.full(2, -2.0), np.full(2, 2.0),
                 UdeasSettings(restarts=3, max_length=12))
    fs = [h.best_f for h in r.history]
    assert all(b < a for a, b in itertools.pairwise(fs))
    assert fs[-1] == r.f
    assert r.history[-1].evaluations <= r.evaluations


def test_history_check_stops_repeated_restarts_without_changing_the_answer() -> None:
    lb, ub = np.full(2, -5.12), np.full(2, 5.12)
    plain = minimize(batch(rastrigin), lb, ub, UdeasSettings(restarts=30, max_length=12))
    checked = minimize(batch(rastrigin), lb, ub,
                       UdeasSettings(restarts=30, max_length=12, history_depth=6))
    assert any(r.status == "history" for r in checked.restarts)
    assert checked.requests < plain.requests
    assert checked.f == plain.f


def test_interrupt_keeps_the_best_so_far() -> None:
    calls = 0
    seen: list[float] = []

    def objective(xs: Sequence[FloatArray]) -> list[float]:
        nonlocal calls
        calls += 1
        if calls == 15:
            raise KeyboardInterrupt
        out = [sphere(x) for x in xs]
        seen.extend(out)
        return out

    r = minimize(objective, np.full(3, -5.0), np.full(3, 5.0), UdeasSettings(restarts=2))
    assert r.status == "interrupted"
    assert r.f == min(seen) and r.evaluations == len(seen)
    assert all(rec.status == "interrupted" for rec in r.restarts)


# Accuracy claims (docs/tuning.md §2): known minimum to the stated accuracy
# within the stated number of distinct evaluations.


def test_sphere_4d() -> None:
    r = minimize(batch(sphere), np.full(4, -5.0), np.full(4, 5.0),
                 UdeasSettings(restarts=1, max_length=16))
    assert r.f < 1e-8
    assert np.max(np.abs(r.x - SPHERE_CENTRE)) < 1e-4
    assert r.evaluations <= 300


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rosenbrock_2d(seed: int) -> None:
    # 4-D Rosenbrock is not claimed: coordinate steps crawl along its curved
    # valley and several seeds stall there (docs/tuning.md §2).
    r = minimize(batch(rosenbrock), np.full(2, -2.0), np.full(2, 2.0),
                 UdeasSettings(restarts=10, max_length=16, seed=seed))
    assert r.f < 1e-6 and np.max(np.abs(r.x - 1.0)) < 1e-3
    assert r.evaluations <= 2_000


@pytest.mark.slow
def test_rastrigin_2d_global_minimum_with_restarts() -> None:
    # A local search: each restart ends in a local minimum (near an integer
    # point); the global one (f = 0 at x = 0) needs enough restarts.
    lb, ub = np.full(2, -5.12), np.full(2, 5.12)
    hits = 0
    for seed in range(5):
        r = minimize(batch(rastrigin), lb, ub,
                     UdeasSettings(restarts=100, initial_length=4, max_length=16, seed=seed))
        assert r.evaluations <= 6_000
        for rec in r.restarts:
            assert rec.best_x is not None
            assert np.max(np.abs(rec.best_x - np.round(rec.best_x))) < 0.05
        hits += r.f < 1e-5
    assert hits >= 4


@pytest.mark.parametrize(
    "changes, word",
    [
        (dict(initial_length=0), "initial string length"),
        (dict(initial_length=5, max_length=4), "below the initial"),
        (dict(max_length=60), "52 bits"),
        (dict(restarts=0), "restarts"),
        (dict(budget=0), "budget"),
        (dict(seed=-1), "seed"),
        (dict(history_depth=2), "history check depth"),
        (dict(concurrent_restarts=0), "concurrent"),
    ],
)
def test_bad_settings_are_rejected(changes: dict[str, int], word: str) -> None:
    with pytest.raises(SelfmotionError, match=word):
        UdeasSettings(**changes).validated()  # type: ignore[arg-type]


def test_bad_bounds_are_rejected() -> None:
    with pytest.raises(SelfmotionError, match="upper > lower"):
        minimize(batch(sphere), np.array([1.0]), np.array([1.0]))
