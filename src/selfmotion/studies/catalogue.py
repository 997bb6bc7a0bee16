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

from dataclasses import dataclass, field
from pathlib import Path

from selfmotion.studies.folders import read_walltime
from selfmotion.studies.headline import HeadlineColumn

__all__ = [
    "COMMITTED_EVENTS",
    "COMMITTED_ORACLES",
    "COMMITTED_SETS",
    "COMMITTED_SET_ORACLES",
    "HEADLINE_COLUMNS",
    "POSE_HEADLINE_COLUMNS",
    "TEST_SETS",
    "Committed",
    "committed",
]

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
    # issue 22, item 1: the limit-keeping methods on the compiled loop
    # issue 22, item 2: torque_qp on the compiled loop (eleventh session)
    ("WAM seed 0, 4 s, --limits all", ("wam_seed0_4s_mixed_benchmark_limits_all",
                                       "wam_seed0_4s_mixed_benchmark_limits_all_safe",
                                       "wam_seed0_4s_mixed_benchmark_torque_qp",
                                       "wam_seed0_4s_mixed_benchmark_torque_lookahead")),
    # issue 22, item 2: torque_qp with safe_qp, both on the Python loop
    # issue 22, item 2: lookahead beside torque_lookahead (fourteenth session)
    ("Panda seed 0, 4 s, --limits all", ("panda_seed0_4s_mixed_benchmark_limits_all",
                                         "panda_seed0_4s_mixed_benchmark_torque_qp",
                                         "panda_seed0_4s_mixed_benchmark_limits_all_safe",
                                         "panda_seed0_4s_mixed_benchmark_torque_lookahead")),
    # issue 20: every method on the WAM's pose families (fifteenth session)
    # and the two planners again after the tracking law's damping (sixteenth session)
    ("WAM seed 0, 4 s, pose, --limits all", ("wam_seed0_4s_pose_benchmark",
                                             "wam_seed0_4s_pose_benchmark_planners")),
    ("Panda seed 0, 4 s, pose, --limits all", ("panda_seed0_4s_pose_benchmark",
                                               "panda_seed0_4s_pose_benchmark_planners")),
)  # fmt: skip
"""(label, folders) of docs/benchmark.md's sets, in the tables' order."""

TEST_SETS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("WAM seed 100, 4 s, --limits all", ("wam_seed100_4s_mixed_benchmark",)),
    ("Panda seed 100, 4 s, --limits all", ("panda_seed100_4s_mixed_benchmark",)),
    ("WAM seed 101, 10 s, --limits all", ("wam_seed101_10s_mixed_benchmark",)),
    ("Panda seed 101, 10 s, --limits all", ("panda_seed101_10s_mixed_benchmark",)),
    ("WAM seed 102, 4 s, --limits all", ("wam_seed102_4s_mixed_benchmark",)),
    ("Panda seed 102, 4 s, --limits all", ("panda_seed102_4s_mixed_benchmark",)),
    # issue 20: every method on the pose families, two test seeds (seventeenth session)
    ("WAM seed 100, 4 s, pose, --limits all", ("wam_seed100_4s_pose_benchmark",)),
    ("Panda seed 100, 4 s, pose, --limits all", ("panda_seed100_4s_pose_benchmark",)),
    ("WAM seed 101, 4 s, pose, --limits all", ("wam_seed101_4s_pose_benchmark",)),
    ("Panda seed 101, 4 s, pose, --limits all", ("panda_seed101_4s_pose_benchmark",)),
)
"""The test seeds' sets (docs/benchmark.md, "Development and test seeds"): run once,
with the final code, every method; part of the tables once their folders are
committed (until then the opening table says how to make them)."""


_REST = {
    # the methods with no --limits all rows on the development seed yet (the
    # limit-keeping ones ran in ..._limits_all_safe, torque_qp in ..._torque_qp)
    "wam": "lookahead pink mink",
    "panda": "lookahead pink mink",
}


def _oracle(arm: str, seed: int, folder: str, t_final: int = 4) -> str:
    return (f"selfmotion feasibility --robot {arm} --scenarios 200 --seed {seed} "
            f"--t-final {t_final} "
            f"--workers 1 --cache-dir CACHE --out docs/results/{folder}")


