"""The obstacle family's results (docs/obstacles.md, section 10, "Benchmark results"),
re-summarised from a ``selfmotion benchmark --family obstacle`` folder.

Rows are kept for the scenarios on which *every* controller of the run
finished (a run interrupted mid-scenario leaves one scenario partly done; it
is dropped so that every method is scored on the same scenarios) and
summarised again with :func:`selfmotion.bench.summary.summarize_runs`; the
meta gains ``scenarios_complete``, ``runs_complete`` and ``run_time_sum_s``.
A run killed before it wrote summary.json (only stream.csv) gets its meta
from the rows, the wall time and the worker count given, marked interrupted.

:func:`resummarise` returns the data (it writes nothing);
:mod:`selfmotion.report.obstacle_table` renders the table and, if asked,
writes the re-made summary back into the folder.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from selfmotion.bench.summary import summarize_runs
from selfmotion.core.errors import SelfmotionError
from selfmotion.studies.folders import read_json, read_runs

__all__ = ["ObstacleResult", "complete_rows", "meta_from_rows", "resummarise"]


@dataclass(frozen=True)
class ObstacleResult:
    """A folder re-summarised: ``doc`` is summary.json's content (``meta`` and the
    summary, whose ``obstacle`` object the table shows); ``rows`` the rows kept."""

    folder: Path
    doc: dict[str, Any]
    rows: list[dict[str, Any]]


def complete_rows(
    rows: Sequence[dict[str, Any]], controllers: Sequence[str]
) -> list[dict[str, Any]]:
    """The rows of the scenarios that every one of ``controllers`` finished."""
    done: dict[str, set[str]] = {}
    for r in rows:
        done.setdefault(str(r["scenario"]), set()).add(str(r["controller"]))
    keep = {s for s, cs in done.items() if set(controllers) <= cs}
    return [r for r in rows if str(r["scenario"]) in keep]


def meta_from_rows(
    rows: Sequence[dict[str, Any]], wall_time: float, workers: int
) -> dict[str, Any]:
    """The meta of a run stopped before it wrote summary.json, from its streamed rows
    (the benchmark defaults of the obstacle table: 200 scenarios, seed 0, 4 s, 1 ms)."""
    if not rows:
        raise SelfmotionError("stream.csv holds no row: nothing to summarise")
    controllers = list(dict.fromkeys(str(r["controller"]) for r in rows))
    robot = str(rows[0]["scenario"]).rsplit("-", 2)[0]
    return {
        "robot": {"wam7": "wam"}.get(robot, robot), "scenarios": 200, "seed": 0,
        "family": "obstacle", "mode": str(rows[0]["mode"]), "t_final": 4.0, "dt": 1e-3,
        "tolerance": 0.01, "workers": workers, "loop": "auto", "interrupted": True,
        "controllers": controllers, "wall_time_s": wall_time, "runs": len(rows),
        "runs_total": 200 * len(controllers),
        "meta_from": "stream.csv (the run was stopped before writing summary.json)",
    }  # fmt: skip


def resummarise(folder: Path, wall_time: float = math.nan, workers: int = 2) -> ObstacleResult:
    """``folder``'s summary re-made from its complete scenarios (module docstring);
    ``wall_time`` (s) and ``workers`` are used only when it has no summary.json."""
    if not folder.is_dir():
        raise SelfmotionError(f"benchmark folder {folder} does not exist")
    rows = read_runs(folder)
    if (folder / "summary.json").is_file():
        previous = read_json(folder / "summary.json")
        meta = dict(previous["meta"])
    else:
        previous = {}
        meta = meta_from_rows(rows, wall_time, workers)
    controllers = list(meta["controllers"])
    for r in rows:  # read_table turns "" and text into str, numbers into float
        r["obstacle_feasible"] = str(r.get("obstacle_feasible", ""))
        r["clearance_pair"] = str(r.get("clearance_pair", ""))
    rows = complete_rows(rows, controllers)
    if not rows:
        raise SelfmotionError(f"{folder}: no scenario was finished by every controller")
    summary = summarize_runs(rows, controllers)
    summary["feasibility"] = previous.get("feasibility", {"computed": False, "reason": "skipped"})
    if "obstacle" not in summary:
        raise SelfmotionError(f"{folder} is not an obstacle-family run (no obstacle rows)")
    meta = {
        **meta,
        "scenarios_complete": len({r["scenario"] for r in rows}),
        "runs_complete": len(rows),
        "run_time_sum_s": sum(float(r["wall_time"]) for r in rows),
    }
    return ObstacleResult(folder, {"meta": meta, **summary}, rows)
