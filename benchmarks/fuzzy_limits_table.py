"""The fuzzy_limits results table of docs/fuzzy.md, from benchmark outputs.

    python benchmarks/fuzzy_limits_table.py BENCH_DIR [LABEL=BENCH_DIR ...]

Each BENCH_DIR is a ``selfmotion benchmark --out`` folder; its
``summary.json`` gives success (Wilson 95 % interval), limit stops and
success on the feasible scenarios, its ``runs.csv`` the final errors, whose
median is given with a distribution-free 95 % interval (the order statistics
k_lo, k_hi of the binomial(n, 1/2) quantiles, so P(x_(k_lo) <= median <=
x_(k_hi)) >= 0.95). ``LABEL=DIR`` renames every controller of DIR as
``LABEL`` (for a run of fuzzy_limits with another z). Prints a Markdown table.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path
from typing import Any

from scipy.stats import binom


def median_ci(values: list[float], level: float = 0.95) -> tuple[float, float, float]:
    """(median, low, high): the order-statistic interval of the median."""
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


def rows_of(folder: Path, label: str | None) -> list[dict[str, Any]]:
    summary = json.loads((folder / "summary.json").read_text())
    with (folder / "runs.csv").open() as fh:
        runs = list(csv.DictReader(fh))
    feas = summary.get("feasibility", {})
    out = []
    for name, c in summary["controllers"].items():
        errors = [float(r["final_error"]) for r in runs if r["controller"] == name]
        med, lo, hi = median_ci([e for e in errors if math.isfinite(e)])
        f = feas.get("controllers", {}).get(name, {}) if isinstance(feas, dict) else {}
        n = int(c["runs"])
        ok = round(c["success_rate"] * n)
        ci = c["success_rate_ci95"]
        row = {
            "controller": label or name,
            "success": f"{ok}/{n} ({100 * ok / n:.1f} %)",
            "ci": f"{100 * ci[0]:.1f}-{100 * ci[1]:.1f} %",
            "stops": str(c["limit_violations"]),
            "feasible": "-",
            "feasible_ci": "-",
            "error": f"{med:.3g} ({lo:.3g}-{hi:.3g})",
            "peak": f"{c['median_peak_torque']:.3g}",
        }
        if f.get("success_rate_feasible") is not None:
            nf = int(feas["feasible"])
            kf = round(f["success_rate_feasible"] * nf)
            fci = f["success_rate_feasible_ci95"]
            row["feasible"] = f"{kf}/{nf} ({100 * kf / nf:.1f} %)"
            row["feasible_ci"] = f"{100 * fci[0]:.1f}-{100 * fci[1]:.1f} %"
        out.append(row)
    return out


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    rows: list[dict[str, Any]] = []
    for arg in argv:
        label, _, path = arg.rpartition("=")
        rows += rows_of(Path(path), label or None)
    print(
        "| controller | success | 95 % CI | limit stops | success on feasible | 95 % CI "
        "| final error, m: median (95 % CI) | peak torque, N m (median) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['controller']} | {r['success']} | {r['ci']} | {r['stops']} | {r['feasible']} "
            f"| {r['feasible_ci']} | {r['error']} | {r['peak']} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
