"""The obstacle part of a benchmark's summary (summary.json's ``obstacle``, a
section of summary.md), over the runs with a scene (the ``obstacle`` family,
docs/obstacles.md): per controller the success rate on the scenarios feasible
by construction (with its Wilson interval, selfmotion.bench.stats) and the
successes on the certified-infeasible ones (0 unless something is wrong),
contact stops (``collision``), joint-limit stops, the median and the minimum
over runs of each run's minimum clearance (m, negative in penetration), and the
median final error."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from selfmotion.bench.cells import _ci_cell, _f, _pct
from selfmotion.bench.stats import _ci, _finite, _median, _rate

__all__ = ["obstacle_markdown", "obstacle_summary"]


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
