"""docs/fuzzy.md's "Results on the test seed" table, as Markdown (the figures from
:mod:`selfmotion.studies.fuzzy_limits_table`)."""

from __future__ import annotations

from collections.abc import Sequence

from selfmotion.studies.fuzzy_limits_table import FuzzyLimitsRow

__all__ = ["fuzzy_limits_table"]


def _rate(k: int, n: int) -> str:
    return f"{k}/{n} ({100 * k / n:.1f} %)"


def _ci(ci: tuple[float, float]) -> str:
    return f"{100 * ci[0]:.1f}-{100 * ci[1]:.1f} %"


def fuzzy_limits_table(rows: Sequence[FuzzyLimitsRow]) -> str:
    """The table: a row per controller, success with its Wilson interval on all and on
    the feasible scenarios, limit stops, the final error's median with its
    order-statistic interval, the median peak torque."""
    lines = [
        "| controller | success | 95 % CI | limit stops | success on feasible | 95 % CI "
        "| final error, m: median (95 % CI) | peak torque, N m (median) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        med, lo, hi = r.final_error
        feasible = "-"
        feasible_ci = "-"
        if r.feasible_runs is not None and r.feasible_successes is not None and r.feasible_ci:
            feasible = _rate(r.feasible_successes, r.feasible_runs)
            feasible_ci = _ci(r.feasible_ci)
        lines.append(
            f"| {r.controller} | {_rate(r.successes, r.runs)} | {_ci(r.success_ci)} "
            f"| {r.limit_stops} | {feasible} | {feasible_ci} "
            f"| {med:.3g} ({lo:.3g}-{hi:.3g}) | {r.median_peak_torque:.3g} |"
        )
    return "\n".join(lines)
