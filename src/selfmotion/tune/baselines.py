"""The optimisers uDEAS is compared with, run at an exact evaluation budget.

Every method minimises the same batch objective over a box and stops after
exactly ``budget`` evaluations (the last batch is cut to fit); the answer is
the best point it evaluated. Baselines: scipy's differential evolution
(``scipy.optimize.differential_evolution``, defaults except polish off and
deferred updating so each generation is one parallel batch) and CMA-ES (the
``cma`` package, started at the box centre with sigma0 = 0.3 of the box in
coordinates scaled to [0, 1], box handled by its bounds option, restarted with
a fresh seed whenever it stops before the budget).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.tune.udeas import BatchObjective, UdeasSettings, minimize

__all__ = [
    "Budgeted",
    "MethodResult",
    "evaluations_to_reach",
    "run_cmaes",
    "run_de",
    "run_udeas",
]


class _BudgetExhausted(Exception):  # control flow inside run_at_budget, never raised out
    """Raised inside a baseline when the evaluation budget is used up."""


@dataclass
class Budgeted:
    """A batch objective that records every evaluation and stops at ``budget``."""

    objective: BatchObjective
    budget: int
    xs: list[FloatArray] = field(default_factory=list)
    fs: list[float] = field(default_factory=list)

    def __call__(self, points: Sequence[FloatArray]) -> list[float]:
        room = self.budget - len(self.fs)
        if room <= 0:
            raise _BudgetExhausted
        pts = [np.asarray(p, dtype=float) for p in points[:room]]
        vals = [float(v) for v in self.objective(pts)]
        vals = [math.inf if math.isnan(v) else v for v in vals]
        self.xs.extend(pts)
        self.fs.extend(vals)
        if len(pts) < len(points):
            raise _BudgetExhausted
        return vals

    def best(self) -> tuple[FloatArray, float]:
        if not self.fs:
            raise SelfmotionError("no evaluation was made")
        i = int(np.argmin(self.fs))
        return self.xs[i], self.fs[i]

    def trace(self) -> list[float]:
        """Best value after each evaluation."""
        return list(np.minimum.accumulate(self.fs)) if self.fs else []


@dataclass(frozen=True)
class MethodResult:
    """Best point and value after ``evaluations`` evaluations, and the best-so-far trace."""

    method: str
    x: FloatArray
    f: float
    evaluations: int
    trace: list[float]


def run_udeas(
    objective: BatchObjective,
    lower: FloatArray,
    upper: FloatArray,
    budget: int,
    seed: int,
    restarts: int,
    max_length: int = 16,
    initial_length: int = 2,
) -> MethodResult:
    b = Budgeted(objective, budget)
    settings = UdeasSettings(
        initial_length=initial_length,
        max_length=max_length,
        restarts=restarts,
        budget=budget,
        seed=seed,
    )
    minimize(b, lower, upper, settings)
    x, f = b.best()
    return MethodResult("uDEAS", x, f, len(b.fs), b.trace())


def run_de(
    objective: BatchObjective, lower: FloatArray, upper: FloatArray, budget: int, seed: int
) -> MethodResult:
    from scipy.optimize import differential_evolution

    b = Budgeted(objective, budget)

    def mapper(func: Callable[[FloatArray], float], pop: Iterable[FloatArray]) -> list[float]:
        del func
        return b(list(pop))

    try:
        differential_evolution(
            lambda x: 0.0,  # never called: the mapper evaluates
            list(zip(lower, upper, strict=True)),
            seed=seed,
            maxiter=10**9,
            tol=0.0,
            atol=0.0,
            polish=False,
            updating="deferred",
            workers=mapper,
        )
    except _BudgetExhausted:
        pass
    x, f = b.best()
    return MethodResult("DE (scipy)", x, f, len(b.fs), b.trace())


def run_cmaes(
    objective: BatchObjective, lower: FloatArray, upper: FloatArray, budget: int, seed: int
) -> MethodResult:
    import cma

    lb, ub = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    b = Budgeted(objective, budget)

    def batch_unit(us: Sequence[Any]) -> list[float]:
        return b([lb + (ub - lb) * np.clip(np.asarray(u), 0.0, 1.0) for u in us])

    attempt = 0
    try:
        while len(b.fs) < budget:
            es = cma.CMAEvolutionStrategy(
                np.full(lb.size, 0.5),
                0.3,
                {"bounds": [0.0, 1.0], "seed": seed * 1000 + attempt + 1, "verbose": -9},
            )
            while not es.stop():
                us = es.ask()
                es.tell(us, batch_unit(us))
            attempt += 1
    except _BudgetExhausted:
        pass
    x, f = b.best()
    return MethodResult("CMA-ES (cma)", x, f, len(b.fs), b.trace())


def evaluations_to_reach(trace: list[float], target: float) -> int | None:
    """First evaluation count at which the best value is <= target (None: never)."""
    for i, v in enumerate(trace):
        if v <= target:
            return i + 1
    return None
