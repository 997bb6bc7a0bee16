"""The per-controller summary of a benchmark: summary.json and summary.md.

The summary aggregates per controller (and per controller and scenario
family): success rate with its 95 % Wilson interval (selfmotion.bench.stats),
completed rate, runs stopped at a joint limit ("limit violations": the safety
monitor stops a run at the first crossing, so a run has at most one), runs
stopped as singular, and the median over runs of min limit margin, min
manipulability, RMS and final error, costs, peak torque and the per-run
median / p95 step times; the tails (p95, max) of peak torque, and wins and
losses against ``conventional`` scenario by scenario. The obstacle and
feasibility sections are selfmotion.bench.obstacle_summary's and
selfmotion.bench.feasibility_summary's; the per-run table's files,
selfmotion.bench.run_table's."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.bench.cells import _ci_cell, _f
from selfmotion.bench.feasibility_summary import feasibility_markdown
from selfmotion.bench.obstacle_summary import obstacle_markdown, obstacle_summary
from selfmotion.bench.stats import _ci, _finite, _median
from selfmotion.core.output import write_json, write_text

__all__ = [
    "aggregate",
    "limit_loads",
    "limits_markdown",
    "orientation_markdown",
    "pairwise",
    "summarize_runs",
    "summary_markdown",
    "torque_and_cost",
    "torque_markdown",
    "write_summary",
]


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


# Peak torque and task cost (issue 10): the tails matter for torque, so the 95th
# percentile and the maximum over runs are kept beside the median.
_TAILS = ("peak_torque", "peak_torque_ratio")


def torque_and_cost(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per group of runs: median, p95 and max over runs of peak |tau| (N m) and of
    peak |tau_i| / tau_i^max (the worst joint, where the model has effort limits),
    how many runs exceed a limit (ratio > 1), and the median of int |e| dt (m s).
    Rows without these columns (older tables) give NaN."""
    out: dict[str, Any] = {}
    for key in _TAILS:
        vals = _finite([r.get(key, float("nan")) for r in rows])
        out[f"median_{key}"] = float(np.median(vals)) if vals else float("nan")
        out[f"p95_{key}"] = float(np.percentile(vals, 95)) if vals else float("nan")
        out[f"max_{key}"] = float(np.max(vals)) if vals else float("nan")
    ratios = _finite([r.get("peak_torque_ratio", float("nan")) for r in rows])
    out["runs_over_torque_limit"] = sum(v > 1.0 for v in ratios) if ratios else None
    iae = _finite([r.get("task_error_integral", float("nan")) for r in rows])
    out["median_task_error_integral"] = float(np.median(iae)) if iae else float("nan")
    out["p95_task_error_integral"] = float(np.percentile(iae, 95)) if iae else float("nan")
    return out


