"""Success counts the velocity and effort limits (issue 21; docs/benchmark.md "Success")."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from selfmotion.bench.config import BenchmarkConfig
from selfmotion.bench.metrics import RunMetrics, score_run
from selfmotion.bench.runner import run_benchmark
from selfmotion.bench.summary import aggregate
from selfmotion.cli import main
from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.limits import ArmLimits
from selfmotion.scenarios.generate import GeneratorSettings
from selfmotion.sim.log import RunLog
from selfmotion.sim.loop import RunResult
from selfmotion.studies.folders import read_runs

ROOT = Path(__file__).resolve().parents[2]
LIMITS = ArmLimits(
    lower=np.array([-1.0, -1.0]),
    upper=np.array([1.0, 1.0]),
    velocity=np.array([2.0, 1.0]),
    effort=np.array([100.0, 10.0]),
    acceleration=np.full(2, np.inf),
)


def _result(tau: np.ndarray, qd: np.ndarray) -> RunResult:
    rows, n = qd.shape
    log = RunLog.allocate(rows, n, 2)
    log.t[:] = np.arange(rows) * 0.1
    log.q[:] = 0.0
    log.qd[:] = qd
    log.w[:] = 1.0
    log.beta[:] = 0.5
    log.e[:] = 0.0
    log.tau[:] = tau
    log.meta["dt"] = 0.1
    return RunResult(log=log, status="completed", stop=None, wall_time=0.0)


def _score(result: RunResult, criterion: str, mode: str = "dynamic") -> RunMetrics:
    return score_run(
        result, LIMITS.lower, LIMITS.upper, scenario="s", family="f", controller="c",
        mode=mode, arm=LIMITS, criterion=criterion,
    )  # fmt: skip


def test_a_run_over_a_torque_limit_fails_as_torque_limit_with_its_joint_and_ratio() -> None:
    tau = np.array([[10.0, 3.0], [-40.0, 5.0], [20.0, -12.5], [0.0, 1.0]])
    qd = np.full((4, 2), 0.5)
    m = _score(_result(tau, qd), "all")
    assert not m.success and m.success_position
    assert m.limit_fault == "torque_limit" and m.fault_time == pytest.approx(0.2)
    assert m.torque_joint == 2 and m.torque_ratio == pytest.approx(1.25)
    assert m.torque_time == pytest.approx(0.2)
    assert m.velocity_ratio == pytest.approx(0.5) and m.velocity_joint == 2
    # the run is scored, not stopped: the status and the old criterion are unchanged
    assert m.status == "completed" and m.completed
    for criterion in ("position", "position+velocity"):  # torque not counted
        other = _score(_result(tau, qd), criterion)
        assert other.success and other.limit_fault == "" and math.isnan(other.fault_time)
        assert other.torque_ratio == m.torque_ratio  # measured whatever the criterion


def test_the_earlier_excess_is_the_fault_and_velocity_counts_without_torque() -> None:
    tau = np.array([[10.0, 3.0], [10.0, 3.0], [200.0, 3.0]])
    qd = np.array([[0.0, 0.0], [0.0, 1.5], [0.0, 0.0]])  # 1.5 of 1 rad/s at t = 0.1
    m = _score(_result(tau, qd), "all")
    assert m.limit_fault == "velocity_limit" and m.fault_time == pytest.approx(0.1)
    assert m.velocity_joint == 2 and m.velocity_ratio == pytest.approx(1.5)
    assert m.torque_ratio == pytest.approx(2.0) and m.torque_time == pytest.approx(0.2)
    assert _score(_result(tau, qd), "position+velocity").limit_fault == "velocity_limit"
    # kinematic mode has no torque (NaN): only the velocity limit can count
    kin = _score(_result(np.full((3, 2), np.nan), qd), "all", "kinematic")
    assert kin.limit_fault == "velocity_limit" and math.isnan(kin.torque_ratio)
    calm = _score(_result(np.full((3, 2), np.nan), qd * 0.5), "all", "kinematic")
    assert calm.success and calm.limit_fault == ""


def test_a_criterion_other_than_position_needs_the_limits() -> None:
    res = _result(np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(SelfmotionError, match="needs the arm's limits"):
        score_run(res, LIMITS.lower, LIMITS.upper, scenario="s", family="f", controller="c",
                  mode="dynamic", criterion="all")
    with pytest.raises(SelfmotionError, match="unknown --limits"):
        _score(res, "velocity")


def test_the_summary_counts_faults_and_old_successes_over_a_limit() -> None:
    tau = np.array([[10.0, 3.0], [-40.0, 12.0]])
    rows = [
        _score(_result(tau, np.zeros((2, 2))), "all").row(),
        _score(_result(tau * 0.5, np.zeros((2, 2))), "all").row(),
    ]
    a = aggregate(rows)
    assert a["success_rate"] == 0.5 and a["success_rate_position"] == 1.0
    assert a["torque_faults"] == 1 and a["position_successes_over_torque"] == 1
    assert a["faults_at_start"] == 0  # the excess is at t = 0.1 s
    assert a["max_torque_ratio"] == pytest.approx(1.2)


def test_limits_position_reproduces_the_committed_success() -> None:
    """`--limits position` scores runs as every table before issue 21 did: the first
    scenarios of the committed WAM seed-0 set come out as committed."""
    folder = ROOT / "docs" / "results" / "wam_seed0_4s_mixed_benchmark_baselines"
    committed = {(r["scenario"], r["controller"]): r for r in read_runs(folder)}
    cfg = BenchmarkConfig(
        robot="wam", scenarios=3, seed=0, controllers=("conventional", "proposed"),
        workers=1, generator=GeneratorSettings(t_final=4.0), limits="position",
    )  # fmt: skip
    rows = run_benchmark(cfg, progress=False).rows
    assert len(rows) == 6
    for r in rows:
        old = committed[(r["scenario"], r["controller"])]
        assert r["success"] == old["success"] == r["success_position"]
        assert r["final_error"] == pytest.approx(old["final_error"], rel=1e-9, abs=1e-15)
        assert r["limits"] == "position" and r["limit_fault"] == ""
    # under `all` the same runs keep their old verdict in success_position
    allc = run_benchmark(BenchmarkConfig(**{**cfg.__dict__, "limits": "all"}), progress=False)
    for a, p in zip(allc.rows, rows, strict=True):
        assert a["success_position"] == p["success"]
        assert a["success"] == (p["success"] and a["limit_fault"] == "")


def test_bad_limit_flags_give_one_line_errors(tmp_path: Path, capsys) -> None:
    out = str(tmp_path / "out")
    for argv, field in (
        (["--limits", "torque"], "--limits"),
        (["--velocity-limit=-1"], "--velocity-limit"),
        (["--effort-limit", "nan"], "--effort-limit"),
        (["--scenarios", "1", "--effort-limit", "1,2"], "--effort-limit"),
    ):
        assert main(["benchmark", *argv, "--out", out]) == 2
        err = capsys.readouterr().err.strip()
        assert field in err and "\n" not in err, err
        assert not Path(out).exists()
