"""The summary table of both controllers in Markdown (summary.md).

The metrics themselves (:func:`summarize`, :func:`limit_margin`) are the
studies' (:mod:`selfmotion.studies.common`); they are re-exported here.
"""

from __future__ import annotations

from typing import Any

from selfmotion.robot.limits import limit_margin
from selfmotion.studies.common import summarize

__all__ = ["SUMMARY_ROWS", "comparison_table", "format_value", "limit_margin", "summarize"]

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
