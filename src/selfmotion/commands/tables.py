"""``selfmotion tables ACTION``: the tables and parameter choices docs/ quotes, re-made.

One sub-command with an action per table, rather than one script each (they
were ``benchmarks/*.py``): each action calls a study in
:mod:`selfmotion.studies` (which returns data) and a renderer in
:mod:`selfmotion.report`, prints the Markdown, and with ``--out DIR`` also
writes ``ACTION.md`` and ``ACTION.json`` (the data) there under a manifest,
as every command does. ``--docs FILE`` replaces the generated block of a doc
in place (between its marker comments), leaving every other byte alone.

Actions (``selfmotion tables ACTION --help`` for the flags):

- ``results``: docs/benchmark.md's ceiling, methods, lookahead and runtimes
  tables and docs/feasibility.md's oracle table, from benchmark / feasibility
  folders; ``--committed`` uses the folders kept in docs/results/
  (:mod:`selfmotion.studies.catalogue`).
- ``obstacle``: docs/obstacles.md section 10, from ``--family obstacle`` folders.
- ``fuzzy-limits``: docs/fuzzy.md's test-seed table, from benchmark folders.
- ``fuzzy-limits-benchmark``: ``selfmotion benchmark`` with ``fuzzy_limits_hand``
  registered (the runs that table compares); takes every benchmark flag.
- ``experiment``: docs/experiment.md's tables (58 MuJoCo runs).
- ``obstacle-gain``: the k_clear sweep of docs/obstacles.md section 9.
- ``lookahead-recheck``: the scenarios the lookahead's centred stage touches.
- ``events``: a lookahead event log summarised (``events_summary.json``).
- ``peer-gain``: pink's or mink's frame-task gain swept (docs/benchmark.md).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from selfmotion.commands import peer_gain_table, results_table
from selfmotion.commands.common import add_force_argument, open_run
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.output import write_json, write_text
from selfmotion.core.validation import (
    SCENARIOS,
    SEED,
    T_FINAL,
    WORKERS,
    Bound,
    check_folder_path,
    cli_number,
)
from selfmotion.studies.defaults import DEFAULT_GAINS, GAIN_METHODS

if TYPE_CHECKING:
    from selfmotion.studies import obstacle_gain

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "tables"
HELP = "Re-make the tables docs/ quotes from result folders (or by running their studies)."

K_CLEAR = Bound(0.0, 1e3, "rad^2/(m s)")
"""An obstacle push gain k_clear of the sweep (0: no push)."""
WALL_TIME = Bound(0.0, 1e7, "s")


def _out(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", metavar="DIR", help="also write ACTION.md and ACTION.json here")
    add_force_argument(p)


def _add_obstacle(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "dirs",
        nargs="+",
        type=Path,
        metavar="DIR",
        help="selfmotion benchmark --family obstacle folders",
    )
    p.add_argument(
        "--docs",
        type=Path,
        metavar="FILE",
        help="replace the obstacle-table block of this file (docs/obstacles.md)",
    )
    p.add_argument(
        "--wall-time",
        type=cli_number(WALL_TIME),
        nargs="+",
        metavar="S",
        help="one per DIR: for a run stopped before summary.json",
    )
    p.add_argument(
        "--workers",
        type=cli_number(WORKERS),
        default=2,
        help="for a run stopped before summary.json (2)",
    )
    p.add_argument(
        "--rewrite",
        action="store_true",
        help="write runs.csv, summary.json/.md, clearance.png back into each DIR",
    )
    _out(p)  # fmt: skip


def _add_fuzzy(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "dirs",
        nargs="+",
        metavar="[LABEL=]DIR",
        help="benchmark folders; LABEL= renames every controller of DIR",
    )
    _out(p)  # fmt: skip


def _add_experiment(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=cli_number(WORKERS), default=2, help="processes (2)")
    p.add_argument("--no-ideal", action="store_true", help="skip the rigid-body runs")
    _out(p)


def _add_gain(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="wam", help="wam (default) or panda")
    p.add_argument("--seed", type=cli_number(SEED), default=1, help="training seed (1; not 0)")
    p.add_argument("--scenarios", type=cli_number(SCENARIOS), default=40, help="(40)")
    p.add_argument(
        "--gains",
        type=cli_number(K_CLEAR),
        nargs="+",
        default=list(DEFAULT_GAINS),
        help="k_clear values",
    )
    p.add_argument(
        "--methods", nargs="+", default=list(GAIN_METHODS), choices=GAIN_METHODS
    )
    _out(p)  # fmt: skip


def _add_recheck(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="wam", help="wam (default) or panda")
    p.add_argument("--seed", type=cli_number(SEED), default=0, help="(0)")
    p.add_argument("--scenarios", type=cli_number(SCENARIOS), default=200, help="(200)")
    p.add_argument("--t-final", type=cli_number(T_FINAL), default=4.0, help="s (4)")
    p.add_argument("--old", type=Path, metavar="FILE", help="an earlier runs.csv(.gz)")
    _out(p)


def _add_events(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", type=Path, metavar="FILE", help="$SELFMOTION_LOOKAHEAD_LOG of a run")
    _out(p)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from selfmotion.commands import benchmark

    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    for name, add, help_ in (
        ("results", results_table.add_arguments,
         "docs/benchmark.md and docs/feasibility.md result tables"),
        ("obstacle", _add_obstacle, "docs/obstacles.md: the obstacle-family table"),
        ("fuzzy-limits", _add_fuzzy, "docs/fuzzy.md: fuzzy_limits on the test seed"),
        ("fuzzy-limits-benchmark", benchmark.add_arguments,
         "selfmotion benchmark with fuzzy_limits_hand registered (local engine only)"),
        ("experiment", _add_experiment, "docs/experiment.md: the MuJoCo tables"),
        ("obstacle-gain", _add_gain, "docs/obstacles.md section 9: the k_clear sweep"),
        ("lookahead-recheck", _add_recheck, "the scenarios the centred stage touches"),
        ("events", _add_events, "a lookahead event log summarised"),
        ("peer-gain", peer_gain_table.add_arguments,
         "docs/benchmark.md: the peers' frame-task gain swept"),
    ):  # fmt: skip
        add(sub.add_parser(name, help=help_, description=help_))


def _emit(args: argparse.Namespace, markdown: str, data: Any = None) -> None:
    """Print ``markdown``; with --out also ACTION.md and ACTION.json in that folder."""
    print(markdown)
    if getattr(args, "out", None) is None:
        return
    with open_run(args, NAME) as run_out:
        write_text(run_out.folder / f"{args.action}.md", markdown + "\n")
        if data is not None:
            write_json(run_out.folder / f"{args.action}.json", data, default=str)


def _results(args: argparse.Namespace) -> int:
    _emit(args, *results_table.run(args))
    return 0


def _obstacle(args: argparse.Namespace) -> int:
    from selfmotion.report import obstacle_table as obstacle_report
    from selfmotion.studies.obstacle_table import resummarise

    walls = args.wall_time or [float("nan")] * len(args.dirs)
    if len(walls) != len(args.dirs):
        raise SelfmotionError(f"give one --wall-time per DIR ({len(args.dirs)}), got {len(walls)}")
    results = [resummarise(d, w, args.workers) for d, w in zip(args.dirs, walls, strict=True)]
    text = obstacle_report.tables(results)
    if args.rewrite:
        for r in results:
            obstacle_report.rewrite_folder(r)
    if args.docs is not None:
        obstacle_report.write_docs(args.docs, text)
    _emit(args, text, [r.doc for r in results])
    return 0


def _fuzzy(args: argparse.Namespace) -> int:
    from selfmotion.report.fuzzy_limits_table import fuzzy_limits_table
    from selfmotion.studies.fuzzy_limits_table import fuzzy_limits_rows

    folders: list[tuple[str | None, Path]] = []
    for arg in args.dirs:
        label, _, path = arg.rpartition("=")
        folders.append((label or None, Path(path)))
    rows = fuzzy_limits_rows(folders)
    _emit(args, fuzzy_limits_table(rows), [asdict(r) for r in rows])
    return 0


def _fuzzy_benchmark(args: argparse.Namespace) -> int:
    from selfmotion.commands import benchmark
    from selfmotion.studies.fuzzy_limits_hand import register_hand

    if args.engine != "local":
        raise SelfmotionError(
            "fuzzy-limits-benchmark needs --engine local: fuzzy_limits_hand is registered in "
            "this process, and only forked local workers see it"
        )
    register_hand()
    return benchmark.run(args)


def _experiment(args: argparse.Namespace) -> int:
    # imported here: the MuJoCo experiment loads mujoco's renderer, which reads
    # MUJOCO_GL on import, and the other commands check that variable first
    from selfmotion.report import experiment_table as experiment_report
    from selfmotion.studies import experiment_table

    def progress(r: dict[str, Any], done: int, total: int) -> None:
        print(f"[{done}/{total}] {r['case']} {r['kind']}: {experiment_report.outcome(r)} "
              f"({r['wall_time']:.1f} s)", file=sys.stderr, flush=True)  # fmt: skip

    table = experiment_table.run_all(args.workers, not args.no_ideal, progress=progress)
    data = {
        "cases": [dict(vars(c), kinds=list(c.kinds)) for c in table.cases],
        "runs": table.runs(),
        "ideal": table.ideal,
        "wall_time": table.wall_time,
        "workers": table.workers,
    }
    _emit(args, experiment_report.experiment_markdown(table), data)
    return 0


def _gain(args: argparse.Namespace) -> int:
    from selfmotion.report.obstacle_gain import gain_header, gain_row, gain_table
    from selfmotion.studies import obstacle_gain

    t0 = time.perf_counter()
    shown: list[bool] = []

    def progress(row: obstacle_gain.GainRow) -> None:
        if not shown:
            shown.append(True)
            print(gain_header(args.robot, args.seed, row.scenarios), file=sys.stderr)
        print(gain_row(row), file=sys.stderr, flush=True)

    sweep = obstacle_gain.gain_sweep(
        args.robot, args.seed, args.scenarios, args.gains, args.methods, progress
    )
    _emit(args, gain_table(sweep) + f"\n({time.perf_counter() - t0:.0f} s)", asdict(sweep))
    return 0


def _recheck(args: argparse.Namespace) -> int:
    from selfmotion.report.lookahead_recheck import recheck_row, recheck_table
    from selfmotion.studies.lookahead_recheck import recheck

    t0 = time.perf_counter()
    progress: Callable[[Any], None] = lambda row: print(  # noqa: E731
        recheck_row(row), file=sys.stderr, flush=True
    )
    result = recheck(args.robot, args.seed, args.scenarios, args.t_final, args.old, progress)
    _emit(args, recheck_table(result, time.perf_counter() - t0), asdict(result))
    return 0


def _events(args: argparse.Namespace) -> int:
    from selfmotion.studies import lookahead_events

    summary = lookahead_events.load_events(args.log)
    brief = {k: v for k, v in summary.items() if k != "fallback_list"}
    print(json.dumps(brief, indent=1))
    if args.out is not None:
        with open_run(args, NAME) as run_out:
            write_json(run_out.folder / "events_summary.json", summary, indent=1)
    return 0


def _peer_gain(args: argparse.Namespace) -> int:
    _emit(args, *peer_gain_table.run(args))
    return 0


_ACTIONS: dict[str, Callable[[argparse.Namespace], int]] = {
    "results": _results,
    "obstacle": _obstacle,
    "fuzzy-limits": _fuzzy,
    "fuzzy-limits-benchmark": _fuzzy_benchmark,
    "experiment": _experiment,
    "obstacle-gain": _gain,
    "lookahead-recheck": _recheck,
    "events": _events,
    "peer-gain": _peer_gain,
}


def run(args: argparse.Namespace) -> int:
    if args.action != "fuzzy-limits-benchmark" and getattr(args, "out", None) is not None:
        # refused before any work; the folder itself is made only once there is a table
        check_folder_path(args.out, "output folder")
    return _ACTIONS[args.action](args)
