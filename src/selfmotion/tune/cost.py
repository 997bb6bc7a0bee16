"""The tuning cost: C = integral of qd^T W qd dt (33) over one closed-loop run,
with an explicit, ordered penalty for runs that fail (docs/tuning.md §3).

A run is *feasible* when it reaches t_final without a stop and its final
tracking error |e(t_final)| is at most ``error_tolerance`` (m). Then the cost
is C itself. Otherwise it is a penalty above every feasible cost, ordered by
how early and how badly the run failed (B = ``penalty_base``):

* lost the task (completed, |e(t_final)| = e_f > tol):
  B (2 - tol / e_f), in (B, 2B): larger final errors cost more;
* stopped at t_s (joint limit, singular Jacobian, non-finite state, ...):
  B (3 - t_s / t_final), in (2B, 3B]: earlier stops cost more.

So any feasible run beats any run that loses the task, which beats any run
that stops, and within each class the order is graded (not flat), which gives
the search a slope towards feasibility. The ordering holds as long as every
feasible C is below B; ``CostResult.above_base`` flags a feasible C >= B.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.fuzzy.membership import Z_LOWER, Z_UPPER
from selfmotion.methods.options import ControllerOptions
from selfmotion.scenarios.paper import Scenario, paper_scenario
from selfmotion.sim.loop import RunResult
from selfmotion.sim.run import Mode, run_scenario
from selfmotion.tune.defaults import (
    DEFAULT_ERROR_TOLERANCE,
    DEFAULT_PENALTY_BASE,
    DEFAULT_START_SIGMA,
)

__all__ = [
    "DEFAULT_ERROR_TOLERANCE",
    "DEFAULT_PENALTY_BASE",
    "DEFAULT_START_SIGMA",
    "ControllerCost",
    "CostResult",
    "CostSpec",
    "Outcome",
    "ScenarioSource",
    "average_results",
    "cached_scenario",
    "check_box",
    "evaluate",
    "file_source",
    "penalised_value",
    "result_cost",
]

Outcome = Literal["feasible", "lost_task", "stopped"]



@dataclass(frozen=True)
class ScenarioSource:
    """Where the tuned scenario comes from, in a form any worker can rebuild.

    kind "paper": :func:`paper_scenario`; kind "file": the TOML scenario file
    at the absolute ``path`` (selfmotion.scenarios.files), which every worker
    reads itself, so a remote cluster needs the file at the same path.
    ``dt`` (s) and ``t_final`` (s), if given, replace the scenario's.
    """

    kind: Literal["paper", "file"] = "paper"
    path: str = ""
    dt: float | None = None
    t_final: float | None = None

    @property
    def name(self) -> str:
        return "paper" if self.kind == "paper" else self.path

    def build(self) -> Scenario:
        if self.kind == "paper":
            scenario = paper_scenario()
        else:
            from selfmotion.scenarios.files import load_scenario

            scenario = load_scenario(self.path)
        changes: dict[str, object] = {}
        if self.dt is not None:
            changes["dt"] = check_positive(self.dt, "dt")
        if self.t_final is not None:
            changes["t_final"] = check_positive(self.t_final, "t_final")
        return scenario.with_(**changes) if changes else scenario


def file_source(
    path: str | Path, dt: float | None = None, t_final: float | None = None
) -> ScenarioSource:
    """A :class:`ScenarioSource` for a scenario file, checked here once."""
    p = Path(path)
    if not p.is_file():
        raise SelfmotionError(f"cannot read scenario file {p}: no such file")
    source = ScenarioSource(kind="file", path=str(p.resolve()), dt=dt, t_final=t_final)
    source.build()
    return source


@dataclass(frozen=True)
class CostSpec:
    """Everything that defines the cost of a candidate z (hashable, picklable).

    error_tolerance in m; penalty_base B is dimensionless like C (rad^2/s).
    """

    source: ScenarioSource = field(default_factory=ScenarioSource)
    options: ControllerOptions = field(default_factory=ControllerOptions)
    mode: Mode = "dynamic"
    error_tolerance: float = DEFAULT_ERROR_TOLERANCE
    penalty_base: float = DEFAULT_PENALTY_BASE
    start_samples: int = 1
    start_sigma: float = DEFAULT_START_SIGMA
    start_seed: int = 0
    """With start_samples = K > 1 the cost of z is the mean over K runs: the
    scenario's own start and K - 1 starts q0 + d_k, d_k ~ N(0, start_sigma^2)
    per joint (rad), the same d_k for every z (seeded by start_seed), so
    candidates are compared on common starts (docs/tuning.md §5.3)."""

    def validated(self) -> CostSpec:
        check_positive(self.error_tolerance, "error tolerance")
        check_positive(self.penalty_base, "penalty base")
        if self.mode not in ("dynamic", "kinematic"):
            raise SelfmotionError(f"unknown mode {self.mode!r}: use 'dynamic' or 'kinematic'")
        if self.start_samples < 1:
            raise SelfmotionError(f"start samples must be >= 1, got {self.start_samples}")
        check_positive(self.start_sigma, "start perturbation")
        return self

    def start_offsets(self, n: int) -> list[FloatArray]:
        """The K offsets of q0 (rad): zero first, then the seeded perturbations."""
        rng = np.random.default_rng(self.start_seed)
        return [np.zeros(n)] + [
            rng.normal(scale=self.start_sigma, size=n) for _ in range(self.start_samples - 1)
        ]

    def describe(self) -> dict[str, Any]:
        return {
            "scenario": self.source.name,
            "dt": self.source.dt,
            "t_final": self.source.t_final,
            "note": "dt/t_final null: the scenario's own",
            "mode": self.mode,
            "options": asdict(self.options),
            "error_tolerance_m": self.error_tolerance,
            "penalty_base": self.penalty_base,
            "start_samples": self.start_samples,
            "start_sigma_rad": self.start_sigma,
            "start_seed": self.start_seed,
        }


@dataclass(frozen=True)
class CostResult:
    """The cost of one z: ``value`` (what the tuner minimises), C (33) over the
    logged run (rad^2/s, W-weighted), outcome, stop time (s) and reason, final
    tracking error (m), simulated time reached (s), wall and CPU time of the
    run (s; CPU time is the figure that does not grow when others share the cores)."""

    z: tuple[float, ...]
    value: float
    cost_c: float
    outcome: Outcome
    stop_time: float | None
    stop_reason: str | None
    final_error: float
    t_end: float
    wall_time: float
    above_base: bool = False
    cpu_time: float = 0.0

    @property
    def feasible(self) -> bool:
        return self.outcome == "feasible"

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["z"] = list(self.z)
        d["feasible"] = self.feasible
        return d


def penalised_value(
    cost_c: float,
    completed: bool,
    t_end: float,
    t_final: float,
    final_error: float,
    error_tolerance: float,
    penalty_base: float,
) -> tuple[float, Outcome]:
    """The tuner's cost and the outcome class (module docstring)."""
    if not completed or not np.isfinite(final_error):
        frac = min(max(t_end / t_final, 0.0), 1.0)
        return penalty_base * (3.0 - frac), "stopped"
    if final_error > error_tolerance:
        return penalty_base * (2.0 - error_tolerance / final_error), "lost_task"
    return cost_c, "feasible"


