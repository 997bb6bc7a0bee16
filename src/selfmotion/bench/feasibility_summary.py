"""The feasibility part of a benchmark's summary (summary.json's ``feasibility``,
a section of summary.md), from the oracle's verdict per scenario in the
``feasible`` column: counts, the ceiling = feasible / scenarios (the best
success rate a controller could have if it solved every scenario the oracle
proved solvable; ``unknown`` counts as not feasible; ``infeasible_proved``, from
the oracle's rows, how many infeasible verdicts carry a proof: all of them under
the ``limits`` criterion, not so under ``kinematic-legacy``), per controller the
success rate on the feasible scenarios and how its runs on the infeasible ones
ended. A run on an infeasible scenario ends **cleanly** when the safety monitor
did not have to stop it at a joint limit, every logged q is inside its limits
and its final error is a finite number in the log: it completed (t_final
reached, the shortfall reported as its final error) or the method stopped it
itself (a singular / invalid-state report, or another stop that is not a
joint-limit crossing). Rates come with Wilson intervals (selfmotion.bench.stats)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from selfmotion.bench.cells import _ci_cell, _pct
from selfmotion.bench.stats import _ci, _rate

__all__ = ["clean_end", "feasibility_markdown", "feasibility_summary"]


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


def feasibility_markdown(f: dict[str, Any]) -> list[str]:
    """The feasibility section of summary.md: one line of counts (or why there
    are none) and the per-controller table."""
    if not f.get("computed"):
        return ["", f"Feasibility: not computed ({f.get('reason', 'skipped')}).", ""]
    head = (
        f"Feasibility ceiling (oracle, docs/feasibility.md): {f['feasible']} feasible, "
        f"{f['infeasible']} infeasible"
        + (f" ({f['infeasible_proved']} proved)" if "infeasible_proved" in f else "")
        + f", {f['unknown']} unknown of {f['scenarios']} scenarios"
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
