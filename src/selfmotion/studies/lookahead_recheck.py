"""Which scenarios the lookahead's centred-rollout stage touches, and their runs
(the ``lookahead_recheck.md`` tables kept beside the runs they recheck in
docs/results/, quoted by docs/benchmark.md, "Reaching the ceiling").

The global plan's extra stage (``LookaheadSettings.centring``, docs/baselines.md)
runs only when the first stage's plan leaves the path; on every other scenario
the lookahead's code path, and so its run, is unchanged. :func:`recheck`
solves the global plan of every scenario, keeps those where the stage ran,
re-runs ``lookahead`` on them in the benchmark's dynamic loop
(:func:`selfmotion.bench.single_run.run_single`) and pairs each new outcome with
the one of an earlier runs.csv(.gz).
"""

from __future__ import annotations

import csv
import gzip
import io
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from selfmotion.bench.robots import load_robot
from selfmotion.bench.single_run import run_single
from selfmotion.control.build import build_controller
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.lookahead import LookaheadResolver
from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
from selfmotion.scenarios.paper import Scenario

__all__ = ["Outcome", "Recheck", "RecheckRow", "centred_scenarios", "old_outcomes", "recheck"]


@dataclass(frozen=True)
class Outcome:
    """One lookahead run's end: success, final |e| (m), stop reason ("" if none)."""

    success: bool
    final_error: float
    stop: str


@dataclass(frozen=True)
class RecheckRow:
    """A scenario the stage touched: the earlier outcome (None if not in the old
    file) and the new one."""

    scenario: str
    old: Outcome | None
    new: Outcome


@dataclass(frozen=True)
class Recheck:
    """robot, seed, how many scenarios were planned, a row per touched scenario."""

    robot: str
    seed: int
    scenarios: int
    rows: list[RecheckRow]


def old_outcomes(path: Path | None) -> dict[str, Outcome]:
    """The ``lookahead`` rows of an earlier runs.csv or runs.csv.gz, by scenario name."""
    if path is None:
        return {}
    if not path.is_file():
        raise SelfmotionError(f"earlier runs file {path} does not exist")
    raw = path.read_bytes()
    text = gzip.decompress(raw).decode() if path.suffix == ".gz" else raw.decode()
    return {
        r["scenario"]: Outcome(r["success"] == "True", float(r["final_error"]), r["stop_reason"])
        for r in csv.DictReader(io.StringIO(text))
        if r["controller"] == "lookahead"
    }


def centred_scenarios(robot: str, seed: int, scenarios: int, t_final: float) -> list[Scenario]:
    """The scenarios among the first ``scenarios`` of ``seed`` whose global plan took
    the centred stage."""
    model = load_robot(robot)
    gen = GeneratorSettings(t_final=t_final)
    touched = []
    for i in range(scenarios):
        sc = generate_scenario(model, seed, i, gen)
        r = build_controller(sc, "lookahead").resolver
        if not isinstance(r, LookaheadResolver):
            raise SelfmotionError("the registered 'lookahead' is not the LookaheadResolver")
        r.solve_global(0.0, sc.q0, sc.qd0)
        if r.global_centred:
            touched.append(sc)
    return touched


def recheck(
    robot: str = "wam",
    seed: int = 0,
    scenarios: int = 200,
    t_final: float = 4.0,
    old: Path | None = None,
    progress: Callable[[RecheckRow], None] | None = None,
) -> Recheck:
    """The recheck (module docstring); ``progress`` sees each row as it is run."""
    before = old_outcomes(old)
    rows = []
    for sc in centred_scenarios(robot, seed, scenarios, t_final):
        # scored as the committed outcomes it is paired with were (the position
        # criterion of the tables before issue 21), so the pairs compare like with like
        r = run_single(sc, "lookahead", "dynamic", 0.01, "auto", limits="position").row()
        row = RecheckRow(
            sc.name,
            before.get(sc.name),
            Outcome(bool(r["success"]), float(r["final_error"]), str(r["stop_reason"] or "")),
        )
        rows.append(row)
        if progress is not None:
            progress(row)
    return Recheck(robot, seed, scenarios, rows)