def result_cost(
    z: FloatArray,
    run: RunResult,
    t_final: float,
    spec: CostSpec,
    wall_time: float,
    cpu_time: float = 0.0,
) -> CostResult:
    """Classify a finished run and price it."""
    log = run.log
    final_error = float(np.linalg.norm(log.e[-1])) if log.e.size else float("inf")
    completed = run.status == "completed"
    t_end = float(run.stop.time) if run.stop is not None else float(log.t[-1])
    c = log.cost()
    value, outcome = penalised_value(
        c, completed, t_end, t_final, final_error, spec.error_tolerance, spec.penalty_base
    )
    return CostResult(
        z=tuple(float(v) for v in z),
        value=float(value),
        cost_c=c,
        outcome=outcome,
        stop_time=None if run.stop is None else float(run.stop.time),
        stop_reason=None if run.stop is None else run.stop.reason,
        final_error=final_error,
        t_end=t_end,
        wall_time=wall_time,
        above_base=outcome == "feasible" and c >= spec.penalty_base,
        cpu_time=cpu_time,
    )


_SCENARIOS: dict[ScenarioSource, Scenario] = {}


def cached_scenario(source: ScenarioSource) -> Scenario:
    """The scenario of ``source``, built once per process."""
    if source not in _SCENARIOS:
        _SCENARIOS[source] = source.build()
    return _SCENARIOS[source]


