"""``selfmotion benchmark``: every controller on many seeded scenarios, in parallel
on local processes, Dask distributed or Ray (selfmotion.core.engines)."""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from selfmotion.bench.choices import ENGINES, LOOPS, MODES
from selfmotion.commands.common import (
    add_force_argument,
    add_robot_arguments,
    check_engine_flags,
    open_run,
)
from selfmotion.commands.limit_flags import add_limit_arguments
from selfmotion.commands.task_flags import TASKS, add_task_arguments, task_families
from selfmotion.core.criteria import DEFAULT_ORIENTATION_TOLERANCE, DEFAULT_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.extras import check_robot_extra
from selfmotion.core.interrupts import deferred_sigint
from selfmotion.core.manifest import MANIFEST, read_manifest
from selfmotion.core.validation import (
    DT,
    SCENARIOS,
    SEED,
    T_FINAL,
    TOLERANCE,
    WORKERS,
    check_folder_path,
    cli_number,
)
from selfmotion.methods.names import BUILTIN_METHODS
from selfmotion.scenarios.families import FAMILIES, KNOWN_FAMILIES, POSE_FAMILIES
from selfmotion.sim.compile_note import announce_compile

if TYPE_CHECKING:
    from selfmotion.bench.config import BenchmarkConfig
    from selfmotion.bench.runner import BenchmarkResult

__all__ = ["HELP", "NAME", "TASKS", "add_arguments", "identity", "resumable_rows", "run"]


NAME = "benchmark"
HELP = "Run every controller on N seeded scenarios in parallel; write a table, summary, plots."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_arguments(parser)
    parser.add_argument(
        "--scenarios", type=cli_number(SCENARIOS), default=200, help="number of scenarios (200)"
    )
    parser.add_argument("--seed", type=cli_number(SEED), default=0, help="scenario seed (0)")
    parser.add_argument(
        "--controllers",
        nargs="+",
        metavar="NAME",
        help=f"methods to run (default all: {', '.join(BUILTIN_METHODS)})",
    )
    parser.add_argument("--mode", default="dynamic", help="dynamic (default) or kinematic")
    parser.add_argument(
        "--workers", type=cli_number(WORKERS), default=min(2, os.cpu_count() or 1),
        help="processes (default 2; never more than there are runs)",
    )
    parser.add_argument(
        "--engine", choices=ENGINES, default="local",
        help="local processes (default, forked), Dask distributed, or Ray",
    )
    parser.add_argument("--address", help="scheduler/cluster address for --engine dask|ray")
    parser.add_argument(
        "--loop", choices=LOOPS, default="auto",
        help="simulation loop: auto (default: compiled where a method has one), python "
        "(per-call resolve/step timings) or compiled (fail for methods without one)",
    )
    add_task_arguments(
        parser, KNOWN_FAMILIES,
        "draw every scenario from one family, e.g. 'obstacle' (docs/obstacles.md); "
        "default: the cycle " + ", ".join(FAMILIES),
    )  # fmt: skip
    parser.add_argument(
        "--t-final", type=cli_number(T_FINAL), default=4.0, help="horizon per scenario, s (4)"
    )
    parser.add_argument(
        "--dt", type=cli_number(DT), default=1e-3, help="control period, s (1e-3)"
    )
    parser.add_argument(
        "--tolerance",
        type=cli_number(TOLERANCE),
        default=DEFAULT_TOLERANCE,
        help=f"final-error tolerance for success, m ({DEFAULT_TOLERANCE})",
    )
    add_limit_arguments(parser)
    parser.add_argument("--out", default="benchmark", help="output folder (default ./benchmark)")
    parser.add_argument(
        "--no-feasibility", action="store_true",
        help="do not ask the feasibility oracle about each scenario (column 'feasible' empty)",
    )
    parser.add_argument(
        "--feasibility-cache", metavar="DIR",
        help="oracle cache folder (default $SELFMOTION_CACHE, else ~/.cache/selfmotion/...)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--resume", action="store_true",
        help="continue the interrupted benchmark in --out: run only what did not finish "
        "(the same settings are required; workers and engine may differ)",
    )
    add_force_argument(parser)


def identity(config: BenchmarkConfig) -> dict[str, Any]:
    """What decides a benchmark's rows: a resumed run must match it exactly
    (engine, address and workers do not change a row, the feasibility oracle
    is asked again at the end of every run, so neither is part of it)."""
    ident: dict[str, Any] = {
        "robot": config.robot,
        "ee_frame": config.ee_frame,
        "scenarios": config.scenarios,
        "seed": config.seed,
        "controllers": list(config.controller_names()),
        "mode": config.mode,
        "tolerance": config.tolerance,
        **({} if config.orientation_tolerance == DEFAULT_ORIENTATION_TOLERANCE
           else {"orientation_tolerance": config.orientation_tolerance}),
        "generator": asdict(config.generator),
        "loop": config.loop,
        "limits": config.limits,
        "velocity_limit": config.velocity_limit,
        "effort_limit": config.effort_limit,
        "fault_filter": config.fault_filter,
    }
    if config.base_frame is not None:  # absent before --base-frame existed: old runs resume
        ident["base_frame"] = config.base_frame
    return ident