def _bench(arm: str, seed: int, folder: str, controllers: str = "", t_final: int = 4,
           oracle: str = "--feasibility-cache CACHE", task: str = "") -> str:
    return (f"selfmotion benchmark --robot {arm} "
            + (f"--task {task} " if task else "")
            + f"--scenarios 200 --seed {seed} --mode dynamic "
            f"--t-final {t_final} --limits all --workers 2 {oracle}"
            + (f" --controllers {controllers}" if controllers else "")
            + f" --out docs/results/{folder}")


def _commands(arm: str, seed: int, t_final: int = 4) -> tuple[str, ...]:
    """What makes (or completes) a column of the opening table: the oracle first, so
    the benchmark reads its 200 verdicts from the same cache. The development seed's
    compiled-loop methods ran (``..._limits_all``, ``..._limits_all_safe``); the rest
    go into a folder of their own, added to the set's entry in COMMITTED_SETS."""
    if seed in (100, 101, 102):
        h = f"{seed}_{t_final}s"
        # seed 102's oracle and benchmark ran side by side: the benchmark asks no
        # oracle and its rows take their verdicts from the oracle folder
        # (COMMITTED_SET_ORACLES)
        oracle = "--no-feasibility" if seed == 102 else "--feasibility-cache CACHE"
        return (_oracle(arm, seed, f"{arm}_seed{h}_mixed_feasibility", t_final),
                _bench(arm, seed, f"{arm}_seed{h}_mixed_benchmark", t_final=t_final,
                       oracle=oracle))
    return (_oracle(arm, seed, f"{arm}_seed{seed}_4s_mixed_feasibility_limits"),
            _bench(arm, seed, f"{arm}_seed{seed}_4s_mixed_benchmark_limits_all_rest", _REST[arm]))


HEADLINE_COLUMNS: tuple[HeadlineColumn, ...] = (
    HeadlineColumn("WAM", "development seed 0", "WAM seed 0, 4 s, --limits all",
                   _commands("wam", 0)),
    HeadlineColumn("WAM", "test seed 100", "WAM seed 100, 4 s, --limits all",
                   _commands("wam", 100)),
    HeadlineColumn("WAM", "test seed 101, 10 s", "WAM seed 101, 10 s, --limits all",
                   _commands("wam", 101, 10)),
    HeadlineColumn("WAM", "test seed 102", "WAM seed 102, 4 s, --limits all",
                   _commands("wam", 102)),
    HeadlineColumn("Panda", "development seed 0", "Panda seed 0, 4 s, --limits all",
                   _commands("panda", 0)),
    HeadlineColumn("Panda", "test seed 100", "Panda seed 100, 4 s, --limits all",
                   _commands("panda", 100)),
    HeadlineColumn("Panda", "test seed 101, 10 s", "Panda seed 101, 10 s, --limits all",
                   _commands("panda", 101, 10)),
    HeadlineColumn("Panda", "test seed 102", "Panda seed 102, 4 s, --limits all",
                   _commands("panda", 102)),
)  # fmt: skip
"""The column groups of docs/benchmark.md's opening table (selfmotion.studies.headline)."""


def _pose_bench(arm: str, seed: int) -> tuple[str, ...]:
    """A pose set's one command: no pose oracle has run on these scenarios, so the
    ceiling is the methods' witnesses (every target is the FK of an in-limit
    configuration, docs/tasks.md)."""
    folder = f"{arm}_seed{seed}_4s_pose_benchmark"
    return ("SELFMOTION_LOOKAHEAD_LOG=events.jsonl "
            + _bench(arm, seed, folder, oracle="--no-feasibility", task="pose"),)


POSE_HEADLINE_COLUMNS: tuple[HeadlineColumn, ...] = tuple(
    HeadlineColumn(name, split, f"{name} seed {seed}, 4 s, pose, --limits all",
                   _pose_bench(arm, seed))
    for arm, name in (("wam", "WAM"), ("panda", "Panda"))
    for seed, split in ((0, "development seed 0"), (100, "test seed 100"),
                        (101, "test seed 101"))
)
"""The column groups of docs/benchmark.md's pose table: the opening table's twin on
the pose families (issue 20, item 6)."""

