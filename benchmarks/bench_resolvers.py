"""Benchmark: microseconds per ``resolve`` call of every registered method.

Fixed inputs: 200 configurations drawn (seed 0) from the inner 80 % of the
WAM's joint ranges, a task error of 2 cm and a task velocity of 0.1 m/s,
the paper's subtasks. Each method is warmed up on all inputs once, then each
input is resolved ``--repeats`` times; the figures are the median and the 95th
percentile over all calls. This times the method alone (not kinematics,
subtasks or the torque law, which are the same for every method).

Usage: python benchmarks/bench_resolvers.py [--repeats N] [--robot wam|panda]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from selfmotion.control.build import paper_subtasks
from selfmotion.methods import registry
from selfmotion.methods.base import ResolverInput
from selfmotion.robot.catalogue import load_arm
from selfmotion.scenarios.paper import Scenario, paper_scenario
from selfmotion.subtasks.base import evaluate_subtasks


def inputs(robot_name: str, count: int = 200) -> tuple[Scenario, list[ResolverInput]]:
    robot = load_arm(robot_name)
    scenario = paper_scenario().with_(
        robot=robot, q0=0.5 * (robot.lower + robot.upper), qd0=np.zeros(robot.n)
    )
    rng = np.random.default_rng(0)
    mid, half = 0.5 * (robot.lower + robot.upper), 0.4 * (robot.upper - robot.lower)
    subtasks = paper_subtasks(scenario)
    out = []
    for _ in range(count):
        q = mid + half * rng.uniform(-1, 1, robot.n)
        kin = robot.kinematics(q)
        e = 0.02 * rng.normal(size=3)
        out.append(
            ResolverInput(
                t=0.0,
                q=q,
                qd=0.1 * rng.normal(size=robot.n),
                kin=kin,
                x_d=kin.x + e,
                xd_d=0.1 * rng.normal(size=3),
                e=e,
                subtasks=evaluate_subtasks(subtasks, q, kin),
                dt=1e-3,
            )
        )
    return scenario, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--robot", default="wam")
    args = parser.parse_args()
    scenario, inps = inputs(args.robot)
    report = {}
    for name in registry.names():
        resolver = registry.build_resolver(name, scenario)
        for inp in inps:  # warm-up
            resolver.resolve(inp)
        samples = []
        for _ in range(args.repeats):
            resolver.reset()
            for inp in inps:
                t0 = time.perf_counter_ns()
                resolver.resolve(inp)
                samples.append(time.perf_counter_ns() - t0)
        us = np.asarray(samples) / 1e3
        report[name] = {
            "median_us": round(float(np.median(us)), 1),
            "p95_us": round(float(np.percentile(us, 95)), 1),
        }
        print(
            f"{name:20s} median {report[name]['median_us']:8.1f} us   "
            f"p95 {report[name]['p95_us']:8.1f} us"
        )
    print(json.dumps({"robot": args.robot, "repeats": args.repeats, "resolve_us": report}))


if __name__ == "__main__":
    main()