def limit_loads(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per group of runs (issue 21): the success rate under the position-only criterion
    (``success_position``, the criterion before issue 21) beside the counted one, the
    runs that criterion failed at a velocity or torque limit (and how many of those
    at the first step, t = 0), the successes under
    the position criterion that exceed a velocity or torque limit, and the median
    and max peak loads. Rows without these columns (older tables) give None / NaN."""
    if not rows or "success_position" not in rows[0]:
        return {"success_rate_position": None}
    n = len(rows)
    old = [r for r in rows if _true(r["success_position"])]
    out: dict[str, Any] = {
        "success_rate_position": len(old) / n,
        "success_rate_position_ci95": _ci(len(old), n),
        "velocity_faults": sum(r.get("limit_fault") == "velocity_limit" for r in rows),
        "torque_faults": sum(r.get("limit_fault") == "torque_limit" for r in rows),
        # the first logged step (t = 0): the torque law's answer to the start from rest
        "faults_at_start": sum(
            bool(r.get("limit_fault")) and _at_start(r.get("fault_time")) for r in rows
        ),
        "position_successes": len(old),
        "position_successes_over_velocity": sum(_over(r["velocity_ratio"]) for r in old),
        "position_successes_over_torque": sum(_over(r["torque_ratio"]) for r in old),
    }
    for key in ("velocity_ratio", "torque_ratio"):
        vals = _finite([r.get(key, float("nan")) for r in rows])
        out[f"median_{key}"] = float(np.median(vals)) if vals else float("nan")
        out[f"max_{key}"] = float(np.max(vals)) if vals else float("nan")
    return out


def _at_start(v: Any) -> bool:
    try:
        return float(v) == 0.0
    except (TypeError, ValueError):
        return False


def _true(v: Any) -> bool:
    return v is True or str(v).lower() == "true"


def _over(v: Any) -> bool:
    try:
        return float(v) > 1.0
    except (TypeError, ValueError):
        return False


def limits_markdown(cs: dict[str, Any], criterion: str) -> list[str]:
    """The limits table: success under the counted criterion and under the position
    criterion, the faults, and how many position-criterion successes exceed a limit."""
    if not any(a.get("success_rate_position") is not None for a in cs.values()):
        return []
    lines = [
        "",
        f"Limits (success counts `{criterion}`; `position` is the criterion before issue 21; "
        "peak load = max |qd_i| / qd_i^max and max |tau_i| / tau_i^max, motor current on "
        "the WAM; median / max over runs):",
        "",
        "| controller | success | success (position) | velocity faults | torque faults | "
        "faults at t = 0 | position successes over velocity / torque limit | velocity load | "
        "torque load |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, a in cs.items():
        if a.get("success_rate_position") is None:
            continue
        lines.append(
            f"| {name} | {a['success_rate']:.1%} | {a['success_rate_position']:.1%} "
            f"| {a['velocity_faults']} | {a['torque_faults']} | {a['faults_at_start']} "
            f"| {a['position_successes_over_velocity']} / {a['position_successes_over_torque']} "
            f"of {a['position_successes']} "
            f"| {_f(a['median_velocity_ratio'])} / {_f(a['max_velocity_ratio'])} "
            f"| {_f(a['median_torque_ratio'])} / {_f(a['max_torque_ratio'])} |"
        )
    return lines


def aggregate(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Summary fields of a group of runs of one controller."""
    n = len(rows)
    wins = sum(bool(r["success"]) for r in rows)
    out: dict[str, Any] = {
        "runs": n,
        "success_rate": wins / n,
        "success_rate_ci95": _ci(wins, n),
        "completed_rate": sum(bool(r["completed"]) for r in rows) / n,
        "limit_violations": sum(bool(r["limit_violation"]) for r in rows),
        "singular_stops": sum(r["stop_reason"] == "singular" for r in rows),
        "beta_positive_rate": sum(bool(r["beta_positive"]) for r in rows) / n,
    }
    for key in _MEDIANS:
        out[f"median_{key}"] = _median([r[key] for r in rows])
    completed = [r for r in rows if r["completed"]]
    out["median_final_error_completed"] = _median([r["final_error"] for r in completed])
    for key in ("final_orientation_error", "rms_orientation_error"):  # pose tasks, deg
        vals = _finite([r.get(key, float("nan")) for r in rows])
        if vals:
            out[f"median_{key}"] = float(np.median(vals))
            out[f"p95_{key}"] = float(np.percentile(vals, 95))
    out.update(torque_and_cost(rows))
    out.update(limit_loads(rows))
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
    obstacle = obstacle_summary(rows, controllers)
    if obstacle is not None:
        extra["obstacle"] = obstacle
    return {
        **extra,
        "controllers": {c: aggregate(rs) for c, rs in by_c.items() if rs},
        # an interrupted benchmark can hold a family's runs of some methods only: a
        # method without runs in a family has no entry there (aggregate needs one run)
        "families": {
            f: {
                c: aggregate(fr)
                for c, rs in by_c.items()
                if (fr := [r for r in rs if r["family"] == f])
            }
            for f in families
        },
    }


def torque_markdown(cs: dict[str, Any]) -> list[str]:
    """The peak-torque and task-cost table (median / p95 / max over runs)."""
    lines = [
        "",
        "Peak torque and task cost (over runs: median / p95 / max; ratio = peak |tau_i| / "
        "tau_i^max of the worst joint, where the model has effort limits; int |e| dt in m s):",
        "",
        "| controller | peak tau (N m) | peak tau / limit | runs over a limit | "
        "int abs(e) dt (median / p95) |",
        "|---|---|---|---|---|",
    ]
    for name, a in cs.items():
        if "median_task_error_integral" not in a:
            continue
        over = a.get("runs_over_torque_limit")
        lines.append(
            f"| {name} | {_f(a['median_peak_torque'])} / {_f(a['p95_peak_torque'])} / "
            f"{_f(a['max_peak_torque'])} | {_f(a['median_peak_torque_ratio'])} / "
            f"{_f(a['p95_peak_torque_ratio'])} / {_f(a['max_peak_torque_ratio'])} "
            f"| {'-' if over is None else over} "
            f"| {_f(a['median_task_error_integral'])} / {_f(a['p95_task_error_integral'])} |"
        )
    return lines


def orientation_markdown(cs: dict[str, Any]) -> list[str]:
    """The orientation-error table of the runs on a pose task (none without any)."""
    named = [(n, a) for n, a in cs.items() if "median_final_orientation_error" in a]
    if not named:
        return []
    lines = [
        "",
        "Orientation error on the pose task (|log3(R_d R^T)|, deg; median / p95 over runs):",
        "",
        "| controller | RMS orientation err (deg) | final orientation err (deg) |",
        "|---|---|---|",
    ]
    for name, a in named:
        lines.append(
            f"| {name} | {_f(a['median_rms_orientation_error'])} / "
            f"{_f(a['p95_rms_orientation_error'])} | {_f(a['median_final_orientation_error'])} / "
            f"{_f(a['p95_final_orientation_error'])} |"
        )
    return lines


def summary_markdown(summary: dict[str, Any], header: str) -> str:
    """The summary as Markdown tables (one overall, one success rate per family)."""
    cs = summary["controllers"]
    lines = [
        header,
        "",
        "| controller | success | success 95 % CI | completed | limit stops | singular stops | "
        "min margin (rad) | min manip. (m^3) | RMS err (m) | final err (m) | "
        "cost qd'qd | peak tau (N m) | resolve us (med / p95) | step us (med / p95) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, a in cs.items():
        lines.append(
            f"| {name} | {a['success_rate']:.1%} | {_ci_cell(a['success_rate_ci95'])} "
            f"| {a['completed_rate']:.1%} "
            f"| {a['limit_violations']} | {a['singular_stops']} "
            f"| {_f(a['median_min_limit_margin'])} | {_f(a['median_min_manipulability'])} "
            f"| {_f(a['median_rms_error'])} | {_f(a['median_final_error'])} "
            f"| {_f(a['median_cost_qd'])} | {_f(a['median_peak_torque'])} "
            f"| {_f(a['median_resolve_us_median'])} / {_f(a['median_resolve_us_p95'])} "
            f"| {_f(a['median_step_us_median'])} / {_f(a['median_step_us_p95'])} |"
        )
    lines += torque_markdown(cs)
    lines += orientation_markdown(cs)
    lines += limits_markdown(cs, str(summary.get("limits", "position")))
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
    if "obstacle" in summary:
        lines += obstacle_markdown(summary["obstacle"])
    if "feasibility" in summary:
        lines += feasibility_markdown(summary["feasibility"])
    lines.append("")
    return "\n".join(lines)


def _limits_clause(meta: dict[str, Any]) -> str:
    """What the counted criterion adds to success, for the summary's header."""
    criterion = meta.get("limits", "position")
    if criterion == "position":
        return ""
    what = "every |qd_i| within its velocity limit"
    if criterion == "all" and meta.get("mode") == "dynamic":
        what += " and every |tau_i| within its effort limit (motor currents on the WAM)"
    return f", {what} at every step (`--limits {criterion}`, {meta.get('split', '')} seed)"


def write_summary(summary: dict[str, Any], meta: dict[str, Any], out: Path) -> list[Path]:
    """summary.json (meta + summary) and summary.md."""
    doc = {"meta": meta, **summary}
    write_json(out / "summary.json", doc, default=str)
    header = (
        f"# Benchmark: {meta['robot']}, {meta['scenarios']} scenarios (seed {meta['seed']}), "
        f"{meta['mode']} mode, t_final {meta['t_final']} s, dt {meta['dt']} s\n\n"
        f"Success = completed, every joint inside its limits, every beta_i > 0, "
        f"final |e| < {meta['tolerance']} m"
        + (", no contact" if meta.get("family") == "obstacle" else "")
        + (f", final orientation error < {meta['orientation_tolerance']:g} deg on a pose task"
           if meta.get("task") == "pose" else "")
        + _limits_clause(meta)
        + ". Medians over runs. "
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
    write_text(out / "summary.md", summary_markdown(summary, header))
    return [out / "summary.json", out / "summary.md"]
