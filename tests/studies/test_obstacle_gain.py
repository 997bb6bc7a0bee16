"""selfmotion.studies.obstacle_gain and its report: the k_clear sweep (docs/obstacles.md s. 9)."""

from __future__ import annotations

import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.report.obstacle_gain import gain_table
from selfmotion.studies.obstacle_gain import GainRow, GainSweep, gain_sweep

from .helpers import table_rows


def test_the_test_seed_and_methods_without_a_gain_are_refused() -> None:
    with pytest.raises(SelfmotionError, match="test seed"):
        gain_sweep(seed=0)
    with pytest.raises(SelfmotionError, match="no k_clear"):
        gain_sweep(methods=("qp",))


def test_the_table_has_a_row_per_method_and_gain() -> None:
    rows = [GainRow(m, g, 3, 2, 1, 0, 0) for m in ("gradient_projection", "wln_nullspace")
            for g in (0.0, 4.0)]  # fmt: skip
    text = gain_table(GainSweep("wam", 1, [0, 2, 5], rows))
    assert text.splitlines()[0] == "wam seed 1: 3 feasible obstacle scenarios"
    cells = table_rows(text)
    assert len(cells) == 5 and cells[2][:3] == ["gradient_projection", "4", "2/3"]


@pytest.mark.slow
def test_a_small_sweep_counts_every_run_once() -> None:
    seen: list[GainRow] = []
    sweep = gain_sweep("wam", 1, 2, (0.0, 4.0), ("gradient_projection",), seen.append)
    assert seen == sweep.rows and len(sweep.rows) == 2
    for r in sweep.rows:
        assert r.scenarios == len(sweep.feasible)
        assert 0 <= r.successes <= r.scenarios
        # a success has no stop; a failure has at most one (none: the final error missed)
        assert r.contact_stops + r.limit_stops + r.other_stops <= r.scenarios - r.successes