COMMITTED_EVENTS: tuple[tuple[str, str], ...] = (
    ("WAM seed 0, 4 s (CPU-time budget)", "wam_seed0_4s_mixed_benchmark_lookahead"),
    ("WAM seed 0, 4 s (wall-clock budget)", "wam_seed0_4s_mixed_benchmark_lookahead_wallclock"),
    ("Panda seed 0, 4 s (CPU-time budget)", "panda_seed0_4s_mixed_benchmark_lookahead"),
    ("WAM seed 1, 10 s (CPU-time budget)", "wam_seed1_10s_mixed_benchmark_lookahead"),
    ("WAM seed 2, 10 s (CPU-time budget)", "wam_seed2_10s_mixed_benchmark_lookahead"),
    ("Panda seed 1, 10 s (CPU-time budget)", "panda_seed1_10s_mixed_benchmark"),
    ("Panda seed 2, 10 s (CPU-time budget)", "panda_seed2_10s_mixed_benchmark"),
    # issue 21: the test seed (the WAM's ran without the event log: no row)
    ("Panda seed 100, 4 s (wall-clock budget)", "panda_seed100_4s_mixed_benchmark"),
    # the second test seed, 10 s
    ("WAM seed 101, 10 s (wall-clock budget)", "wam_seed101_10s_mixed_benchmark"),
    ("Panda seed 101, 10 s (wall-clock budget)", "panda_seed101_10s_mixed_benchmark"),
    # the third test seed, 4 s (fifteenth session)
    ("WAM seed 102, 4 s (wall-clock budget)", "wam_seed102_4s_mixed_benchmark"),
    ("Panda seed 102, 4 s (wall-clock budget)", "panda_seed102_4s_mixed_benchmark"),
    ("WAM seed 0, 4 s, pose (wall-clock budget)", "wam_seed0_4s_pose_benchmark"),
    ("Panda seed 0, 4 s, pose (wall-clock budget)", "panda_seed0_4s_pose_benchmark"),
    ("WAM seed 0, 4 s, pose, damped tracking (wall-clock budget)",
     "wam_seed0_4s_pose_benchmark_planners"),
    ("Panda seed 0, 4 s, pose, damped tracking (wall-clock budget)",
     "panda_seed0_4s_pose_benchmark_planners"),
    # issue 20: the pose families' test seed 100 (seventeenth session)
    ("WAM seed 100, 4 s, pose (wall-clock budget)", "wam_seed100_4s_pose_benchmark"),
    ("Panda seed 100, 4 s, pose (wall-clock budget)", "panda_seed100_4s_pose_benchmark"),
)
"""(label, folder with events_summary.json) of the lookahead table."""

COMMITTED_ORACLES: tuple[tuple[str, str], ...] = (
    ("WAM seed 0, 4 s", "wam_seed0_4s_mixed_feasibility"),
    ("Panda seed 0, 4 s", "panda_seed0_4s_mixed_feasibility"),
    ("WAM seed 1, 10 s", "wam_seed1_10s_mixed_feasibility"),
    ("WAM seed 2, 10 s", "wam_seed2_10s_mixed_feasibility"),
    ("Panda seed 1, 10 s", "panda_seed1_10s_mixed_feasibility"),
    ("Panda seed 2, 10 s", "panda_seed2_10s_mixed_feasibility"),
    # issue 21: the limits criterion on the arm's limits (ArmLimits)
    ("WAM seed 0, 4 s (limits)", "wam_seed0_4s_mixed_feasibility_limits"),
    ("Panda seed 0, 4 s (limits)", "panda_seed0_4s_mixed_feasibility_limits"),
    ("WAM seed 100, 4 s (limits)", "wam_seed100_4s_mixed_feasibility"),
    ("Panda seed 100, 4 s (limits)", "panda_seed100_4s_mixed_feasibility"),
    ("WAM seed 101, 10 s (limits)", "wam_seed101_10s_mixed_feasibility"),
    ("Panda seed 101, 10 s (limits)", "panda_seed101_10s_mixed_feasibility"),
    ("WAM seed 102, 4 s (limits)", "wam_seed102_4s_mixed_feasibility"),
    ("Panda seed 102, 4 s (limits)", "panda_seed102_4s_mixed_feasibility"),
)
"""(label, ``selfmotion feasibility`` folder) of docs/feasibility.md's oracle table
(a folder not committed is left out)."""

