"""Per-run table files and the per-controller summary of a benchmark.

The per-run table is written as CSV (always) and Parquet (when pyarrow is
installed). The summary aggregates per controller (and per controller and
scenario family): success rate, completed rate, runs stopped at a joint
limit ("limit violations": the safety monitor stops a run at the first
crossing, so a run has at most one), runs stopped as singular, and the
median over runs of min limit margin, min manipulability, RMS and final
error, costs, peak torque and the per-run median / p95 step times.

Every success rate comes with its 95 % Wilson score interval
(:func:`wilson`, ``*_ci95`` = [low, high]): for k successes in n runs,
p = k/n and z = 1.96,

    (p + z^2/2n -/+ z sqrt(p (1-p)/n + z^2/4n^2)) / (1 + z^2/n),

which, unlike p -/+ z sqrt(p (1-p)/n), stays inside [0, 1] and does not
collapse to a point at k = 0 or k = n (the usual case here: 196 of 196).

The feasibility part (:func:`feasibility_summary`, the oracle's verdict per
scenario in the ``feasible`` column): counts, the ceiling = feasible /
scenarios (the best success rate a controller could have if it solved every
scenario the oracle proved solvable; ``unknown`` counts as not feasible),
per controller the success rate on the feasible scenarios and how its runs
on the infeasible ones ended. A run on an infeasible scenario ends
**cleanly** when the safety monitor did not have to stop it at a joint
limit, every logged q is inside its limits and its final error is a finite
number in the log: it completed (t_final reached, the shortfall reported as
its final error) or the method stopped it itself (a singular / invalid-state
report, or another stop that is not a joint-limit crossing).

The obstacle part (:func:`obstacle_summary`, runs with a scene: the
``obstacle`` family, docs/obstacles.md): per controller the success rate on
the scenarios feasible by construction (with its interval) and the successes
on the certified-infeasible ones (0 unless something is wrong), contact stops
(``collision``), joint-limit stops, the median and the minimum over runs of
each run's minimum clearance (m, negative in penetration), and the median
final error.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.output import atomic, write_csv, write_json, write_text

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


_INT_COLUMNS = ("stop_joint", "peak_torque_joint")

# Peak torque and task cost (issue 10): the tails matter for torque, so the 95th
# percentile and the maximum over runs are kept beside the median.
_TAILS = ("peak_torque", "peak_torque_ratio")


def _finite(values: Sequence[Any]) -> list[float]:
    return [float(v) for v in values if isinstance(v, int | float) and math.isfinite(v)]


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


def write_table(rows: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """runs.csv, and runs.parquet if pyarrow is importable."""
    paths = []
    csv_path = out / "runs.csv"
    with atomic(csv_path) as tmp, tmp.open("w", newline="") as fh:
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
    with atomic(out / "runs.parquet") as tmp:
        pq.write_table(table, tmp)
    paths.append(out / "runs.parquet")
    return paths


STREAM = "runs.partial.csv"
"""The per-run table as the runs finish (``selfmotion benchmark``; docs/usage.md)."""
STREAM_INDEX = "scenario_index"


def _row_types() -> dict[str, str]:
    """Column -> "str" | "float" | "int" | "bool", from RunMetrics' annotations."""
    from dataclasses import fields

    from selfmotion.bench.metrics import RunMetrics

    return {f.name: str(f.type) for f in fields(RunMetrics)}


def _parse(value: str, kind: str) -> Any:
    if kind == "bool":
        if value not in ("True", "False"):
            raise ValueError(f"not a bool: {value!r}")
        return value == "True"
    if kind == "int":
        return int(value)
    if kind == "float":
        return float(value)
    return value


