"""lookahead against safe_qp on WAM seed-0 benchmark scenarios, with the planner's log.

    python benchmarks/bench_lookahead.py [--random N] [--seed S] [--json FILE] [--indices I ...]
    python benchmarks/bench_lookahead.py --events FILE [--json OUT]

The second form (also ``selfmotion tables events FILE``) reads the planner's event
log that ``lookahead`` appends to
``$SELFMOTION_LOOKAHEAD_LOG`` (one JSON line per solve, from every worker of a
``selfmotion benchmark`` run) and prints the solve-time statistics of the
global plans (before the motion), the initial windows (t = 0) and the budgeted
replans (median / p95 / max), and every fallback with its reason.

Runs the 11 scenarios that defeat ``safe_qp`` (0002, 0007, 0024, 0032, 0079, 0149,
0194 feasible; 0092, 0122, 0172, 0174 infeasible, docs/feasibility.md) and N
(default 20) of the other 189, drawn with ``numpy.random.default_rng(seed)``,
each with ``lookahead`` and ``safe_qp`` on the benchmark's dynamic loop (4 s,
RigidBodyPlant, SafetyMonitor, Python loop), one process. The benchmark row
(bench/metrics.py) has no column for the planner's fallbacks, so this script
builds the run itself (as ``selfmotion.bench.single_run.run_single`` does, without
its timing wrapper) and reads ``resolver.events``. Prints one line per run and
the solve-time statistics; ``--json`` writes every row.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from selfmotion.bench.metrics import score_run
from selfmotion.bench.robots import load_robot
from selfmotion.control.build import build_controller
from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor
from selfmotion.studies.lookahead_events import load_events

HARD_FEASIBLE = (2, 7, 24, 32, 79, 149, 194)
HARD_INFEASIBLE = (92, 122, 172, 174)


def run(scenario, name: str) -> dict:  # type: ignore[no-untyped-def]
    ctrl = build_controller(scenario, name)
    robot = scenario.robot
    plant = RigidBodyPlant(robot, scenario.plant_substeps)
    monitor = SafetyMonitor(robot.lower, robot.upper)
    t0 = time.perf_counter()
    result = simulate_scenario(scenario, ctrl, plant, monitor, "dynamic", engine="python")
    wall = time.perf_counter() - t0
    m = score_run(
        result,
        robot.lower,
        robot.upper,
        scenario=scenario.name,
        family=scenario.name.rsplit("-", 1)[-1],
        controller=name,
        mode="dynamic",
        tolerance=DEFAULT_TOLERANCE,
        effort_limit=robot.model.effortLimit,
    )
    row = {
        "scenario": scenario.name,
        "controller": name,
        "success": m.success,
        "status": m.status,
        "stop": m.stop_reason,
        "final_error": m.final_error,
        "min_margin": m.min_limit_margin,
        "peak_torque": m.peak_torque,
        "wall_time": wall,
    }
    r = ctrl.resolver
    events = getattr(r, "events", None)
    if events is not None:
        row["solve_times"] = [e.solve_time for e in events]
        row["budgets"] = [e.budget for e in events]
        row["fallbacks"] = int(getattr(r, "fallback_count", 0))
        row["fallback_steps"] = int(getattr(r, "fallback_steps", 0))
        row["reconfigured"] = int(sum(e.reconfigured for e in events))
        row["fallback_events"] = [
            {"t": e.t, "status": e.status, "solve_time": e.solve_time} for e in events if e.fallback
        ]
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--events", help="summarise this lookahead event log instead")
    parser.add_argument("--random", type=int, default=20)
    parser.add_argument("--seed", type=int, default=10)
    parser.add_argument("--indices", type=int, nargs="*")
    parser.add_argument("--controllers", nargs="*", default=["lookahead", "safe_qp"])
    parser.add_argument("--json")
    args = parser.parse_args()
    if args.events:
        summary = load_events(Path(args.events))
        brief = {k: v for k, v in summary.items() if k != "fallback_list"}
        print(json.dumps(brief, indent=1))
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(summary, fh, indent=1)
        return
    if args.indices:
        indices = list(args.indices)
    else:
        others = sorted(set(range(200)) - set(HARD_FEASIBLE) - set(HARD_INFEASIBLE))
        rng = np.random.default_rng(args.seed)
        picked = sorted(int(i) for i in rng.choice(others, size=args.random, replace=False))
        indices = [*HARD_FEASIBLE, *HARD_INFEASIBLE, *picked]
    robot = load_robot("wam")
    rows = []
    start = time.perf_counter()
    for i in indices:
        scenario = generate_scenario(robot, 0, i, GeneratorSettings())
        for name in args.controllers:
            row = run(scenario, name)
            rows.append(row)
            extra = ""
            if "solve_times" in row:
                st = np.asarray(row["solve_times"])
                extra = (
                    f" solves {st.size} med {1e3 * np.median(st):.0f} p95 "
                    f"{1e3 * np.percentile(st, 95):.0f} max {1e3 * st.max():.0f} ms,"
                    f" fallbacks {row['fallbacks']}, reconfigured {row['reconfigured']}"
                )
            print(
                f"{row['scenario']:26s} {name:10s} success={row['success']!s:5s} "
                f"{row['status']:9s} {row['stop'] or '-':11s} err {row['final_error']:.4f} m "
                f"margin {row['min_margin']:.4f} rad wall {row['wall_time']:.1f} s{extra}",
                flush=True,
            )
    la = [r for r in rows if "solve_times" in r]
    if la:
        every = np.concatenate([np.asarray(r["solve_times"]) for r in la])
        budgeted = np.concatenate(
            [np.asarray(r["solve_times"])[np.asarray(r["budgets"]) < 1.0] for r in la]
        )
        for label, st in (("all solves", every), ("replans (0.1 s budget)", budgeted)):
            print(
                f"{label}: {st.size}, median {1e3 * np.median(st):.1f} ms, p95 "
                f"{1e3 * np.percentile(st, 95):.1f} ms, max {1e3 * st.max():.1f} ms"
            )
        print(f"fallbacks: {sum(r['fallbacks'] for r in la)} in {len(la)} runs")
    print(f"total wall time {time.perf_counter() - start:.0f} s")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"indices": indices, "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