def resumable_rows(
    folder: Path, config: BenchmarkConfig
) -> dict[tuple[int, str], dict[str, Any]]:
    """The finished runs of the benchmark in ``folder`` (for ``--resume``), keyed
    by (scenario index, controller); SelfmotionError, before anything is
    written, if there is none or it was run with other settings."""
    from selfmotion.bench.run_table import STREAM, read_stream, read_table

    prev = read_manifest(folder)
    if prev is None:
        raise SelfmotionError(f"nothing to resume in {folder}: it has no {MANIFEST} of selfmotion")
    if prev.get("command") != NAME:
        raise SelfmotionError(
            f"cannot resume {folder}: it holds `selfmotion {prev.get('command')}` results"
        )
    saved, wanted = prev.get("benchmark"), json.loads(json.dumps(identity(config)))
    if saved != wanted:
        saved = saved if isinstance(saved, dict) else {}
        diff = [
            f"{k} {saved.get(k)!r} there, {wanted[k]!r} here"
            for k in wanted if saved.get(k) != wanted[k]
        ]
        raise SelfmotionError(
            f"cannot resume {folder}: it was run with other settings ({'; '.join(diff)}); "
            "give the same settings, or rerun without --resume"
        )
    stream = folder / STREAM
    if stream.is_file():
        return {(i, str(r["controller"])): r for i, r in read_stream(stream)}
    table = folder / "runs.csv"
    if not table.is_file():
        return {}
    # a finished folder keeps no stream: runs.csv has every row, by scenario name
    from selfmotion.bench.jobs import scenario_names

    index = {name: i for i, name in enumerate(scenario_names(config))}
    done: dict[tuple[int, str], dict[str, Any]] = {}
    for row in read_table(table):
        row.pop("feasible", None)
        if row.get("scenario") in index:
            done[(index[str(row["scenario"])], str(row["controller"]))] = row
    return done


def run(args: argparse.Namespace) -> int:
    """Ctrl-C (exit 130) keeps every finished run: runs.partial.csv gets each
    row as its run finishes, and the table, summary and plots of the finished
    runs are written (the manifest says "interrupted"); ``--resume`` runs the
    rest. A complete run writes runs.csv and removes the stream."""
    # What the install cannot run is refused before the heavy imports below (seconds).
    if args.mode not in MODES:
        raise SelfmotionError(f"unknown --mode {args.mode!r}: use 'dynamic' or 'kinematic'")
    check_engine_flags(args.engine, args.address)
    check_robot_extra(args.robot)
    from selfmotion.bench.config import BenchmarkConfig, controllers_for
    from selfmotion.bench.feasibility import FeasibilityOptions
    from selfmotion.bench.run_table import STREAM, RowStream
    from selfmotion.bench.runner import preflight, run_benchmark
    from selfmotion.scenarios.generate import GeneratorSettings, ObstacleSettings

    controllers = controllers_for(args.controllers)
    families = task_families(args.family, args.task)
    config = BenchmarkConfig(
        robot=args.robot,
        ee_frame=args.ee_frame,
        base_frame=args.base_frame,
        scenarios=args.scenarios,
        seed=args.seed,
        controllers=controllers,
        mode=args.mode,
        workers=args.workers,
        tolerance=args.tolerance,
        orientation_tolerance=args.orientation_tolerance,
        generator=GeneratorSettings(
            t_final=args.t_final,
            dt=args.dt,
            families=families,
            obstacle=ObstacleSettings(tolerance=args.tolerance),
        ),
        loop=args.loop,
        engine=args.engine,
        address=args.address,
        limits=args.limits,
        velocity_limit=args.velocity_limit,
        effort_limit=args.effort_limit,
        fault_filter=args.fault_filter,
    ).validated()
    # Every input checked before the output folder is made or its manifest
    # written: the arm, the horizon's memory, the methods' compiled forms
    # (--loop compiled), the cache folder, and for --resume the earlier run's
    # settings (a refused resume leaves the folder as it was, and creates none).
    preflight(config)
    if args.feasibility_cache is not None:
        check_folder_path(args.feasibility_cache, "--feasibility-cache")
    options = None if args.no_feasibility else FeasibilityOptions(cache=args.feasibility_cache)
    done = resumable_rows(Path(args.out), config) if args.resume else {}
    with open_run(args, NAME, resume=args.resume, extra={"benchmark": identity(config)}) as run_out:
        out = run_out.folder
        # the stream first: a Ctrl-C from here on leaves it (with the runs that finished)
        stream = RowStream(out / STREAM, sorted(((i, r) for (i, _), r in done.items()),
                                                key=lambda t: t[0]))
        try:
            # the note after the folder's rerun policy, so a refused folder prints one line
            announce_compile(
                "python" if config.loop == "python" else "compiled",
                methods=config.controller_names(),  # each kernel is compiled on first use
            )
            result = run_benchmark(
                config, progress=not args.no_progress, feasibility=options, done=done,
                on_run=stream.append,
            )
        finally:
            stream.close()
        if result.interrupted:
            run_out.status = "interrupted"
        if result.rows:
            # held over the writing (about a second), so the files of the runs
            # that finished all get written; a Ctrl-C meanwhile comes after
            with deferred_sigint(patience=2):
                written = _write(args, result, controllers, out, config)
                if not result.interrupted:
                    run_out.discard(out / STREAM)  # complete: runs.csv has every row
    if not result.rows:
        print(f"selfmotion: interrupted before any of the {result.total} runs finished",
              file=sys.stderr)
        return 130
    print((out / "summary.md").read_text())
    print(json.dumps({"wall_time_s": round(result.wall_time, 1)}))
    print("wrote " + ", ".join(str(p) for p in written))
    print(f"view the runs: selfmotion view {out}")
    if result.interrupted:
        print(f"selfmotion: interrupted: wrote the {len(result.rows)} of {result.total} runs "
              f"that had finished (continue with --resume)", file=sys.stderr)
        return 130
    return 0


