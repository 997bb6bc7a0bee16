"""Writing ``selfmotion sensitivity``: ``sensitivity.json`` and ``sensitivity.md``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from selfmotion.core.output import write_json, write_text
from selfmotion.studies.sensitivity import SensitivityResult

__all__ = ["markdown_table", "write_sensitivity"]


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The sensitivity table as Markdown."""
    head = (
        "| variant | change | conventional | proposed | proposed: min q1 margin (rad) "
        "| proposed: max w_i/w_j | proposed: final error (m) |\n|---|---|---|---|---|---|---|"
    )

    def outcome(r: dict[str, Any]) -> str:
        if r["status"] == "completed":
            return "completed"
        return f"stopped {r['stop_time']:.4f} s (q{r['stop_joint']})"

    lines = [head]
    for row in rows:
        c, p = row["conventional"], row["proposed"]
        lines.append(
            f"| {row['variant']} | {row['change']} | {outcome(c)} | {outcome(p)} "
            f"| {p['min_margin_q1']:.4f} | {p['w_spread']:.3f} | {p['final_error']:.4f} |"
        )
    return "\n".join(lines) + "\n"


def write_sensitivity(result: SensitivityResult, out: Path) -> str:
    """sensitivity.json and sensitivity.md in ``out``; returns the table."""
    write_json(out / "sensitivity.json", result.rows)
    table = markdown_table(result.rows)
    write_text(out / "sensitivity.md", table)
    return table
