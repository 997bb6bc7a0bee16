"""Benchmark: the compiled control step, per stage and whole, timed inside numba.

Scenario: the paper's Section 5 scenario on the WAM, dt = 1 ms. The states
(q, qd, x_d, xd_d) are the rows of one 10 s dynamic run of the same method,
cycled through, so every call sees a realistic, changing state.

* stages (inside numba, each call timed by clock_gettime around it, the
  ~20 ns of the clock pair subtracted): the chain unpack + kinematics, the
  subtask stage, the resolver, and the inverse dynamics + torque law, on
  buffers of their own (so the figures do not depend on how control_step
  carves its scratch);
* step: ``control_step`` and ``checked_control_step`` inside numba, and
  ``RealtimeController.step`` from Python;
* run: ``run_scenario(paper_scenario(), kind, "dynamic", options).wall_time``
  (the compiled loop: step, log row, plant substeps, safety check).

Each timing follows a warm-up; median and p99 over ``--calls`` calls
(default 50,000; p10 too, which a shared machine's load disturbs
least), the run wall time as best and median of ``--runs`` runs.

Usage: python benchmarks/bench_compiled_step.py [--calls N] [--runs N]
       [--methods proposed_sec51,conventional,...]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any

import numpy as np
from numba import literally, njit

from nsclock import clock_cost, now
from selfmotion.control import pack as P
from selfmotion.control.dispatch import resolve_stage
from selfmotion.control.realtime import RealtimeController
from selfmotion.control.realtime_step import checked_control_step
from selfmotion.control.stages import hold_stage, torque_stage
from selfmotion.control.step import control_step, subtasks_stage, unpack_chain
from selfmotion.robot import chain_dynamics as cd
from selfmotion.robot import chain_kinematics as ck
from selfmotion.scenarios.paper import paper_scenario
from selfmotion.sim.run import run_scenario

STAGES = ("kinematics", "subtasks", "resolver", "dynamics", "control_step", "checked_step")


@njit
def _time_stages(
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
    """ns[s, c]: nanoseconds of stage s (STAGES order) in call c; ``spec`` the real-time
    step's (control.dispatch), which names the method's kernel."""
    literally(spec)
    n = ip[P.I_N]
    nb = ip[P.I_NB]
    ts = np.zeros(2, np.int64)
    x = np.empty(3)
    jac = np.empty((3, n))
    axes = np.empty((3, n))
    beta = np.empty(nb)
    grad = np.empty((nb, n))
    v = np.empty(3)
    qd_ref = np.empty(n)
    w = np.empty(n)
    e_n = np.empty(n)
    qd_cmd = np.empty(n)
    qdd_ref = np.empty(n)
    y_phi = np.empty(n)
    tau = np.empty(n)
    e = np.empty(3)
    cws = np.empty(ck.chain_workspace_size(n))
    hold = np.zeros(n + 1)
    smem = np.zeros(mem.size)
    rows = qs.shape[0]
    alpha = fp[ip[P.I_ALPHA] : ip[P.I_ALPHA] + 3]
    p = fp[ip[P.I_P_OFF] : ip[P.I_P_OFF] + ip[P.I_P_LEN]]
    fo = ip[P.I_FRICTION]
    go = ip[P.I_GAIN]
    for c in range(calls):
        k = c % rows
        q = qs[k]
        qd = qds[k]
        t0 = now(ts)
        chain = unpack_chain(fp, ip[P.I_CHAIN], ip[P.I_EE_JOINT], n)
        ck.chain_kinematics_into(chain, q, x, jac, axes, cws)
        t1 = now(ts)
        for r in range(3):
            e[r] = xs_d[k, r] - x[r]
            v[r] = xds_d[k, r] + alpha[r] * e[r]
        t2 = now(ts)
        subtasks_stage(spec, fp, ip, q, jac, axes, beta, grad, ws, cws)
        t3 = now(ts)
        code = resolve_stage(
            spec, 0, p, smem[n + 1 :], ws, q, qd, jac, axes, beta, grad, v, dt,
            qd_ref, w, e_n,
        )  # fmt: skip
        t4 = now(ts)
        hold_stage(qd_ref, code == 0, hold, dt, ip[P.I_MIDPOINT] != 0, qd_cmd, qdd_ref)
        t5 = now(ts)
        cd.chain_inverse_dynamics_from_frames(chain, qd, qd_cmd, qdd_ref, y_phi, cws)
        torque_stage(
            y_phi, fp[fo : fo + n], fp[fo + n : fo + 2 * n], fp[go : go + n], qd_cmd, qd, jac,
            e, tau,
        )  # fmt: skip
        t6 = now(ts)
        control_step(spec, fp, ip, mem, ws, out, q, qd, xs_d[k], xds_d[k], dt, True)
        t7 = now(ts)
        checked_control_step(spec, fp, ip, mem, ws, out, q, qd, xs_d[k], xds_d[k], dt, True)
        t8 = now(ts)
        ns[0, c] = t1 - t0
        ns[1, c] = t3 - t2
        ns[2, c] = t4 - t3
        ns[3, c] = t6 - t5
        ns[4, c] = t7 - t6
        ns[5, c] = t8 - t7


def _stats(us: np.ndarray) -> dict[str, float]:
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "p10_us": float(np.percentile(us, 10)),  # robust to load on a shared machine
    }


def bench_method(method: str, calls: int, runs: int) -> dict[str, Any]:
    scenario = paper_scenario()
    rt = RealtimeController(scenario, method, "dynamic")
    result = run_scenario(scenario, method, "dynamic")
    log = result.log
    qs = np.ascontiguousarray(log.q)
    qds = np.ascontiguousarray(log.qd)
    xs_d = np.ascontiguousarray(log.x_d)
    xds_d = np.ascontiguousarray([scenario.trajectory(float(t))[1] for t in log.t])
    ns = np.zeros((len(STAGES), calls))
    args = (rt.spec, rt._fp, rt._ip, rt._mem, rt._ws, rt._out, qs, qds, xs_d, xds_d, rt.dt)
    _time_stages(*args, min(calls, 2000), ns)  # compile and warm up
    _time_stages(*args, calls, ns)
    clock = clock_cost(np.zeros(2, np.int64), 10000)
    row: dict[str, Any] = {"method": method, "calls": calls, "clock_ns": clock}
    for s, name in enumerate(STAGES):
        row[name] = _stats((ns[s] - clock) / 1e3)
    # from Python, through the real-time API
    rt.reset()
    py = np.empty(calls)
    rows = qs.shape[0]
    for c in range(calls + 2000):
        k = c % rows
        t0 = time.perf_counter()
        rt.step(0.0, qs[k], qds[k], xs_d[k], xds_d[k])
        if c >= 2000:
            py[c - 2000] = time.perf_counter() - t0
    row["realtime_step_python"] = _stats(py * 1e6)
    walls = []
    for _ in range(runs):
        walls.append(run_scenario(scenario, method, "dynamic").wall_time)
    row["run_10s_wall_s"] = {"best": min(walls), "median": statistics.median(walls)}
    row["run_status"] = str(result.status)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=50_000)
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--methods", default="proposed_sec51,conventional")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON too")
    args = parser.parse_args()
    rows = [bench_method(m, args.calls, args.runs) for m in args.methods.split(",")]
    if args.json:
        print(json.dumps(rows, indent=2))
    for r in rows:
        print(f"{r['method']}  ({r['calls']} calls, clock pair {r['clock_ns']:.0f} ns subtracted)")
        for name in (*STAGES, "realtime_step_python"):
            s = r[name]
            print(
                f"  {name:22s} median {s['median_us']:7.3f} us   p99 {s['p99_us']:7.3f} us"
                f"   p10 {s['p10_us']:7.3f} us"
            )
        w = r["run_10s_wall_s"]
        print(
            f"  10 s dynamic run       best {w['best']:.4f} s   median {w['median']:.4f} s"
            f"   ({r['run_status']})"
        )


if __name__ == "__main__":
    main()