COMMITTED_SET_ORACLES: tuple[tuple[str, str], ...] = (
    # the sets scored on `position` against the kinematic-legacy oracle they were run with
    ("WAM seed 0, 4 s", "wam_seed0_4s_mixed_feasibility"),
    ("WAM seed 0, 4 s, lookahead on the wall clock", "wam_seed0_4s_mixed_feasibility"),
    ("Panda seed 0, 4 s", "panda_seed0_4s_mixed_feasibility"),
    ("WAM seed 1, 10 s", "wam_seed1_10s_mixed_feasibility"),
    ("WAM seed 2, 10 s", "wam_seed2_10s_mixed_feasibility"),
    ("Panda seed 1, 10 s", "panda_seed1_10s_mixed_feasibility"),
    ("Panda seed 2, 10 s", "panda_seed2_10s_mixed_feasibility"),
    # issue 21: the sets scored on `all` against the `limits` oracle on the arm's limits
    ("WAM seed 0, 4 s, --limits all", "wam_seed0_4s_mixed_feasibility_limits"),
    ("Panda seed 0, 4 s, --limits all", "panda_seed0_4s_mixed_feasibility_limits"),
    ("WAM seed 100, 4 s, --limits all", "wam_seed100_4s_mixed_feasibility"),
    ("Panda seed 100, 4 s, --limits all", "panda_seed100_4s_mixed_feasibility"),
    ("WAM seed 101, 10 s, --limits all", "wam_seed101_10s_mixed_feasibility"),
    ("Panda seed 101, 10 s, --limits all", "panda_seed101_10s_mixed_feasibility"),
    ("WAM seed 102, 4 s, --limits all", "wam_seed102_4s_mixed_feasibility"),
    ("Panda seed 102, 4 s, --limits all", "panda_seed102_4s_mixed_feasibility"),
)
"""(set label, ``selfmotion feasibility`` folder) whose verdicts and proofs each set's
ceiling with its witnesses is judged against (docs/benchmark.md, "The ceiling and
its witnesses"): the oracle of the set's own success criterion."""


@dataclass(frozen=True)
class Committed:
    """The arguments of :func:`selfmotion.studies.results_tables.results_tables` for
    the folders present under one root."""

    sets: list[tuple[str, list[Path]]]
    oracles: list[tuple[str, Path]]
    events: list[tuple[str, Path]]
    times: dict[str, int]
    set_oracles: list[tuple[str, Path]] = field(default_factory=list)


def committed(root: Path) -> Committed:
    """The committed sets, oracle runs and event summaries found under ``root``
    (normally ``docs/results``), and the wall times of their ``walltime.txt``."""
    sets = [
        (label, [root / f for f in folders])
        for label, folders in COMMITTED_SETS + TEST_SETS
        if all((root / f / "summary.json").is_file() for f in folders)
    ]
    oracles = [
        (label, root / f)
        for label, f in COMMITTED_ORACLES
        if _has_oracle(root / f)
    ]
    events = [
        (label, root / f / "events_summary.json")
        for label, f in COMMITTED_EVENTS
        if (root / f / "events_summary.json").is_file()
    ]
    present = {label for label, _ in sets}
    set_oracles = [
        (label, root / f)
        for label, f in COMMITTED_SET_ORACLES
        if label in present and _has_oracle(root / f)
    ]
    times: dict[str, int] = {}
    for folder in [f for _, fs in sets for f in fs] + [f for _, f in oracles]:
        if (folder / "walltime.txt").is_file():
            times.update(read_walltime((folder / "walltime.txt").read_text()))
    return Committed(sets, oracles, events, times, set_oracles)


def _has_oracle(folder: Path) -> bool:
    return (folder / "feasibility.json.gz").is_file() or (folder / "feasibility.json").is_file()
