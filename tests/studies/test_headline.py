"""selfmotion.studies.headline and its block: docs/benchmark.md's opening table."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

from selfmotion.bench.stats import wilson
from selfmotion.report.headline import headline_block
from selfmotion.studies.headline import HeadlineColumn, headline
from selfmotion.studies.results_tables import results_tables

from .helpers import row, table_rows, write_folder

COLUMNS = (
    HeadlineColumn("WAM", "development seed 0", "dev", ("make dev",)),
    HeadlineColumn("WAM", "test seed 100", "test", ("make test",)),
)


def _data(tmp: Path):  # type: ignore[no-untyped-def]
    """4 scenarios scored on `all`: a wins 0 and 1, b wins 1 and 3; the oracle (limits)
    calls 0 feasible and 2 infeasible (proved), and covers 3 of the 4."""
    wins = {"a": {0, 1}, "b": {1, 3}}
    rows = [row(i, m, success=i in w, limits="all") for m, w in wins.items() for i in range(4)]
    folder = write_folder(tmp / "bench", rows, limits="all", split="development")
    doc = {"robot": "wam", "seed": 0, "oracle": {"criterion": "limits"},
           "rows": [{"index": 0, "status": "feasible"}, {"index": 1, "status": "unknown"},
                    {"index": 2, "status": "infeasible", "proved": True}]}  # fmt: skip
    (tmp / "oracle").mkdir()
    (tmp / "oracle" / "feasibility.json.gz").write_bytes(gzip.compress(json.dumps(doc).encode()))
    return results_tables([("dev", [folder])], set_oracles=[("dev", tmp / "oracle")])


def test_a_run_without_verdicts_takes_its_oracle_folders(tmp_path: Path) -> None:
    f = _data(tmp_path).figures["dev"]["feasibility"]
    assert (f["feasible"], f["infeasible"], f["unknown"]) == (1, 1, 2)  # 3: not covered
    assert f["infeasible_scenarios"] == [2]


def test_the_cells_are_the_rates_on_all_and_on_the_ceiling(tmp_path: Path) -> None:
    h = headline(_data(tmp_path), COLUMNS, methods=("a", "b", "c"))
    assert h.present == {"dev": True, "test": False}
    ceil = h.ceilings["dev"]
    assert ceil is not None
    assert (ceil["feasible"], ceil["infeasible_proved"], ceil["unknown"]) == (3, 1, 0)
    assert (ceil["from_oracle_only"], ceil["from_methods_only"], ceil["from_both"]) == (0, 2, 1)
    a = h.cells["a"]["dev"]
    assert a is not None and (a.wins, a.runs, a.feasible) == (2, 4, 3)
    assert h.cells["c"]["dev"] is None and h.cells["a"]["test"] is None
    text = headline_block(h)
    table = table_rows(text.split("\n\n")[1])
    assert len({len(r) for r in table}) == 1  # every row as wide as the head
    assert table[1][1:3] == ["3 / 1 / 0 of 4", "75.0% (3/4) [" + _ci(3, 4) + "]"]
    cells = {r[0]: r for r in table[2:]}
    assert cells["a"][1:5] == [f"50.0% (2/4) [{_ci(2, 4)}]", f"66.7% (2/3) [{_ci(2, 3)}]",
                               "not run yet", "not run yet"]  # fmt: skip
    assert cells["c"][1] == "not run"
    assert "To make WAM, test seed 100" in text and "make test" in text
    assert "To complete WAM, development seed 0" in text  # c has no rows there
    assert "covers 3 of 4 scenarios" in text


def _ci(k: int, n: int) -> str:
    lo, hi = wilson(k, n)
    return f"{100 * lo:.1f}-{100 * hi:.1f}%"


def test_the_scope_names_what_the_runs_were(tmp_path: Path) -> None:
    """The pose tables (docs/benchmark.md) are the same block under another heading."""
    h = headline(_data(tmp_path), COLUMNS, methods=("a", "b"))
    assert headline_block(h).startswith("**WAM**, 200 scenarios, dynamic, 4 s, `--limits all`:")
    pose = headline_block(h, "the pose families")
    assert pose.startswith("**WAM**, the pose families:")
    assert pose.split("\n", 1)[1] == headline_block(h).split("\n", 1)[1]
