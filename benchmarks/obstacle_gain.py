"""How the obstacle push gain k_clear of gradient projection and WLN + null space
was chosen (docs/obstacles.md section 9): success on a *training* seed of the
``obstacle`` family, never on the test seed 0 of the benchmark table.

    python benchmarks/obstacle_gain.py --robot wam --seed 1 --scenarios 40 \
        --gains 0 0.5 1 2 4 8

Each (gain, method, scenario) is one dynamic 4 s run on the benchmark's set-up
(selfmotion.bench.single_run: the obstacle subtask, the collision monitor); the
table gives successes, contact stops and joint-limit stops per gain.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from selfmotion.bench import single_run
from selfmotion.bench.metrics import score_run
from selfmotion.bench.obstacles import obstacle_verdict
from selfmotion.bench.robots import load_robot
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.core.criteria import DEFAULT_TOLERANCE
from selfmotion.methods.obstacle_constraint import ClearanceRows
from selfmotion.scenarios.generate import OBSTACLE, GeneratorSettings
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.scene_setup import score_clearance

METHODS = ("gradient_projection", "wln_nullspace")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="wam")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scenarios", type=int, default=40)
    ap.add_argument("--gains", type=float, nargs="+", default=[0.0, 0.5, 1.0, 2.0, 4.0, 8.0])
    ap.add_argument("--methods", nargs="+", default=list(METHODS))
    args = ap.parse_args()
    if args.seed == 0:
        ap.error("seed 0 is the test seed of the benchmark table: choose the gain on another")
    robot = load_robot(args.robot, None)
    gen = GeneratorSettings(families=(OBSTACLE,))
    feasible = [i for i in range(args.scenarios) if obstacle_verdict(gen, i) == "feasible"]
    scenarios = [benchmark_scenario(robot, args.seed, i, gen) for i in feasible]
    print(f"{args.robot} seed {args.seed}: {len(scenarios)} feasible obstacle scenarios")
    print("| method | k_clear | success | contact stops | joint-limit stops | other stops |")
    print("|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    for method in args.methods:
        for gain in args.gains:
            ok = contact = limit = other = 0
            for sc in scenarios:
                ctrl, plant, monitor = single_run._setup(sc, method, "dynamic")
                res = ctrl.resolver
                res.settings = dataclasses.replace(res.settings, k_clear=gain)
                res.use_clearance(res.clearance)
                result = simulate_scenario(sc, ctrl, plant, monitor, "dynamic", engine="auto")
                rows = ClearanceRows.of(ctrl.subtasks)
                assert rows is not None
                m = score_run(
                    result,
                    robot.lower,
                    robot.upper,
                    scenario=sc.name,
                    family=OBSTACLE,
                    controller=method,
                    mode="dynamic",
                    tolerance=DEFAULT_TOLERANCE,
                    clearance=(rows, score_clearance(result, rows)),
                )
                reason = result.stop.reason if result.stop is not None else ""
                ok += bool(m.success)
                contact += reason == "collision"
                limit += reason == "joint_limit"
                other += bool(reason) and reason not in ("collision", "joint_limit")
            n = len(scenarios)
            print(f"| {method} | {gain:g} | {ok}/{n} | {contact} | {limit} | {other} |", flush=True)
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