def _write(
    args: argparse.Namespace,
    result: BenchmarkResult,
    controllers: tuple[str, ...],
    out: Path,
    config: BenchmarkConfig,
) -> list[Path]:
    """runs.csv (and .parquet), summary.json, summary.md and the three plots."""
    from selfmotion.bench import plots
    from selfmotion.bench.feasibility_summary import feasibility_summary
    from selfmotion.bench.labels import limits_meta, run_labels
    from selfmotion.bench.robots import load_robot
    from selfmotion.bench.run_table import write_table
    from selfmotion.bench.summary import summarize_runs, write_summary

    written = write_table(result.rows, out)
    summary = summarize_runs(result.rows, controllers)
    summary["limits"] = args.limits
    ran = {r["controller"] for r in result.rows}
    controllers = tuple(c for c in controllers if c in ran)  # all, unless interrupted
    fr = result.feasibility
    summary["feasibility"] = (
        {"computed": False, "reason": "skipped (--no-feasibility)"} if fr is None
        else feasibility_summary(
            result.rows, controllers, args.scenarios, fr.verdicts, fr.summary_fields()
        )
    )
    meta = {
        "robot": args.robot,
        "ee_frame": args.ee_frame,
        "base_frame": args.base_frame,
        "scenarios": args.scenarios,
        "seed": args.seed,
        "family": args.family or "mixed",
        "mode": args.mode,
        "t_final": args.t_final,
        "dt": args.dt,
        "tolerance": args.tolerance,
        **({"task": "pose", "orientation_tolerance": args.orientation_tolerance}
           if args.task == "pose" or args.family in POSE_FAMILIES else {}),
        "engine": result.engine,
        "address": args.address,
        "workers": result.workers,
        "workers_requested": args.workers,
        "loop": args.loop,
        "runs": len(result.rows),
        "runs_total": result.total,
        "runs_resumed": result.resumed,
        "interrupted": result.interrupted,
        "controllers": list(controllers),
        "wall_time_s": result.wall_time,
        "cpu_count": os.cpu_count(),
        **run_labels(args.seed, args.limits),
        "arm_limits": limits_meta(config.arm_limits(load_robot(args.robot, args.ee_frame))),
    }
    written += write_summary(summary, meta, out)
    tag = f"{args.robot}, {args.scenarios} scenarios, {args.mode}"
    written.append(plots.success_rates(summary, out / "success.png", f"Success rate ({tag})"))
    written.append(
        plots.error_distributions(
            result.rows, controllers, out / "errors.png", f"Tracking errors ({tag})"
        )
    )
    written.append(
        plots.margin_distributions(
            result.rows, controllers, out / "margins.png", f"Joint-limit margin ({tag})"
        )
    )
    if "obstacle" in summary:
        from selfmotion.sim.scene_setup import D_SAFE

        written.append(
            plots.clearance_distributions(
                result.rows, controllers, out / "clearance.png", f"Obstacle clearance ({tag})",
                D_SAFE,
            )
        )
    return written
