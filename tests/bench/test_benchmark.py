"""The benchmark runner, its scores, its files and the command line."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from selfmotion.bench.config import BenchmarkConfig
from selfmotion.bench.metrics import score_run
from selfmotion.bench.runner import run_benchmark
from selfmotion.bench.summary import aggregate
from selfmotion.cli import main
from selfmotion.core.errors import SelfmotionError
from selfmotion.scenarios.generate import GeneratorSettings
from selfmotion.sim.log import RunLog
from selfmotion.sim.loop import RunResult
from selfmotion.sim.safety import StopEvent

SHORT = GeneratorSettings(t_final=0.2)


def _result(q, beta, e, stop=None):
    rows, n = len(q), 2
    log = RunLog.allocate(rows, n, beta.shape[1])
    log.t[:] = np.arange(rows) * 0.1
    log.q[:] = q
    log.qd[:] = 1.0
    log.w[:] = 2.0
    log.beta[:] = beta
    log.e[:] = e
    log.meta["dt"] = 0.1
    return RunResult(log=log, status="stopped" if stop else "completed", stop=stop, wall_time=0.0)


def _score(result):
    return score_run(
        result,
        np.array([-1.0, -1.0]),
        np.array([1.0, 1.0]),
        scenario="s",
        family="f",
        controller="c",
        mode="kinematic",
        tolerance=0.01,
    )


def test_success_needs_completion_limits_positive_beta_and_small_error():
    q = np.zeros((3, 2))
    beta = np.full((3, 3), 0.2)
    e = np.zeros((3, 3))
    good = _score(_result(q, beta, e))
    assert good.success and good.cost_qd == pytest.approx(3 * 2 * 0.1)
    assert good.cost_w == pytest.approx(2.0 * good.cost_qd)
    bad_beta = beta.copy()
    bad_beta[1, 2] = -1e-3
    assert not _score(_result(q, bad_beta, e)).success
    big_e = e.copy()
    big_e[-1, 0] = 0.02
    m = _score(_result(q, beta, big_e))
    assert not m.success and m.final_error == pytest.approx(0.02)
    assert m.rms_error == pytest.approx(np.sqrt(0.02**2 / 3))
    out = q.copy()
    out[-1, 1] = 1.01
    stop = StopEvent(0.2, "joint_limit", 2, 1.0)
    m = _score(_result(out, beta, e, stop))
    assert not m.success and m.limit_violation and m.stop_joint == 2
    assert m.min_limit_margin == pytest.approx(-0.01)


def test_runs_are_the_same_with_one_or_two_workers():
    cfg = BenchmarkConfig(
        scenarios=2,
        seed=3,
        controllers=("conventional", "qp"),
        mode="kinematic",
        workers=1,
        generator=SHORT,
    )
    one = run_benchmark(cfg, progress=False).rows
    two = run_benchmark(BenchmarkConfig(**{**cfg.__dict__, "workers": 2}), progress=False).rows
    assert len(one) == 4
    for a, b in zip(one, two, strict=True):
        assert (a["scenario"], a["controller"]) == (b["scenario"], b["controller"])
        assert a["final_error"] == b["final_error"] and a["cost_qd"] == b["cost_qd"]


def test_config_rejects_bad_input():
    with pytest.raises(SelfmotionError, match="unknown controller"):
        BenchmarkConfig(controllers=("nope",)).validated()
    with pytest.raises(SelfmotionError, match="mode"):
        BenchmarkConfig(mode="fast").validated()
    with pytest.raises(SelfmotionError, match="scenarios"):
        BenchmarkConfig(scenarios=0).validated()


def test_the_command_writes_table_summary_and_plots(tmp_path, capsys):
    out = tmp_path / "b"
    code = main(
        [
            "benchmark",
            "--scenarios",
            "2",
            "--controllers",
            "conventional",
            "dls",
            "--mode",
            "kinematic",
            "--workers",
            "1",
            "--t-final",
            "0.2",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert code == 0
    with (out / "runs.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 and {r["controller"] for r in rows} == {"conventional", "dls"}
    summary = json.loads((out / "summary.json").read_text())
    for name in ("conventional", "dls"):
        mine = [r for r in rows if r["controller"] == name]
        rate = sum(r["success"] == "True" for r in mine) / len(mine)
        assert summary["controllers"][name]["success_rate"] == pytest.approx(rate)
    for png in ("success.png", "errors.png", "margins.png"):
        assert (out / png).stat().st_size > 0
    assert "success" in (out / "summary.md").read_text()


def test_the_command_reports_bad_input(tmp_path, capsys):
    assert main(["benchmark", "--controllers", "nope", "--out", str(tmp_path)]) == 2
    assert "unknown controller" in capsys.readouterr().err
    assert main(["benchmark", "--mode", "fast", "--out", str(tmp_path)]) == 2
    assert main(["benchmark", "--robot", "no_such_arm", "--out", str(tmp_path)]) == 2


def test_aggregate_counts():
    rows = [
        {
            "success": True,
            "completed": True,
            "limit_violation": False,
            "stop_reason": "",
            "beta_positive": True,
            "final_error": 0.001,
            **dict.fromkeys(_keys(), 1.0),
        },
        {
            "success": False,
            "completed": False,
            "limit_violation": True,
            "stop_reason": "joint_limit",
            "beta_positive": False,
            "final_error": 0.1,
            **dict.fromkeys(_keys(), 3.0),
        },
    ]
    a = aggregate(rows)
    assert a["success_rate"] == 0.5 and a["limit_violations"] == 1
    assert a["median_rms_error"] == pytest.approx(2.0)
    assert a["median_final_error_completed"] == pytest.approx(0.001)


def _keys():
    return (
        "min_limit_margin",
        "min_manipulability",
        "rms_error",
        "cost_qd",
        "cost_w",
        "peak_torque",
        "resolve_us_median",
        "resolve_us_p95",
        "step_us_median",
        "step_us_p95",
    )


def test_the_table_reads_back_and_pairwise_counts(tmp_path):
    from selfmotion.bench.run_table import read_table, write_table
    from selfmotion.bench.summary import pairwise

    rows = run_benchmark(
        BenchmarkConfig(
            scenarios=2,
            controllers=("conventional", "dls"),
            mode="kinematic",
            workers=1,
            generator=SHORT,
        ),
        progress=False,
    ).rows
    write_table(rows, tmp_path)
    back = read_table(tmp_path / "runs.csv")
    assert [r["final_error"] for r in back] == [r["final_error"] for r in rows]
    assert [r["success"] for r in back] == [r["success"] for r in rows]
    wl = pairwise(back, ("conventional", "dls"), "conventional")
    assert wl["conventional"] == {"wins": 0, "losses": 0}
    ok = {(r["controller"], r["scenario"]): r["success"] for r in back}
    scen = {r["scenario"] for r in back}
    assert wl["dls"]["wins"] == sum(ok["dls", s] and not ok["conventional", s] for s in scen)


def test_parquet_table_when_pyarrow_is_installed(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    from selfmotion.bench.run_table import write_table

    rows = [{"scenario": "s", "controller": "c", "success": True, "final_error": 0.5}]
    paths = write_table(rows, tmp_path)
    assert tmp_path / "runs.parquet" in paths
    assert pq.read_table(tmp_path / "runs.parquet").to_pylist() == rows
