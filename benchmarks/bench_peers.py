"""Per-step latency of the real-time step against pink's and mink's IK steps.

Fixed scenario: the paper's (Section 5.1) with Section 5.1's g, whose
proposed run completes the 10 s; its logged states (q, qd, x_d, xd_d at every
1 ms control step) are the input sequence every method steps through, in
order, in one process:

* ``RealtimeController.step`` (selfmotion.control.realtime), conventional,
  proposed and the limit-keeping methods with a compiled form (``SAFE``:
  safe_qp, the QP with the safe box, safe_wln, safe_proposed, the safety
  layer, on core.qp_dense, sns, and torque_qp, safe_qp with the torque
  (motor-current) rows on the step's torque map): the compiled control step,
  torque (41) out;
* ``TaskSpaceController.step``: the same controller stepped through its Python
  objects (Pinocchio kinematics and dynamics, the resolver's kernel, the
  stage kernels);
* pink's ``solve_ik`` (Pinocchio; FrameTask on the end-effector position,
  orientation cost 0, ConfigurationLimit, daqp) on the same Pinocchio model;
* mink's ``solve_ik`` (MuJoCo; FrameTask on the "ee" site, position only,
  ConfigurationLimit, daqp) on the MuJoCo WAM of selfmotion.mujoco.mjcf.

Each timed call includes what a user's loop would do per step with that
library (pink/mink: update the configuration with q, set the target, solve).
The inputs of every step (t, q, qd, x_d, xd_d) are built before the timing,
as a driver hands them over; each timed call is ``step(*inputs[k])`` between
two ``perf_counter_ns`` reads, and the same call of a function that does
nothing is timed too ("timer floor": the cost of the call and the clock
reads, included in every figure). ``--warmup`` steps are run first and not
timed. Prints median and p99 (us) and each method's median as a multiple of
the real-time proposed step, and pink's and mink's median as a multiple of
each real-time step of ``SAFE`` (issue 22's target: >= 6).

    python benchmarks/bench_peers.py [--steps 5000] [--warmup 500] [--json FILE]
                                     [--task position|pose]

``--task pose``: the pose task (docs/tasks.md) instead: the states of a
``proposed_sec51`` run on the WAM pose scenario ``pose_path`` of seed 0
(index 1, t_final = steps x 1 ms, on the Python loop), x_d = (p, quaternion
w-x-y-z), xd_d = (v, w); the real-time step with ``task="pose"``, the Python
controller, pink's FrameTask and mink's with position and orientation cost 1
and the full SE3 target. (mink's "ee" site is the MJCF's; its orientation
target is the Pinocchio frame's quaternion as given, the same cost per solve.)

Needs the peers extra: pip install 'selfmotion[peers]'.
"""

from __future__ import annotations

import argparse
import gc
import json
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from selfmotion.control.build import build_controller
from selfmotion.methods.options import ControllerOptions
from selfmotion.scenarios.paper import Scenario, paper_scenario
from selfmotion.sim.run import run_scenario

# The limit-keeping methods with a compiled form (issue 22's target: pink and mink >= 6x).
SAFE = ("safe_qp", "safe_wln", "safe_proposed", "sns", "torque_qp")


def _scenario(task: str) -> Scenario:
    if task == "position":
        return paper_scenario()
    from selfmotion.robot.wam import wam7
    from selfmotion.scenarios.generate import POSE_FAMILIES, GeneratorSettings, generate_scenario

    return generate_scenario(wam7(), 0, 1, GeneratorSettings(families=POSE_FAMILIES, t_final=10.0))


def _states(steps: int, task: str = "position") -> tuple[np.ndarray, ...]:
    scenario = _scenario(task)
    run = run_scenario(scenario, "proposed", "dynamic", ControllerOptions(projection="sec51"))
    log = run.log
    if log.t.size < steps:
        raise SystemExit(f"the paper run has only {log.t.size} steps")
    xs, xds = [], []
    for t in log.t[:steps]:
        x_d, xd_d = scenario.trajectory(float(t))
        xs.append(x_d)
        xds.append(xd_d)
    return (
        np.ascontiguousarray(log.t[:steps]),
        np.ascontiguousarray(log.q[:steps]),
        np.ascontiguousarray(log.qd[:steps]),
        np.ascontiguousarray(xs, dtype=float),
        np.ascontiguousarray(xds, dtype=float),
    )


