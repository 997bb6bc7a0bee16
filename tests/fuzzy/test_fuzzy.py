"""Fuzzy weights: the Mamdani engine against scikit-fuzzy, the sets and Table I."""

from __future__ import annotations

import numpy as np
import pytest
import skfuzzy
from skfuzzy import control as ctrl

from selfmotion.core.errors import SelfmotionError
from selfmotion.fuzzy import (
    PAPER_Z,
    TABLE_I,
    Z_LOWER,
    Z_UPPER,
    FuzzyWeights,
    MamdaniEngine,
    gaussian_family,
    triangular_family,
)
from selfmotion.fuzzy.membership import check_z
from tests.fuzzy.polyline import polyline_centroid

GRID = 401


def reference_weight(z: np.ndarray, family, e_i: float, total: float) -> float:
    """The same inference in scikit-fuzzy: min AND, product implication, max, centroid."""
    sets = family(z)
    hi_err = max(10.0, 2.0 * e_i)
    hi_tot = max(40.0, 2.0 * total)
    u_err = np.linspace(0.0, hi_err, 4001)
    u_tot = np.linspace(0.0, hi_tot, 4001)
    lo, hi = sets.universe
    u_w = np.linspace(lo, hi, GRID)
    err = ctrl.Antecedent(u_err, "err")
    tot = ctrl.Antecedent(u_tot, "tot")
    w = ctrl.Consequent(u_w, "w", defuzzify_method="centroid")
    for label, mu in zip(("S", "L"), sets.error, strict=True):
        err[label] = mu(u_err)
    for label, mu in zip(("S", "M", "L"), sets.total, strict=True):
        tot[label] = mu(u_tot)
    for label, mu in zip(("S", "M", "L"), sets.weight, strict=True):
        w[label] = mu(u_w)
    names_err, names = ("S", "L"), ("S", "M", "L")
    rules = [
        ctrl.Rule(err[names_err[r.error]] & tot[names[r.total]], w[names[r.weight]])
        for r in TABLE_I
    ]
    system = ctrl.ControlSystem(rules)
    sim = ctrl.ControlSystemSimulation(system)
    sim.input["err"] = e_i
    sim.input["tot"] = total
    # scikit-fuzzy's default implication is min; the paper's Table II says product.
    for rule in system.rules:
        rule.and_func = np.fmin
        rule.or_func = np.fmax
    sim.compute()
    return float(sim.output["w"])


def test_exact_centroid_against_scikit_fuzzy_on_a_fine_grid(rng: np.random.Generator) -> None:
    """The default exact centroid (32) equals skfuzzy's centroid in the fine-grid limit
    (skfuzzy's polyline centroid, vectorised: tests/fuzzy/polyline.py)."""
    fine = 200_001
    for _ in range(10):
        z = Z_LOWER + (Z_UPPER - Z_LOWER) * rng.uniform(size=6)
        e = np.abs(rng.normal(scale=rng.choice([0.1, 1.0, 3.0]), size=7))
        exact = FuzzyWeights(z)(e)
        sets = triangular_family(z)
        grid = np.linspace(*sets.universe, fine)
        total = e.sum()
        for i in range(7):
            agg = np.zeros_like(grid)
            for r in TABLE_I:
                a = _skfuzzy_membership(sets.error[r.error], e[i])
                b = _skfuzzy_membership(sets.total[r.total], total)
                agg = np.fmax(agg, min(a, b) * sets.weight[r.weight](grid))
            assert exact[i] == pytest.approx(polyline_centroid(grid, agg), rel=1e-8)


def test_exact_and_grid_centroids_converge(rng: np.random.Generator) -> None:
    """The grid centroid approaches the exact one as the grid is refined."""
    e = np.array([0.05, 0.3, 1.2, 0.0, 2.5, 0.7, 0.1])
    exact = FuzzyWeights(PAPER_Z)(e)
    errs = [
        np.abs(FuzzyWeights(PAPER_Z, grid_points=g)(e) - exact).max() for g in (101, 1001, 10001)
    ]
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-6


def _skfuzzy_membership(mu, x: float) -> float:
    """scikit-fuzzy's interpolation, with our constant extension beyond the last breakpoint."""
    if x >= mu.xs[-1]:
        return float(mu.ys[-1])
    return float(skfuzzy.interp_membership(mu.xs, mu.ys, x))


