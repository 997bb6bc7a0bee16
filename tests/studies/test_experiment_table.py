"""selfmotion.studies.experiment_cases / experiment_table and their report (docs/experiment.md)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import pytest

from selfmotion.report.experiment_table import SENSITIVITY, experiment_markdown, outcome, tables
from selfmotion.studies.experiment_cases import KINDS, cases, settings
from selfmotion.studies.experiment_table import ExperimentTable, run_case

from .helpers import table_rows


def test_the_cases_are_the_docs_58_runs_each_once() -> None:
    all_cases = cases()
    keys = [c.key for c in all_cases]
    assert len(keys) == len(set(keys))
    assert sum(len(c.kinds) for c in all_cases) == 58  # README: 58 MuJoCo runs
    assert set(SENSITIVITY) <= set(keys)
    base = next(c for c in all_cases if c.key == "defaults")
    s = settings(replace(base, payload=0.0, dt=1e-3), "proposed")
    assert s.kinds == ("proposed",) and s.payload == 0.0 and s.dt == 1e-3
    assert s.options.projection == "eq45" and s.coast == 0.0


def _metrics(key: str, kind: str, stopped: bool) -> dict[str, Any]:
    peak = {"value": 3.5, "motor": 2, "motor1": 1.5}
    return {
        "case": key, "kind": kind, "engine": "python",
        "status": "stopped" if stopped else "completed",
        "stop": {"reason": "joint_limit", "time": 0.512, "joint": 1, "motor": None}
        if stopped else None,
        "t_end": 10.0, "min_beta": 0.002, "min_beta_index": 1, "min_margin": 0.0102,
        "min_margin_joint": 1, "past_limit": 0.0, "past_limit_joint": 1, "time_past_limit": 0.0,
        "final_error": 0.0073, "peak_after_startup": peak, "peak_stop_window": peak,
        "peak_overall": peak, "startup_time_above_fault": 0.004, "first_overcurrent": None,
        "tau0": [0.0, 12.0, -3.0, 0, 0, 0, 0], "command_current0": [0.1] * 7,
        "velocity_gain_K": [1.0] * 7, "wall_time": 1.0,
    }  # fmt: skip


def test_every_table_has_its_rows_from_synthetic_runs() -> None:
    all_cases = cases()
    results = {(c.key, k): _metrics(c.key, k, k == "conventional")
               for c in all_cases for k in c.kinds}  # fmt: skip
    table = ExperimentTable(results, all_cases, {}, 12.0, 2)
    text = experiment_markdown(table)
    sections = [line for line in text.splitlines() if line.startswith("## ")]
    assert len(sections) == 6
    rows = table_rows(text)
    first = rows[1:3]
    assert [r[0] for r in first] == list(KINDS)
    assert "joint limit 0.512 s (q1)" in first[0][2] and "**completes**" in first[1][2]
    assert sum(r[0].startswith("`sec51`, payload") for r in rows) == 1
    assert text.endswith("58 MuJoCo runs (python loop), 2 workers, wall 12.0 s; "
                         "sum of run times 58.0 s")  # fmt: skip
    assert tables(results, all_cases) in text


def test_outcome_words() -> None:
    r = _metrics("x", "proposed", True)
    assert outcome(r) == "joint limit 0.512 s"
    r["stop"] = {"reason": "motor_current_fault", "time": 0.0035, "motor": 7, "joint": None}
    assert outcome(r) == "current fault, motor 7, 3.5 ms"
    assert outcome({"status": "error", "error": "E: x"}) == "raises E: x"


@pytest.mark.slow
def test_one_short_case_on_mujoco() -> None:
    base = next(c for c in cases() if c.key == "defaults")
    r = run_case(replace(base, t_final=0.05), "proposed")
    assert r["status"] in ("completed", "stopped"), r.get("error")
    assert r["case"] == "defaults" and r["kind"] == "proposed"
    assert r["t_end"] <= 0.05 + 1e-9 and len(r["tau0"]) == 7
    assert r["min_margin"] > 0.0 and r["peak_overall"]["value"] > 0.0
