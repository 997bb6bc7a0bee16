"""``selfmotion reproduce``: the paper's Section 5.1 simulation, both controllers."""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

import numpy as np

from selfmotion.commands.common import (
    add_controller_options,
    controller_options,
    load_z,
    parse_vector,
    prepare_output_dir,
)
from selfmotion.controllers import Kind, run_scenario
from selfmotion.errors import SelfmotionError
from selfmotion.report import figures
from selfmotion.report.summary import comparison_table, summarize
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.sim.log import RunLog

NAME = "reproduce"
HELP = "Reproduce the paper's simulation (Section 5.1): Figs. 4(a), 4(b), 5 and a summary."

DEFAULT_DT = 1e-3

# Section 5.1 of the paper, for the side-by-side table.
PAPER_CLAIMS: dict[str, dict[str, Any]] = {
    "conventional": {
        "status": "stopped",
        "stop_time": 0.4816,
        "stop_joint": 1,
        "note": "q1 reaches its limit -2.6 rad",
    },
    "proposed": {
        "status": "completed",
        "stop_time": None,
        "stop_joint": None,
        "note": "all beta_i > 0, tracking error converges to zero",
    },
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", default="reproduction", help="output folder (default ./reproduction)"
    )
    parser.add_argument(
        "--mode", default="dynamic", help="dynamic (torque-level, default) or kinematic (qd = q_r)"
    )
    parser.add_argument("--z", metavar="FILE", help="JSON file with z1..z6 (e.g. tuning.json)")
    parser.add_argument(
        "--scenario",
        metavar="FILE",
        help="a TOML scenario file (docs/benchmark.md) instead of the paper's Section 5",
    )
    parser.add_argument(
        "--dt", type=float, default=DEFAULT_DT, help="control period in s (default 1e-3)"
    )
    parser.add_argument(
        "--torque-limit",
        metavar="TAU",
        help="also stop a run when |tau_i| exceeds these limits: comma-separated N m, "
        "one per joint (dynamic mode)",
    )
    parser.add_argument(
        "--q0",
        metavar="Q",
        help="start configuration instead of (64): comma-separated joint angles in rad",
    )
    add_controller_options(parser)


def summary_markdown(summary: dict[str, Any]) -> str:
    """The summary table; the paper's figures stand beside ours for the paper's scenario."""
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
    lines += [
        "",
        "min_beta per subtask:",
        "",
        f"- conventional: {', '.join(f'{v:.4f}' for v in conv['min_beta'])}",
        f"- proposed: {', '.join(f'{v:.4f}' for v in prop['min_beta'])}",
        "",
        f"Choices: {json.dumps(summary['choices'])}",
        "",
    ]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    if args.mode not in ("dynamic", "kinematic"):
        raise SelfmotionError(f"unknown --mode {args.mode!r}: use 'dynamic' or 'kinematic'")
    out = prepare_output_dir(args.out)
    options = controller_options(args)
    if args.scenario:
        from selfmotion.scenarios.files import load_scenario

        scenario = load_scenario(args.scenario)
        if args.dt != DEFAULT_DT:
            scenario = scenario.with_(dt=args.dt)
    else:
        scenario = paper_scenario(dt=args.dt)
    if args.z:
        scenario = scenario.with_(z=load_z(args.z))
    if args.q0:
        scenario = scenario.with_(q0=parse_vector(args.q0, "--q0"))
    robot = scenario.robot
    torque_limit = None
    if args.torque_limit:
        torque_limit = parse_vector(args.torque_limit, "--torque-limit")
        if torque_limit.shape != (robot.n,) or not np.all(torque_limit > 0.0):
            raise SelfmotionError(f"--torque-limit needs {robot.n} positive numbers")
    results = {}
    summary: dict[str, Any] = {
        "mode": args.mode,
        "scenario": scenario.name,
        "z": [float(v) for v in scenario.z],
        "dt": scenario.dt,
        "choices": dataclasses.asdict(options),
        "torque_limit": None if torque_limit is None else torque_limit.tolist(),
    }
    kinds: tuple[Kind, ...] = ("conventional", "proposed")
    for kind in kinds:
        result = run_scenario(scenario, kind, args.mode, options, torque_limit)
        results[kind] = result
        result.log.save(out / f"{kind}.npz")
        summary[kind] = summarize(result, robot.lower, robot.upper)
    summary["paper"] = None if args.scenario else PAPER_CLAIMS
    logs: dict[str, RunLog] = {k: r.log for k, r in results.items()}
    tag = f"{args.mode} simulation"
    figures.joint_angles(logs, robot.lower, robot.upper, out / "fig4a.png", f"Fig. 4(a), {tag}")
    figures.subtask_functions(logs, out / "fig4b.png", f"Fig. 4(b), {tag}")
    figures.tracking_errors(logs, out / "fig5.png", f"Fig. 5, {tag}")
    figures.weights_and_null_space_error(
        logs["proposed"], out / "weights.png", f"Proposed controller: fuzzy weights and e_N, {tag}"
    )
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    md = summary_markdown(summary)
    (out / "summary.md").write_text(md)
    print(md)
    print(f"wrote {out}/fig4a.png, fig4b.png, fig5.png, weights.png, summary.json, summary.md")
    return 0
