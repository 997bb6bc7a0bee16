"""The allocation-free Mamdani kernel on the packed engine against the old kernel and skfuzzy."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.fuzzy import (
    PAPER_Z,
    TABLE_I,
    Z_LOWER,
    Z_UPPER,
    FuzzyWeights,
    gaussian_family,
    triangular_family,
)
from selfmotion.fuzzy import compiled as fz
from selfmotion.fuzzy.centroid import exact_centroid_into
from tests import reference_kernels
from tests.alloc import allocations_per_call
from tests.fuzzy.polyline import polyline_centroid

TOL = 1e-14
FAMILIES = {"triangular": triangular_family, "gaussian": gaussian_family}


def _inputs(rng: np.random.Generator, z: np.ndarray) -> np.ndarray:
    """|e_N| of 7 joints: small, large, zeros and exact breakpoints of the input sets."""
    e = np.abs(rng.normal(scale=rng.choice([0.02, 0.3, 1.5, 6.0]), size=7))
    e[rng.uniform(size=7) < 0.1] = 0.0
    e[rng.uniform(size=7) < 0.1] = z[0]
    return e


@pytest.mark.parametrize("grid", [0, 3, 401])
@pytest.mark.parametrize("family", list(FAMILIES))
def test_packed_mamdani_equals_kernels_mamdani(
    family: str, grid: int, rng: np.random.Generator
) -> None:
    worst = 0.0
    scratch = np.full(1000, np.nan)  # contents undefined on entry
    out = np.empty(7)
    for _ in range(150):
        z = Z_LOWER + (Z_UPPER - Z_LOWER) * rng.uniform(size=6)
        fw = FuzzyWeights(z, FAMILIES[family], grid_points=grid)
        e = _inputs(rng, z)
        for total in (e.sum(), z[1], z[2], 0.0, 3.0 * z[2]):
            old, fired = reference_kernels.mamdani(e, total, *fw.engine.arrays)
            # a 3-point grid can miss every fired set: both must say so
            assert fz.mamdani_into(e, total, fw.engine.packed, out, scratch) == fired
            if not fired:
                continue
            worst = max(worst, float(np.max(np.abs(out - old))))
            np.testing.assert_array_equal(fw.engine.infer(e, total), out)
    assert worst <= TOL


def test_grid_centroid_without_room_for_the_envelope(rng: np.random.Generator) -> None:
    """A ws too short for the grid envelope gives the same answer (point by point)."""
    fw = FuzzyWeights(PAPER_Z, grid_points=401)
    short = np.empty(fz.mamdani_scratch(3))
    full = np.empty(fz.mamdani_scratch(3, n_grid=401))
    a, b = np.empty(7), np.empty(7)
    for _ in range(50):
        e = _inputs(rng, PAPER_Z)
        assert fz.mamdani_into(e, e.sum(), fw.engine.packed, a, short)
        assert fz.mamdani_into(e, e.sum(), fw.engine.packed, b, full)
        np.testing.assert_array_equal(a, b)


def test_exact_centroid_into_equals_exact_centroid(rng: np.random.Generator) -> None:
    for family in FAMILIES.values():
        fw = FuzzyWeights(PAPER_Z, family)
        _, _, _, _, _, _, pts, vals, *_ = fw.engine.arrays
        fa, fb, cuts = np.empty(3), np.empty(3), np.empty(5)
        for _ in range(200):
            level = rng.uniform(size=3) * (rng.uniform(size=3) < 0.7)
            old = reference_kernels.exact_centroid(level, pts, vals)
            new = exact_centroid_into(level, fw.engine.packed, fa, fb, cuts)
            assert new[0] == pytest.approx(old[0], rel=TOL, abs=TOL)
            assert new[1] == pytest.approx(old[1], rel=TOL, abs=TOL)


def test_packed_interp_is_numpy_interp(rng: np.random.Generator) -> None:
    xs = np.array([0.0, 0.3, 0.3, 0.7, 1.0, 1.0, 2.5])  # repeated breakpoints
    ys = rng.uniform(size=xs.size)
    e = np.concatenate([xs, ys])
    probes = np.concatenate([rng.uniform(-1.0, 3.0, 500), xs, [np.inf, -np.inf, np.nan]])
    for k in (2, 3, 5, 7):
        for x in probes:
            got = fz._interp_packed(float(x), e, 0, xs.size, k)
            want = np.interp(x, xs[:k], ys[:k])
            assert got == want or (np.isnan(got) and np.isnan(want))


def test_no_rule_is_reported() -> None:
    fw = FuzzyWeights(PAPER_Z)
    e = np.array([0.1, np.nan, 0.2])
    assert not fz.mamdani_into(e, 0.3, fw.engine.packed, np.empty(3), np.empty(64))
    assert not reference_kernels.mamdani(e, 0.3, *fw.engine.arrays)[1]


@pytest.mark.slow
@pytest.mark.parametrize("family", list(FAMILIES))
def test_packed_exact_centroid_against_scikit_fuzzy(family: str, rng: np.random.Generator) -> None:
    """The packed kernel's exact centroid (32) equals skfuzzy's defuzz on a fine grid
    (skfuzzy's polyline centroid, vectorised: tests/fuzzy/polyline.py)."""
    fine = 200_001
    out = np.empty(7)
    for _ in range(4):
        z = Z_LOWER + (Z_UPPER - Z_LOWER) * rng.uniform(size=6)
        sets = FAMILIES[family](z)
        engine = FuzzyWeights(z, FAMILIES[family]).engine
        e = np.abs(rng.normal(scale=rng.choice([0.1, 1.0, 3.0]), size=7))
        assert fz.mamdani_into(e, e.sum(), engine.packed, out, np.empty(64))
        grid = np.linspace(*sets.universe, fine)
        for i in range(7):
            agg = np.zeros_like(grid)
            for r in TABLE_I:
                a = float(sets.error[r.error](e[i]))
                b = float(sets.total[r.total](e.sum()))
                agg = np.fmax(agg, min(a, b) * sets.weight[r.weight](grid))
            assert out[i] == pytest.approx(polyline_centroid(grid, agg), rel=1e-8)


def test_packed_mamdani_allocates_nothing(rng: np.random.Generator) -> None:
    e = _inputs(rng, PAPER_Z)
    ws = np.empty(1000)
    for family in FAMILIES.values():
        for grid in (0, 401):
            packed = FuzzyWeights(PAPER_Z, family, grid_points=grid).engine.packed
            assert allocations_per_call(fz.mamdani_into, e, e.sum(), packed, e.copy(), ws) == 0

