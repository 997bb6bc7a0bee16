"""Benchmark: microseconds per subtask evaluation, obstacle subtasks beside the paper's.

Fixed set-up: the WAM with its collision primitives (13 geometries,
docs/obstacles.md) and a 3-obstacle scene (a sphere, a box, a capsule);
configurations drawn uniformly within the joint limits (seeded). For each
subtask, ``evaluate(q, kin)`` is called on the same configurations in turn
(kin computed once per q, outside the timing), after a warm-up; the report
gives the median and p99 in microseconds, of the wall clock and of the
thread's CPU time (on a shared machine the wall p99 measures preemption by
other processes; the CPU p99 does not), and the ratio of the medians to the
joint-limit + manipulability pair (62)-(63) timed in the same run.

* obstacles: ObstacleSubtask, 7 links x 3 obstacles = 21 betas (36 geometry pairs);
* self_collision: SelfCollisionSubtask on the WAM's self pairs;
* joint_limits + manipulability: the paper's beta_1..beta_8.

Usage: python benchmarks/bench_obstacles.py [--samples N] [--warmup N] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from selfmotion.geometry import Obstacle, Scene, wam_collision_model
from selfmotion.robot.wam import wam7
from selfmotion.subtasks import (
    JointLimitSubtask,
    ManipulabilitySubtask,
    ObstacleSubtask,
    SelfCollisionSubtask,
)

SCENE = Scene(
    [
        Obstacle.sphere((0.387, 0.18, 0.46), 0.05, name="ball"),
        Obstacle.box((0.45, -0.3, 0.25), (0.2, 0.1, 0.3), rpy=(0.1, 0.2, 0.3), name="crate"),
        Obstacle.capsule((-0.3, 0.3, 0.6), 0.04, 0.5, rpy=(1.2, 0.0, 0.4), name="pole"),
    ]
)


def _time(fn: Callable[[int], object], samples: int, warmup: int) -> np.ndarray:
    """(samples, 2): wall and thread-CPU microseconds per call."""
    for i in range(warmup):
        fn(i % samples)
    out = np.empty((samples, 2))
    for i in range(samples):
        c0 = time.thread_time_ns()
        t0 = time.perf_counter_ns()
        fn(i)
        t1 = time.perf_counter_ns()
        out[i] = ((t1 - t0) / 1e3, (time.thread_time_ns() - c0) / 1e3)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    robot = wam7()
    cm = wam_collision_model(robot)
    rng = np.random.default_rng(args.seed)
    qs = rng.uniform(robot.lower, robot.upper, (args.samples, robot.n))
    kins = [robot.kinematics(q) for q in qs]
    jl = JointLimitSubtask(robot.lower, robot.upper)
    manip = ManipulabilitySubtask()
    obst = ObstacleSubtask(cm, SCENE, d_safe=0.05)
    selfc = SelfCollisionSubtask(cm, d_safe=0.02)

    def paper(i: int) -> object:
        return jl.evaluate(qs[i], kins[i]), manip.evaluate(qs[i], kins[i])

    cases: dict[str, Callable[[int], object]] = {
        "joint_limits+manipulability": paper,
        "obstacles": lambda i: obst.evaluate(qs[i], kins[i]),
        "self_collision": lambda i: selfc.evaluate(qs[i], kins[i]),
    }
    sizes = {
        "joint_limits+manipulability": (jl.size + manip.size, 0),
        "obstacles": (obst.size, obst.distances.k),
        "self_collision": (selfc.size, selfc.distances.k),
    }
    results: dict[str, Any] = {}
    # interleave: time each case in two halves so drift on a shared machine hits all
    times: dict[str, list[np.ndarray]] = {k: [] for k in cases}
    for _ in range(2):
        for name, fn in cases.items():
            times[name].append(_time(fn, args.samples, args.warmup))
    ref = float(np.median(np.concatenate(times["joint_limits+manipulability"])[:, 0]))
    print(f"WAM, {len(cm.links)} collision geometries, {len(SCENE)} obstacles, "
          f"{args.samples} configurations x 2 passes")  # fmt: skip
    print(f"{'subtask':28s} {'betas':>5s} {'pairs':>5s} {'median us':>9s} {'p99 us':>8s} "
          f"{'cpu med':>8s} {'cpu p99':>8s} {'ratio':>6s}")  # fmt: skip
    for name in cases:
        t = np.concatenate(times[name])
        med, p99 = float(np.median(t[:, 0])), float(np.percentile(t[:, 0], 99))
        cmed, cp99 = float(np.median(t[:, 1])), float(np.percentile(t[:, 1], 99))
        betas, pairs = sizes[name]
        results[name] = {
            "betas": betas, "geometry_pairs": pairs, "median_us": med, "p99_us": p99,
            "cpu_median_us": cmed, "cpu_p99_us": cp99, "ratio_to_paper_subtasks": med / ref,
        }  # fmt: skip
        print(f"{name:28s} {betas:5d} {pairs:5d} {med:9.1f} {p99:8.1f} {cmed:8.1f} {cp99:8.1f} "
              f"{med / ref:6.1f}")  # fmt: skip
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)


if __name__ == "__main__":
    main()
