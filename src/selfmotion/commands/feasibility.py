"""``selfmotion feasibility``: which benchmark scenarios can be solved at all."""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import Any

from selfmotion.commands.common import add_force_argument, add_robot_arguments, open_run
from selfmotion.commands.task_flags import add_task_arguments, task_families
from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.extras import check_robot_extra
from selfmotion.core.output import write_csv, write_json
from selfmotion.core.validation import (
    DT,
    KNOTS,
    MARGIN,
    SCENARIOS,
    SEED,
    T_FINAL,
    TOLERANCE,
    WORKERS,
    check_folder_path,
    check_horizon,
    cli_number,
)
from selfmotion.scenarios.families import FAMILIES, POSE_FAMILIES

__all__ = ["COLUMNS", "HELP", "NAME", "add_arguments", "run"]

NAME = "feasibility"
HELP = "Decide for each seeded benchmark scenario whether a limit-respecting solution exists."

COLUMNS = (
    "index",
    "scenario",
    "status",
    "final_error",
    "rms_error",
    "margin",
    "min_margin",
    "static_bound",
    "reach_bound",
    "proved_bound",
    "proved",
    "limiting_joints",
    "solve_time",
    "ipopt_status",
    "stages",
    "cached",
    "peak_velocity_ratio",
    "peak_torque_ratio",
    "final_orientation_error",
    "rms_orientation_error",
    "note",
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_arguments(parser)
    parser.add_argument(
        "--scenarios", type=cli_number(SCENARIOS), default=200, help="number of scenarios (200)"
    )
    parser.add_argument("--seed", type=cli_number(SEED), default=0, help="scenario seed (0)")
    parser.add_argument(
        "--t-final", type=cli_number(T_FINAL), default=4.0, help="horizon per scenario, s (4)"
    )
    parser.add_argument("--dt", type=cli_number(DT), default=1e-3, help="check period, s (1e-3)")
    parser.add_argument(
        "--workers", type=cli_number(WORKERS), default=1, help="processes (default 1)"
    )
    parser.add_argument("--out", default="feasibility", help="output folder (./feasibility)")
    add_task_arguments(
        parser, (*FAMILIES, *POSE_FAMILIES),
        "draw every scenario from one family (default: the cycle " + ", ".join(FAMILIES)
        + "; the obstacle family is not judged by the oracle)",
    )  # fmt: skip
    parser.add_argument(
        "--criterion",
        choices=("limits", "kinematic-legacy"),  # oracle_settings.CRITERIA (not imported: startup)
        default="limits",
        help="what feasible means: limits (success's: position, velocity and effort limits, "
        "the default) or kinematic-legacy (the oracle before issue 21)",
    )
    parser.add_argument(
        "--margin",
        type=cli_number(MARGIN),
        default=None,
        help="joint-limit margin, rad (the criterion's: 0 for limits, 1e-3 for kinematic-legacy)",
    )
    parser.add_argument(
        "--tolerance",
        type=cli_number(TOLERANCE),
        default=DEFAULT_TOLERANCE,
        help=f"final-error tolerance, m ({DEFAULT_TOLERANCE})",
    )
    parser.add_argument(
        "--knots", type=cli_number(KNOTS), default=60, help="transcription knots (60)"
    )
    parser.add_argument(
        "--cache-dir", help="cache folder (default $SELFMOTION_CACHE or ~/.cache/selfmotion/...)"
    )
    parser.add_argument("--no-cache", action="store_true", help="solve again, store nothing")
    add_force_argument(parser)


def _cell(value: Any) -> Any:
    if isinstance(value, list | tuple):
        return " ".join(str(v) for v in value)
    if isinstance(value, float):
        return f"{value:.6g}"
    return value


def _json_safe(value: Any) -> Any:
    """NaN and infinities as null, so feasibility.json is strict JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    return value


def run(args: argparse.Namespace) -> int:
    check_robot_extra(args.robot)  # before the heavy imports (seconds)
    from selfmotion.bench.feasibility_batch import check_scenarios, make_jobs
    from selfmotion.feasibility._casadi import require_casadi
    from selfmotion.feasibility.oracle_settings import OracleSettings
    from selfmotion.scenarios.generate import GeneratorSettings

    families = task_families(args.family, args.task)  # a bad pairing fails before casadi
    require_casadi()
    settings = OracleSettings(
        criterion=args.criterion,
        margin=args.margin,
        tolerance=args.tolerance,
        knots=args.knots,
        orientation_tolerance=args.orientation_tolerance,
    )
    margin = settings.box_margin
    pose = any(f in POSE_FAMILIES for f in families)
    generator = (
        GeneratorSettings(t_final=args.t_final, dt=args.dt)
        if families == FAMILIES  # the position cycle: the settings (and cache keys) as before
        else GeneratorSettings(t_final=args.t_final, dt=args.dt, families=families)
    )
    from selfmotion.bench.robots import load_robot

    robot = load_robot(args.robot, args.ee_frame, args.base_frame)  # bad --robot fails here
    from selfmotion.feasibility.arm_settings import arm_oracle_settings
    from selfmotion.robot.limits import arm_limits

    # The limits success counts by default (--limits all, dynamic): the same arrays.
    settings = arm_oracle_settings(robot, arm_limits(robot), base=settings)
    check_horizon(args.t_final, args.dt, robot.n, "--t-final", "--dt")
    narrow = (robot.upper - robot.lower) / 2.0 <= margin
    if narrow.any():
        i = int(narrow.argmax())
        raise SelfmotionError(
            f"--margin {margin:g} rad leaves no room inside joint {i + 1}'s limits "
            f"[{robot.lower[i]:.4f}, {robot.upper[i]:.4f}] {robot.units[i]}"
        )
    if args.cache_dir is not None:
        check_folder_path(args.cache_dir, "--cache-dir")
    with open_run(args, NAME) as run_out:
        out = run_out.folder
        jobs = make_jobs(
            args.robot,
            args.ee_frame,
            args.scenarios,
            args.seed,
            generator,
            settings,
            args.cache_dir,
            not args.no_cache,
            args.base_frame,
        )
        result = check_scenarios(jobs, args.workers)
        if result.interrupted:
            run_out.status = "interrupted"
            if not result.rows:
                print(f"selfmotion: interrupted before any of the {result.total} scenarios "
                      "was decided", file=sys.stderr)
                return 130
        csv_path = write_csv(
            Path(out) / "feasibility.csv",
            COLUMNS,
            ([_cell(row.get(c, "")) for c in COLUMNS] for row in result.rows),
        )
        infeasible = [r["index"] for r in result.rows if r["status"] == "infeasible"]
        unknown = [r["index"] for r in result.rows if r["status"] == "unknown"]
        meta = {
            "robot": args.robot,
            "ee_frame": args.ee_frame,
            "base_frame": args.base_frame,
            "scenarios": args.scenarios,
            "seed": args.seed,
            "t_final": args.t_final,
            "dt": args.dt,
            "workers": args.workers,
            **({"family": args.family} if args.family else {}),
            **({"task": "pose"} if pose else {}),
            "oracle": settings.as_dict(pose=pose),
            "counts": result.counts,
            "infeasible": infeasible,
            "unknown": unknown,
            "cached": sum(bool(r.get("cached")) for r in result.rows),
            "interrupted": result.interrupted,
            "decided": len(result.rows),
            "wall_time_s": result.wall_time,
            "cpu_count": os.cpu_count(),
        }
        json_path = write_json(
            Path(out) / "feasibility.json", _json_safe({**meta, "rows": result.rows}), indent=1
        )
    c = result.counts
    decided = f"{len(result.rows)} of " if result.interrupted else ""
    print(
        f"{args.robot}, seed {args.seed}, {decided}{args.scenarios} "
        f"{'pose ' if pose else ''}scenarios, {args.t_final:g} s: "
        f"{c['feasible']} feasible, {c['infeasible']} infeasible "
        f"({sum(bool(r['proved']) for r in result.rows if r['status'] == 'infeasible')} proved), "
        f"{c['unknown']} unknown [{settings.criterion}] "
        f"({meta['cached']} from the cache, {result.wall_time:.1f} s)"
    )
    for r in result.rows:
        if r["status"] != "feasible":
            print(
                f"  {r['index']:4d} {r['status']:10s} best final error {r['final_error']:.4g} m, "
                f"bound {r['reach_bound']:.4g} m (proved >= {r['proved_bound']:.4g} m: "
                f"{'yes' if r['proved'] else 'no'}), limiting joints {r['limiting_joints']}"
            )
    print(f"wrote {csv_path}, {json_path}")
    if result.interrupted:
        print(f"selfmotion: interrupted: wrote the {len(result.rows)} of {result.total} scenarios "
              "that had been decided (each is in the cache: the same command continues "
              "from there)", file=sys.stderr)
        return 130
    return 0
