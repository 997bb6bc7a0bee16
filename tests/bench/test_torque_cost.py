"""Peak torque against the effort limits and the integrated task error (issue 10)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from selfmotion.bench.metrics import score_run
from selfmotion.bench.summary import summarize_runs, summary_markdown, torque_and_cost
from selfmotion.sim.log import RunLog
from selfmotion.sim.loop import RunResult


def _result(tau: np.ndarray, e: np.ndarray) -> RunResult:
    rows, n = tau.shape
    log = RunLog.allocate(rows, n, 2)
    log.t[:] = np.arange(rows) * 0.1
    log.q[:] = 0.0
    log.qd[:] = 0.0
    log.w[:] = 1.0
    log.beta[:] = 0.5
    log.e[:] = e
    log.tau[:] = tau
    log.meta["dt"] = 0.1
    return RunResult(log=log, status="completed", stop=None, wall_time=0.0)


def _score(result: RunResult, effort: np.ndarray | None):
    return score_run(
        result,
        np.array([-1.0, -1.0]),
        np.array([1.0, 1.0]),
        scenario="s",
        family="f",
        controller="c",
        mode="dynamic",
        effort_limit=effort,
    )


def test_the_worst_joint_relative_to_its_limit_and_the_error_integral():
    tau = np.array([[10.0, -3.0], [-40.0, 5.0], [20.0, 9.0]])
    e = np.array([[0.3, 0.0, 0.4], [0.0, 0.1, 0.0], [0.0, 0.0, 0.0]])
    # Joint 1 peaks at 40 of 100 (0.4), joint 2 at 9 of 10 (0.9): joint 2 is the worst.
    m = _score(_result(tau, e), np.array([100.0, 10.0]))
    assert m.peak_torque == pytest.approx(40.0)
    assert m.peak_torque_ratio == pytest.approx(0.9) and m.peak_torque_joint == 2
    assert m.task_error_integral == pytest.approx((0.5 + 0.1 + 0.0) * 0.1)
    # A model without effort limits (pinocchio stores 1.8e308) has no ratio.
    none = _score(_result(tau, e), np.full(2, np.finfo(float).max))
    assert math.isnan(none.peak_torque_ratio) and none.peak_torque_joint == 0
    assert math.isnan(_score(_result(tau, e), None).peak_torque_ratio)


def test_the_summary_reports_tails_and_runs_over_a_limit():
    rows = [
        {"peak_torque": float(p), "peak_torque_ratio": r, "task_error_integral": 0.01 * p}
        for p, r in zip(range(1, 21), [0.5] * 19 + [1.5], strict=True)
    ]
    out = torque_and_cost(rows)
    assert out["max_peak_torque"] == 20.0 and out["median_peak_torque"] == 10.5
    assert out["p95_peak_torque"] == pytest.approx(np.percentile(np.arange(1, 21), 95))
    assert out["runs_over_torque_limit"] == 1 and out["max_peak_torque_ratio"] == 1.5
    assert out["median_task_error_integral"] == pytest.approx(0.105)
    # Older tables without the columns: NaN, no count.
    old = torque_and_cost([{"peak_torque": 3.0}])
    assert math.isnan(old["median_peak_torque_ratio"]) and old["runs_over_torque_limit"] is None


def test_the_markdown_has_the_torque_table():
    base = {
        "scenario": "s",
        "family": "f",
        "controller": "c",
        "success": True,
        "completed": True,
        "limit_violation": False,
        "stop_reason": "",
        "beta_positive": True,
    }
    row = {
        **base,
        "peak_torque": 5.0,
        "peak_torque_ratio": 0.25,
        "task_error_integral": 0.002,
    }
    for key in (
        "min_limit_margin",
        "min_manipulability",
        "rms_error",
        "final_error",
        "cost_qd",
        "cost_w",
        "resolve_us_median",
        "resolve_us_p95",
        "step_us_median",
        "step_us_p95",
    ):
        row[key] = 1.0
    md = summary_markdown(summarize_runs([row], ["c"]), "# t")
    assert "| c | 5 / 5 / 5 | 0.25 / 0.25 / 0.25 | 0 | 0.002 / 0.002 |" in md


def test_a_family_some_methods_have_no_runs_in_is_summarised_without_them():
    """An interrupted benchmark can hold a family's runs of one method only."""
    row = {"scenario": "s", "family": "f", "controller": "c", "success": True,
           "completed": True, "limit_violation": False, "stop_reason": "",
           "beta_positive": True, "peak_torque": 5.0, "peak_torque_ratio": 0.25,
           "task_error_integral": 0.002}  # fmt: skip
    for key in ("min_limit_margin", "min_manipulability", "rms_error", "final_error",
                "cost_qd", "cost_w", "resolve_us_median", "resolve_us_p95",
                "step_us_median", "step_us_p95"):  # fmt: skip
        row[key] = 1.0
    other = {**row, "family": "g", "controller": "d"}
    summary = summarize_runs([row, other], ["c", "d"])
    assert set(summary["families"]["f"]) == {"c"}
    assert set(summary["families"]["g"]) == {"d"}