class RowStream:
    """``runs.partial.csv``: one line per finished run, appended and flushed as
    it finishes, so a Ctrl-C or a crash keeps every run that finished.

    Columns: ``scenario_index`` then the RunMetrics fields, without
    ``feasible`` (the oracle's verdicts come at the end). Values are written
    with ``str``, i.e. floats with ``repr``, which :func:`read_stream` reads
    back to the same float, so rows read back equal the rows that were run.
    ``rows`` (an interrupted run's, when resuming) are written first, as a
    new file (atomically); then the file is opened for appending.
    """

    def __init__(self, path: Path, rows: Sequence[tuple[int, dict[str, Any]]] = ()) -> None:
        self.path = path
        self.columns = [STREAM_INDEX, *_row_types()]
        write_csv(path, self.columns, (self._cells(i, r) for i, r in rows))
        self._fh: Any = path.open("a", newline="")

    def _cells(self, index: int, row: dict[str, Any]) -> list[Any]:
        return [index, *(row[c] for c in self.columns[1:])]

    def append(self, index: int, row: dict[str, Any]) -> None:
        """One run's row: formatted first, then written in one call and flushed
        (a KeyboardInterrupt comes between Python calls, so never mid-line)."""
        buf = io.StringIO()
        csv.writer(buf).writerow(self._cells(index, row))
        line = buf.getvalue()
        self._fh.write(line)
        self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def read_stream(path: Path) -> list[tuple[int, dict[str, Any]]]:
    """(scenario index, row) of every complete line of a ``runs.partial.csv``.

    A last line without its line end (the writer was killed while writing it)
    and lines that do not parse are dropped; a repeated (index, controller)
    keeps its first row."""
    types = _row_types()
    try:
        with path.open(newline="") as fh:
            text = fh.read()
    except OSError as exc:
        raise SelfmotionError(f"cannot read {path}: {exc.strerror or exc}") from None
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]
    reader = csv.reader(lines)
    header = next(reader, None)
    if header is None:
        return []
    if header != [STREAM_INDEX, *types]:
        raise SelfmotionError(
            f"{path} does not have the columns of this selfmotion's per-run table; "
            "rerun without --resume"
        )
    out: list[tuple[int, dict[str, Any]]] = []
    seen: set[tuple[int, str]] = set()
    for cells in reader:
        if len(cells) != len(header):
            continue
        try:
            index = int(cells[0])
            row = {c: _parse(v, types[c]) for c, v in zip(header[1:], cells[1:], strict=True)}
        except ValueError:
            continue
        key = (index, str(row["controller"]))
        if key not in seen:
            seen.add(key)
            out.append((index, row))
    return out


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
                        row[k] = float(v) if k not in _INT_COLUMNS else int(v)
                    except ValueError:
                        row[k] = v
            rows.append(row)
    return rows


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
    out.update(torque_and_cost(rows))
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
        "families": {
            f: {c: aggregate([r for r in rs if r["family"] == f]) for c, rs in by_c.items() if rs}
            for f in families
        },
    }


def clean_end(row: dict[str, Any]) -> bool:
    """The run ended cleanly (module docstring): no joint-limit stop, inside the
    limits, a finite final error."""
    fe = row["final_error"]
    return (
        not bool(row["limit_violation"])
        and bool(row["within_limits"])
        and isinstance(fe, int | float)
        and math.isfinite(fe)
    )


