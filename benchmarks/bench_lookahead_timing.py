"""lookahead under the two real-time models (issue 21, item 5), on WAM seed-0 scenarios.

    python benchmarks/bench_lookahead_timing.py [--scenarios N] [--t-final T] [--json FILE]

Runs ``lookahead`` on the first N (default 20) WAM seed-0 benchmark scenarios
(4 s, the benchmark's dynamic loop: RigidBodyPlant, SafetyMonitor, Python loop,
one process) twice: under ``timing="measured"`` with the wall clock (the default
since issue 21: a plan is applied when its solve, timed in wall time, would have
returned) and under ``timing="stepped"`` with the CPU clock (the model before:
the simulation waits for the solve, a plan over its 0.1 s CPU budget is dropped).
Prints per run the success, the replans' wall times and how many plans arrived
after their start; at the end, per model, the success count and the wall-time
distribution of the replans (median, p95, p99, max; the initial window and the
global plan, both solved before the motion, are not replans). ``--json`` writes
every row. Wall times depend on the machine's load: note it (``uptime``).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import replace

import numpy as np

from selfmotion.bench.metrics import score_run
from selfmotion.bench.robots import load_robot
from selfmotion.control.build import build_controller
from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.methods.lookahead import LookaheadResolver
from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor

MODELS = {"measured-wall": ("measured", "wall"), "stepped-cpu": ("stepped", "cpu")}


def run(scenario, model: str) -> dict:  # type: ignore[no-untyped-def]
    ctrl = build_controller(scenario, "lookahead")
    base = ctrl.resolver
    timing, clock = MODELS[model]
    settings = replace(base.settings, timing=timing, clock=clock)
    ctrl.resolver = LookaheadResolver(
        scenario.robot, scenario.trajectory, scenario.t_final, base.v_max, settings,
        label=scenario.name,
    )
    robot = scenario.robot
    plant = RigidBodyPlant(robot, scenario.plant_substeps)
    monitor = SafetyMonitor(robot.lower, robot.upper)
    t0 = time.perf_counter()
    result = simulate_scenario(scenario, ctrl, plant, monitor, "dynamic", engine="python")
    wall = time.perf_counter() - t0
    m = score_run(
        result, robot.lower, robot.upper, scenario=scenario.name,
        family=scenario.name.rsplit("-", 1)[-1], controller="lookahead", mode="dynamic",
        tolerance=DEFAULT_TOLERANCE, effort_limit=robot.model.effortLimit,
    )
    events = [e for e in ctrl.resolver.events if not e.status.startswith("global:")]
    replans = events[1:]  # the first is the initial window, installed at once
    return {
        "scenario": scenario.name,
        "model": model,
        "success": m.success,
        "status": m.status,
        "stop": m.stop_reason,
        "final_error": m.final_error,
        "wall_time": wall,
        "replan_wall": [e.wall_time for e in replans],
        "replan_solve": [e.solve_time for e in replans],
        "late": sum(e.arrival > e.start + 1e-9 for e in replans),
        "fallbacks": sum(e.fallback for e in replans),
        "fallback_steps": int(ctrl.resolver.fallback_steps),
    }


def _stats(a: np.ndarray) -> str:
    q = np.percentile(a, [50, 95, 99]) * 1e3
    return (f"median {q[0]:.1f} ms, p95 {q[1]:.1f} ms, p99 {q[2]:.1f} ms, "
            f"max {1e3 * a.max():.1f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=20)
    parser.add_argument("--t-final", type=float, default=4.0)
    parser.add_argument("--models", nargs="*", default=list(MODELS))
    parser.add_argument("--json")
    args = parser.parse_args()
    robot = load_robot("wam")
    gen = GeneratorSettings(t_final=args.t_final)
    rows = []
    start = time.perf_counter()
    print(f"load average at start {os.getloadavg()}", flush=True)
    for i in range(args.scenarios):
        scenario = generate_scenario(robot, 0, i, gen)
        for model in args.models:
            row = run(scenario, model)
            rows.append(row)
            w = np.asarray(row["replan_wall"])
            print(
                f"{row['scenario']:26s} {model:13s} success={row['success']!s:5s} "
                f"{row['status']:9s} {row['stop'] or '-':11s} err {row['final_error']:.4f} m "
                f"run {row['wall_time']:.1f} s, replans {w.size} wall med "
                f"{1e3 * np.median(w):.0f} max {1e3 * w.max():.0f} ms, late {row['late']}, "
                f"fallbacks {row['fallbacks']}",
                flush=True,
            )
    summary = {}
    for model in args.models:
        mine = [r for r in rows if r["model"] == model]
        w = np.concatenate([np.asarray(r["replan_wall"]) for r in mine])
        c = np.concatenate([np.asarray(r["replan_solve"]) for r in mine])
        ok = sum(bool(r["success"]) for r in mine)
        summary[model] = {
            "success": ok, "runs": len(mine), "replans": int(w.size),
            "wall_ms": [float(v) for v in np.percentile(w, [50, 95, 99]) * 1e3] + [1e3 * w.max()],
            "late": sum(r["late"] for r in mine), "fallbacks": sum(r["fallbacks"] for r in mine),
        }
        print(f"{model}: success {ok}/{len(mine)}; replans {w.size}, wall {_stats(w)}; "
              f"judged clock {_stats(c)}; late {summary[model]['late']}, "
              f"fallbacks {summary[model]['fallbacks']}")
    print(f"load average at end {os.getloadavg()}; total wall {time.perf_counter() - start:.0f} s")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"summary": summary, "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
