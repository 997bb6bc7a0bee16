"""Per-run table files and the per-controller summary of a benchmark.

The per-run table is written as CSV (always) and Parquet (when pyarrow is
installed). The summary aggregates per controller (and per controller and
scenario family): success rate, completed rate, runs stopped at a joint
limit ("limit violations": the safety monitor stops a run at the first
crossing, so a run has at most one), runs stopped as singular, and the
median over runs of min limit margin, min manipulability, RMS and final
error, costs, peak torque and the per-run median / p95 step times.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

_MEDIANS = (
    "min_limit_margin",
    "min_manipulability",
    "rms_error",
    "final_error",
    "cost_qd",
    "cost_w",
    "peak_torque",
    "resolve_us_median",
    "resolve_us_p95",
    "step_us_median",
    "step_us_p95",
)


def write_table(rows: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """runs.csv, and runs.parquet if pyarrow is importable."""
    paths = []
    csv_path = out / "runs.csv"
    with csv_path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    paths.append(csv_path)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return paths
    table = pa.Table.from_pylist(list(rows))
    pq.write_table(table, out / "runs.parquet")
    paths.append(out / "runs.parquet")
    return paths


def read_table(path: Path) -> list[dict[str, Any]]:
    """Rows of a runs.csv written by :func:`write_table`, with bools and numbers restored."""
    rows: list[dict[str, Any]] = []
    with path.open(newline="") as fh:
        for raw in csv.DictReader(fh):
            row: dict[str, Any] = {}
            for k, v in raw.items():
                if v in ("True", "False"):
                    row[k] = v == "True"
                else:
                    try:
                        row[k] = float(v) if k != "stop_joint" else int(v)
                    except ValueError:
                        row[k] = v
            rows.append(row)
    return rows


def _median(values: list[float]) -> float:
    finite = [v for v in values if isinstance(v, int | float) and math.isfinite(v)]
    return float(np.median(finite)) if finite else float("nan")


def aggregate(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Summary fields of a group of runs of one controller."""
    n = len(rows)
    out: dict[str, Any] = {
        "runs": n,
        "success_rate": sum(bool(r["success"]) for r in rows) / n,
        "completed_rate": sum(bool(r["completed"]) for r in rows) / n,
        "limit_violations": sum(bool(r["limit_violation"]) for r in rows),
        "singular_stops": sum(r["stop_reason"] == "singular" for r in rows),
        "beta_positive_rate": sum(bool(r["beta_positive"]) for r in rows) / n,
    }
    for key in _MEDIANS:
        out[f"median_{key}"] = _median([r[key] for r in rows])
    completed = [r for r in rows if r["completed"]]
    out["median_final_error_completed"] = _median([r["final_error"] for r in completed])
    return out


def pairwise(
    rows: Sequence[dict[str, Any]], controllers: Sequence[str], reference: str
) -> dict[str, dict[str, int]]:
    """Per controller c: scenarios where c succeeds and ``reference`` fails ("wins"),
    and the reverse ("losses"), over the scenarios both were run on."""
    ok = {(r["controller"], r["scenario"]): bool(r["success"]) for r in rows}
    scen = sorted({r["scenario"] for r in rows})
    out: dict[str, dict[str, int]] = {}
    for c in controllers:
        both = [s for s in scen if (c, s) in ok and (reference, s) in ok]
        out[c] = {
            "wins": sum(ok[(c, s)] and not ok[(reference, s)] for s in both),
            "losses": sum(ok[(reference, s)] and not ok[(c, s)] for s in both),
        }
    return out


