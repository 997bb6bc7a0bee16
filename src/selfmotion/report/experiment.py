"""Writing ``selfmotion experiment``: the run logs and currents, Figs. 6(a), 6(b),
7, the motor currents, ``summary.json``, ``summary.md`` and, rendered
off-screen, Fig. 8 and ``motion.gif``."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from selfmotion.core.output import atomic, save_npz, write_json, write_text
from selfmotion.core.validation import FloatArray
from selfmotion.report import figures
from selfmotion.report.currents import motor_currents
from selfmotion.report.summary import comparison_table
from selfmotion.sim.log import RunLog
from selfmotion.studies.experiment import PAPER_CLAIMS, ExperimentResult

__all__ = [
    "FIG8_PANEL",
    "GIF_FPS",
    "PANEL",
    "ExperimentReport",
    "render_motion",
    "summary_markdown",
    "write_experiment",
]

GIF_FPS = 10.0
PANEL = (400, 300)  # motion.gif, per controller (px)
FIG8_PANEL = (640, 480)


@dataclass(frozen=True)
class ExperimentReport:
    """What was written: summary.json's content (with "render"), summary.md, file names."""

    summary: dict[str, Any]
    markdown: str
    written: list[str]


def _fault_text(fault: dict[str, Any] | None) -> str:
    if fault is None:
        return "none"
    where = f"motor {fault['motor']}" if fault.get("motor") else f"joint {fault.get('joint')}"
    return f"{fault['reason']} on {where} at {fault['time']:.4f} s"


def summary_markdown(summary: dict[str, Any]) -> str:
    conv, prop = summary["conventional"], summary["proposed"]
    pc, pp = PAPER_CLAIMS["conventional"], PAPER_CLAIMS["proposed"]
    plant = summary["plant"]
    lines = ["# Section 5.2 on the MuJoCo WAM", ""]
    lines += comparison_table(summary, PAPER_CLAIMS, paper_label="paper, real arm")
    for kind, s in (("conventional", conv), ("proposed", prop)):
        lines.append("")
        lines.append(f"- {kind}: safety stop: {_fault_text(s['fault'])}")
        lines.append(
            "  - peak |I| per motor (A): " + ", ".join(f"{v:.2f}" for v in s["peak_current"])
        )
        first = s["first_overcurrent"]
        lines.append(
            "  - instantaneous |I| first above the fault level: "
            + (
                "never"
                if first is None
                else f"motor {first['motor']}, {abs(first['value']):.2f} A at {first['time']:.4f} s"
            )
        )
    lines += [
        "",
        f"Paper, conventional: {pc['note']}, at t = 0.512 s.",
        f"Paper, proposed: {pp['note']}.",
        "",
        f"Plant: {json.dumps(plant)}",
        "",
        f"Choices: {json.dumps(summary['choices'])}",
        "",
        f"Rendering: {summary['render']['status']}: {summary['render']['message']}",
        "",
    ]
    return "\n".join(lines)


def render_motion(
    out: Path, result: ExperimentResult, logs: dict[str, RunLog], coasts: dict[str, RunLog]
) -> dict[str, str]:
    """fig8.png and motion.gif, or a clear note if no GL context can be made."""
    from selfmotion.mujoco import render
    from selfmotion.mujoco.mjcf import build_wam7_model

    model = build_wam7_model(result.config.differences, scene=result.scenario.scene)
    t_final = result.scenario.t_final
    ordered = {k: logs[k] for k in ("proposed", "conventional")}
    try:
        scene = render.ArmScene(model, *FIG8_PANEL, factory=render.make_renderer)
    except render.RenderUnavailable as exc:
        return {"status": "unavailable", "message": str(exc)}
    try:
        render.write_fig8(scene, ordered, t_final, out / "fig8.png")
    finally:
        scene.close()
    scene = render.ArmScene(model, *PANEL, factory=render.make_renderer)
    try:
        _, frames = render.write_motion_gif(
            scene, ordered, t_final, out / "motion.gif", GIF_FPS, coasts
        )
    finally:
        scene.close()
    return {"status": "ok", "message": f"fig8.png, motion.gif ({frames} frames at {GIF_FPS:g} fps)"}


def write_experiment(result: ExperimentResult, out: Path, render: bool = True) -> ExperimentReport:
    """Everything ``selfmotion experiment`` writes, into ``out`` (``render=False``:
    no fig8.png and motion.gif, and summary.json says "skipped")."""
    robot = result.scenario.robot
    logs: dict[str, RunLog] = {}
    coasts: dict[str, RunLog] = {}
    currents: dict[str, tuple[FloatArray, FloatArray]] = {}
    stops: dict[str, float | None] = {}
    for kind, run in result.runs.items():
        if run.coast is not None:
            coasts[kind] = run.coast
        logs[kind] = run.result.log
        with atomic(out / f"{kind}.npz") as tmp:
            run.result.log.save(tmp)
        currents[kind] = (run.current_t, run.current)
        save_npz(out / f"{kind}_currents.npz", t=run.current_t, current=run.current)
        stop = run.result.stop
        stops[kind] = None if stop is None else float(stop.time)
    summary = dict(result.summary)
    tag = "MuJoCo WAM"
    figures.joint_angles(
        logs, robot.lower, robot.upper, out / "fig6a.png", f"Fig. 6(a), {tag}", after_stop=coasts
    )
    figures.subtask_functions(logs, out / "fig6b.png", f"Fig. 6(b), {tag}")
    figures.tracking_errors(logs, out / "fig7.png", f"Fig. 7, {tag}")
    motor_currents(
        currents, result.config.fault_current, out / "currents.png", f"Motor currents, {tag}", stops
    )
    if render:
        summary["render"] = render_motion(out, result, logs, coasts)
    else:
        summary["render"] = {"status": "skipped", "message": "--no-render"}
    write_json(out / "summary.json", summary)
    md = summary_markdown(summary)
    write_text(out / "summary.md", md)
    written = ["fig6a.png", "fig6b.png", "fig7.png", "currents.png", "summary.json", "summary.md"]
    written += ["conventional.npz", "proposed.npz", "*_currents.npz"]
    if summary["render"]["status"] == "ok":
        written += ["fig8.png", "motion.gif"]
    return ExperimentReport(summary=summary, markdown=md, written=written)
