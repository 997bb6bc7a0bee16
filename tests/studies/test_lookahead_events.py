"""selfmotion.studies.lookahead_events: the planner's event log summarised."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from selfmotion.core.errors import SelfmotionError
from selfmotion.studies.lookahead_events import event_summary, load_events, solve_stats


def _events() -> list[dict[str, object]]:
    out: list[dict[str, object]] = []
    for run in (0, 1):
        out.append(
            {
                "run": run,
                "status": "global:Solve_Succeeded",
                "solve_time": 0.1 + run,
                "wall_time": 0.2 + run,
                "iterations": 20 + run,
                "start": 0.0,
                "t": 0.0,
                "budget": 5.0,
                "fallback": False,
                "following": run == 1,
            }
        )
        out.append(
            {
                "run": run,
                "status": "ok",
                "solve_time": 0.008,
                "wall_time": 0.01,
                "start": 0.0,
                "t": 0.0,
                "budget": 1.0,
                "fallback": False,
            }
        )
        for k in range(1, 4):
            late = run == 1 and k == 3
            out.append(
                {
                    "run": run,
                    "status": "over_budget" if late else "ok",
                    "solve_time": 0.2 if late else 0.004,
                    "wall_time": 0.005,
                    "start": 0.1 * k,
                    "t": 0.1 * k,
                    "budget": 0.1,
                    "fallback": late,
                }
            )
    return out  # fmt: skip


def test_counts_add_up() -> None:
    s = event_summary(_events())
    assert s["runs"] == 2 and s["events"] == 10
    assert s["global"]["count"] + s["initial"]["count"] + s["replans"]["count"] == s["events"]
    assert (s["global"]["count"], s["initial"]["count"], s["replans"]["count"]) == (2, 2, 6)
    assert s["fallbacks"] == 1 and s["fallback_reasons"] == {"over_budget": 1}
    assert s["runs_with_fallback"] == [1] and s["global_following"] == [1]
    assert s["replans_over_budget"] == 1 and s["clock"] == "cpu"
    assert s["global"]["max_ms"] == pytest.approx(1100.0)
    assert s["global_wall"]["median_ms"] == pytest.approx(700.0)


def test_stats_of_nothing_and_of_one() -> None:
    assert solve_stats([]) == {"count": 0}
    assert solve_stats([0.002]) == {"count": 1, "median_ms": 2.0, "p95_ms": 2.0, "p99_ms": 2.0,
                                    "max_ms": 2.0}  # fmt: skip


def test_a_run_judged_on_the_wall_clock_reads_as_wall() -> None:
    """Every event carries wall_time now; on the wall clock (the default) solve_time is
    it, so the summary says "wall" (it once said "cpu" whenever wall_time was there)."""
    events = [dict(e, solve_time=e["wall_time"]) for e in _events()]
    assert event_summary(events)["clock"] == "wall"
    assert event_summary(_events())["clock"] == "cpu"


def test_log_and_summary_files_agree(tmp_path: Path) -> None:
    log = tmp_path / "look.jsonl"
    log.write_text("".join(json.dumps(e) + "\n" for e in _events()) + "\n")
    summary = load_events(log)
    (tmp_path / "events_summary.json").write_text(json.dumps(summary))
    assert load_events(tmp_path / "events_summary.json") == summary
    (tmp_path / "bad.jsonl").write_text('{"run": 0}\n')
    with pytest.raises(SelfmotionError, match="not an event log"):
        load_events(tmp_path / "bad.jsonl")
