"""Writing ``selfmotion reproduce``: the run logs, Figs. 4(a), 4(b), 5, the fuzzy
weights, ``summary.json`` and ``summary.md``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from selfmotion.core.output import atomic, write_json, write_text
from selfmotion.report import figures
from selfmotion.report.summary import comparison_table
from selfmotion.sim.log import RunLog
from selfmotion.studies.reproduction import ReproductionResult

__all__ = ["summary_markdown", "write_reproduction"]


def summary_markdown(summary: dict[str, Any]) -> str:
    """The summary table; the paper's figures stand beside ours for the paper's scenario."""
    paper_rows = summary.get("paper_rows")
    if paper_rows is not None:  # a scene: the table's min beta is over (62), (63) only
        summary = summary | {
            k: summary[k] | {"min_beta": summary[k]["min_beta"][:paper_rows]}
            for k in ("conventional", "proposed")
        }
    conv, prop = summary["conventional"], summary["proposed"]
    paper = summary.get("paper")
    if paper:
        pc, pp = paper["conventional"], paper["proposed"]
        lines = [f"# Reproduction of Section 5.1 ({summary['mode']} mode)", ""]
        lines += comparison_table(summary, paper)
        lines += [
            "",
            f"Paper, conventional: {pc['note']}, stops at t = 0.4816 s.",
            f"Paper, proposed: {pp['note']}.",
        ]
    else:
        lines = [
            f"# Conventional and proposed controllers on scenario {summary['scenario']!r} "
            f"({summary['mode']} mode)",
            "",
        ]
        lines += comparison_table(summary, None)
    if "clearance" in conv:
        lines += ["", "Obstacles (the scene's link-obstacle distances, d_safe = "
                  f"{summary['d_safe']} m):", ""]  # fmt: skip
        for kind in ("conventional", "proposed"):
            c = summary[kind]["clearance"]
            hit = "contact (stopped)" if c["contact"] else "no contact"
            lines.append(f"- {kind}: {hit}, min clearance {c['min_clearance']:.4f} m ({c['pair']})")
    lines += [
        "",
        "min_beta per subtask" + (" (62), (63):" if "clearance" in conv else ":"),
        "",
        f"- conventional: {', '.join(f'{v:.4f}' for v in conv['min_beta'])}",
        f"- proposed: {', '.join(f'{v:.4f}' for v in prop['min_beta'])}",
        "",
        f"Choices: {json.dumps(summary['choices'])}",
        "",
    ]
    return "\n".join(lines)


def write_reproduction(result: ReproductionResult, out: Path) -> str:
    """Everything ``selfmotion reproduce`` writes, into ``out``; returns summary.md."""
    robot = result.scenario.robot
    for kind, run in result.runs.items():
        with atomic(out / f"{kind}.npz") as tmp:
            run.log.save(tmp)
    logs: dict[str, RunLog] = {k: r.log for k, r in result.runs.items()}
    tag = f"{result.settings.mode} simulation"
    figures.joint_angles(logs, robot.lower, robot.upper, out / "fig4a.png", f"Fig. 4(a), {tag}")
    rows = result.clearance
    paper_rows = None if rows is None else rows.start
    figures.subtask_functions(logs, out / "fig4b.png", f"Fig. 4(b), {tag}", paper_rows)
    if rows is not None:
        figures.clearance_over_time(
            logs, rows.columns, list(rows.labels), out / "clearance.png",
            f"Link-obstacle distances, {tag}", rows.d_safe, rows.length_scale,
        )  # fmt: skip
    figures.tracking_errors(logs, out / "fig5.png", f"Fig. 5, {tag}")
    figures.weights_and_null_space_error(
        logs["proposed"], out / "weights.png", f"Proposed controller: fuzzy weights and e_N, {tag}"
    )
    write_json(out / "summary.json", result.summary)
    md = summary_markdown(result.summary)
    write_text(out / "summary.md", md)
    return md
