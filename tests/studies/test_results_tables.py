"""selfmotion.studies.results_tables and its report: the tables of docs/benchmark.md
and docs/feasibility.md, on small synthetic folders and on the committed ones."""

from __future__ import annotations

import gzip
import json
import re
from pathlib import Path

import pytest

from selfmotion.bench.stats import wilson
from selfmotion.core.errors import SelfmotionError
from selfmotion.report.results_tables import blocks, write_docs
from selfmotion.studies.catalogue import (
    COMMITTED_EVENTS,
    COMMITTED_SETS,
    HEADLINE_COLUMNS,
    POSE_HEADLINE_COLUMNS,
    committed,
)
from selfmotion.studies.headline import headline
from selfmotion.studies.results_tables import load_set, results_tables, set_figures

from .helpers import row, table_rows, write_folder

REPO = Path(__file__).resolve().parents[2]
VERDICTS = ["feasible", "feasible", "feasible", "infeasible"]


def _base(tmp: Path) -> Path:
    """conventional and qp on 4 scenarios (3 feasible, 1 infeasible); conventional
    fails scenario 1 (feasible) and 3 (infeasible)."""
    rows = [
        row(i, c, feasible=VERDICTS[i], success=not (c == "conventional" and i in (1, 3)))
        for c in ("conventional", "qp")
        for i in range(4)
    ]
    rows[3 + 4]["success"] = False  # qp fails the infeasible one too
    return write_folder(tmp / "base", rows, gz=True)


def _rerun(tmp: Path) -> Path:
    """qp again, now failing scenario 0: the later folder's rows must win."""
    rows = [row(i, "qp", feasible=VERDICTS[i], success=i not in (0, 3)) for i in range(4)]
    return write_folder(tmp / "rerun", rows, wall_time_s=3.0)


def test_merging_two_folders_keeps_the_later_rows(tmp_path: Path) -> None:
    s = load_set("S", [_base(tmp_path), _rerun(tmp_path)])
    assert len(s.rows) == 8  # 4 conventional from the base, 4 qp from the rerun
    qp = [r for r in s.rows if r["controller"] == "qp"]
    assert [r["success"] for r in qp] == [False, True, True, False]
    assert [m["folder"] for m in s.metas] == ["base", "rerun"]


def test_counts_add_up_and_the_interval_holds_the_rate(tmp_path: Path) -> None:
    s = load_set("S", [_base(tmp_path), _rerun(tmp_path)])
    fig = set_figures(s.rows)
    f = fig["feasibility"]
    assert (f["scenarios"], f["feasible"], f["infeasible"], f["unknown"]) == (4, 3, 1, 0)
    assert f["infeasible_scenarios"] == [3]
    for name, c in fig["controllers"].items():
        assert c["runs"] == 4
        assert c["wins"] == round(c["success_rate"] * c["runs"])
        assert c["feasible_runs"] + c["infeasible_runs"] == c["runs"]
        lo, hi = wilson(c["wins"], c["runs"])
        assert lo <= c["success_rate"] <= hi, name
        assert c["successes_feasible"] == c["feasible_runs"] - len(c["feasible_failures"])
    assert fig["controllers"]["conventional"]["feasible_failures"] == [1]
    assert fig["controllers"]["qp"]["feasible_failures"] == [0]
    assert fig["controllers"]["conventional"]["limit_stops_feasible"] == 1


def test_every_block_is_a_table_with_a_row_per_method(tmp_path: Path) -> None:
    (tmp_path / "walltime.txt").write_text("rerun 5 s wall\n")
    data = results_tables([("S", [_base(tmp_path), _rerun(tmp_path)])], times={"rerun": 5})
    out = blocks(data)
    assert set(out) == {"ceiling", "methods", "runtimes", "history", "witness"}
    for key, text in out.items():
        rows = table_rows(text)
        assert len({len(r) for r in rows}) == 1, key  # every row as wide as the head
    methods = table_rows(out["methods"])
    assert [r[0] for r in methods[1:]] == ["conventional", "qp"]
    assert methods[1][1] == "50.0% (2/4)"
    ceiling = table_rows(out["ceiling"])[1]
    assert ceiling[:5] == ["S", "4", "3", "1", "0"]
    # no oracle folder for S: the runs' own verdicts, no proof, so 3 is unknown; every
    # scenario a method won (0, 1, 2) is a witness, all of them also the oracle's
    witness = table_rows(out["witness"])[1]
    assert witness[:10] == ["S", "position", "- (none)", "4", "3", "0", "0", "3", "0", "1"]
    assert witness[-2:] == ["none", "none"]
    runtimes = {r[1]: r for r in table_rows(out["runtimes"])[1:]}
    assert runtimes["rerun"][-1] == "5 s (0 min 05 s)"
    assert runtimes["base"][-1] == "-"