def summarize_runs(rows: Sequence[dict[str, Any]], controllers: Sequence[str]) -> dict[str, Any]:
    """{"controllers": {name: aggregate}, "families": {family: {name: aggregate}},
    "vs_conventional": pairwise(...)} (the last only when "conventional" was run)."""
    by_c = {c: [r for r in rows if r["controller"] == c] for c in controllers}
    families = sorted({r["family"] for r in rows})
    extra: dict[str, Any] = {}
    if "conventional" in controllers:
        extra["vs_conventional"] = pairwise(rows, controllers, "conventional")
    return {
        **extra,
        "controllers": {c: aggregate(rs) for c, rs in by_c.items() if rs},
        "families": {
            f: {c: aggregate([r for r in rs if r["family"] == f]) for c, rs in by_c.items() if rs}
            for f in families
        },
    }


def _f(v: float, digits: int = 3) -> str:
    return "-" if not math.isfinite(v) else f"{v:.{digits}g}"


def summary_markdown(summary: dict[str, Any], header: str) -> str:
    """The summary as Markdown tables (one overall, one success rate per family)."""
    cs = summary["controllers"]
    lines = [
        header,
        "",
        "| controller | success | completed | limit stops | singular stops | "
        "min margin (rad) | min manip. (m^3) | RMS err (m) | final err (m) | "
        "cost qd'qd | peak tau (N m) | resolve us (med / p95) | step us (med / p95) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, a in cs.items():
        lines.append(
            f"| {name} | {a['success_rate']:.1%} | {a['completed_rate']:.1%} "
            f"| {a['limit_violations']} | {a['singular_stops']} "
            f"| {_f(a['median_min_limit_margin'])} | {_f(a['median_min_manipulability'])} "
            f"| {_f(a['median_rms_error'])} | {_f(a['median_final_error'])} "
            f"| {_f(a['median_cost_qd'])} | {_f(a['median_peak_torque'])} "
            f"| {_f(a['median_resolve_us_median'])} / {_f(a['median_resolve_us_p95'])} "
            f"| {_f(a['median_step_us_median'])} / {_f(a['median_step_us_p95'])} |"
        )
    fams = summary["families"]
    lines += ["", "Success rate by scenario family:", ""]
    lines.append("| controller | " + " | ".join(fams) + " |")
    lines.append("|---|" + "---|" * len(fams))
    for name in cs:
        cells = [f"{fams[f][name]['success_rate']:.0%}" if name in fams[f] else "-" for f in fams]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if "vs_conventional" in summary:
        lines += [
            "",
            "Against the conventional APF controller, scenario by scenario (wins: this "
            "controller succeeds where the conventional one fails; losses: the reverse):",
            "",
            "| controller | wins | losses |",
            "|---|---|---|",
        ]
        for name, wl in summary["vs_conventional"].items():
            if name != "conventional":
                lines.append(f"| {name} | {wl['wins']} | {wl['losses']} |")
    lines.append("")
    return "\n".join(lines)


def write_summary(summary: dict[str, Any], meta: dict[str, Any], out: Path) -> list[Path]:
    """summary.json (meta + summary) and summary.md."""
    doc = {"meta": meta, **summary}
    (out / "summary.json").write_text(json.dumps(doc, indent=2, default=str))
    header = (
        f"# Benchmark: {meta['robot']}, {meta['scenarios']} scenarios (seed {meta['seed']}), "
        f"{meta['mode']} mode, t_final {meta['t_final']} s, dt {meta['dt']} s\n\n"
        f"Success = completed, every joint inside its limits, every beta_i > 0, "
        f"final |e| < {meta['tolerance']} m. Medians over runs. "
        f"Wall time {meta['wall_time_s']:.0f} s on {meta['workers']} worker(s)."
    )
    if meta.get("loop", "python") != "python":
        header += (
            f" Loop: {meta['loop']}; on the compiled loop resolve us is not measured (-) "
            "and step us is the run's wall time per step (the whole loop)."
        )
    if meta.get("interrupted"):
        header += (
            f"\n\n**Interrupted (Ctrl-C): {meta['runs']} of {meta['runs_total']} runs "
            "finished; only those are summarised.**"
        )
    (out / "summary.md").write_text(summary_markdown(summary, header))
    return [out / "summary.json", out / "summary.md"]
