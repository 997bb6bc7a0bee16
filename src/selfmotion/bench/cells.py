"""Cells of summary.md's tables (selfmotion.bench.summary and its feasibility and
obstacle sections): a rate as a percentage, a Wilson interval as low-high %, a
number to 3 significant digits; "-" where there is none."""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__: list[str] = []


def _pct(v: float | None, digits: int = 1) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{100 * v:.{digits}f}%"


def _ci_cell(ci: Sequence[float | None]) -> str:
    lo, hi = ci
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return "-"
    return f"{100 * lo:.1f}-{100 * hi:.1f}%"


def _f(v: float, digits: int = 3) -> str:
    return "-" if not math.isfinite(v) else f"{v:.{digits}g}"
