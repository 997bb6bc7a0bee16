"""The run folders kept in ``docs/results/`` and the table sets they make.

This is what ``benchmarks/issue10_tables.sh`` was: which committed folders
form which set of docs/benchmark.md's tables, which event summaries feed its
lookahead table and which oracle runs feed docs/feasibility.md's. ``selfmotion
tables results --committed`` regenerates those tables from them. Folder names
follow docs/results/README.md (``<arm>_seed<S>_<T>s_<family>_<kind>[_<variant>]``).

A set of several folders merges their runs (a controller in two: the later
folder's rows win): the ``..._benchmark_lookahead`` folders are the
``lookahead``-only reruns after the follow stage (docs/baselines.md), which
replace the ``lookahead`` rows of the full runs in the figures; the earlier
``lookahead`` rows (``..._lookahead_nofollow`` and the full runs') stay in the
set's data and its ``history`` block, labelled (issue 21). A set, oracle or event
summary whose folder is missing is left out, as the script did.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from selfmotion.studies.folders import read_walltime

__all__ = ["COMMITTED_EVENTS", "COMMITTED_ORACLES", "COMMITTED_SETS", "Committed", "committed"]

COMMITTED_SETS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("WAM seed 0, 4 s", ("wam_seed0_4s_mixed_benchmark_baselines",
                         "wam_seed0_4s_mixed_benchmark_lookahead_nofollow",
                         "wam_seed0_4s_mixed_benchmark_lookahead")),
    ("WAM seed 0, 4 s, lookahead on the wall clock",
     ("wam_seed0_4s_mixed_benchmark_lookahead_wallclock",)),
    ("Panda seed 0, 4 s", ("panda_seed0_4s_mixed_benchmark",
                           "panda_seed0_4s_mixed_benchmark_sns_safe",
                           "panda_seed0_4s_mixed_benchmark_lookahead")),
    ("WAM seed 1, 10 s", ("wam_seed1_10s_mixed_benchmark",
                          "wam_seed1_10s_mixed_benchmark_lookahead")),
    ("WAM seed 2, 10 s", ("wam_seed2_10s_mixed_benchmark",
                          "wam_seed2_10s_mixed_benchmark_lookahead")),
    ("Panda seed 1, 10 s", ("panda_seed1_10s_mixed_benchmark",)),
    ("Panda seed 2, 10 s", ("panda_seed2_10s_mixed_benchmark",)),
    # issue 21: the compiled-loop methods again, success counting the arm's limits
    # (--limits all, no oracle run: every verdict unknown)
    ("WAM seed 0, 4 s, --limits all", ("wam_seed0_4s_mixed_benchmark_limits_all",)),
    ("Panda seed 0, 4 s, --limits all", ("panda_seed0_4s_mixed_benchmark_limits_all",)),
)  # fmt: skip
"""(label, folders) of docs/benchmark.md's sets, in the tables' order."""

COMMITTED_EVENTS: tuple[tuple[str, str], ...] = (
    ("WAM seed 0, 4 s (CPU-time budget)", "wam_seed0_4s_mixed_benchmark_lookahead"),
    ("WAM seed 0, 4 s (wall-clock budget)", "wam_seed0_4s_mixed_benchmark_lookahead_wallclock"),
    ("Panda seed 0, 4 s (CPU-time budget)", "panda_seed0_4s_mixed_benchmark_lookahead"),
    ("WAM seed 1, 10 s (CPU-time budget)", "wam_seed1_10s_mixed_benchmark_lookahead"),
    ("WAM seed 2, 10 s (CPU-time budget)", "wam_seed2_10s_mixed_benchmark_lookahead"),
    ("Panda seed 1, 10 s (CPU-time budget)", "panda_seed1_10s_mixed_benchmark"),
    ("Panda seed 2, 10 s (CPU-time budget)", "panda_seed2_10s_mixed_benchmark"),
)
"""(label, folder with events_summary.json) of the lookahead table."""

COMMITTED_ORACLES: tuple[tuple[str, str], ...] = (
    ("WAM seed 0, 4 s", "wam_seed0_4s_mixed_feasibility"),
    ("Panda seed 0, 4 s", "panda_seed0_4s_mixed_feasibility"),
    ("WAM seed 1, 10 s", "wam_seed1_10s_mixed_feasibility"),
    ("WAM seed 2, 10 s", "wam_seed2_10s_mixed_feasibility"),
    ("Panda seed 1, 10 s", "panda_seed1_10s_mixed_feasibility"),
    ("Panda seed 2, 10 s", "panda_seed2_10s_mixed_feasibility"),
)
"""(label, ``selfmotion feasibility`` folder) of docs/feasibility.md's oracle table."""


@dataclass(frozen=True)
class Committed:
    """The arguments of :func:`selfmotion.studies.results_tables.results_tables` for
    the folders present under one root."""

    sets: list[tuple[str, list[Path]]]
    oracles: list[tuple[str, Path]]
    events: list[tuple[str, Path]]
    times: dict[str, int]


def committed(root: Path) -> Committed:
    """The committed sets, oracle runs and event summaries found under ``root``
    (normally ``docs/results``), and the wall times of their ``walltime.txt``."""
    sets = [
        (label, [root / f for f in folders])
        for label, folders in COMMITTED_SETS
        if all((root / f / "summary.json").is_file() for f in folders)
    ]
    oracles = [
        (label, root / f)
        for label, f in COMMITTED_ORACLES
        if (root / f / "feasibility.json.gz").is_file() or (root / f / "feasibility.json").is_file()
    ]
    events = [
        (label, root / f / "events_summary.json")
        for label, f in COMMITTED_EVENTS
        if (root / f / "events_summary.json").is_file()
    ]
    times: dict[str, int] = {}
    for folder in [f for _, fs in sets for f in fs] + [f for _, f in oracles]:
        if (folder / "walltime.txt").is_file():
            times.update(read_walltime((folder / "walltime.txt").read_text()))
    return Committed(sets, oracles, events, times)
