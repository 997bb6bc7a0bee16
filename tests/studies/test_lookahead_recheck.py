"""selfmotion.studies.lookahead_recheck and its report (docs/results/*/lookahead_recheck.md)."""

from __future__ import annotations

from pathlib import Path

import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.report.lookahead_recheck import recheck_table
from selfmotion.studies.lookahead_recheck import Outcome, Recheck, RecheckRow, old_outcomes

from .helpers import row, table_rows, write_runs

REPO = Path(__file__).resolve().parents[2]


def test_old_outcomes_are_the_lookahead_rows(tmp_path: Path) -> None:
    rows = [row(0, "lookahead", final_error=0.002), row(0, "qp"),
            row(1, "lookahead", success=False, final_error=0.05)]  # fmt: skip
    path = write_runs(tmp_path, rows, "runs.csv.gz")
    old = old_outcomes(path)
    assert set(old) == {rows[0]["scenario"], rows[2]["scenario"]}
    assert old[rows[2]["scenario"]] == Outcome(False, 0.05, "joint_limit")
    assert old_outcomes(None) == {}
    with pytest.raises(SelfmotionError, match="does not exist"):
        old_outcomes(tmp_path / "none.csv")


def test_the_table_pairs_old_and_new() -> None:
    rows = [
        RecheckRow("wam7-0002-toward_limit", Outcome(True, 0.002, ""), Outcome(True, 0.0019, "")),
        RecheckRow("wam7-0009-line", None, Outcome(False, 0.05, "joint_limit")),
    ]
    text = recheck_table(Recheck("wam", 0, 200, rows), 17.2)
    assert text.splitlines()[0] == "wam seed 0: the centred stage ran on 2 of 200 scenarios (17 s)"
    cells = table_rows(text)
    assert cells[1] == ["wam7-0002-toward_limit", "True / 0.0020 / -", "True / 0.0019 / -"]
    assert cells[2][1] == "?" and cells[2][2] == "False / 0.0500 / joint_limit"


def test_the_committed_recheck_has_the_same_shape() -> None:
    path = REPO / "docs/results/panda_seed0_4s_mixed_benchmark/lookahead_recheck.md"
    lines = path.read_text().splitlines()
    n = int(lines[0].split("ran on ")[1].split(" of ")[0])
    assert len(table_rows("\n".join(lines))) == n + 1


@pytest.mark.slow
def test_a_small_recheck_runs() -> None:
    from selfmotion.studies.lookahead_recheck import recheck

    res = recheck("wam", 0, 2, 0.5)
    assert res.scenarios == 2 and len(res.rows) <= 2
