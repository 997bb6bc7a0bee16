"""The figures of docs/fuzzy.md's "Results on the test seed" table (``fuzzy_limits``
against the hand-chosen z and the other methods), from benchmark folders.

Each folder is a ``selfmotion benchmark --out`` folder: its ``summary.json``
gives success (Wilson 95 % interval), limit stops and success on the feasible
scenarios, its runs the final errors, whose median is given with a
distribution-free 95 % interval (:func:`median_ci`). A label renames every
controller of its folder (for a run of ``fuzzy_limits`` with another z).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from scipy.stats import binom

from selfmotion.core.errors import SelfmotionError
from selfmotion.studies.folders import read_json, read_runs

__all__ = ["FuzzyLimitsRow", "fuzzy_limits_rows", "median_ci", "rows_of"]


def median_ci(values: Sequence[float], level: float = 0.95) -> tuple[float, float, float]:
    """(median, low, high): the order-statistic interval of the median.

    The ends are the order statistics x_(k_lo), x_(k_hi) with k_lo the
    binomial(n, 1/2) quantile at (1 - level)/2 and k_hi = n - k_lo + 1, so
    P(x_(k_lo) <= median <= x_(k_hi)) >= level; NaN for no values.
    """
    x = sorted(values)
    n = len(x)
    if n == 0:
        return (math.nan, math.nan, math.nan)
    med = x[n // 2] if n % 2 else 0.5 * (x[n // 2 - 1] + x[n // 2])
    alpha = 1.0 - level
    lo = int(binom.ppf(alpha / 2.0, n, 0.5))  # 1-based rank of the lower end
    hi = n - lo + 1
    lo = max(lo, 1)
    hi = min(hi, n)
    return med, x[lo - 1], x[hi - 1]


@dataclass(frozen=True)
class FuzzyLimitsRow:
    """One controller of one folder: counts, Wilson intervals (fractions), the final
    error's median and its interval (m), the median peak torque (N m). The
    feasible-scenario fields are None when the folder has no oracle verdicts."""

    controller: str
    runs: int
    successes: int
    success_ci: tuple[float, float]
    limit_stops: int
    feasible_runs: int | None
    feasible_successes: int | None
    feasible_ci: tuple[float, float] | None
    final_error: tuple[float, float, float]
    median_peak_torque: float


def rows_of(folder: Path, label: str | None = None) -> list[FuzzyLimitsRow]:
    """A row per controller of ``folder`` (renamed ``label`` if given)."""
    if not (folder / "summary.json").is_file():
        raise SelfmotionError(f"benchmark folder {folder} has no summary.json")
    summary = read_json(folder / "summary.json")
    runs = read_runs(folder)
    feas = summary.get("feasibility", {})
    out = []
    for name, c in summary["controllers"].items():
        errors = [float(r["final_error"]) for r in runs if r["controller"] == name]
        f = feas.get("controllers", {}).get(name, {}) if isinstance(feas, dict) else {}
        n = int(c["runs"])
        nf = kf = None
        fci = None
        if f.get("success_rate_feasible") is not None:
            nf = int(feas["feasible"])
            kf = round(f["success_rate_feasible"] * nf)
            fci = (
                float(f["success_rate_feasible_ci95"][0]),
                float(f["success_rate_feasible_ci95"][1]),
            )
        out.append(
            FuzzyLimitsRow(
                controller=label or name,
                runs=n,
                successes=round(c["success_rate"] * n),
                success_ci=(float(c["success_rate_ci95"][0]), float(c["success_rate_ci95"][1])),
                limit_stops=int(c["limit_violations"]),
                feasible_runs=nf,
                feasible_successes=kf,
                feasible_ci=fci,
                final_error=median_ci([e for e in errors if math.isfinite(e)]),
                median_peak_torque=float(c["median_peak_torque"]),
            )
        )
    return out


def fuzzy_limits_rows(folders: Sequence[tuple[str | None, Path]]) -> list[FuzzyLimitsRow]:
    """The table's rows: every controller of every (label, folder), in order."""
    return [row for label, folder in folders for row in rows_of(folder, label)]
