"""The result tables of docs/benchmark.md and docs/feasibility.md, as Markdown.

Each function renders one block of :class:`~selfmotion.studies.results_tables.ResultsTables`;
:func:`blocks` gives them all under their keys (``ceiling``, ``methods``,
``runtimes``, ``history`` (every folder's rows, labelled, issue 21), and
``oracle`` / ``lookahead`` when there are oracle runs / event summaries), and
:func:`write_docs` puts each between its ``<!-- results:KEY begin -->`` and
``<!-- results:KEY end -->`` markers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.bench.stats import wilson
from selfmotion.report.headline import POSE_SCOPE, headline_block, witness_block
from selfmotion.report.markers import write_blocks
from selfmotion.studies.ceiling import oracle_criterion
from selfmotion.studies.headline import HeadlineData
from selfmotion.studies.results_tables import OracleRun, ResultsTables

__all__ = [
    "blocks",
    "ceiling_block",
    "headline_block",
    "history_block",
    "lookahead_block",
    "methods_block",
    "oracle_block",
    "runtimes_block",
    "witness_block",
    "write_docs",
]


def _pct(k: int, n: int) -> str:
    return "-" if n == 0 else f"{100.0 * k / n:.1f}% ({k}/{n})"


def _ci(k: int, n: int) -> str:
    if n == 0:
        return "-"
    lo, hi = wilson(k, n)
    return f"{100 * lo:.1f}-{100 * hi:.1f}%"


def _g(v: Any, digits: int = 3) -> str:
    if v is None or not isinstance(v, int | float) or not math.isfinite(v):
        return "-"
    return f"{v:.{digits}g}"


def _seconds(s: int | None) -> str:
    return "-" if s is None else f"{s} s ({s // 60} min {s % 60:02d} s)"


def ceiling_block(figures: dict[str, dict[str, Any]]) -> str:
    """The feasibility ceiling of each set: the oracle's verdicts and the rate with
    its Wilson 95 % interval."""
    lines = [
        "| set | scenarios | feasible | infeasible | unknown | ceiling (95 % CI) | "
        "infeasible scenarios |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, fig in figures.items():
        f = fig["feasibility"]
        n = f["scenarios"]
        # a set without an oracle run (every verdict unknown) has no ceiling, not 0 %
        ceiling = (
            "- (no oracle run)" if f["unknown"] == n
            else f"{_pct(f['feasible'], n)} ({_ci(f['feasible'], n)})"
        )
        lines.append(
            f"| {label} | {n} | {f['feasible']} | {f['infeasible']} | {f['unknown']} "
            f"| {ceiling} "
            f"| {', '.join(str(i) for i in f['infeasible_scenarios']) or '-'} |"
        )
    return "\n".join(lines)


def _solve_times(rows: Sequence[dict[str, Any]]) -> str:
    """Median / p95 / max of the oracle's own solve time per scenario (s), over the
    verdicts it solved (a row read from the cache carries the time of its first solve)."""
    t = [float(r["solve_time"]) for r in rows if isinstance(r.get("solve_time"), int | float)]
    if not t:
        return "-"
    q = np.percentile(t, [50, 95, 100])
    return f"{q[0]:.1f} / {q[1]:.1f} / {q[2]:.1f}"


def oracle_block(oracles: Sequence[OracleRun]) -> str:
    """The oracle's own runs (``selfmotion feasibility`` folders)."""
    lines = [
        "| oracle run | robot | seed | horizon (s) | scenarios | feasible | infeasible "
        "(proved) | unknown | ceiling (95 % CI) | infeasible / unknown scenarios | "
        "solved / from cache | wall time | solve s per scenario (med / p95 / max) | criterion |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for o in oracles:
        f = o.doc
        c, n = f["counts"], f["scenarios"]
        proved = sum(bool(r.get("proved")) for r in f["rows"] if r["status"] == "infeasible")
        bad = [str(i) for i in f["infeasible"]] + [f"{i}?" for i in f["unknown"]]
        lines.append(
            f"| {o.label} | {f['robot']} | {f['seed']} | {f['t_final']} | {n} | {c['feasible']} "
            f"| {c['infeasible']} ({proved}) | {c['unknown']} "
            f"| {_pct(c['feasible'], n)} ({_ci(c['feasible'], n)}) "
            f"| {', '.join(bad) or '-'} | {n - f['cached']} / {f['cached']} "
            f"| {f['wall_time_s']:.0f} s | {_solve_times(f['rows'])} | {oracle_criterion(f)} |"
        )
    lines.append("")
    lines.append("(`?`: unknown, neither a trajectory nor a certificate was found.)")
    return "\n".join(lines)


def _fail_cell(fails: list[int]) -> str:
    if not fails:
        return "-"
    return ", ".join(str(i) for i in fails) if len(fails) <= 12 else f"{len(fails)} scenarios"


def methods_block(figures: dict[str, dict[str, Any]]) -> str:
    """Per set, one row per controller: success on all and on the feasible scenarios,
    limit stops, clean ends on infeasible ones, torque and task-error figures."""
    out: list[str] = []
    for label, fig in figures.items():
        f = fig["feasibility"]
        out += [
            f"**{label}** ({f['feasible']} feasible, {f['infeasible']} infeasible, "
            f"{f['unknown']} unknown):",
            "",
            "| controller | success (all) | 95 % CI | success on feasible | 95 % CI | "
            "limit stops (all / on feasible) | infeasible: clean end | "
            "peak tau N m (med / p95 / max) | peak tau / limit (med / max) | "
            "RMS err m (med) | int abs(e) dt m s (med) | final err m (med) | "
            "failed feasible scenarios |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for c, a in fig["controllers"].items():
            n, k = a["runs"], a["wins"]
            kf, nf = a["successes_feasible"], a["feasible_runs"]
            out.append(
                f"| {c} | {_pct(k, n)} | {_ci(k, n)} | {_pct(kf, nf)} | {_ci(kf, nf)} "
                f"| {a['limit_violations']} / {a['limit_stops_feasible']} "
                f"| {a['infeasible_clean']}/{a['infeasible_runs']} "
                f"| {_g(a['median_peak_torque'])} / {_g(a['p95_peak_torque'])} / "
                f"{_g(a['max_peak_torque'])} "
                f"| {_g(a['median_peak_torque_ratio'])} / {_g(a['max_peak_torque_ratio'])} "
                f"| {_g(a['median_rms_error'])} | {_g(a['median_task_error_integral'])} "
                f"| {_g(a['median_final_error'])} "
                f"| {_fail_cell(a['feasible_failures'])} |"
            )
        out.append("")
    return "\n".join(out).rstrip()


def runtimes_block(
    metas: dict[str, list[dict[str, Any]]],
    times: dict[str, int],
    oracles: Sequence[OracleRun] = (),
) -> str:
    """The wall times of every set's folders (the command's timer and the run
    script's), then of the oracle runs that have a script time."""
    lines = [
        "| run | folder | controllers | runs | horizon (s) | workers | loop | "
        "wall time (command's timer) | wall time (script) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, ms in metas.items():
        for m in ms:
            name = m["folder"]
            cs = m.get("controllers", [])
            lines.append(
                f"| {label} | {name} | {len(cs) if len(cs) > 2 else ', '.join(cs)} "
                f"| {m.get('runs')} | {m.get('t_final')} | {m.get('workers')} "
                f"| {m.get('loop')} | {m.get('wall_time_s', float('nan')):.0f} s "
                f"| {_seconds(times.get(name))} |"
            )
    for o in oracles:
        if o.folder not in times:
            continue
        f = o.doc
        lines.append(
            f"| oracle | {o.folder} | - | {f.get('scenarios', 200)} | {f.get('t_final', '-')} "
            f"| {f.get('workers', '-')} | - | {f.get('wall_time_s', float('nan')):.0f} s "
            f"| {_seconds(times[o.folder])} |"
        )
    return "\n".join(lines)


def _stats(
    st: dict[str, Any],
    scale: float,
    fmt: str,
    keys: tuple[str, ...] = ("median_ms", "p95_ms", "max_ms"),
    last: str | None = None,
) -> str:
    """"a / b / c" of the solve-time statistics ``st`` (ms) divided by ``scale``, the
    last one with format ``last`` if given; "-" when there were no solves, and for a
    statistic the summary does not hold (p99 before the twelfth session)."""
    if not st.get("count"):
        return "-"
    cells = [format(st[k] / scale, last if (last and k == keys[-1]) else fmt) if k in st
             else "-" for k in keys]  # fmt: skip
    return " / ".join(cells)


def lookahead_block(events: dict[str, dict[str, Any]]) -> str:
    """The planner's solve times and fallbacks, one row per event summary."""
    lines = [
        "| set | budget clock | runs | global plan s (med / p95 / max) | global plan wall s "
        "(med / max) | initial window ms (med / p95 / max) | replans | replan ms "
        "(med / p95 / max) | replan wall ms (med / p95 / p99 / max) | fallbacks (late / failed) | "
        "runs with a fallback |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, e in events.items():
        g, i, r = e["global"], e["initial"], e["replans"]
        gw, rw = e["global_wall"], e["replans_wall"]
        late = e["fallback_reasons"].get("over_budget", 0)
        lines.append(
            f"| {label} | {e['clock']} | {e['runs']} "
            f"| {_stats(g, 1e3, '.2f')} | {_stats(gw, 1e3, '.2f', ('median_ms', 'max_ms'))} "
            f"| {_stats(i, 1.0, '.0f')} "
            f"| {r['count']} | {_stats(r, 1.0, '.1f', last='.0f')} "
            f"| {_stats(rw, 1.0, '.1f', ('median_ms', 'p95_ms', 'p99_ms', 'max_ms'), '.0f')} "
            f"| {e['fallbacks']} ({late} / {e['fallbacks'] - late}) "
            f"| {len(e['runs_with_fallback'])} |"
        )
    return "\n".join(lines)


def history_block(history: dict[str, list[dict[str, Any]]]) -> str:
    """One row per folder of every set, labelled (criterion, split, code version,
    date): the controllers the tables take from it, and those a later folder
    replaced, with the success they had here (kept in the data, not shown above)."""
    lines = [
        "| set | folder | criterion | split | code | date | controllers used | "
        "replaced by a later folder (success here) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label, entries in history.items():
        folders = list(dict.fromkeys(h["run_folder"] for h in entries))
        for folder in folders:
            mine = [h for h in entries if h["run_folder"] == folder]
            h0 = mine[0]
            used = [h["controller"] for h in mine if h["used"]]
            old = [f"{h['controller']} {_pct(h['wins'], h['runs'])}" for h in mine if not h["used"]]
            lines.append(
                f"| {label} | {folder} | {h0['run_limits']} | {h0['run_split']} "
                f"| {h0['run_code']} | {h0['run_date'] or '-'} "
                f"| {len(used) if len(used) > 2 else ', '.join(used) or '-'} "
                f"| {'; '.join(old) or '-'} |"
            )
    return "\n".join(lines)


def blocks(
    data: ResultsTables,
    headline: HeadlineData | None = None,
    pose_headline: HeadlineData | None = None,
) -> dict[str, str]:
    """Every block of ``data`` under its key (module docstring), the opening table
    ``headline`` (key ``headline``) and its pose-task twin ``pose_headline`` (key
    ``pose_headline``) when given."""
    out = {
        "ceiling": ceiling_block(data.figures),
        "methods": methods_block(data.figures),
        "runtimes": runtimes_block(data.metas, data.times, data.oracles),
    }
    if data.history:
        out["history"] = history_block(data.history)
    if data.ceilings:
        out["witness"] = witness_block(data.ceilings)
    if headline is not None:
        out["headline"] = headline_block(headline)
    if pose_headline is not None:
        out["pose_headline"] = headline_block(pose_headline, POSE_SCOPE)
    if data.oracles:
        out["oracle"] = oracle_block(data.oracles)
    if data.events:
        out["lookahead"] = lookahead_block(data.events)
    return out


def write_docs(docs: Sequence[Path], rendered: dict[str, str]) -> dict[Path, list[str]]:
    """Each block of ``rendered`` into every doc that has its markers; the keys
    written, per doc."""
    marked = {
        key: (f"<!-- results:{key} begin -->", f"<!-- results:{key} end -->", body)
        for key, body in rendered.items()
    }
    return {doc: write_blocks(doc, marked) for doc in docs}
