"""``selfmotion feasibility``: files written, bad input refused."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from selfmotion.cli import main

pytest.importorskip("casadi")


def test_writes_csv_and_json(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "out"
    args = ["feasibility", "--scenarios", "2", "--t-final", "0.5", "--knots", "10"]
    args += ["--out", str(out), "--cache-dir", str(tmp_path / "cache")]
    assert main(args) == 0
    data = json.loads((out / "feasibility.json").read_text())
    assert sum(data["counts"].values()) == 2
    assert set(data["counts"]) == {"feasible", "infeasible", "unknown"}
    assert [r["index"] for r in data["rows"]] == [0, 1]
    with (out / "feasibility.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 and rows[0]["status"] in ("feasible", "infeasible", "unknown")
    assert "2 scenarios" in capsys.readouterr().out
    assert main(args) == 0  # second run: every verdict from the cache
    assert json.loads((out / "feasibility.json").read_text())["cached"] == 2


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--robot", "kuka"], "--robot must be one of wam, panda"),
        (["--scenarios", "0"], "argument --scenarios: must be a whole number in [1, "),
        (["--margin", "-1"], "argument --margin: must be a number in [0, 1] rad"),
        (["--margin", "5"], "argument --margin: must be a number in [0, 1] rad"),
        (["--workers", "0"], "argument --workers: must be a whole number in [1, "),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path: Path, args: list[str], message: str) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "selfmotion.cli", "feasibility", *args, "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr


def test_pose_families_are_judged_on_the_angle_too(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "pose"
    args = ["feasibility", "--task", "pose", "--scenarios", "2", "--t-final", "1.5"]
    args += ["--knots", "10", "--out", str(out), "--cache-dir", str(tmp_path / "cache")]
    assert main(args) == 0
    data = json.loads((out / "feasibility.json").read_text())
    assert data["task"] == "pose" and data["oracle"]["orientation_tolerance"] == 1.0
    with (out / "feasibility.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    # both targets are the FK of in-limit configurations (pose_hold, pose_path)
    assert [r["scenario"].split("-")[-1] for r in rows] == ["pose_hold", "pose_path"]
    assert [r["status"] for r in rows] == ["feasible", "feasible"]
    assert all(float(r["final_orientation_error"]) < 1.0 for r in rows)
    assert "2 pose scenarios" in capsys.readouterr().out
    # the position cycle's verdicts are other cache entries: nothing is read back for it
    position = tmp_path / "position"
    pos_args = ["feasibility", "--scenarios", "1", "--t-final", "1.5", "--knots", "10"]
    assert main([*pos_args, "--out", str(position), "--cache-dir", str(tmp_path / "cache")]) == 0
    assert json.loads((position / "feasibility.json").read_text())["cached"] == 0
