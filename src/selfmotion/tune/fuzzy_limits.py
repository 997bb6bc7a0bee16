"""Tuning the 5 parameters z of ``fuzzy_limits`` with uDEAS on a training set of scenarios.

The training set is a list of benchmark scenarios (``selfmotion.scenarios.generate``)
of one robot and one seed that is *not* the test seed (the benchmark's seed 0):
by default WAM seed 100, the first 40 scenarios of the two families where
every method's failures happen on the WAM (``toward_limit``, ``large_error``:
docs/benchmark.md) and the first 10 of the other three (so that a z that
breaks plain tracking is seen), 4 s, dynamic, as the benchmark runs them
(compiled loop, the same torque law, plant and limit monitor).

Cost of a z over the training runs s = 1..S (lower is better):

    C(z) = F + (1/3) mean_s [ min(e_s / tol, 1) + exp(-max(m_s, 0) / m0)
                              + min(tau_s / tau0, 1) ]

F = the number of failed runs (benchmark success criterion,
``bench.metrics.score_run``); e_s the final task error (m), tol the success
tolerance (0.01 m); m_s the run's minimum distance to a joint limit (rad),
m0 = 0.05 rad; tau_s the run's peak |tau_i| (N m), tau0 = 500 N m (10 x the
median peak of the conventional controller on the WAM benchmark). The three
terms lie in [0, 1] together, so no change of them outweighs one more
success: the cost orders z by failures first, then by how close the runs
end to the target, how far they keep from the limits and how gently they
get there, which gives uDEAS a slope between equal failure counts. The
torque term is there because the benchmark applies no torque limit: steep
weights (w up to 10^4) switching within a few steps make qd_ref jump, and
the feed-forward M qdd_ref of (41) turns that into peaks of 1e4 N m that
the success criterion would not see (measured on seed 100 scenario 14).

``python -m selfmotion.tune.fuzzy_limits --out DIR`` runs the search
(``--restarts``, ``--max-length``, ``--workers``, ``--seed``; local processes)
and writes ``tuning.json``: the best z, its cost and runs, every evaluation,
and the settings.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.bench.metrics import RunMetrics, score_run
from selfmotion.bench.robots import load_robot
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.control.build import paper_subtasks
from selfmotion.control.torque import TaskSpaceController, TorqueGains
from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.core.engines import ProcessEngine, SerialEngine
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.methods.fuzzy_limits import (
    Z_LOWER,
    Z_UPPER,
    FuzzyLimitsResolver,
    FuzzyLimitsSettings,
    check_limits_z,
)
from selfmotion.methods.options import Engine
from selfmotion.scenarios.generate import FAMILIES, GeneratorSettings
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor
from selfmotion.tune.udeas import UdeasSettings, minimize

__all__ = [
    "HARD_FAMILIES",
    "MARGIN_SCALE",
    "TORQUE_SCALE",
    "TrainingCost",
    "TrainingSet",
    "main",
    "run_z",
    "training_cost",
    "training_indices",
    "tune_fuzzy_limits",
]

HARD_FAMILIES = ("toward_limit", "large_error")
MARGIN_SCALE = 0.05
"""m0 (rad) of the margin term of C."""
TORQUE_SCALE = 500.0
"""tau0 (N m) of the torque term of C."""


def training_indices(n_hard: int = 40, n_easy: int = 10) -> tuple[int, ...]:
    """The first n_hard scenario indices of HARD_FAMILIES and the first n_easy of the others,
    in the generator's family order (index i is family FAMILIES[i % 5])."""
    hard: list[int] = []
    easy: list[int] = []
    i = 0
    while len(hard) < n_hard or len(easy) < n_easy:
        family = FAMILIES[i % len(FAMILIES)]
        if family in HARD_FAMILIES:
            if len(hard) < n_hard:
                hard.append(i)
        elif len(easy) < n_easy:
            easy.append(i)
        i += 1
    return tuple(sorted(hard + easy))


