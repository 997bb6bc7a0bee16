"""Benchmark: microseconds per call of kernels.apf_resolve (old) and resolve_apf (new).

States: ``--states`` random WAM configurations inside the inner 90 % of the
joint ranges, with the paper's subtasks (7 joint limits + manipulability),
random qd and task velocity; the calls cycle through them, carrying W from
call to call as a control loop does. Controllers: conventional (W = I) and
proposed (fuzzy W, paper z*, exact centroid), eq45, one pass; ``--extra``
adds the grid centroid (401 points), Gaussian sets and 2 passes.

* compiled: a numba loop makes the calls; each call is timed inside the loop
  with clock_gettime(CLOCK_MONOTONIC) through ctypes (its own cost, printed
  as "timer", is included in every figure);
* "new" is resolve_apf with BLAS products (what ApfResolver runs, bit for
  bit the old kernel), "loops" with p[7] = PRODUCTS_LOOPS (core.pinv and core.matvec loops);
* python: each call is made from Python and timed with perf_counter_ns
  (numba's argument unboxing included). The old kernel is called as
  ApfResolver called it (auxiliary_signals, then apf_resolve with the
  engine's 13-array tuple).

Both after ``--warmup`` calls. Median and p99 per call, and old / new.

Usage: python benchmarks/bench_apf_kernel.py [--calls N] [--states K] [--extra]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from nsclock import now
from selfmotion.core.workspace import workspace
from selfmotion.fuzzy import PAPER_Z, FuzzyWeights, gaussian_family
from selfmotion.methods.apf import ApfResolver, ApfSettings
from selfmotion.methods.apf_kernel import PRODUCTS_LOOPS, resolve_apf
from selfmotion.methods.weights import IdentityWeights
from selfmotion.robot.wam import wam7
from selfmotion.subtasks import apf
from selfmotion.subtasks.base import evaluate_subtasks
from selfmotion.subtasks.joint_limits import JointLimitSubtask
from selfmotion.subtasks.manipulability import ManipulabilitySubtask

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the old kernels live in tests/
from tests import reference_kernels


@njit
def _timer_cost(calls: int, buf: np.ndarray, out: np.ndarray) -> None:
    for k in range(calls):
        t0 = now(buf)
        out[k] = now(buf) - t0


@njit
def _loop_old(
    calls: int, jac: Any, beta: Any, grad: Any, qd: Any, v: Any, ks: float, transpose: bool,
    iterations: int, scale: float, fuzzy: Any, adaptive: bool, buf: Any, out: Any,
) -> float:  # fmt: skip
    n = qd.shape[1]
    w_prev = np.ones(n)
    check = 0.0
    for k in range(calls):
        s = k % jac.shape[0]
        t0 = now(buf)
        y = apf.auxiliary_signals_compiled(beta[s], ks)
        qd_ref, w, e_n, status = reference_kernels.apf_resolve(
            jac[s], grad[s], y, qd[s], v[s], ks, transpose, w_prev, iterations, scale,
            fuzzy, adaptive,
        )  # fmt: skip
        if status == 0:
            w_prev = w
        out[k] = now(buf) - t0
        check += qd_ref[0] + e_n[1]
    return check


@njit
def _loop_new(
    calls: int, p: Any, mem: Any, ws: Any, q: Any, jac: Any, axes: Any, beta: Any, grad: Any,
    qd: Any, v: Any, qd_ref: Any, w: Any, e_n: Any, buf: Any, out: Any,
) -> float:  # fmt: skip
    check = 0.0
    for k in range(calls):
        s = k % jac.shape[0]
        t0 = now(buf)
        resolve_apf(
            p, mem, ws, q[s], qd[s], jac[s], axes[s], beta[s], grad[s], v[s], 1e-3,
            qd_ref, w, e_n,
        )  # fmt: skip
        out[k] = now(buf) - t0
        check += qd_ref[0] + e_n[1]
    return check


def _states(count: int, seed: int) -> dict[str, np.ndarray]:
    robot = wam7()
    rng = np.random.default_rng(seed)
    subtasks = [JointLimitSubtask(robot.lower, robot.upper), ManipulabilitySubtask()]
    mid, half = 0.5 * (robot.lower + robot.upper), 0.45 * (robot.upper - robot.lower)
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("q", "jac", "axes", "beta", "grad")}
    for q in mid + half * rng.uniform(-1.0, 1.0, size=(count, robot.n)):
        kin = robot.kinematics(q)
        sub = evaluate_subtasks(subtasks, q, kin)
        for key, val in (("q", q), ("jac", kin.jacobian), ("axes", kin.axes),
                         ("beta", sub.beta), ("grad", sub.gradient)):  # fmt: skip
            cols[key].append(np.asarray(val, dtype=float))
    out = {k: np.ascontiguousarray(np.stack(v)) for k, v in cols.items()}
    out["qd"] = rng.normal(scale=0.5, size=(count, robot.n))
    out["v"] = rng.normal(scale=0.2, size=(count, 3))
    return out


def _stats(ns: np.ndarray) -> tuple[float, float]:
    us = ns / 1000.0
    return float(np.median(us)), float(np.percentile(us, 99))


def bench(name: str, resolver: ApfResolver, st: dict[str, np.ndarray], calls: int,
          warmup: int) -> None:  # fmt: skip
    s = resolver.settings
    weights = resolver.weights
    adaptive = bool(weights.adaptive)
    fuzzy = (weights.engine if adaptive else FuzzyWeights().engine).arrays  # type: ignore[attr-defined]
    scale = float(getattr(weights, "input_scale", 1.0))
    transpose = s.projection == "eq45"
    n = st["q"].shape[1]
    p = resolver.kernel_spec(n).params
    mem = np.zeros(n + 1)
    ws = workspace(n, st["beta"].shape[1])
    qd_ref, w, e_n = np.empty(n), np.empty(n), np.empty(n)
    buf = np.zeros(2, dtype=np.int64)
    out = np.empty(calls, dtype=np.int64)
    old_args = (st["jac"], st["beta"], st["grad"], st["qd"], st["v"], s.ks, transpose,
                s.w_iterations, scale, fuzzy, adaptive, buf)  # fmt: skip
    new_args = (p, mem, ws, st["q"], st["jac"], st["axes"], st["beta"], st["grad"], st["qd"],
                st["v"], qd_ref, w, e_n, buf)  # fmt: skip
    rows = {}
    _loop_old(warmup, *old_args, out)
    _loop_old(calls, *old_args, out)
    rows["compiled old"] = _stats(out)
    _loop_new(warmup, *new_args, out)
    _loop_new(calls, *new_args, out)
    rows["compiled new"] = _stats(out)
    p_loops = resolver.kernel_spec(n, PRODUCTS_LOOPS).params
    loop_args = (p_loops, *new_args[1:])
    _loop_new(warmup, *loop_args, out)
    _loop_new(calls, *loop_args, out)
    rows["compiled loops"] = _stats(out)

    # from Python
    k_states = st["q"].shape[0]
    times = np.empty(calls, dtype=np.int64)
    w_prev = np.ones(n)
    for k in range(warmup + calls):
        i = k % k_states
        t0 = time.perf_counter_ns()
        y = apf.auxiliary_signals_compiled(st["beta"][i], s.ks)
        _, w_new, _, status = reference_kernels.apf_resolve(
            st["jac"][i], st["grad"][i], y, st["qd"][i], st["v"][i], s.ks, transpose, w_prev,
            s.w_iterations, scale, fuzzy, adaptive,
        )  # fmt: skip
        t1 = time.perf_counter_ns()
        if status == 0:
            w_prev = w_new
        if k >= warmup:
            times[k - warmup] = t1 - t0
    rows["python old"] = _stats(times)
    mem[:] = 0.0
    q, jac, axes, beta, grad, qd, v = (st[k] for k in ("q", "jac", "axes", "beta", "grad", "qd",
                                                       "v"))  # fmt: skip
    for k in range(warmup + calls):
        i = k % k_states
        t0 = time.perf_counter_ns()
        resolve_apf(p, mem, ws, q[i], qd[i], jac[i], axes[i], beta[i], grad[i], v[i], 1e-3,
                    qd_ref, w, e_n)  # fmt: skip
        t1 = time.perf_counter_ns()
        if k >= warmup:
            times[k - warmup] = t1 - t0
    rows["python new"] = _stats(times)
    mem[:] = 0.0
    for k in range(warmup + calls):
        i = k % k_states
        t0 = time.perf_counter_ns()
        resolve_apf(p_loops, mem, ws, q[i], qd[i], jac[i], axes[i], beta[i], grad[i], v[i],
                    1e-3, qd_ref, w, e_n)  # fmt: skip
        t1 = time.perf_counter_ns()
        if k >= warmup:
            times[k - warmup] = t1 - t0
    rows["python loops"] = _stats(times)
    for where in ("compiled", "python"):
        mo, po = rows[f"{where} old"]
        for kind in ("new", "loops"):
            mn, pn = rows[f"{where} {kind}"]
            print(
                f"{name:<18} {where:<8} old median {mo:7.3f} p99 {po:7.3f} | {kind:<5} median "
                f"{mn:7.3f} p99 {pn:7.3f} us | old/{kind} {mo / mn:5.2f} (p99 {po / pn:5.2f})"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20_000)
    ap.add_argument("--warmup", type=int, default=2_000)
    ap.add_argument("--states", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--extra", action="store_true")
    args = ap.parse_args()
    st = _states(args.states, args.seed)
    buf = np.zeros(2, dtype=np.int64)
    out = np.empty(args.calls, dtype=np.int64)
    _timer_cost(args.calls, buf, out)
    _timer_cost(args.calls, buf, out)
    print(f"timer (clock_gettime pair): median {np.median(out):.0f} ns, included below")
    print("load average at start: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    cases = [
        ("conventional", ApfResolver(ApfSettings(), IdentityWeights())),
        ("proposed", ApfResolver(ApfSettings(), FuzzyWeights(PAPER_Z))),
    ]
    if args.extra:
        one = ApfSettings()
        cases += [
            ("proposed grid401", ApfResolver(one, FuzzyWeights(PAPER_Z, grid_points=401))),
            ("proposed gaussian", ApfResolver(one, FuzzyWeights(PAPER_Z, gaussian_family))),
            ("proposed 2 passes", ApfResolver(ApfSettings(w_iterations=2), FuzzyWeights(PAPER_Z))),
        ]
    for name, resolver in cases:
        bench(name, resolver, st, args.calls, args.warmup)
    print("load average at end: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))


if __name__ == "__main__":
    main()
