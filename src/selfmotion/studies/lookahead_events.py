"""The lookahead planner's event log, summarised: the solve times and fallbacks that
docs/benchmark.md's "planner's solve times and fallbacks" table quotes.

``lookahead`` appends one JSON line per solve to ``$SELFMOTION_LOOKAHEAD_LOG``
(from every worker of a ``selfmotion benchmark`` run). :func:`event_summary`
turns that log into the statistics of the global plans (before the motion),
the initial windows (t = 0) and the budgeted replans (median / p95 / max, ms),
and every fallback with its reason; the folders in ``docs/results/`` keep it
as ``events_summary.json`` (``selfmotion tables events LOG``).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.core.errors import SelfmotionError

__all__ = ["event_summary", "load_events", "solve_stats"]


def solve_stats(values: Sequence[float]) -> dict[str, float]:
    """count, and median / p95 / p99 / max in ms of solve times given in s (count 0 only
    when there are none; summaries written before the twelfth session have no p99)."""
    a = np.asarray(values, dtype=float)
    if a.size == 0:
        return {"count": 0}
    return {
        "count": int(a.size),
        "median_ms": float(1e3 * np.median(a)),
        "p95_ms": float(1e3 * np.percentile(a, 95)),
        "p99_ms": float(1e3 * np.percentile(a, 99)),
        "max_ms": float(1e3 * a.max()),
    }


def _judged_on_cpu(events: Sequence[dict[str, Any]]) -> bool:
    return any(e.get("wall_time", e["solve_time"]) != e["solve_time"] for e in events)


def event_summary(events: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Solve-time statistics and fallbacks of the events of one log (module docstring).

    A global plan is an event whose status starts with ``global:``; an initial
    window one at its own start (``start == t``) with a budget beyond 0.5 s;
    every other event a replan. Events from before the CPU-time budget have no
    ``wall_time``: their ``solve_time`` is it. The clock is ``wall`` when every
    solve_time is its wall time (the default, ``LookaheadSettings.clock``), else
    ``cpu`` (a solve judged on CPU time differs from its wall time).
    """
    glob = [e for e in events if str(e["status"]).startswith("global:")]
    rest = [e for e in events if not str(e["status"]).startswith("global:")]
    initial = [e for e in rest if e["start"] == e["t"] and e["budget"] > e["start"] + 0.5]
    replans = [e for e in rest if e not in initial]
    falls = [e for e in events if e["fallback"]]
    reasons: dict[str, int] = {}
    for e in falls:
        reasons[e["status"]] = reasons.get(e["status"], 0) + 1
    runs = sorted({e["run"] for e in events})
    return {
        "runs": len(runs),
        "events": len(events),
        "global": solve_stats([e["solve_time"] for e in glob]),
        "global_iterations_median": float(np.median([e["iterations"] for e in glob]))
        if glob
        else None,
        "global_status": sorted({e["status"] for e in glob}),
        # runs whose global plan leaves the path and is followed in joint space
        "global_following": sorted({e["run"] for e in glob if e.get("following")}),
        "initial": solve_stats([e["solve_time"] for e in initial]),
        "replans": solve_stats([e["solve_time"] for e in replans]),
        "global_wall": solve_stats([e.get("wall_time", e["solve_time"]) for e in glob]),
        "replans_wall": solve_stats([e.get("wall_time", e["solve_time"]) for e in replans]),
        # judged on the wall clock, a solve's solve_time is its wall_time; older logs
        # (before the CPU-time budget) have no wall_time and were wall-clock runs
        "clock": "cpu" if _judged_on_cpu(events) else "wall",
        "replans_over_budget": sum(e["solve_time"] > e["budget"] for e in replans),
        "fallbacks": len(falls),
        "fallback_reasons": reasons,
        "runs_with_fallback": sorted({e["run"] for e in falls}),
        "fallback_list": [
            {"run": e["run"], "t": e["t"], "status": e["status"], "solve_ms": 1e3 * e["solve_time"]}
            for e in falls
        ],
    }


def load_events(path: Path) -> dict[str, Any]:
    """An event log's summary: from the log itself (``.jsonl``, one event a line) or
    from a summary written earlier (``events_summary.json``)."""
    if not path.is_file():
        raise SelfmotionError(f"lookahead event file {path} does not exist")
    text = path.read_text()
    try:
        if path.suffix == ".jsonl":
            return event_summary([json.loads(line) for line in text.splitlines() if line.strip()])
        out: dict[str, Any] = json.loads(text)
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise SelfmotionError(f"lookahead event file {path} is not an event log: {exc}") from None
    return out