def test_oracle_and_event_blocks(tmp_path: Path) -> None:
    doc = {
        "robot": "wam", "seed": 0, "t_final": 4.0, "scenarios": 3, "workers": 1,
        "counts": {"feasible": 1, "infeasible": 1, "unknown": 1},
        "infeasible": [2], "unknown": [1], "cached": 1, "wall_time_s": 9.6,
        "rows": [{"status": "feasible"}, {"status": "unknown"},
                 {"status": "infeasible", "proved": True}],
    }  # fmt: skip
    oracle = tmp_path / "oracle"
    oracle.mkdir()
    (oracle / "feasibility.json.gz").write_bytes(gzip.compress(json.dumps(doc).encode()))
    events = tmp_path / "events.jsonl"
    ev = [
        {"run": 0, "status": "global:ok", "solve_time": 0.2, "iterations": 10, "start": 0.0,
         "t": 0.0, "budget": 5.0, "fallback": False},
        {"run": 0, "status": "ok", "solve_time": 0.01, "start": 0.1, "t": 0.1, "budget": 0.2,
         "fallback": False},
        {"run": 0, "status": "over_budget", "solve_time": 0.3, "start": 0.2, "t": 0.2,
         "budget": 0.3, "fallback": True},
    ]  # fmt: skip
    events.write_text("".join(json.dumps(e) + "\n" for e in ev))
    data = results_tables(
        [("S", [_base(tmp_path)])], [("W", oracle)], [("W", events)], {"oracle": 10}
    )
    out = blocks(data)
    o = table_rows(out["oracle"])[1]
    assert o[6] == "1 (1)" and o[9] == "2, 1?" and o[10] == "2 / 1"
    lk = table_rows(out["lookahead"])[1]
    assert lk[5] == "-" and lk[6] == "2"  # no initial window, 2 replans
    assert lk[-2] == "1 (1 / 0)"  # one late fallback
    assert table_rows(out["runtimes"])[-1][:2] == ["oracle", "oracle"]


def test_write_docs_replaces_only_between_the_markers(tmp_path: Path) -> None:
    doc = tmp_path / "doc.md"
    head, tail = "# Title\n\ntext before\n", "\ntext after\n"
    doc.write_text(
        head + "<!-- results:ceiling begin -->\nold\n<!-- results:ceiling end -->" + tail
    )
    done = write_docs([doc], {"ceiling": "| new |", "methods": "| m |"})
    assert done == {doc: ["ceiling"]}
    assert doc.read_text() == (
        head + "<!-- results:ceiling begin -->\n| new |\n<!-- results:ceiling end -->" + tail
    )
    (tmp_path / "other.md").write_text("no markers\n")
    with pytest.raises(SelfmotionError, match="none of the markers"):
        write_docs([tmp_path / "other.md"], {"ceiling": "x"})


def test_a_folder_without_summary_is_refused(tmp_path: Path) -> None:
    with pytest.raises(SelfmotionError, match=r"no summary\.json"):
        load_set("S", [tmp_path])


@pytest.mark.slow
def test_the_committed_folders_give_the_docs_tables() -> None:
    """Regenerating from docs/results gives the blocks docs/ holds, byte for byte."""
    c = committed(REPO / "docs" / "results")
    assert len(c.sets) >= len(COMMITTED_SETS) and len(c.oracles) >= 6
    assert len(c.events) == len(COMMITTED_EVENTS)
    data = results_tables(c.sets, c.oracles, c.events, c.times, c.set_oracles)
    out = blocks(data, headline(data, HEADLINE_COLUMNS), headline(data, POSE_HEADLINE_COLUMNS))
    assert "headline" in out and "pose_headline" in out and "witness" in out
    text = (REPO / "docs" / "benchmark.md").read_text() + (
        REPO / "docs" / "feasibility.md"
    ).read_text()
    for key, body in out.items():
        m = re.search(rf"<!-- results:{key} begin -->\n(.*?)<!-- results:{key} end -->", text, re.S)
        assert m is not None, key
        assert m.group(1) == body + "\n", key


def test_every_earlier_run_stays_labelled_in_the_history(tmp_path: Path) -> None:
    """The held-out protocol's mechanism (issue 21): a later folder replaces an earlier
    one in the figures only; both stay in the data, labelled with their criterion,
    split, code version and date."""
    base = _base(tmp_path)  # a folder from before issue 21: no labels in its meta
    rerun_rows = [
        row(i, "qp", feasible=VERDICTS[i], success=i not in (0, 3), limits="all")
        for i in range(4)
    ]
    rerun = write_folder(
        tmp_path / "rerun", rerun_rows, seed=100, limits="all", split="test",
        code_version="0.1.0+abc", date="2026-12-23",
    )  # fmt: skip
    s = load_set("S", [base, rerun])
    assert len(s.all_rows) == 12 and len(s.rows) == 8  # nothing dropped from the data
    old_qp = [r for r in s.all_rows if r["controller"] == "qp" and r["run_folder"] == "base"]
    assert [r["success"] for r in old_qp] == [True, True, True, False]
    assert {r["run_limits"] for r in old_qp} == {"position"}
    assert {r["run_split"] for r in old_qp} == {"development"}  # seed 0
    data = results_tables([("S", [base, rerun])])
    h = {(e["run_folder"], e["controller"]): e for e in data.history["S"]}
    assert h[("base", "qp")]["used"] is False and h[("rerun", "qp")]["used"] is True
    assert h[("base", "conventional")]["used"] is True
    assert h[("base", "qp")]["wins"] == 3 and h[("rerun", "qp")]["wins"] == 2
    assert h[("rerun", "qp")]["run_split"] == "test"
    assert h[("rerun", "qp")]["run_code"] == "0.1.0+abc"
    assert h[("base", "qp")]["run_code"] == "before issue 21"
    text = blocks(data)["history"]
    cells = {c[1]: c for c in table_rows(text)[1:]}  # one row per folder
    assert cells["base"][2:6] == ["position", "development", "before issue 21", "-"]
    assert cells["base"][6] == "conventional" and cells["base"][7] == "qp 75.0% (3/4)"
    assert cells["rerun"][2:6] == ["all", "test", "0.1.0+abc", "2026-12-23"]
    assert cells["rerun"][6] == "qp" and cells["rerun"][7] == "-"
