"""`selfmotion benchmark --task pose`: the pose families, the orientation columns, the
orientation tolerance in success, and the pose oracle's verdicts on the same tolerance."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from selfmotion.cli import main


@pytest.mark.slow
def test_a_pose_benchmark_scores_orientation(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    argv = [
        "benchmark", "--task", "pose", "--scenarios", "2", "--controllers", "wln",
        "--t-final", "1.5", "--workers", "1", "--no-progress",
        "--feasibility-cache", str(tmp_path / "cache"), "--out", str(out),
    ]  # fmt: skip
    assert main(argv) == 0
    rows = list(csv.DictReader((out / "runs.csv").open()))
    assert [r["family"] for r in rows] == ["pose_hold", "pose_path"]
    for r in rows:
        final = float(r["final_orientation_error"])
        assert 0.0 <= final < float(r["rms_orientation_error"])  # deg, the error fell
        assert r["feasible"] == "feasible"  # targets are FK of in-limit configurations
    summary = (out / "summary.md").read_text()
    assert "Orientation error on the pose task" in summary
    assert "2 feasible, 0 infeasible (0 proved), 0 unknown of 2 scenarios" in summary
    meta = json.loads((out / "summary.json").read_text())["meta"]
    assert meta["task"] == "pose" and meta["orientation_tolerance"] == 1.0
    # a tolerance no run meets makes every pose run fail, the position error unchanged
    strict = tmp_path / "strict"
    strict_argv = [*argv[:-1], str(strict), "--orientation-tolerance", "1e-9", "--no-feasibility"]
    assert main(strict_argv) == 0
    strict_rows = list(csv.DictReader((strict / "runs.csv").open()))
    assert all(r["success"] == "False" for r in strict_rows)
    assert [r["final_error"] for r in strict_rows] == [r["final_error"] for r in rows]
