"""The benchmark's feasibility ceiling: the ``feasible`` column, the summary's
``feasibility`` object and table, the oracle's cache on a rerun,
``--no-feasibility``, and a missing casadi (every verdict unknown, one line why).

Most tests stub the oracle (``check_one``) with fixed verdicts; one runs the
real oracle on two tiny scenarios, twice, the second time from its cache."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import pytest

from selfmotion.bench import feasibility_batch as batch
from selfmotion.bench.config import BenchmarkConfig
from selfmotion.bench.feasibility import FeasibilityOptions
from selfmotion.bench.feasibility_summary import clean_end, feasibility_summary
from selfmotion.bench.runner import run_benchmark
from selfmotion.bench.stats import wilson
from selfmotion.cli import main
from selfmotion.core.errors import SelfmotionError
from selfmotion.feasibility import _casadi
from selfmotion.scenarios.generate import GeneratorSettings

FIXED = {0: "feasible", 1: "infeasible", 2: "unknown"}


def _cli(out: Path, *extra: str, scenarios: int = 3) -> list[str]:
    return ["benchmark", "--scenarios", str(scenarios), "--controllers", "conventional",
            "dls", "--t-final", "0.2", "--workers", "1", "--no-progress", "--out", str(out),
            *extra]


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "runs.csv").open() as fh:
        return list(csv.DictReader(fh))


@pytest.fixture
def stub(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """check_one returns FIXED[index] without solving; the list collects the indices asked."""
    calls: list[int] = []

    def fake(job: batch.BatchJob) -> dict[str, Any]:
        calls.append(job.index)
        return {"index": job.index, "status": FIXED[job.index], "cached": False,
                "solve_time": 0.5, "note": "stub" if FIXED[job.index] == "unknown" else ""}

    monkeypatch.setattr(_casadi, "require_casadi", lambda: object())
    monkeypatch.setattr(batch, "check_one", fake)
    return calls


def test_wilson_interval_known_values() -> None:
    lo, hi = wilson(1, 2)
    assert lo == pytest.approx(0.09453, abs=1e-5) and hi == pytest.approx(0.90547, abs=1e-5)
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.27753, abs=1e-5)
    lo, hi = wilson(196, 196)
    assert hi == 1.0 and lo == pytest.approx(0.98078, abs=1e-5)
    assert all(math.isnan(v) for v in wilson(0, 0))


def _row(controller: str, feasible: str, **kw: Any) -> dict[str, Any]:
    base = {"controller": controller, "feasible": feasible, "success": False,
            "completed": True, "limit_violation": False, "within_limits": True,
            "final_error": 0.02}
    return {**base, **kw}


def test_feasibility_summary_counts_ceiling_and_clean_ends() -> None:
    rows = [
        _row("a", "feasible", success=True, final_error=1e-4),
        _row("a", "feasible"),
        _row("a", "infeasible"),  # completed, error reported: clean
        _row("a", "unknown", success=True),
        _row("b", "feasible", success=True),
        _row("b", "feasible", success=True),
        _row("b", "infeasible", completed=False, limit_violation=True, within_limits=False),
    ]
    verdicts = {0: "feasible", 1: "feasible", 2: "infeasible", 3: "unknown"}
    f = feasibility_summary(rows, ["a", "b"], 4, verdicts, {"reason": None})
    assert (f["feasible"], f["infeasible"], f["unknown"]) == (2, 1, 1)
    assert f["ceiling"] == 0.5 and f["ceiling_ci95"] == pytest.approx(list(wilson(2, 4)))
    assert f["infeasible_scenarios"] == [2] and f["unknown_scenarios"] == [3]
    a, b = f["controllers"]["a"], f["controllers"]["b"]
    assert a["success_rate_feasible"] == 0.5 and a["feasible_runs"] == 2
    assert a["success_rate_feasible_ci95"] == pytest.approx(list(wilson(1, 2)))
    assert (a["infeasible_runs"], a["infeasible_clean"], a["infeasible_limit_stops"]) == (1, 1, 0)
    assert b["success_rate_feasible"] == 1.0
    assert (b["infeasible_clean"], b["infeasible_limit_stops"]) == (0, 1)
    # a stop by the method itself (singular) is clean; a non-finite final error is not
    assert clean_end(_row("c", "infeasible", completed=False))
    assert not clean_end(_row("c", "infeasible", final_error=float("nan")))


def test_the_column_and_the_summary_agree(tmp_path: Path, stub: list[int]) -> None:
    out = tmp_path / "b"
    assert main(_cli(out)) == 0
    assert sorted(stub) == [0, 1, 2]  # one oracle job per scenario, not per run
    rows = _rows(out)
    assert len(rows) == 6
    for r in rows:
        assert r["feasible"] == FIXED[int(r["scenario"].split("-")[1])]
    f = json.loads((out / "summary.json").read_text())["feasibility"]
    assert f["computed"] and f["reason"] is None
    assert (f["feasible"], f["infeasible"], f["unknown"]) == (1, 1, 1)
    assert f["ceiling"] == pytest.approx(1 / 3)
    assert f["unknown_notes"] == ["stub"] and f["cached"] == 0
    for name in ("conventional", "dls"):
        c = f["controllers"][name]
        mine = [r for r in rows if r["controller"] == name and r["feasible"] == "feasible"]
        k = sum(r["success"] == "True" for r in mine)
        assert c["feasible_runs"] == len(mine) == 1
        assert c["success_rate_feasible"] == k / len(mine)
        assert c["infeasible_runs"] == 1
    md = (out / "summary.md").read_text()
    assert "Feasibility ceiling" in md and "| success on feasible | 95 % CI |" in md
    assert "success 95 % CI" in md


def test_no_feasibility_leaves_the_column_empty(tmp_path: Path, stub: list[int]) -> None:
    out = tmp_path / "b"
    assert main(_cli(out, "--no-feasibility", scenarios=2)) == 0
    assert stub == []
    assert {r["feasible"] for r in _rows(out)} == {""}
    f = json.loads((out / "summary.json").read_text())["feasibility"]
    assert f == {"computed": False, "reason": "skipped (--no-feasibility)"}
    assert "Feasibility: not computed" in (out / "summary.md").read_text()
    # the library default asks nothing either
    cfg = BenchmarkConfig(scenarios=1, controllers=("conventional",), workers=1,
                          generator=GeneratorSettings(t_final=0.1))
    res = run_benchmark(cfg, progress=False)
    assert res.feasibility is None and res.rows[0]["feasible"] == ""


def test_missing_casadi_gives_unknown_with_the_reason(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def missing() -> Any:
        raise SelfmotionError("the feasibility oracle needs casadi (with IPOPT): "
                              "pip install 'selfmotion[feasibility]'")

    monkeypatch.setattr(_casadi, "require_casadi", missing)
    out = tmp_path / "b"
    assert main(_cli(out, scenarios=2)) == 0
    assert {r["feasible"] for r in _rows(out)} == {"unknown"}
    f = json.loads((out / "summary.json").read_text())["feasibility"]
    assert f["unknown"] == 2 and f["feasible"] == f["infeasible"] == 0
    assert f["ceiling"] is None and "needs casadi" in f["reason"]
    md = (out / "summary.md").read_text()
    lines = [ln for ln in md.splitlines() if "needs casadi" in ln]
    assert len(lines) == 1 and lines[0].startswith("Feasibility unknown:")


@pytest.mark.slow
def test_the_real_oracle_end_to_end_and_its_cache_on_a_rerun(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("casadi")
    cache = tmp_path / "cache"
    args = ["--feasibility-cache", str(cache), "--workers", "2"]
    first = tmp_path / "first"
    assert main(_cli(first, *args, scenarios=2)) == 0
    f1 = json.loads((first / "summary.json").read_text())["feasibility"]
    assert f1["cached"] == 0 and f1["solved"] == 2 and f1["cache_dir"] == str(cache.resolve())
    assert f1["feasible"] + f1["infeasible"] + f1["unknown"] == 2
    assert len(list(cache.glob("*.json"))) == 2
    assert {r["feasible"] for r in _rows(first)} <= {"feasible", "infeasible", "unknown"}

    from selfmotion.feasibility.oracle import Oracle

    def no_solving(self: Oracle, scenario: Any) -> Any:
        raise AssertionError("the oracle solved on a rerun")

    monkeypatch.setattr(Oracle, "check", no_solving)  # forked workers inherit it
    again = tmp_path / "again"
    assert main(_cli(again, *args, scenarios=2)) == 0
    f2 = json.loads((again / "summary.json").read_text())["feasibility"]
    assert f2["cached"] == 2 and f2["solved"] == 0 and f2["unknown_notes"] == []
    for k in ("feasible", "infeasible", "unknown", "ceiling"):
        assert f2[k] == f1[k]
    assert [r["feasible"] for r in _rows(again)] == [r["feasible"] for r in _rows(first)]


def test_options_use_the_benchmark_tolerance(stub: list[int]) -> None:
    from selfmotion.bench.feasibility import feasibility_jobs
    from selfmotion.feasibility.oracle_settings import OracleSettings

    cfg = BenchmarkConfig(scenarios=2, tolerance=0.02, generator=GeneratorSettings(t_final=1.0))
    jobs = feasibility_jobs(cfg, FeasibilityOptions(settings=OracleSettings(knots=10)))
    assert [j.index for j in jobs] == [0, 1]
    assert all(j.settings.tolerance == 0.02 and j.settings.knots == 10 for j in jobs)
    assert all(j.generator == cfg.generator and j.seed == cfg.seed for j in jobs)
