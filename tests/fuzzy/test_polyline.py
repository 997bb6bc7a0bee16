"""The vectorised centroid the fine-grid tests use is scikit-fuzzy's own centroid."""

from __future__ import annotations

import numpy as np
import pytest
import skfuzzy

from selfmotion.fuzzy import PAPER_Z, TABLE_I, triangular_family
from tests.fuzzy.polyline import polyline_centroid


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_it_is_scikit_fuzzy_s_centroid(seed: int) -> None:
    rng = np.random.default_rng(seed)
    sets = triangular_family(PAPER_Z)
    grid = np.linspace(*sets.universe, 20_001)
    agg = np.zeros_like(grid)
    for r in TABLE_I:  # clipped weight sets at random firing strengths, aggregated by max
        agg = np.fmax(agg, rng.uniform() * sets.weight[r.weight](grid))
    assert polyline_centroid(grid, agg) == pytest.approx(
        skfuzzy.defuzz(grid, agg, "centroid"), rel=1e-12
    )


def test_a_triangle_s_centroid_is_a_third_of_the_way() -> None:
    x = np.array([0.0, 1.0, 3.0])
    y = np.array([0.0, 1.0, 0.0])
    assert polyline_centroid(x, y) == pytest.approx(4.0 / 3.0, rel=1e-15)