def check_box(z: FloatArray) -> FloatArray:
    """z as 6 floats inside the Section 5.1 ranges [Z_LOWER, Z_UPPER], or raise."""
    zz = np.asarray(z, dtype=float).reshape(-1)
    if zz.shape != (6,) or not np.all(np.isfinite(zz)):
        raise SelfmotionError(f"z must be 6 finite numbers, got {z!r}")
    if np.any(zz < Z_LOWER) or np.any(zz > Z_UPPER):
        raise SelfmotionError(f"z = {zz.tolist()} lies outside the ranges of Section 5.1")
    return zz


def evaluate(spec: CostSpec, z: FloatArray, q0_offset: FloatArray | None = None) -> CostResult:
    """Run the proposed controller with membership parameters z and price it.

    ``q0_offset`` (rad), if given, is added to the scenario's start and the
    cost is that one run's (used by :mod:`selfmotion.tune.robustness`).
    Otherwise, with ``spec.start_samples`` = K > 1, it is the mean over the K
    starts of :meth:`CostSpec.start_offsets` (:func:`average_results`).
    """
    zz = check_box(z)
    if q0_offset is None and spec.start_samples > 1:
        n = cached_scenario(spec.source).robot.n
        return average_results([evaluate(spec, zz, d) for d in spec.start_offsets(n)])
    scenario = cached_scenario(spec.source).with_(z=zz)
    if q0_offset is not None:
        scenario = scenario.with_(q0=scenario.q0 + np.asarray(q0_offset, dtype=float))
    start, cpu = time.perf_counter(), time.process_time()
    run = run_scenario(scenario, "proposed", spec.mode, spec.options)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    return result_cost(zz, run, scenario.t_final, spec, wall, cpu)


_OUTCOME_RANK: dict[Outcome, int] = {"feasible": 0, "lost_task": 1, "stopped": 2}


def average_results(results: list[CostResult]) -> CostResult:
    """One CostResult for runs of the same z from several starts.

    value and C are the means; the outcome is the worst (feasible only if
    every run is), with that run's stop; final error is the largest, t_end
    the earliest; wall and CPU times add up. A mean of K values of which one
    is a penalty is at least B / K, above every feasible C while B / K is.
    """
    worst = max(results, key=lambda r: (_OUTCOME_RANK[r.outcome], -r.t_end))
    c = float(np.mean([r.cost_c for r in results]))
    return CostResult(
        z=results[0].z,
        value=float(np.mean([r.value for r in results])),
        cost_c=c,
        outcome=worst.outcome,
        stop_time=worst.stop_time,
        stop_reason=worst.stop_reason,
        final_error=max(r.final_error for r in results),
        t_end=min(r.t_end for r in results),
        wall_time=sum(r.wall_time for r in results),
        above_base=worst.outcome == "feasible" and any(r.above_base for r in results),
        cpu_time=sum(r.cpu_time for r in results),
    )


@dataclass(frozen=True)
class ControllerCost:
    """Picklable callable z -> CostResult for the engines (one spec, any worker)."""

    spec: CostSpec

    def __call__(self, z: FloatArray) -> CostResult:
        return evaluate(self.spec, z)
