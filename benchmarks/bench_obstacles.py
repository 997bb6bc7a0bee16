"""Benchmark: the obstacle and self-collision subtasks per step, compiled and Python.

Fixed set-up: the WAM with its collision primitives (13 geometries,
docs/obstacles.md) and a 3-obstacle scene (a sphere, a box, a capsule);
configurations drawn uniformly within the joint limits (seeded).

1. **Subtask evaluation per step** (microseconds per call, median / p95 / p99
   after a warm-up):

   * compiled: the step's subtask stage (``control.step.subtasks_stage``)
     inside numba, each call timed by clock_gettime around it (the clock
     pair's cost subtracted), on controllers packed with (a) the paper's
     joint-limit (62) + manipulability (63) blocks, (b) those + the
     ObstacleSubtask block (7 links x 3 obstacles = 21 betas, 36 geometry
     pairs), (c) those + the SelfCollisionSubtask block; and (d) the joint-limit
     block alone. The chain frames the stage reads are computed once per q
     before the timed call, as in the step.
   * Python: ``evaluate(q, kin)`` of the subtask objects (kin computed once per
     q, outside the timing): the joint-limit block, the obstacle block on the
     distance kernels (the default), the same on coal (``backend="coal"``: the
     Python path before the kernels), the self-collision block on both.

2. **Full compiled control step with obstacles** (``control_step`` inside
   numba, the proposed APF controller (Section 5.1 projection) and gradient
   projection, paper subtasks alone and + obstacles + self-collision), on the
   states of one 2 s kinematic run of the same controller near the scene.

Usage: python benchmarks/bench_obstacles.py [--calls N] [--warmup N] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import literally, njit

from nsclock import clock_cost, now
from selfmotion.control import pack as P
from selfmotion.control.build import build_controller, paper_subtasks
from selfmotion.control.pack import pack_controller
from selfmotion.control.step import control_step, output_size, subtasks_stage, unpack_chain
from selfmotion.control.torque import TaskSpaceController
from selfmotion.core.workspace import workspace
from selfmotion.geometry import Obstacle, Scene, wam_collision_model
from selfmotion.robot import chain_kinematics as ck
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.line import StraightLine
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import simulate
from selfmotion.sim.plant import KinematicPlant
from selfmotion.subtasks import (
    JointLimitSubtask,
    ManipulabilitySubtask,
    ObstacleSubtask,
    SelfCollisionSubtask,
)
from selfmotion.subtasks.base import Subtask

SCENE = Scene(
    [
        Obstacle.sphere((0.387, 0.18, 0.46), 0.05, name="ball"),
        Obstacle.box((0.45, -0.3, 0.25), (0.2, 0.1, 0.3), rpy=(0.1, 0.2, 0.3), name="crate"),
        Obstacle.capsule((-0.3, 0.3, 0.6), 0.04, 0.5, rpy=(1.2, 0.0, 0.4), name="pole"),
    ]
)
Q0 = np.array([0.0, 0.7, 0.0, 1.9, 0.0, 0.4, 0.0])


@njit
def _time_subtasks(
    spec: str, fp: np.ndarray, ip: np.ndarray, qs: np.ndarray, calls: int, ns: np.ndarray
) -> None:
    """ns[c]: nanoseconds of subtasks_stage at qs[c % rows] (frames computed before)."""
    literally(spec)
    n = ip[P.I_N]
    nb = ip[P.I_NB]
    ts = np.zeros(2, np.int64)
    x = np.empty(3)
    jac = np.empty((3, n))
    axes = np.empty((3, n))
    beta = np.empty(nb)
    grad = np.empty((nb, n))
    cws = np.empty(ck.chain_workspace_size(n))
    rest = np.empty(24 * (n + nb + 3) ** 2 + 256)
    chain = unpack_chain(fp, ip[P.I_CHAIN], ip[P.I_EE_JOINT], n)
    for c in range(calls):
        q = qs[c % qs.shape[0]]
        ck.chain_kinematics_into(chain, q, x, jac, axes, cws)
        t0 = now(ts)
        subtasks_stage(spec, fp, ip, q, jac, axes, beta, grad, rest, cws)
        ns[c] = now(ts) - t0


@njit
def _time_steps(
    spec: str,
    fp: np.ndarray,
    ip: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    out: np.ndarray,
    qs: np.ndarray,
    qds: np.ndarray,
    xs_d: np.ndarray,
    xds_d: np.ndarray,
    dt: float,
    calls: int,
    ns: np.ndarray,
) -> None:
    """ns[c]: nanoseconds of one control_step (dynamic) at state c % rows."""
    literally(spec)
    ts = np.zeros(2, np.int64)
    rows = qs.shape[0]
    for c in range(calls):
        k = c % rows
        t0 = now(ts)
        control_step(spec, fp, ip, mem, ws, out, qs[k], qds[k], xs_d[k], xds_d[k], dt, True)
        ns[c] = now(ts) - t0


def _stats(us: np.ndarray) -> dict[str, float]:
    return {
        "median_us": float(np.median(us)),
        "p95_us": float(np.percentile(us, 95)),
        "p99_us": float(np.percentile(us, 99)),
    }


def _controller(
    robot: Any, subtasks: list[Subtask], method: str, sc: Scenario
) -> TaskSpaceController:
    base = build_controller(sc, method)
    return TaskSpaceController(robot, base.resolver, subtasks, base.gains, name=method)


def _scenario() -> Scenario:
    robot = wam7()
    x0 = robot.forward_kinematics(Q0)
    end = x0 + np.array([0.0, 0.35, 0.0])
    line = StraightLine(start=tuple(x0), end=(end[0], end[1], end[2]), period=4.0)
    return Scenario("bench", robot, line, Q0, np.zeros(7), t_final=2.0, dt=1e-2, scene=SCENE)


def compiled_subtasks(qs: np.ndarray, calls: int, warmup: int, sc: Scenario) -> dict[str, Any]:
    robot = sc.robot
    cm = wam_collision_model(robot)
    paper = paper_subtasks(sc)
    sets = {
        "joint_limits": [JointLimitSubtask(robot.lower, robot.upper)],
        "paper (62)+(63)": paper,
        "paper + obstacles": [*paper, ObstacleSubtask(cm, SCENE, d_safe=0.05)],
        "paper + obstacles + self": [
            *paper, ObstacleSubtask(cm, SCENE, d_safe=0.05), SelfCollisionSubtask(cm),
        ],
    }  # fmt: skip
    clock = clock_cost(np.zeros(2, np.int64), 10000)
    out: dict[str, Any] = {}
    for name, subs in sets.items():
        packed = pack_controller(_controller(robot, subs, "gradient_projection", sc))
        assert not isinstance(packed, str), packed
        ns = np.zeros(max(calls, warmup))
        _time_subtasks(packed.spec(), packed.fp, packed.ip, qs, warmup, ns)
        _time_subtasks(packed.spec(), packed.fp, packed.ip, qs, calls, ns)
        out[name] = {"betas": packed.n_beta, **_stats((ns[:calls] - clock) / 1e3)}
    return out


def _time_python(fn: Callable[[int], object], samples: int, warmup: int) -> np.ndarray:
    for i in range(warmup):
        fn(i % samples)
    out = np.empty(samples)
    for i in range(samples):
        t0 = time.perf_counter_ns()
        fn(i)
        out[i] = (time.perf_counter_ns() - t0) / 1e3
    return out


def python_subtasks(qs: np.ndarray, warmup: int, sc: Scenario) -> dict[str, Any]:
    robot = sc.robot
    cm = wam_collision_model(robot)
    kins = [robot.kinematics(q) for q in qs]
    cases: dict[str, Subtask] = {
        "joint_limits": JointLimitSubtask(robot.lower, robot.upper),
        "manipulability": ManipulabilitySubtask(),
        "obstacles (kernels)": ObstacleSubtask(cm, SCENE, d_safe=0.05),
        "obstacles (coal)": ObstacleSubtask(cm, SCENE, d_safe=0.05, backend="coal"),
        "self_collision (kernels)": SelfCollisionSubtask(cm),
        "self_collision (coal)": SelfCollisionSubtask(cm, backend="coal"),
    }
    res: dict[str, Any] = {}
    for name, sub in cases.items():
        t = _time_python(lambda i, s=sub: s.evaluate(qs[i], kins[i]), qs.shape[0], warmup)  # type: ignore[misc]
        res[name] = {"betas": sub.size, **_stats(t)}
    return res


def compiled_steps(calls: int, warmup: int, sc: Scenario) -> dict[str, Any]:
    robot = sc.robot
    cm = wam_collision_model(robot)
    clock = clock_cost(np.zeros(2, np.int64), 10000)
    res: dict[str, Any] = {}
    for method in ("proposed_sec51", "gradient_projection"):
        full = [
            *paper_subtasks(sc),
            ObstacleSubtask(cm, SCENE, d_safe=0.03),
            SelfCollisionSubtask(cm),
        ]
        # the states of a run of this controller near the scene
        run = simulate(
            _controller(robot, full, method, sc), KinematicPlant(7), sc.trajectory, sc.q0,
            sc.qd0, sc.t_final, sc.dt, None, mode="kinematic",
        )  # fmt: skip
        log = run.log
        qs, qds = np.ascontiguousarray(log.q), np.ascontiguousarray(log.qd)
        xs_d = np.ascontiguousarray(log.x_d)
        xds_d = np.ascontiguousarray([sc.trajectory(float(t))[1] for t in log.t])
        for label, subs in (("paper", paper_subtasks(sc)), ("paper + obstacles + self", full)):
            packed = pack_controller(_controller(robot, subs, method, sc))
            assert not isinstance(packed, str), packed
            mem = np.zeros(packed.memory_size)
            ws = workspace(packed.n, packed.n_beta)
            out = np.zeros(output_size(packed.n, packed.n_beta))
            ns = np.zeros(max(calls, warmup))
            args = (packed.spec(), packed.fp, packed.ip, mem, ws, out, qs, qds, xs_d, xds_d, sc.dt)
            _time_steps(*args, warmup, ns)
            _time_steps(*args, calls, ns)
            res[f"{method}: {label}"] = {
                "betas": packed.n_beta, "run": run.status, **_stats((ns[:calls] - clock) / 1e3),
            }  # fmt: skip
    return res


def _print(title: str, rows: dict[str, Any]) -> None:
    print(title)
    print(f"  {'':40s} {'betas':>5s} {'median us':>10s} {'p95 us':>8s} {'p99 us':>8s}")
    for name, r in rows.items():
        print(
            f"  {name:40s} {r['betas']:5d} {r['median_us']:10.2f} {r['p95_us']:8.2f} "
            f"{r['p99_us']:8.2f}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000, help="compiled calls per case")
    ap.add_argument("--samples", type=int, default=2000, help="Python calls per case")
    ap.add_argument("--warmup", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    sc = _scenario()
    robot = sc.robot
    rng = np.random.default_rng(args.seed)
    qs = rng.uniform(robot.lower, robot.upper, (args.samples, robot.n))
    results = {
        "compiled_subtask_stage": compiled_subtasks(qs, args.calls, args.warmup, sc),
        "python_evaluate": python_subtasks(qs, args.warmup, sc),
        "compiled_control_step": compiled_steps(args.calls, args.warmup, sc),
    }
    cm = wam_collision_model(robot)
    print(f"WAM, {len(cm.links)} collision geometries, {len(SCENE)} obstacles "
          f"(sphere, box, capsule); {args.samples} random configurations")  # fmt: skip
    _print("compiled subtask stage (inside numba), per call", results["compiled_subtask_stage"])
    _print("Python evaluate(q, kin), per call", results["python_evaluate"])
    _print("compiled control step (inside numba, dynamic)", results["compiled_control_step"])
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)


if __name__ == "__main__":
    main()
