"""The statistics of a benchmark's summaries: medians over the finite values, and
success rates with their 95 % Wilson score interval (:func:`wilson`,
``*_ci95`` = [low, high]): for k successes in n runs, p = k/n and z = 1.96,

    (p + z^2/2n -/+ z sqrt(p (1-p)/n + z^2/4n^2)) / (1 + z^2/n),

which, unlike p -/+ z sqrt(p (1-p)/n), stays inside [0, 1] and does not
collapse to a point at k = 0 or k = n (the usual case here: 196 of 196)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["Z95", "wilson"]


def _finite(values: Sequence[Any]) -> list[float]:
    return [float(v) for v in values if isinstance(v, int | float) and math.isfinite(v)]


def _median(values: list[float]) -> float:
    finite = [v for v in values if isinstance(v, int | float) and math.isfinite(v)]
    return float(np.median(finite)) if finite else float("nan")


Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of ``successes`` / ``n`` (NaN, NaN for n = 0)."""
    if n <= 0:
        return (float("nan"), float("nan"))
    p = successes / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return (max(0.0, centre - half), min(1.0, centre + half))


def _ci(successes: int, n: int) -> list[float | None]:
    """The Wilson interval as JSON ([low, high], null for n = 0)."""
    lo, hi = wilson(successes, n)
    return [None, None] if n <= 0 else [lo, hi]


def _rate(successes: int, n: int) -> float | None:
    return successes / n if n > 0 else None
