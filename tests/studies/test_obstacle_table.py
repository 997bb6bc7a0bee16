"""selfmotion.studies.obstacle_table and its report: docs/obstacles.md section 10."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.report.obstacle_table import BEGIN, END, rewrite_folder, table, write_docs
from selfmotion.studies.obstacle_table import complete_rows, resummarise

from .helpers import row, table_rows, write_folder, write_runs

REPO = Path(__file__).resolve().parents[2]
METHODS = ("gradient_projection", "wln")


def _rows() -> list[dict[str, object]]:
    """3 scenarios (0, 1 feasible, 2 infeasible) for both methods, then scenario 3 for
    the first method only, as a run interrupted mid-scenario leaves it."""
    out = []
    for i, verdict in enumerate(("feasible", "feasible", "infeasible")):
        for c in METHODS:
            contact = c == "wln" and i == 1
            out.append(row(i, c, family="obstacle", obstacle_feasible=verdict,
                           min_clearance=-0.001 if contact else 0.02 + 0.01 * i,
                           contact=contact, success=not contact and verdict == "feasible",
                           limit_violation=False,
                           stop_reason="collision" if contact else ""))  # fmt: skip
    out.append(row(3, METHODS[0], family="obstacle", obstacle_feasible="feasible"))
    return out


def test_only_scenarios_every_method_finished_are_kept() -> None:
    kept = complete_rows(_rows(), METHODS)
    assert len(kept) == 6
    assert {r["scenario"] for r in kept} == {row(i, "x")["scenario"] for i in range(3)}


def test_resummarised_counts(tmp_path: Path) -> None:
    folder = write_folder(tmp_path / "obs", _rows(), family="obstacle", scenarios=4)
    res = resummarise(folder)
    meta, o = res.doc["meta"], res.doc["obstacle"]
    assert (meta["scenarios_complete"], meta["runs_complete"]) == (3, 6)
    assert (o["scenarios"], o["feasible"], o["infeasible"]) == (3, 2, 1)
    gp, wln = o["controllers"]["gradient_projection"], o["controllers"]["wln"]
    assert gp["successes_feasible"] == 2 and wln["successes_feasible"] == 1
    assert wln["contact_stops_feasible"] == 1
    assert wln["min_min_clearance_feasible"] == pytest.approx(-0.001)
    lo, hi = wln["success_rate_feasible_ci95"]
    assert lo <= wln["success_rate_feasible"] <= hi
    text = table(res.doc)
    rows = table_rows(text)
    assert [r[0] for r in rows[1:]] == list(METHODS)
    assert rows[2][1] == "50.0 % (1/2)" and rows[2][3] == "1"
    assert "3 scenarios complete of 4 asked" in text


def test_a_run_stopped_before_its_summary(tmp_path: Path) -> None:
    write_runs(tmp_path, _rows(), "stream.csv")
    res = resummarise(tmp_path, wall_time=42.0, workers=1)
    assert res.doc["meta"]["interrupted"] and res.doc["meta"]["wall_time_s"] == 42.0
    assert "stopped before the end" in table(res.doc)


def test_rewrite_then_reread_gives_the_same_summary(tmp_path: Path) -> None:
    folder = write_folder(tmp_path / "obs", _rows(), family="obstacle")
    first = resummarise(folder)
    rewrite_folder(first)
    written = json.loads((folder / "summary.json").read_text())
    assert written["meta"]["scenarios_complete"] == 3
    assert (folder / "clearance.png").stat().st_size > 0
    again = resummarise(folder)  # the rewritten runs.csv holds the complete rows only
    assert table(again.doc) == table(first.doc)


def test_docs_block_and_refusals(tmp_path: Path) -> None:
    doc = tmp_path / "obstacles.md"
    doc.write_text(f"intro\n{BEGIN}\nold\n{END}\nafter\n")
    write_docs(doc, "new table")
    assert doc.read_text() == f"intro\n{BEGIN}\nnew table\n{END}\nafter\n"
    with pytest.raises(SelfmotionError, match="does not exist"):
        resummarise(tmp_path / "none")
    plain = write_folder(tmp_path / "plain", [row(0, "qp"), row(1, "qp")])
    with pytest.raises(SelfmotionError, match="not an obstacle-family run"):
        resummarise(plain)


@pytest.mark.slow
def test_the_committed_folders_give_the_docs_table() -> None:
    """Re-summarised from the committed runs.csv.gz, the table is docs/obstacles.md's."""
    root = REPO / "docs" / "results"
    results = [resummarise(root / f"{arm}_seed0_4s_obstacle_benchmark") for arm in ("wam", "panda")]
    text = "\n\n".join(table(r.doc) for r in results)
    docs = (REPO / "docs" / "obstacles.md").read_text()
    m = re.search(re.escape(BEGIN) + r"\n(.*?)\n" + re.escape(END), docs, re.S)
    assert m is not None and m.group(1) == text
