"""Benchmark: controller microseconds per step and wall seconds per 10 s run.

Fixed scenario: the paper's Section 5 scenario on the WAM, dynamic mode,
dt = 1 ms, without the joint-limit stop (every run covers the full 10 s).
Each controller is warmed up with a 0.5 s run, then timed over ``--repeats``
full runs on each simulation engine:

* python: the object loop; per-step figures time ``TaskSpaceController.step``
  alone (resolver + torque law), the wall time covers the whole loop
  (controller, plant, safety monitor, log);
* compiled: the whole run as one numba function (sim/compiled.py); only the
  run can be timed, so "us/step" is the run's wall time / steps, with the
  median and p95 taken over the timed runs.

Usage: python benchmarks/bench_step.py [--repeats N] [--projection eq45|sec51]
       [--engine python|compiled|both]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any

import numpy as np

from selfmotion.control.build import build_controller
from selfmotion.methods.options import ControllerOptions
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.sim.loop import simulate
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor


class TimedController:
    """Delegates to a TaskSpaceController and records the duration of each step."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.durations: list[float] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def step(self, *args: Any) -> Any:
        t0 = time.perf_counter()
        out = self.inner.step(*args)
        self.durations.append(time.perf_counter() - t0)
        return out


def bench(
    kind: str, options: ControllerOptions, repeats: int, stop_at_limit: bool, engine: str
) -> dict[str, Any]:
    scenario = paper_scenario()
    robot = scenario.robot
    walls: list[float] = []
    steps_us: list[float] = []
    status = ""
    t_end = 0.0
    for rep in range(repeats + 1):
        inner = build_controller(scenario, kind, options)  # type: ignore[arg-type]
        controller = TimedController(inner) if engine == "python" else inner
        monitor = SafetyMonitor(robot.lower, robot.upper, stop_at_joint_limit=stop_at_limit)
        t_final = 0.5 if rep == 0 else scenario.t_final
        result = simulate(
            controller,  # type: ignore[arg-type]
            RigidBodyPlant(robot),
            scenario.trajectory,
            scenario.q0,
            scenario.qd0,
            t_final,
            scenario.dt,
            monitor,
            engine=engine,  # type: ignore[arg-type]
        )
        if rep == 0:
            continue  # warm-up
        walls.append(result.wall_time)
        steps = result.log.t.size
        if isinstance(controller, TimedController):
            steps_us.extend(d * 1e6 for d in controller.durations)
        else:
            steps_us.append(result.wall_time / steps * 1e6)
        status, t_end = result.status, float(result.log.t[-1])
    arr = np.asarray(steps_us)
    return {
        "controller": kind,
        "engine": engine,
        "status": status,
        "t_end_s": t_end,
        "step_us_median": float(np.median(arr)),
        "step_us_p95": float(np.percentile(arr, 95)),
        "run_wall_s_median": statistics.median(walls),
        "run_wall_s_p95": float(np.percentile(walls, 95)),
        "run_wall_s_per_10s_simulated": statistics.median(walls) * 10.0 / max(t_end, 1e-9),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--projection", choices=["eq45", "sec51"], default="eq45")
    parser.add_argument(
        "--engine", choices=["python", "compiled", "both"], default="both", help="loop(s) to time"
    )
    args = parser.parse_args()
    options = ControllerOptions(projection=args.projection)
    engines = ["python", "compiled"] if args.engine == "both" else [args.engine]
    rows = [
        bench(kind, options, args.repeats, stop_at_limit=False, engine=engine)
        for engine in engines
        for kind in ("conventional", "proposed")
    ]
    print(json.dumps(rows, indent=2))
    print(
        f"{'controller':14s} {'engine':9s} {'us/step med':>12s} {'p95':>8s} "
        f"{'wall s / 10 s run':>18s} {'p95':>6s}"
    )
    for r in rows:
        print(
            f"{r['controller']:14s} {r['engine']:9s} {r['step_us_median']:12.1f} "
            f"{r['step_us_p95']:8.1f} {r['run_wall_s_per_10s_simulated']:18.2f} "
            f"{r['run_wall_s_p95']:6.2f}"
        )


if __name__ == "__main__":
    main()