@dataclass(frozen=True)
class TrainingSet:
    """Which scenarios the cost runs: robot spec, seed, indices, horizon (s), tolerance (m)."""

    robot: str = "wam"
    seed: int = 100
    indices: tuple[int, ...] = field(default_factory=training_indices)
    t_final: float = 4.0
    tolerance: float = DEFAULT_TOLERANCE

    def validated(self) -> TrainingSet:
        if self.seed == 0:
            raise SelfmotionError("seed 0 is the benchmark's test seed: train on another seed")
        if not self.indices:
            raise SelfmotionError("the training set has no scenarios")
        return self


@dataclass(frozen=True)
class TrainingCost:
    """C(z) (module doc) and its parts over the training runs."""

    z: tuple[float, ...]
    value: float
    failures: int
    limit_stops: int
    error_term: float
    margin_term: float
    torque_term: float
    runs: int
    failed: tuple[str, ...]
    wall_time: float


_CACHE: dict[str, Any] = {}


def _scenario(ts: TrainingSet, index: int) -> Scenario:
    key = (ts.robot, ts.seed, ts.t_final)
    if _CACHE.get("key") != key:
        _CACHE.clear()
        _CACHE["key"] = key
        _CACHE["robot"] = load_robot(ts.robot, None)
        _CACHE["scenarios"] = {}
    cache: dict[int, Scenario] = _CACHE["scenarios"]
    if index not in cache:
        settings = GeneratorSettings(t_final=ts.t_final)
        cache[index] = benchmark_scenario(_CACHE["robot"], ts.seed, index, settings)
    return cache[index]


def run_z(scenario: Scenario, z: FloatArray, loop: Engine = "compiled") -> RunMetrics:
    """One dynamic run of fuzzy_limits with parameters z on ``scenario``: its RunMetrics."""
    robot = scenario.robot
    settings = FuzzyLimitsSettings(
        alpha=tuple(float(a) for a in scenario.alpha), ks=scenario.ks, z=tuple(map(float, z))
    )
    resolver = FuzzyLimitsResolver(robot.lower, robot.upper, settings)
    ctrl = TaskSpaceController(
        robot, resolver, paper_subtasks(scenario), TorqueGains(k=scenario.k_gain),
        name="fuzzy_limits",
    )  # fmt: skip
    plant = RigidBodyPlant(robot, scenario.plant_substeps)
    monitor = SafetyMonitor(robot.lower, robot.upper)
    result = simulate_scenario(scenario, ctrl, plant, monitor, "dynamic", engine=loop)
    return score_run(
        result, robot.lower, robot.upper, scenario=scenario.name,
        family=scenario.name.rsplit("-", 1)[-1], controller="fuzzy_limits", mode="dynamic",
        loop=loop,
    )  # fmt: skip


def training_cost(ts: TrainingSet, z: FloatArray) -> TrainingCost:
    """C(z) over the training set (module doc)."""
    zz = check_limits_z(z)
    start = time.perf_counter()
    failed: list[str] = []
    stops = 0
    err = 0.0
    margin = 0.0
    torque = 0.0
    for index in ts.indices:
        m = run_z(_scenario(ts, index), zz)
        success = m.success and m.final_error < ts.tolerance
        if not success:
            failed.append(m.scenario)
        stops += int(m.limit_violation)
        e = m.final_error if math.isfinite(m.final_error) else math.inf
        err += min(e / ts.tolerance, 1.0)
        mm = m.min_limit_margin if math.isfinite(m.min_limit_margin) else 0.0
        margin += math.exp(-max(mm, 0.0) / MARGIN_SCALE)
        tau = m.peak_torque if math.isfinite(m.peak_torque) else math.inf
        torque += min(tau / TORQUE_SCALE, 1.0)
    n = len(ts.indices)
    error_term = err / (3.0 * n)
    margin_term = margin / (3.0 * n)
    torque_term = torque / (3.0 * n)
    return TrainingCost(
        z=tuple(float(v) for v in zz),
        value=len(failed) + error_term + margin_term + torque_term,
        failures=len(failed),
        limit_stops=stops,
        error_term=error_term,
        margin_term=margin_term,
        torque_term=torque_term,
        runs=n,
        failed=tuple(failed),
        wall_time=time.perf_counter() - start,
    )