Inputs = list[tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


def _time(step: Callable[..., Any], inputs: Inputs, warmup: int) -> np.ndarray:
    steps = len(inputs)
    for k in range(warmup):
        step(*inputs[k % steps])
    out = np.empty(steps)
    clock = time.perf_counter_ns
    gc.disable()
    try:
        for k in range(steps):
            a = inputs[k]
            t0 = clock()
            step(*a)
            out[k] = clock() - t0
    finally:
        gc.enable()
    return out / 1e3


def _nothing(t: float, q: np.ndarray, qd: np.ndarray, x: np.ndarray, xd: np.ndarray) -> None:
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--warmup", type=int, default=500)
    parser.add_argument("--json", default=None, help="also write the figures to this file")
    parser.add_argument("--task", choices=("position", "pose"), default="position")
    args = parser.parse_args()
    steps = args.steps
    pose = args.task == "pose"
    ts, qs, qds, xs, xds = _states(steps, args.task)
    inputs: Inputs = [(float(ts[k]), qs[k], qds[k], xs[k], xds[k]) for k in range(steps)]
    scenario = _scenario(args.task)
    dt = scenario.dt
    results: dict[str, np.ndarray] = {}
    results["timer floor (a call that does nothing)"] = _time(_nothing, inputs, args.warmup)

    from selfmotion.control.realtime import RealtimeController

    for name in ("conventional", "proposed_sec51", *SAFE):
        rc = RealtimeController(scenario, name)
        rc.reset(scenario.q0)
        results[f"realtime {name}"] = _time(rc.step, inputs, args.warmup)

    ctrl = build_controller(scenario, "proposed_sec51")
    ctrl.reset()
    results["TaskSpaceController proposed_sec51"] = _time(
        lambda t, q, qd, x, xd: ctrl.step(t, q, qd, x, xd, dt), inputs, args.warmup
    )

    import pink
    import pinocchio as pin
    from pink.limits import ConfigurationLimit as PinkLimit
    from pink.tasks import FrameTask as PinkTask

    robot = scenario.robot
    pconf = pink.Configuration(robot.model, robot.model.createData(), qs[0].copy())
    ptask = PinkTask(robot.ee_frame, position_cost=1.0, orientation_cost=1.0 if pose else 0.0)
    plimit = PinkLimit(robot.model)
    target = pin.SE3.Identity()

    def pink_step(t: float, q: np.ndarray, qd: np.ndarray, x: np.ndarray, xd: np.ndarray) -> Any:
        pconf.update(q)
        target.translation = x[:3]
        if pose:
            target.rotation = pin.Quaternion(x[3], x[4], x[5], x[6]).toRotationMatrix()
        ptask.set_target(target)
        return pink.solve_ik(pconf, [ptask], dt, solver="daqp", limits=[plimit])

    results["pink solve_ik"] = _time(pink_step, inputs, args.warmup)

    import mink

    from selfmotion.mujoco.mjcf import build_wam7_model

    mj_model = build_wam7_model()
    mconf = mink.Configuration(mj_model)
    mtask = mink.FrameTask("ee", "site", position_cost=1.0, orientation_cost=1.0 if pose else 0.0)
    mlimit = mink.ConfigurationLimit(mj_model)
    nq = mj_model.nq
    qfull = np.zeros(nq)

    def mink_step(t: float, q: np.ndarray, qd: np.ndarray, x: np.ndarray, xd: np.ndarray) -> Any:
        qfull[:7] = q
        mconf.update(qfull)
        if pose:  # mink's SE3 is (qw, qx, qy, qz, x, y, z)
            mtask.set_target(mink.SE3(np.concatenate([x[3:], x[:3]])))
        else:
            mtask.set_target(mink.SE3.from_translation(x))
        return mink.solve_ik(mconf, [mtask], dt, solver="daqp", limits=[mlimit])

    results["mink solve_ik"] = _time(mink_step, inputs, args.warmup)

    ref = float(np.median(results["realtime proposed_sec51"]))
    where = "WAM pose scenario pose_path 1" if pose else "paper scenario (sec51)"
    print(f"{steps} steps after {args.warmup} warm-up steps, {where}, one process")
    print(f"{'method':40s} {'median us':>10s} {'p99 us':>10s} {'x realtime proposed':>20s}")
    table = {}
    for name, us in results.items():
        med = float(np.median(us))
        p99 = float(np.percentile(us, 99))
        table[name] = {"median_us": med, "p99_us": p99, "ratio": med / ref}
        print(f"{name:40s} {med:10.2f} {p99:10.2f} {med / ref:20.1f}")
    for name in SAFE:
        safe = float(np.median(results[f"realtime {name}"]))
        for peer in ("pink solve_ik", "mink solve_ik"):
            ratio = float(np.median(results[peer])) / safe
            table[peer][f"ratio_to_{name}"] = ratio
            print(f"{peer} / realtime {name} (median): {ratio:.1f}x")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(table, f, indent=2)


if __name__ == "__main__":
    main()
