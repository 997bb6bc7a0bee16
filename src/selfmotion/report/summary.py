"""Summary metrics of a run, as written to summary.json."""

from __future__ import annotations

from typing import Any

import numpy as np

from selfmotion.sim.loop import RunResult
from selfmotion.validation import FloatArray


def limit_margin(q: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """Distance to the nearer joint limit (rad) per sample and joint; negative if crossed."""
    return np.minimum(q - lower, upper - q)


def summarize(result: RunResult, lower: FloatArray, upper: FloatArray) -> dict[str, Any]:
    """The fields of summary.json for one controller.

    status, stop_time (s or None), stop_reason, stop_joint (1-based or None),
    min_beta (per beta_i, min over the run), min_limit_margin (rad),
    final_error (m, |e| at the last logged sample), cost_C (33), wall_time (s).
    """
    log = result.log
    stop = result.stop
    return {
        "status": result.status,
        "stop_time": None if stop is None else float(stop.time),
        "stop_reason": None if stop is None else stop.reason,
        "stop_joint": None if stop is None else stop.joint,
        "min_beta": [float(v) for v in np.nanmin(log.beta, axis=0)],
        "min_limit_margin": float(np.nanmin(limit_margin(log.q, lower, upper))),
        "final_error": float(np.linalg.norm(log.e[-1])),
        "cost_C": log.cost(),
        "t_end": float(log.t[-1]),
        "wall_time": float(result.wall_time),
    }


SUMMARY_ROWS = (
    ("status", "status"),
    ("stop time (s)", "stop_time"),
    ("stop reason", "stop_reason"),
    ("stop joint", "stop_joint"),
    ("min over i of min_t beta_i", "min_beta"),
    ("min limit margin (rad)", "min_limit_margin"),
    ("final error norm (m)", "final_error"),
    ("cost C (33)", "cost_C"),
    ("wall time (s)", "wall_time"),
)


def format_value(v: Any, digits: int = 4) -> str:
    """A summary value for a Markdown cell ("-" for None, "min x" for a list)."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    if isinstance(v, list):
        return "min " + f"{min(v):.4g}"
    return str(v)


def comparison_table(
    ours: dict[str, dict[str, Any]],
    paper: dict[str, dict[str, Any]] | None,
    paper_label: str = "paper",
) -> list[str]:
    """Markdown rows of the summary fields of both controllers, the paper's beside ours."""
    conv, prop = ours["conventional"], ours["proposed"]
    if paper is None:
        lines = ["| quantity | conventional | proposed |", "|---|---|---|"]
        for label, key in SUMMARY_ROWS:
            lines.append(
                f"| {label} | {format_value(conv.get(key))} | {format_value(prop.get(key))} |"
            )
        return lines
    pc, pp = paper["conventional"], paper["proposed"]
    lines = [
        f"| quantity | conventional (ours) | conventional ({paper_label}) "
        f"| proposed (ours) | proposed ({paper_label}) |",
        "|---|---|---|---|---|",
    ]
    for label, key in SUMMARY_ROWS:
        lines.append(
            f"| {label} | {format_value(conv.get(key))} "
            f"| {format_value(pc.get(key)) if key in pc else ''} "
            f"| {format_value(prop.get(key))} | {format_value(pp.get(key)) if key in pp else ''} |"
        )
    return lines
