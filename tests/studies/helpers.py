"""Synthetic benchmark folders for the studies' tests: rows with every column of a
``selfmotion benchmark`` runs.csv, and the summary.json the command would write."""

from __future__ import annotations

import csv
import gzip
import json
import re
from pathlib import Path
from typing import Any

from selfmotion.bench.feasibility_summary import feasibility_summary
from selfmotion.bench.summary import summarize_runs

# One row of a real `selfmotion benchmark --scenarios 2 --t-final 0.2` run (WAM).
TEMPLATE: dict[str, Any] = {
    "scenario": "wam7-0000-figure8", "family": "figure8", "controller": "conventional",
    "mode": "dynamic", "loop": "compiled", "status": "completed", "stop_reason": "",
    "stop_time": float("nan"), "stop_joint": 0, "t_end": 0.2, "completed": True,
    "within_limits": True, "beta_positive": True, "final_error": 0.0026, "rms_error": 0.0029,
    "success": True, "limit_violation": False, "min_limit_margin": 0.327, "min_beta": 0.0908,
    "min_manipulability": 0.0908, "cost_w": 0.741, "cost_qd": 0.741, "peak_torque": 107.2,
    "peak_torque_ratio": float("nan"), "peak_torque_joint": 0, "task_error_integral": 0.00058,
    "resolve_us_median": float("nan"), "resolve_us_p95": float("nan"), "step_us_median": 12.0,
    "step_us_p95": 12.0, "wall_time": 0.0024, "contact": False, "min_clearance": float("nan"),
    "clearance_pair": "", "obstacle_feasible": "", "feasible": "",
}  # fmt: skip

FAMILIES = ("figure8", "line", "toward_limit", "large_error")


def row(index: int, controller: str, **changes: Any) -> dict[str, Any]:
    """The template row for scenario ``index`` and ``controller``, with ``changes``;
    a failed run (``success=False``) is a joint-limit stop unless told otherwise."""
    family = FAMILIES[index % len(FAMILIES)]
    r = {**TEMPLATE, "scenario": f"wam7-{index:04d}-{family}", "family": family,
         "controller": controller}  # fmt: skip
    if changes.get("success") is False and "limit_violation" not in changes:
        r.update(status="stopped", stop_reason="joint_limit", completed=False,
                 within_limits=False, limit_violation=True)  # fmt: skip
    r.update(changes)
    return r


def write_runs(folder: Path, rows: list[dict[str, Any]], name: str = "runs.csv") -> Path:
    """``rows`` as runs.csv (or runs.csv.gz, or stream.csv) in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    plain = folder / "runs.tmp.csv"
    with plain.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    target = folder / name
    if name.endswith(".gz"):
        target.write_bytes(gzip.compress(plain.read_bytes()))
        plain.unlink()
    else:
        plain.rename(target)
    return target


def meta(controllers: list[str], **changes: Any) -> dict[str, Any]:
    """A summary.json meta like the benchmark's."""
    out: dict[str, Any] = {
        "robot": "wam", "scenarios": 4, "seed": 0, "family": "mixed", "mode": "dynamic",
        "t_final": 0.2, "dt": 0.001, "tolerance": 0.01, "workers": 1, "loop": "auto",
        "runs": 0, "controllers": controllers, "wall_time_s": 12.4,
    }  # fmt: skip
    out.update(changes)
    return out


def write_folder(
    folder: Path, rows: list[dict[str, Any]], gz: bool = False, **meta_changes: Any
) -> Path:
    """A benchmark folder: runs.csv(.gz) and summary.json (summarised as the command does)."""
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    write_runs(folder, rows, "runs.csv.gz" if gz else "runs.csv")
    summary = summarize_runs(rows, controllers)
    scenarios = sorted({r["scenario"] for r in rows})
    verdicts = {int(s.split("-")[1]): r["feasible"] or "unknown"
                for s in scenarios for r in rows if r["scenario"] == s}  # fmt: skip
    summary["feasibility"] = feasibility_summary(rows, controllers, len(scenarios), verdicts)
    m = meta(controllers, runs=len(rows), **meta_changes)
    (folder / "summary.json").write_text(json.dumps({"meta": m, **summary}, default=str))
    return folder


def table_rows(markdown: str) -> list[list[str]]:
    """The cells of every Markdown table row (lines starting with '|'), separator
    rows left out; each row checked to be closed by '|'."""
    out = []
    for line in markdown.splitlines():
        if not line.startswith("|"):
            continue
        assert line.endswith("|"), line
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line[1:-1])]
        if all(set(c) <= {"-"} and c for c in cells):
            continue
        out.append(cells)
    return out