def feasibility_summary(
    rows: Sequence[dict[str, Any]],
    controllers: Sequence[str],
    scenarios: int,
    verdicts: dict[int, str],
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The ``feasibility`` object of summary.json (module docstring): counts over
    the ``scenarios`` (``verdicts``: index -> verdict), the ceiling with its
    interval, the infeasible / unknown indices and, per controller, over the
    runs made: success on the feasible scenarios (with its interval) and how
    the runs on infeasible scenarios ended. ``extra`` (the oracle's cache
    folder, settings, ``reason`` ...) is merged in; with a ``reason`` (the
    oracle could not run) the ceiling is null."""
    extra = dict(extra or {})
    counts = {v: sum(s == v for s in verdicts.values()) for v in ("feasible", "infeasible",
                                                                   "unknown")}
    unavailable = extra.get("reason") is not None and counts["unknown"] == scenarios
    out: dict[str, Any] = {
        "computed": True,
        "scenarios": scenarios,
        **counts,
        "ceiling": None if unavailable else _rate(counts["feasible"], scenarios),
        "ceiling_ci95": [None, None] if unavailable else _ci(counts["feasible"], scenarios),
        "infeasible_scenarios": sorted(i for i, v in verdicts.items() if v == "infeasible"),
        "unknown_scenarios": sorted(i for i, v in verdicts.items() if v == "unknown"),
        **extra,
    }
    per: dict[str, Any] = {}
    for c in controllers:
        mine = [r for r in rows if r["controller"] == c]
        feas = [r for r in mine if r.get("feasible") == "feasible"]
        infeas = [r for r in mine if r.get("feasible") == "infeasible"]
        k = sum(bool(r["success"]) for r in feas)
        per[c] = {
            "feasible_runs": len(feas),
            "successes_feasible": k,
            "success_rate_feasible": _rate(k, len(feas)),
            "success_rate_feasible_ci95": _ci(k, len(feas)),
            "infeasible_runs": len(infeas),
            "infeasible_clean": sum(clean_end(r) for r in infeas),
            "infeasible_completed": sum(bool(r["completed"]) for r in infeas),
            "infeasible_limit_stops": sum(bool(r["limit_violation"]) for r in infeas),
            "infeasible_successes": sum(bool(r["success"]) for r in infeas),
        }
    out["controllers"] = per
    return out


def obstacle_summary(
    rows: Sequence[dict[str, Any]], controllers: Sequence[str]
) -> dict[str, Any] | None:
    """The ``obstacle`` object of summary.json (module docstring); None when no
    run had a scene."""
    scened = [r for r in rows if r.get("obstacle_feasible") in ("feasible", "infeasible")]
    if not scened:
        return None
    scen = {r["scenario"]: r["obstacle_feasible"] for r in scened}
    per: dict[str, Any] = {}
    for c in controllers:
        mine = [r for r in scened if r["controller"] == c]
        if not mine:
            continue
        feas = [r for r in mine if r["obstacle_feasible"] == "feasible"]
        infeas = [r for r in mine if r["obstacle_feasible"] == "infeasible"]
        k = sum(bool(r["success"]) for r in feas)
        clear = _finite([r["min_clearance"] for r in mine])
        clear_f = _finite([r["min_clearance"] for r in feas])
        per[c] = {
            "runs": len(mine),
            "feasible_runs": len(feas),
            "successes_feasible": k,
            "success_rate_feasible": _rate(k, len(feas)),
            "success_rate_feasible_ci95": _ci(k, len(feas)),
            "infeasible_runs": len(infeas),
            "infeasible_successes": sum(bool(r["success"]) for r in infeas),
            "contact_stops": sum(bool(r["contact"]) for r in mine),
            "contact_stops_feasible": sum(bool(r["contact"]) for r in feas),
            "limit_stops": sum(bool(r["limit_violation"]) for r in mine),
            "median_min_clearance": float(np.median(clear)) if clear else float("nan"),
            "min_min_clearance": float(np.min(clear)) if clear else float("nan"),
            "median_min_clearance_feasible": float(np.median(clear_f)) if clear_f else float("nan"),
            "min_min_clearance_feasible": float(np.min(clear_f)) if clear_f else float("nan"),
            "limit_stops_feasible": sum(bool(r["limit_violation"]) for r in feas),
            "median_final_error": _median([r["final_error"] for r in mine]),
            "median_final_error_feasible": _median([r["final_error"] for r in feas]),
            "infeasible_contact_stops": sum(bool(r["contact"]) for r in infeas),
        }
    return {
        "scenarios": len(scen),
        "feasible": sum(v == "feasible" for v in scen.values()),
        "infeasible": sum(v == "infeasible" for v in scen.values()),
        "controllers": per,
    }


def obstacle_markdown(o: dict[str, Any]) -> list[str]:
    """The obstacle section of summary.md."""
    lines = [
        "",
        f"Obstacle family: {o['feasible']} scenarios feasible by construction, "
        f"{o['infeasible']} certified infeasible, of {o['scenarios']}. Success also requires "
        "no contact. Clearance: each run's minimum link-obstacle distance (m).",
        "",
        "| controller | success on feasible | 95 % CI | successes on infeasible | contact stops | "
        "joint-limit stops | min clearance median (m) | min clearance min (m) | "
        "final err median (m) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, c in o["controllers"].items():
        lines.append(
            f"| {name} | {_pct(c['success_rate_feasible'])} "
            f"({c['successes_feasible']}/{c['feasible_runs']}) "
            f"| {_ci_cell(c['success_rate_feasible_ci95'])} "
            f"| {c['infeasible_successes']}/{c['infeasible_runs']} "
            f"| {c['contact_stops']} | {c['limit_stops']} "
            f"| {_f(c['median_min_clearance'])} | {_f(c['min_min_clearance'])} "
            f"| {_f(c['median_final_error'])} |"
        )
    return lines


def _pct(v: float | None, digits: int = 1) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{100 * v:.{digits}f}%"


def _ci_cell(ci: Sequence[float | None]) -> str:
    lo, hi = ci
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return "-"
    return f"{100 * lo:.1f}-{100 * hi:.1f}%"


def feasibility_markdown(f: dict[str, Any]) -> list[str]:
    """The feasibility section of summary.md: one line of counts (or why there
    are none) and the per-controller table."""
    if not f.get("computed"):
        return ["", f"Feasibility: not computed ({f.get('reason', 'skipped')}).", ""]
    head = (
        f"Feasibility ceiling (oracle, docs/feasibility.md): {f['feasible']} feasible, "
        f"{f['infeasible']} infeasible, {f['unknown']} unknown of {f['scenarios']} scenarios"
    )
    if f.get("ceiling") is not None:
        head += f"; ceiling {_pct(f['ceiling'])} (95 % CI {_ci_cell(f['ceiling_ci95'])})"
    if f.get("infeasible_scenarios"):
        head += "; infeasible: " + ", ".join(str(i) for i in f["infeasible_scenarios"])
    if f.get("cached") is not None and f.get("reason") is None:
        head += f"; {f['cached']} verdicts from the cache"
    head += "."
    lines = ["", head]
    if f.get("reason"):
        lines += ["", f"Feasibility unknown: {f['reason']}"]
    lines += [
        "",
        "| controller | success on feasible | 95 % CI | infeasible: clean end | "
        "infeasible: limit stops |",
        "|---|---|---|---|---|",
    ]
    for name, c in f["controllers"].items():
        lines.append(
            f"| {name} | {_pct(c['success_rate_feasible'])} "
            f"({c['successes_feasible']}/{c['feasible_runs']}) "
            f"| {_ci_cell(c['success_rate_feasible_ci95'])} "
            f"| {c['infeasible_clean']}/{c['infeasible_runs']} "
            f"| {c['infeasible_limit_stops']} |"
        )
    lines += [
        "",
        "Clean end: no joint-limit stop, every q inside its limits, a finite final error "
        "(completed, or stopped by the method itself). CIs: Wilson score intervals.",
    ]
    return lines


def _f(v: float, digits: int = 3) -> str:
    return "-" if not math.isfinite(v) else f"{v:.{digits}g}"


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
