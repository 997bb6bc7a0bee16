"""The obstacle-family table of docs/obstacles.md, made from benchmark outputs.

Usage::

    python benchmarks/obstacle_table.py DIR [DIR ...] [--docs docs/obstacles.md]
        [--wall-time S ...] [--workers N]

Each DIR is the output folder of ``selfmotion benchmark --family obstacle``
(summary.json, runs.csv or, for a run stopped early, the rows streamed to
stream.csv). Rows are kept for the scenarios on which *every* controller of
the run finished (a run interrupted mid-scenario leaves one scenario partly
done; it is dropped so that every method is scored on the same scenarios),
summarised again with selfmotion.bench.summary (summary.json / summary.md
rewritten with ``meta.scenarios_complete``; clearance.png redrawn), and the
table is printed from the summary's ``obstacle`` object. A run killed before
it wrote summary.json (only stream.csv) gets its meta from the rows and from
``--wall-time`` (s, one per DIR) and ``--workers``, marked interrupted. With ``--docs`` the
text between ``<!-- obstacle-table:begin -->`` and ``<!-- obstacle-table:end -->``
in that file is replaced by the tables.
"""

from __future__ import annotations

import argparse
import json
import math
import re
from pathlib import Path
from typing import Any

from selfmotion.bench import plots
from selfmotion.bench.run_table import read_table, write_table
from selfmotion.bench.summary import summarize_runs, write_summary
from selfmotion.sim.scene_setup import D_SAFE


def _complete(rows: list[dict[str, Any]], controllers: list[str]) -> list[dict[str, Any]]:
    done: dict[str, set[str]] = {}
    for r in rows:
        done.setdefault(r["scenario"], set()).add(r["controller"])
    keep = {s for s, cs in done.items() if set(controllers) <= cs}
    return [r for r in rows if r["scenario"] in keep]


def _meta_from_rows(rows: list[dict[str, Any]], wall_time: float, workers: int) -> dict[str, Any]:
    controllers: list[str] = []
    for r in rows:
        if r["controller"] not in controllers:
            controllers.append(r["controller"])
    robot = str(rows[0]["scenario"]).rsplit("-", 2)[0]
    return {
        "robot": {"wam7": "wam"}.get(robot, robot), "scenarios": 200, "seed": 0,
        "family": "obstacle", "mode": str(rows[0]["mode"]), "t_final": 4.0, "dt": 1e-3,
        "tolerance": 0.01, "workers": workers, "loop": "auto", "interrupted": True,
        "controllers": controllers, "wall_time_s": wall_time, "runs": len(rows),
        "runs_total": 200 * len(controllers),
        "meta_from": "stream.csv (the run was stopped before writing summary.json)",
    }


def resummarise(out: Path, wall_time: float = float("nan"), workers: int = 2) -> dict[str, Any]:
    """summary.json of ``out`` re-made from its complete scenarios (module docstring)."""
    src = out / "runs.csv" if (out / "runs.csv").is_file() else out / "stream.csv"
    rows = read_table(src)
    if (out / "summary.json").is_file():
        doc = json.loads((out / "summary.json").read_text())
        meta = doc["meta"]
    else:
        doc = {}
        meta = _meta_from_rows(rows, wall_time, workers)
    controllers = list(meta["controllers"])
    for r in rows:  # read_table turns "" and text into str, numbers into float
        r["obstacle_feasible"] = str(r.get("obstacle_feasible", ""))
        r["clearance_pair"] = str(r.get("clearance_pair", ""))
    rows = _complete(rows, controllers)
    summary = summarize_runs(rows, controllers)
    summary["feasibility"] = doc.get("feasibility", {"computed": False, "reason": "skipped"})
    scenarios = len({r["scenario"] for r in rows})
    run_time = sum(float(r["wall_time"]) for r in rows)
    meta = {
        **meta, "scenarios_complete": scenarios, "runs_complete": len(rows),
        "run_time_sum_s": run_time,
    }
    write_table(rows, out)
    write_summary(summary, meta, out)
    tag = f"{meta['robot']}, {scenarios} scenarios, {meta['mode']}"
    plots.clearance_distributions(
        rows, controllers, out / "clearance.png", f"Obstacle clearance ({tag})", D_SAFE
    )
    return {"meta": meta, **summary}


def _cell(v: float | None, digits: int = 3) -> str:
    if v is None or not isinstance(v, int | float) or not math.isfinite(v):
        return "-"
    return f"{v:.{digits}f}"


def table(doc: dict[str, Any]) -> str:
    meta = doc["meta"]
    o = doc["obstacle"]
    head = (
        f"**{meta['robot']}**: {o['scenarios']} scenarios complete of {meta['scenarios']} "
        f"asked (seed {meta['seed']}, {meta['mode']}, {meta['t_final']} s, dt {meta['dt']} s): "
        f"{o['feasible']} feasible by construction, {o['infeasible']} certified infeasible; "
        f"{meta['runs_complete']} runs (the runs' own times sum to "
        f"{meta['run_time_sum_s']:.0f} s, {meta['run_time_sum_s'] / meta['runs_complete']:.1f} s "
        f"a run); wall time {meta['wall_time_s']:.0f} s on {meta['workers']} worker(s)"
        + (", stopped before the end" if meta.get("interrupted") else "")
        + "."
    )
    lines = [
        head,
        "",
        "| method | success | 95 % CI | contact stops | joint-limit stops | "
        "min clearance, median (m) | min clearance, min (m) | final error, median (m) | "
        "infeasible: successes / contact stops |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, c in o["controllers"].items():
        rate = c["success_rate_feasible"]
        lo, hi = c["success_rate_feasible_ci95"]
        ci = "-" if lo is None else f"{100 * lo:.0f}-{100 * hi:.0f} %"
        lines.append(
            f"| {name} | {'-' if rate is None else f'{100 * rate:.1f} %'} "
            f"({c['successes_feasible']}/{c['feasible_runs']}) | {ci} "
            f"| {c['contact_stops_feasible']} | {c['limit_stops_feasible']} "
            f"| {_cell(c['median_min_clearance_feasible'])} "
            f"| {_cell(c['min_min_clearance_feasible'])} "
            f"| {c['median_final_error_feasible']:.2g} "
            f"| {c['infeasible_successes']} / {c['infeasible_contact_stops']} "
            f"of {c['infeasible_runs']} |"
        )
    lines += [
        "",
        "Columns on the feasible scenarios except the last. Min clearance: each run's "
        "minimum link-obstacle distance (negative: penetration at the contact stop); "
        "CI: Wilson 95 %.",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", nargs="+", type=Path)
    parser.add_argument("--docs", type=Path)
    parser.add_argument("--wall-time", type=float, nargs="+", help="s, one per DIR")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    walls = args.wall_time or [float("nan")] * len(args.dirs)
    if len(walls) != len(args.dirs):
        raise SystemExit("give one --wall-time per DIR")
    text = "\n\n".join(
        table(resummarise(d, w, args.workers)) for d, w in zip(args.dirs, walls, strict=True)
    )
    print(text)
    if args.docs is not None:
        doc = args.docs.read_text()
        pattern = re.compile(
            r"(<!-- obstacle-table:begin -->\n).*?(\n<!-- obstacle-table:end -->)", re.S
        )
        if not pattern.search(doc):
            raise SystemExit(f"{args.docs} has no obstacle-table markers")
        args.docs.write_text(pattern.sub(lambda m: m.group(1) + text + m.group(2), doc))


if __name__ == "__main__":
    main()
