"""How much of a tuned cost is round-off: C re-run from minutely moved starts.

Near the z that uDEAS finds on the paper's scenario the start-up transient
amplifies round-off: moving q0 by 1e-14 rad changes C by about 0.3 %
(docs/tuning.md §5.3), while at z* it changes C by 1e-13. A tuner that
reports C to six digits should say which digits mean something, so after a
tuning the best z is re-run ``runs`` times from q0 + d, d ~ N(0, sigma^2 I)
per joint (sigma in rad, default 1e-12: far below any sensor, so the spread
is the cost's own sensitivity, not a physical uncertainty).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from selfmotion.core.engines import Engine, SerialEngine
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.tune.cost import (
    CostResult,
    CostSpec,
    cached_scenario,
    evaluate,
)
from selfmotion.tune.defaults import DEFAULT_PERTURBATION

__all__ = [
    "DEFAULT_PERTURBATION",
    "PerturbedCost",
    "Robustness",
    "robustness",
]



@dataclass(frozen=True)
class Robustness:
    """Spread of the tuner's cost at one z over perturbed starts.

    values: the penalised cost of each run (dimensionless like C); mean, std
    (population), minimum and maximum of those; feasible: how many runs were
    feasible; relative_std = std / |mean|.
    """

    z: tuple[float, ...]
    perturbation: float
    seed: int
    values: tuple[float, ...]
    feasible: int

    @property
    def mean(self) -> float:
        return float(np.mean(self.values))

    @property
    def std(self) -> float:
        return float(np.std(self.values))

    @property
    def relative_std(self) -> float:
        return self.std / abs(self.mean) if self.mean != 0.0 else float("inf")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.update(
            runs=len(self.values),
            mean=self.mean,
            std=self.std,
            min=float(min(self.values)),
            max=float(max(self.values)),
            relative_std=self.relative_std,
            note="cost of the best z re-run from q0 + N(0, perturbation^2) per joint (rad)",
        )
        return d


@dataclass(frozen=True)
class PerturbedCost:
    """Picklable offset -> CostResult at a fixed z, for the engines."""

    spec: CostSpec
    z: tuple[float, ...]

    def __call__(self, offset: FloatArray) -> CostResult:
        return evaluate(self.spec, np.asarray(self.z), offset)


def robustness(
    spec: CostSpec,
    z: FloatArray,
    runs: int = 10,
    perturbation: float = DEFAULT_PERTURBATION,
    seed: int = 0,
    engine: Engine | None = None,
) -> Robustness:
    """Re-run z from ``runs`` perturbed starts (module docstring)."""
    if runs < 2:
        raise SelfmotionError(f"robustness needs at least 2 runs, got {runs}")
    if not np.isfinite(perturbation) or perturbation <= 0.0:
        raise SelfmotionError(f"the q0 perturbation must be a positive number, got {perturbation}")
    n = cached_scenario(spec.source).robot.n
    # the perturbed starts of an averaged cost with runs + 1 samples (the first is q0 itself)
    offsets = replace(
        spec, start_samples=runs + 1, start_sigma=perturbation, start_seed=seed
    ).start_offsets(n)[1:]
    zt = tuple(float(v) for v in np.asarray(z, dtype=float))
    results = (engine or SerialEngine()).map(PerturbedCost(spec, zt), offsets)
    return Robustness(
        z=zt,
        perturbation=float(perturbation),
        seed=seed,
        values=tuple(r.value for r in results),
        feasible=sum(r.feasible for r in results),
    )