@dataclass(frozen=True)
class _Objective:
    """A picklable z -> TrainingCost for the engines."""

    ts: TrainingSet

    def __call__(self, z: FloatArray) -> TrainingCost:
        return training_cost(self.ts, z)


def tune_fuzzy_limits(
    ts: TrainingSet, settings: UdeasSettings, workers: int = 2, log: Any = None
) -> dict[str, Any]:
    """uDEAS over [Z_LOWER, Z_UPPER]; the result as a JSON-ready dict (best z, cost, history)."""
    ts = ts.validated()
    objective = _Objective(ts)
    runs: list[TrainingCost] = []
    engine = SerialEngine() if workers == 1 else ProcessEngine(workers)
    start = time.perf_counter()

    def batch(points: Sequence[FloatArray]) -> list[float]:
        results = engine.map(objective, list(points))
        runs.extend(results)
        if log is not None:
            best = min(runs, key=lambda r: r.value)
            print(
                f"{time.perf_counter() - start:7.1f} s  {len(runs):4d} evaluations  "
                f"best C = {best.value:.4f} ({best.failures} failures) at z = "
                f"{np.round(best.z, 4).tolist()}",
                file=log,
                flush=True,
            )
        return [r.value for r in results]

    try:
        res = minimize(batch, Z_LOWER, Z_UPPER, settings)
    finally:
        engine.close()
    best = min(runs, key=lambda r: r.value)
    return {
        "best_z": list(best.z),
        "best": asdict(best),
        "udeas_best_z": [float(v) for v in res.x],
        "udeas_best_f": res.f,
        "status": res.status,
        "evaluations": res.evaluations,
        "wall_time_s": time.perf_counter() - start,
        "settings": asdict(settings),
        "training_set": asdict(ts),
        "z_lower": Z_LOWER.tolist(),
        "z_upper": Z_UPPER.tolist(),
        "runs": [asdict(r) for r in runs],
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m selfmotion.tune.fuzzy_limits")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--robot", default="wam")
    ap.add_argument("--train-seed", type=int, default=100)
    ap.add_argument("--hard", type=int, default=40)
    ap.add_argument("--easy", type=int, default=10)
    ap.add_argument("--restarts", type=int, default=2)
    ap.add_argument("--initial-length", type=int, default=2)
    ap.add_argument("--max-length", type=int, default=8)
    ap.add_argument("--budget", type=int, default=240)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--evaluate", type=float, nargs=5, default=None, metavar="Z",
                    help="only print C(z) for this z")  # fmt: skip
    a = ap.parse_args(argv)
    try:
        ts = TrainingSet(
            robot=a.robot, seed=a.train_seed, indices=training_indices(a.hard, a.easy)
        ).validated()
        if a.evaluate is not None:
            print(json.dumps(asdict(training_cost(ts, np.asarray(a.evaluate))), indent=1))
            return 0
        settings = UdeasSettings(
            initial_length=a.initial_length, max_length=a.max_length, restarts=a.restarts,
            budget=a.budget, seed=a.seed,
        ).validated()  # fmt: skip
        a.out.mkdir(parents=True, exist_ok=True)
        result = tune_fuzzy_limits(ts, settings, a.workers, log=sys.stdout)
    except SelfmotionError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    (a.out / "tuning.json").write_text(json.dumps(result, indent=1))
    b = result["best"]
    print(f"best z = {result['best_z']}  C = {b['value']:.4f}  failures {b['failures']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
