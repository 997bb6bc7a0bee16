"""Benchmark: the chain kernels a control step needs, old (allocating) against new.

On the WAM, at random states (a pool cycled through so the inputs change
from call to call), per call:

* old: ``chain_kinematics`` + ``chain_dynamics`` (x, J, axes, full M, Vm, G);
* new: ``chain_kinematics_into`` (one forward pass, frames left in ws), then
  ``chain_inverse_dynamics_from_frames`` (M qdd_r + Vm qd_r + G, the torque
  law's model terms), ``chain_mass_from_frames`` and ``chain_bias_from_frames``
  (the plant's first substep at the same q); also each new kernel alone.

Timed two ways, each after a warm-up: from inside a compiled loop (every
call bracketed by clock_gettime(CLOCK_MONOTONIC) through ctypes, whose own
cost is measured and printed, not subtracted), and from Python
(time.perf_counter around the Python-level calls, so it includes numba's
call-boundary cost). Prints median and p99 in microseconds and the old/new
ratio of the medians. The machine is shared, so each figure is measured
``--repeats`` times and the repeat with the lowest median is reported (the
load average is printed with it).

Usage: python benchmarks/bench_chain.py [--calls N] [--repeats R]
       (N >= 20000, R = 3 by default)

Measured 2026-12-16 (2-core Xeon VM shared with other jobs, load ~3.9,
--repeats 5), compiled loop, median / p99 us: old 3.34 / 4.84, new (all
four) 1.60 / 1.75, ratio 2.09; kinematics_into 0.54, inverse dynamics,
mass, bias from the frames 0.45, 0.26, 0.39. From Python: old 7.98, new
6.44 (four calls, mostly numba's argument unboxing).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from nsclock import now
from selfmotion.robot.chain import SerialChain
from selfmotion.robot.chain_dynamics import (
    chain_bias_from_frames,
    chain_bias_into,
    chain_inverse_dynamics_from_frames,
    chain_inverse_dynamics_into,
    chain_mass_from_frames,
    chain_mass_into,
)
from selfmotion.robot.chain_kinematics import chain_kinematics_into, chain_workspace_size
from selfmotion.robot.chain_reference import chain_dynamics, chain_kinematics
from selfmotion.robot.wam import wam7

POOL = 64  # distinct states cycled through


@njit
def _timer_only(ts: np.ndarray, out: np.ndarray) -> None:
    for k in range(out.size):
        t0 = now(ts)
        t1 = now(ts)
        out[k] = t1 - t0


@njit
def _old(chain: Any, qs: np.ndarray, qds: np.ndarray, ts: np.ndarray, out: np.ndarray) -> float:
    sink = 0.0
    for k in range(out.size):
        p = k % qs.shape[0]
        t0 = now(ts)
        x, jac, axes = chain_kinematics(chain, qs[p])
        big_m, big_c, grav = chain_dynamics(chain, qs[p], qds[p])
        t1 = now(ts)
        out[k] = t1 - t0
        sink += x[0] + jac[0, 0] + axes[0, 0] + big_m[0, 0] + big_c[0, 0] + grav[0]
    return sink


@njit
def _new(
    chain: Any,
    qs: np.ndarray,
    qds: np.ndarray,
    qrs: np.ndarray,
    qas: np.ndarray,
    bufs: tuple[np.ndarray, ...],
    which: int,
    ts: np.ndarray,
    out: np.ndarray,
) -> float:
    """which: 0 all four (one forward pass), 1 kinematics_into, 2 inverse_dynamics_into,
    3 mass_into, 4 bias_into (each with its own forward pass), 5 inverse_dynamics, 6 mass,
    7 bias from the frames left in ws (set up before the loop at qs[0])."""
    x, jac, axes, tau, bias, mass, ws = bufs
    sink = 0.0
    for k in range(out.size):
        p = k % qs.shape[0]
        t0 = now(ts)
        if which == 0:
            chain_kinematics_into(chain, qs[p], x, jac, axes, ws)
            chain_inverse_dynamics_from_frames(chain, qds[p], qrs[p], qas[p], tau, ws)
            chain_mass_from_frames(chain, mass, ws)
            chain_bias_from_frames(chain, qds[p], bias, ws)
        elif which == 1:
            chain_kinematics_into(chain, qs[p], x, jac, axes, ws)
        elif which == 2:
            chain_inverse_dynamics_into(chain, qs[p], qds[p], qrs[p], qas[p], tau, ws)
        elif which == 3:
            chain_mass_into(chain, qs[p], mass, ws)
        elif which == 4:
            chain_bias_into(chain, qs[p], qds[p], bias, ws)
        elif which == 5:
            chain_inverse_dynamics_from_frames(chain, qds[p], qrs[p], qas[p], tau, ws)
        elif which == 6:
            chain_mass_from_frames(chain, mass, ws)
        else:
            chain_bias_from_frames(chain, qds[p], bias, ws)
        t1 = now(ts)
        out[k] = t1 - t0
        sink += x[0] + jac[0, 0] + tau[0] + bias[0] + mass[0, 0]
    return sink


def _stats(ns: np.ndarray) -> tuple[float, float]:
    return float(np.median(ns)) / 1e3, float(np.percentile(ns, 99)) / 1e3


def _python_times(call: Callable[[int], Any], calls: int) -> np.ndarray:
    out = np.empty(calls)
    for k in range(calls):
        t0 = time.perf_counter()
        call(k % POOL)
        out[k] = time.perf_counter() - t0
    return out * 1e9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    calls = max(args.calls, 20_000)
    repeats = max(args.repeats, 1)

    robot = wam7()
    chain = SerialChain.from_model(robot).arrays
    n = robot.n
    rng = np.random.default_rng(7)
    mid, half = 0.5 * (robot.lower + robot.upper), 0.45 * (robot.upper - robot.lower)
    qs = mid + half * rng.uniform(-1.0, 1.0, size=(POOL, n))
    qds = rng.normal(scale=1.0, size=(POOL, n))
    qrs = rng.normal(scale=1.0, size=(POOL, n))
    qas = rng.normal(scale=3.0, size=(POOL, n))
    bufs = (
        np.empty(3),
        np.empty((3, n)),
        np.empty((3, n)),
        np.empty(n),
        np.empty(n),
        np.empty((n, n)),
        np.zeros(chain_workspace_size(n)),
    )
    ts = np.zeros(2, dtype=np.int64)
    out = np.empty(calls, dtype=np.int64)

    def compiled(run: Callable[[], Any]) -> tuple[float, float]:
        run()  # warm-up (compiles on the first call)
        best = (float("inf"), float("inf"))
        for _ in range(repeats):
            run()
            best = min(best, _stats(out))
        return best

    rows: list[tuple[str, tuple[float, float]]] = []
    timer = compiled(lambda: _timer_only(ts, out))
    old_c = compiled(lambda: _old(chain, qs, qds, ts, out))
    new_c = compiled(lambda: _new(chain, qs, qds, qrs, qas, bufs, 0, ts, out))
    rows.append(("old kinematics + dynamics", old_c))
    rows.append(("new kin + inv.dyn + mass + bias", new_c))
    labels = [
        "  kinematics_into",
        "  inverse_dynamics_into",
        "  mass_into",
        "  bias_into",
        "  inverse_dynamics_from_frames",
        "  mass_from_frames",
        "  bias_from_frames",
    ]
    for which, label in enumerate(labels, start=1):
        rows.append(
            (label, compiled(lambda w=which: _new(chain, qs, qds, qrs, qas, bufs, w, ts, out)))
        )

    x, jac, axes, tau, bias, mass, ws = bufs

    def py_old(p: int) -> None:
        chain_kinematics(chain, qs[p])
        chain_dynamics(chain, qs[p], qds[p])

    def py_new(p: int) -> None:
        chain_kinematics_into(chain, qs[p], x, jac, axes, ws)
        chain_inverse_dynamics_from_frames(chain, qds[p], qrs[p], qas[p], tau, ws)
        chain_mass_from_frames(chain, mass, ws)
        chain_bias_from_frames(chain, qds[p], bias, ws)

    _python_times(py_old, 2000)
    _python_times(py_new, 2000)
    old_p = min(_stats(_python_times(py_old, calls)) for _ in range(repeats))
    new_p = min(_stats(_python_times(py_new, calls)) for _ in range(repeats))

    print(
        f"WAM (n = {n}), {calls} calls per figure, after a warm-up, best median of {repeats}"
        f" repeats; microseconds per call; load average {os.getloadavg()[0]:.2f}"
    )
    print(f"timer (clock_gettime pair) alone: median {timer[0]:.3f}, p99 {timer[1]:.3f}")
    print(f"{'compiled loop':34s} {'median':>8s} {'p99':>8s}")
    for label, (med, p99) in rows:
        print(f"{label:34s} {med:8.3f} {p99:8.3f}")
    print(f"ratio old / new (median): {old_c[0] / new_c[0]:.2f}, (p99): {old_c[1] / new_c[1]:.2f}")
    print(f"{'from Python':34s} {'median':>8s} {'p99':>8s}")
    print(f"{'old kinematics + dynamics':34s} {old_p[0]:8.3f} {old_p[1]:8.3f}")
    print(f"{'new kin + inv.dyn + mass + bias':34s} {new_p[0]:8.3f} {new_p[1]:8.3f}")
    print(f"ratio old / new (median): {old_p[0] / new_p[0]:.2f}, (p99): {old_p[1] / new_p[1]:.2f}")


if __name__ == "__main__":
    main()
