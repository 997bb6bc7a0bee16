"""The obstacle-family table of docs/obstacles.md (section 10), as Markdown, and the
re-made summary of a folder written back into it.

:func:`table` renders one :class:`~selfmotion.studies.obstacle_table.ObstacleResult`;
:func:`write_docs` puts the tables between ``<!-- obstacle-table:begin -->`` and
``<!-- obstacle-table:end -->``; :func:`rewrite_folder` writes the folder's
runs.csv, summary.json, summary.md and clearance.png from the complete scenarios.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from selfmotion.bench import plots
from selfmotion.bench.run_table import write_table
from selfmotion.bench.summary import write_summary
from selfmotion.report.markers import write_blocks
from selfmotion.sim.scene_setup import D_SAFE
from selfmotion.studies.obstacle_table import ObstacleResult

__all__ = ["BEGIN", "END", "rewrite_folder", "table", "tables", "write_docs"]

BEGIN = "<!-- obstacle-table:begin -->"
END = "<!-- obstacle-table:end -->"


def _cell(v: float | None, digits: int = 3) -> str:
    if v is None or not isinstance(v, int | float) or not math.isfinite(v):
        return "-"
    return f"{v:.{digits}f}"


def table(doc: dict[str, Any]) -> str:
    """One arm's paragraph and table: a row per method, on the feasible scenarios but
    the last column (``doc``: summary.json's content, re-summarised)."""
    meta = doc["meta"]
    o = doc["obstacle"]
    head = (
        f"**{meta['robot']}**: {o['scenarios']} scenarios complete of {meta['scenarios']} "
        f"asked (seed {meta['seed']}, {meta['mode']}, {meta['t_final']} s, dt {meta['dt']} s): "
        f"{o['feasible']} feasible by construction, {o['infeasible']} certified infeasible; "
        f"{meta['runs_complete']} runs (the runs' own times sum to "
        f"{meta['run_time_sum_s']:.0f} s, {meta['run_time_sum_s'] / meta['runs_complete']:.1f} s "
        f"a run); wall time {meta['wall_time_s']:.0f} s on {meta['workers']} worker(s)"
        + (", stopped before the end" if meta.get("interrupted") else "")
        + "."
    )
    lines = [
        head,
        "",
        "| method | success | 95 % CI | contact stops | joint-limit stops | "
        "min clearance, median (m) | min clearance, min (m) | final error, median (m) | "
        "infeasible: successes / contact stops |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, c in o["controllers"].items():
        rate = c["success_rate_feasible"]
        lo, hi = c["success_rate_feasible_ci95"]
        ci = "-" if lo is None else f"{100 * lo:.0f}-{100 * hi:.0f} %"
        lines.append(
            f"| {name} | {'-' if rate is None else f'{100 * rate:.1f} %'} "
            f"({c['successes_feasible']}/{c['feasible_runs']}) | {ci} "
            f"| {c['contact_stops_feasible']} | {c['limit_stops_feasible']} "
            f"| {_cell(c['median_min_clearance_feasible'])} "
            f"| {_cell(c['min_min_clearance_feasible'])} "
            f"| {c['median_final_error_feasible']:.2g} "
            f"| {c['infeasible_successes']} / {c['infeasible_contact_stops']} "
            f"of {c['infeasible_runs']} |"
        )
    lines += [
        "",
        "Columns on the feasible scenarios except the last. Min clearance: each run's "
        "minimum link-obstacle distance (negative: penetration at the contact stop); "
        "CI: Wilson 95 %.",
    ]
    return "\n".join(lines)


def tables(results: Sequence[ObstacleResult]) -> str:
    """Every folder's table, in order, a blank line between."""
    return "\n\n".join(table(r.doc) for r in results)


def write_docs(doc: Path, text: str) -> None:
    """``text`` between the obstacle-table markers of ``doc`` (SelfmotionError if it
    has none)."""
    write_blocks(doc, {"obstacle": (BEGIN, END, text)})


def rewrite_folder(result: ObstacleResult) -> list[Path]:
    """runs.csv (the complete scenarios' rows), summary.json, summary.md and
    clearance.png of ``result`` written into its folder."""
    out = result.folder
    meta = result.doc["meta"]
    summary = {k: v for k, v in result.doc.items() if k != "meta"}
    controllers = list(meta["controllers"])
    files = write_table(result.rows, out) + write_summary(summary, meta, out)
    tag = f"{meta['robot']}, {meta['scenarios_complete']} scenarios, {meta['mode']}"
    plots.clearance_distributions(
        result.rows, controllers, out / "clearance.png", f"Obstacle clearance ({tag})", D_SAFE
    )
    return [*files, out / "clearance.png"]
