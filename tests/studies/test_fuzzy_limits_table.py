"""selfmotion.studies.fuzzy_limits_table / fuzzy_limits_hand and their report (docs/fuzzy.md)."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import binom

from selfmotion.core.errors import SelfmotionError
from selfmotion.report.fuzzy_limits_table import fuzzy_limits_table
from selfmotion.studies.fuzzy_limits_table import fuzzy_limits_rows, median_ci

from .helpers import row, table_rows, write_folder


def test_median_interval_holds_the_median_and_has_its_coverage() -> None:
    rng = random.Random(3)
    for n in (1, 2, 7, 50, 200):
        x = [rng.random() for _ in range(n)]
        med, lo, hi = median_ci(x)
        assert med == pytest.approx(float(np.median(x)))
        assert lo <= med <= hi
        k = sorted(x).index(lo) + 1  # rank of the lower end
        if n >= 10:  # P(X_(k) <= median <= X_(n-k+1)) = 1 - 2 P(B <= k - 1)
            assert 1 - 2 * binom.cdf(k - 1, n, 0.5) >= 0.95
    assert all(np.isnan(median_ci([])))


def test_a_row_per_controller_and_the_labels(tmp_path: Path) -> None:
    a = write_folder(
        tmp_path / "a",
        [row(i, c, feasible="feasible" if i < 3 else "infeasible", success=i != 0,
             final_error=0.001 * (i + 1)) for c in ("fuzzy_limits", "wln") for i in range(4)],
    )  # fmt: skip
    b = write_folder(tmp_path / "b", [row(i, "fuzzy_limits") for i in range(4)])
    rows = fuzzy_limits_rows([(None, a), ("fuzzy_limits_z2", b)])
    assert [r.controller for r in rows] == ["fuzzy_limits", "wln", "fuzzy_limits_z2"]
    r = rows[0]
    assert (r.runs, r.successes, r.limit_stops) == (4, 3, 1)
    assert (r.feasible_runs, r.feasible_successes) == (3, 2)
    assert r.success_ci[0] <= 3 / 4 <= r.success_ci[1]
    assert r.final_error[0] == pytest.approx(0.0025)
    assert rows[2].feasible_runs is None  # no oracle verdicts in b
    cells = table_rows(fuzzy_limits_table(rows))
    assert len(cells) == 4 and {len(c) for c in cells} == {8}
    assert cells[1][1] == "3/4 (75.0 %)" and cells[1][4] == "2/3 (66.7 %)"
    assert cells[3][4] == "-"
    with pytest.raises(SelfmotionError, match="summary"):
        fuzzy_limits_rows([(None, tmp_path)])


def test_the_hand_entry_is_fuzzy_limits_with_the_hand_z() -> None:
    from selfmotion.methods import registry
    from selfmotion.methods.fuzzy_limits import HAND_Z, FuzzyLimitsResolver
    from selfmotion.scenarios.paper import paper_scenario
    from selfmotion.studies.fuzzy_limits_hand import HAND_NAME, hand_resolver, register_hand

    assert register_hand() == HAND_NAME
    assert HAND_NAME in registry.names()
    res = hand_resolver(paper_scenario())
    assert isinstance(res, FuzzyLimitsResolver)
    assert tuple(res.settings.z) == tuple(float(v) for v in HAND_Z)
    register_hand()  # again: replaced, not refused