def test_engine_against_product_implication_by_hand(rng: np.random.Generator) -> None:
    """An independent dense implementation of min/prod/max/centroid with skfuzzy's interp."""
    for _ in range(30):
        z = Z_LOWER + (Z_UPPER - Z_LOWER) * rng.uniform(size=6)
        e = np.abs(rng.normal(scale=1.5, size=7))
        weights = FuzzyWeights(z, grid_points=GRID)(e)
        sets = triangular_family(z)
        lo, hi = sets.universe
        grid = np.linspace(lo, hi, GRID)
        total = e.sum()
        for i in range(7):
            agg = np.zeros_like(grid)
            for r in TABLE_I:
                a = _skfuzzy_membership(sets.error[r.error], e[i])
                b = _skfuzzy_membership(sets.total[r.total], total)
                agg = np.fmax(agg, min(a, b) * sets.weight[r.weight](grid))
            expected = skfuzzy.defuzz(grid, agg, "centroid")
            assert weights[i] == pytest.approx(expected, rel=1e-9)


def test_engine_against_scikit_fuzzy_control_with_min_implication(
    rng: np.random.Generator,
) -> None:
    """scikit-fuzzy's control API clips (min implication); with a one-rule-per-output
    firing pattern clipping and scaling give different sets, so compare our engine run
    with min implication (aggregating clipped sets) to scikit-fuzzy exactly."""
    for _ in range(15):
        z = PAPER_Z + 0.0
        e = np.abs(rng.normal(scale=1.0, size=1))[0]
        total = e + abs(rng.normal(scale=6.0))
        ours_min = _min_implication_weight(z, e, total)
        assert ours_min == pytest.approx(reference_weight(z, triangular_family, e, total), abs=2e-3)


def _min_implication_weight(z: np.ndarray, e_i: float, total: float) -> float:
    sets = triangular_family(z)
    engine = MamdaniEngine(sets, TABLE_I, GRID)
    fire = engine.strengths(np.array([e_i]), total)[0]
    agg = np.zeros_like(engine.grid)
    for r, s in zip(TABLE_I, fire, strict=True):
        agg = np.maximum(agg, np.minimum(s, sets.weight[r.weight](engine.grid)))
    return float(agg @ engine.grid / agg.sum())


def test_triangular_sets_are_partitions_of_unity() -> None:
    sets = triangular_family(PAPER_Z)
    x = np.linspace(0.0, 30.0, 3001)
    np.testing.assert_allclose(sum(mu(x) for mu in sets.error), 1.0)
    np.testing.assert_allclose(sum(mu(x) for mu in sets.total), 1.0)
    w = np.linspace(PAPER_Z[3], PAPER_Z[5], 501)
    np.testing.assert_allclose(sum(mu(w) for mu in sets.weight), 1.0, atol=1e-12)


def test_rule_semantics_of_section_41() -> None:
    """Large |e_N(i)| with a small total -> the largest weight; all small -> Medium."""
    fw = FuzzyWeights(PAPER_Z)
    calm = fw(np.zeros(7))
    np.testing.assert_allclose(calm, calm[0])  # every joint Medium
    one = np.zeros(7)
    one[0] = 3.0  # |e_N(1)| Large, sum = 3 between z2 and z3
    w = fw(one)
    assert w[0] > calm[0] > w[1]  # Large for joint 1, Small for the others
    busy = np.full(7, 3.0)  # every |e_N(i)| Large, sum 21 Large -> Medium
    np.testing.assert_allclose(fw(busy), fw(busy)[0])
    assert fw(busy)[0] == pytest.approx(calm[0], rel=0.05)


def test_weights_lie_inside_the_output_universe(rng: np.random.Generator) -> None:
    for family in (triangular_family, gaussian_family):
        fw = FuzzyWeights(PAPER_Z, family)
        for _ in range(50):
            w = fw(rng.normal(scale=3.0, size=7))
            lo, hi = family(PAPER_Z).universe
            assert np.all(w > lo) and np.all(w < hi)


def test_input_scale_reads_errors_in_other_units() -> None:
    e = np.array([0.03, 0, 0, 0, 0, 0, 0.0])
    np.testing.assert_allclose(
        FuzzyWeights(PAPER_Z, input_scale=100.0)(e), FuzzyWeights(PAPER_Z)(100.0 * e)
    )


@pytest.mark.parametrize(
    ("z", "message"),
    [
        ([3.0, 0.1, 8, 0.15, 0.3, 0.6], "z1 = 3.0 is outside"),
        ([1.0, 0.1, 8, 0.15, 0.3], "6 finite"),
        ([1.0, np.nan, 8, 0.15, 0.3, 0.6], "6 finite"),
    ],
)
def test_bad_z_is_rejected(z: list[float], message: str) -> None:
    with pytest.raises(SelfmotionError, match=message):
        check_z(np.asarray(z))

