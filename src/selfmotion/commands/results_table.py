"""``selfmotion tables results``: docs/benchmark.md's and docs/feasibility.md's result
tables from benchmark and feasibility folders (``--committed``: the folders kept in
docs/results/, :mod:`selfmotion.studies.catalogue`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from selfmotion.commands.common import add_force_argument
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import read_text

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        nargs="+",
        action="append",
        default=[],
        metavar="LABEL DIR",
        help="a set: its label, then its benchmark folders (later rows win)",
    )
    p.add_argument(
        "--oracle",
        nargs=2,
        action="append",
        default=[],
        metavar=("LABEL", "DIR"),
        help="a selfmotion feasibility folder for the oracle table",
    )
    p.add_argument(
        "--events",
        nargs=2,
        action="append",
        default=[],
        metavar=("LABEL", "FILE"),
        help="a lookahead event log (.jsonl) or events_summary.json",
    )
    p.add_argument(
        "--times",
        metavar="FILE",
        help="wall times, lines 'FOLDER SECONDS s wall ...' (walltime.txt)",
    )
    p.add_argument(
        "--committed",
        nargs="?",
        const="docs/results",
        metavar="ROOT",
        help="the sets kept in ROOT (default docs/results), before any --set",
    )
    p.add_argument(
        "--docs",
        nargs="+",
        default=[],
        metavar="FILE",
        help="replace the results:KEY blocks of these Markdown files",
    )
    p.add_argument("--out", metavar="DIR", help="also write results.md and results.json here")
    add_force_argument(p)  # fmt: skip


def run(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    """The blocks' Markdown (each under its key) and their data; ``--docs`` files get
    their blocks replaced in place."""
    from selfmotion.report import results_tables as results_report
    from selfmotion.studies import catalogue
    from selfmotion.studies.folders import read_walltime
    from selfmotion.studies.headline import headline
    from selfmotion.studies.results_tables import results_tables

    sets: list[tuple[str, list[Path]]] = []
    oracles = [(label, Path(d)) for label, d in args.oracle]
    events = [(label, Path(f)) for label, f in args.events]
    times: dict[str, int] = {}
    set_oracles: list[tuple[str, Path]] = []
    if args.committed is not None:
        root = Path(args.committed)
        if not root.is_dir():
            raise SelfmotionError(f"--committed {root}: no such folder")
        found = catalogue.committed(root)
        sets, times = list(found.sets), dict(found.times)
        oracles, events = found.oracles + oracles, found.events + events
        set_oracles = list(found.set_oracles)
    for label, *dirs in args.set:
        if not dirs:
            raise SelfmotionError(f"--set {label!r} names no folder: give LABEL DIR [DIR ...]")
        sets.append((label, [Path(d) for d in dirs]))
    if not sets:
        raise SelfmotionError("no set: give --set LABEL DIR [DIR ...] or --committed")
    if args.times is not None:
        times.update(read_walltime(read_text(args.times, "wall-time file")))
    data = results_tables(sets, oracles, events, times, set_oracles)
    # the opening table of docs/benchmark.md is the committed sets' (its columns name them)
    committed = args.committed is not None
    opening = headline(data, catalogue.HEADLINE_COLUMNS) if committed else None
    pose = headline(data, catalogue.POSE_HEADLINE_COLUMNS) if committed else None
    rendered = results_report.blocks(data, opening, pose)
    results_report.write_docs([Path(d) for d in args.docs], rendered)
    text = "\n\n".join(f"<!-- {key} -->\n{body}" for key, body in rendered.items())
    ceilings = {k: v.ceiling.as_dict() for k, v in data.ceilings.items()}
    return text, {"figures": data.figures, "metas": data.metas, "times": data.times,
                  "ceilings": ceilings}
