"""``selfmotion experiment``: the paper's Section 5.2 on a MuJoCo WAM with its
safety system (docs/experiment.md)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from selfmotion.commands.common import (
    add_controller_options,
    controller_options,
    load_z,
    prepare_output_dir,
)
from selfmotion.controllers import Kind
from selfmotion.errors import SelfmotionError
from selfmotion.report import figures
from selfmotion.report.summary import comparison_table, summarize
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.sim.log import RunLog
from selfmotion.validation import FloatArray, check_positive

if TYPE_CHECKING:  # MuJoCo is imported only when the command runs
    from selfmotion.mujoco.run import ExperimentConfig

NAME = "experiment"
HELP = (
    "The paper's experiment (Section 5.2) on a MuJoCo WAM with a 3.91 A current fault: "
    "Figs. 6, 7, 8, a motion GIF and a summary."
)

# Section 5.2 of the paper, for the side-by-side table.
PAPER_CLAIMS: dict[str, dict[str, Any]] = {
    "conventional": {
        "status": "stopped",
        "stop_time": 0.512,
        "stop_reason": "motor current fault (3.91 A)",
        "stop_joint": 1,
        "note": "tried to cross the q1 limit; the WAM's safety system stopped it at the 3.91 A "
        "fault level; the arm then moved under gravity only",
    },
    "proposed": {
        "status": "completed",
        "stop_time": None,
        "stop_reason": None,
        "stop_joint": None,
        "note": "all joints within limits, all beta_i > 0, tracking error converges to zero",
    },
}
GIF_FPS = 10.0
PANEL = (400, 300)  # motion.gif, per controller (px)
FIG8_PANEL = (640, 480)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="experiment", help="output folder (default ./experiment)")
    parser.add_argument("--z", metavar="FILE", help="JSON file with z1..z6 (e.g. tuning.json)")
    parser.add_argument(
        "--dt", type=float, default=2e-3, help="control period in s (default 2e-3: 500 Hz)"
    )
    parser.add_argument("--t-final", type=float, default=10.0, help="run length in s (default 10)")
    g = parser.add_argument_group("the MuJoCo arm (docs/experiment.md)")
    g.add_argument(
        "--substeps", type=int, default=4, help="physics steps per control period (default 4)"
    )
    g.add_argument(
        "--velocity-loop",
        choices=["analog", "digital"],
        default="analog",
        help="K r of (41) as a fast inner servo (analog, default) or held for dt (digital)",
    )
    g.add_argument(
        "--gain-cap",
        type=float,
        metavar="F",
        help="cap K of (41) per joint at F M_ii(q0) / dt (for the digital loop; changes the "
        "paper's K at the wrist)",
    )
    g.add_argument(
        "--payload", type=float, default=0.3, help="unmodelled tool mass in kg (default 0.3)"
    )
    g.add_argument(
        "--coulomb-fraction",
        type=float,
        default=0.03,
        help="Coulomb friction as a fraction of motor continuous torque (default 0.03)",
    )
    g.add_argument(
        "--fault-filter",
        type=float,
        default=0.05,
        help="time constant (s) of the filter on |I| for the 3.91 A rule; 0 = instantaneous "
        "(default 0.05)",
    )
    g.add_argument(
        "--coast",
        type=float,
        default=1.0,
        help="after a safety stop, simulate the arm with motors off for this many s (Fig. 6a; "
        "default 1)",
    )
    g.add_argument("--no-current-fault", action="store_true", help="disable the 3.91 A rule")
    g.add_argument("--no-joint-limit-stop", action="store_true", help="disable the limit stop")
    g.add_argument(
        "--no-render", action="store_true", help="skip fig8.png and motion.gif (no OpenGL needed)"
    )
    add_controller_options(parser)


def _config(args: argparse.Namespace) -> ExperimentConfig:
    from selfmotion.mujoco.mjcf import PlantDifferences, default_coulomb
    from selfmotion.mujoco.run import ExperimentConfig

    if args.substeps < 1:
        raise SelfmotionError("--substeps must be >= 1")
    if not args.fault_filter >= 0.0:
        raise SelfmotionError("--fault-filter must be >= 0 s")
    if args.gain_cap is not None and not args.gain_cap > 0.0:
        raise SelfmotionError("--gain-cap must be > 0")
    differences = PlantDifferences(
        coulomb=default_coulomb(args.coulomb_fraction), payload_mass=args.payload
    ).validated(7)
    return ExperimentConfig(
        differences=differences,
        velocity_loop=args.velocity_loop,
        substeps=args.substeps,
        fault_filter=args.fault_filter,
        current_fault=not args.no_current_fault,
        stop_at_joint_limit=not args.no_joint_limit_stop,
        gain_cap=args.gain_cap,
    )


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


def _render(
    out: Path,
    logs: dict[str, RunLog],
    coasts: dict[str, RunLog],
    config: ExperimentConfig,
    t_final: float,
) -> dict[str, str]:
    """fig8.png and motion.gif, or a clear note if no GL context can be made."""
    from selfmotion.mujoco import render
    from selfmotion.mujoco.mjcf import build_wam7_model

    model = build_wam7_model(config.differences)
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


def run(args: argparse.Namespace) -> int:
    from selfmotion.mujoco.figures import motor_currents
    from selfmotion.mujoco.run import capped_gains, run_on_mujoco

    check_positive(args.dt, "--dt")
    check_positive(args.t_final, "--t-final")
    out = prepare_output_dir(args.out)
    options = controller_options(args)
    config = _config(args)
    scenario = paper_scenario(dt=args.dt).with_(t_final=args.t_final)
    if args.z:
        scenario = scenario.with_(z=load_z(args.z))
    robot = scenario.robot
    summary: dict[str, Any] = {
        "mode": "mujoco",
        "scenario": scenario.name,
        "z": [float(v) for v in scenario.z],
        "dt": scenario.dt,
        "t_final": scenario.t_final,
        "choices": {
            "projection": options.projection,
            "membership": options.membership,
            "w_iterations": options.w_iterations,
            "feedforward_acceleration": options.feedforward_acceleration,
        },
        "plant": config.to_dict(),
        "coast_after_stop_s": args.coast,
        "velocity_gain_K": [
            float(v)
            for v in (
                capped_gains(scenario, config.gain_cap)
                if config.gain_cap is not None
                else np.full(robot.n, scenario.k_gain)
            )
        ],
    }
    if not args.coast >= 0.0:
        raise SelfmotionError("--coast must be >= 0 s")
    logs: dict[str, RunLog] = {}
    coasts: dict[str, RunLog] = {}
    currents: dict[str, tuple[FloatArray, FloatArray]] = {}
    stops: dict[str, float | None] = {}
    kinds: tuple[Kind, ...] = ("conventional", "proposed")
    for kind in kinds:
        run_ = run_on_mujoco(scenario, kind, options, config, args.coast)
        if run_.coast is not None:
            coasts[kind] = run_.coast
        result = run_.result
        logs[kind] = result.log
        result.log.save(out / f"{kind}.npz")
        s = summarize(result, robot.lower, robot.upper)
        s["fault"] = None if result.stop is None else result.stop.to_dict()
        s["peak_current"] = (
            [float(v) for v in abs(run_.current).max(axis=0)]
            if len(run_.current)
            else [0.0] * robot.n
        )
        s["first_overcurrent"] = run_.first_overcurrent(config.fault_current)
        summary[kind] = s
        currents[kind] = (run_.current_t, run_.current)
        np.savez_compressed(out / f"{kind}_currents.npz", t=run_.current_t, current=run_.current)
        stops[kind] = None if result.stop is None else float(result.stop.time)
    summary["paper"] = PAPER_CLAIMS
    tag = "MuJoCo WAM"
    figures.joint_angles(
        logs, robot.lower, robot.upper, out / "fig6a.png", f"Fig. 6(a), {tag}", after_stop=coasts
    )
    figures.subtask_functions(logs, out / "fig6b.png", f"Fig. 6(b), {tag}")
    figures.tracking_errors(logs, out / "fig7.png", f"Fig. 7, {tag}")
    motor_currents(
        currents, config.fault_current, out / "currents.png", f"Motor currents, {tag}", stops
    )
    if args.no_render:
        summary["render"] = {"status": "skipped", "message": "--no-render"}
    else:
        summary["render"] = _render(out, logs, coasts, config, scenario.t_final)
        if summary["render"]["status"] != "ok":
            print(
                f"selfmotion: warning: {summary['render']['message']}; "
                "fig8.png and motion.gif were not written, everything else was",
                file=sys.stderr,
            )
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    md = summary_markdown(summary)
    (out / "summary.md").write_text(md)
    print(md)
    written = ["fig6a.png", "fig6b.png", "fig7.png", "currents.png", "summary.json", "summary.md"]
    written += ["conventional.npz", "proposed.npz", "*_currents.npz"]
    if summary["render"]["status"] == "ok":
        written += ["fig8.png", "motion.gif"]
    print(f"wrote {out}/" + ", ".join(written))
    return 0
