"""Benchmark: core.box_qp.box_qp against daqp through qpsolvers, on the same problems.

The 1,200 random box QPs of tests/baselines/test_box_qp.py (seed 7), plus
the QP resolver's own problems (H = J^T J + 1e-6 I on random WAM
configurations, the resolver's box). Both solvers are warmed up on every
problem first; each problem is then solved ``--repeats`` times by each, in
alternation, and the figures are the median and 99th percentile of the
per-solve times (microseconds, one call from Python each, i.e. including
the call overhead: numba dispatch for box_qp, qpsolvers' checks and
conversion for daqp). Also: box_qp's iteration counts (cold and warm
started), the largest difference from daqp and both KKT residuals.

Usage: python benchmarks/bench_box_qp.py [--repeats N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import qpsolvers

from selfmotion.core.box_qp import box_qp
from selfmotion.core.workspace import workspace
from tests.baselines.test_box_qp import COUNT, MAX_ITER, kkt_residual, random_problem


def resolver_problems(count: int = 300):
    from selfmotion.robot.wam import wam7

    robot = wam7()
    rng = np.random.default_rng(3)
    mid, half = 0.5 * (robot.lower + robot.upper), 0.45 * (robot.upper - robot.lower)
    dt, vmax = 1e-3, 2.0
    out = []
    for _ in range(count):
        q = mid + half * rng.uniform(-1, 1, robot.n)
        jac = robot.kinematics(q).jacobian
        v = rng.normal(size=3)
        h = jac.T @ jac + 1e-6 * np.eye(robot.n)
        f = -jac.T @ (v * dt)
        lb = np.maximum(0.5 * (robot.lower - q), -vmax * dt)
        ub = np.minimum(0.5 * (robot.upper - q), vmax * dt)
        out.append((h, f, lb, ub))
    return out


def run(problems, repeats: int, label: str) -> None:
    ws = workspace(10, 0)
    cold, warm = [], []
    for h, f, lb, ub in problems:  # warm-up and answers
        n = f.size
        x, st = np.zeros(n), np.zeros(n)
        _, it = box_qp(h, f, lb, ub, x, st, False, ws, MAX_ITER)
        cold.append(it)
        st2 = st.copy()
        _, it2 = box_qp(h, f, lb, ub, np.zeros(n), st2, True, ws, MAX_ITER)
        warm.append(it2)
        qpsolvers.solve_qp(h, f, lb=lb, ub=ub, solver="daqp")
    t_box, t_daqp = [], []
    diff = kkt_box = kkt_daqp = 0.0
    for h, f, lb, ub in problems:
        n = f.size
        x, st = np.zeros(n), np.zeros(n)
        for _ in range(repeats):
            t0 = time.perf_counter()
            box_qp(h, f, lb, ub, x, st, False, ws, MAX_ITER)
            t1 = time.perf_counter()
            xd = qpsolvers.solve_qp(h, f, lb=lb, ub=ub, solver="daqp")
            t2 = time.perf_counter()
            t_box.append(t1 - t0)
            t_daqp.append(t2 - t1)
        diff = max(diff, float(np.max(np.abs(x - xd)) / max(1.0, np.max(np.abs(xd)))))
        kkt_box = max(kkt_box, kkt_residual(h, f, lb, ub, x))
        kkt_daqp = max(kkt_daqp, kkt_residual(h, f, lb, ub, xd))
    tb, td = 1e6 * np.array(t_box), 1e6 * np.array(t_daqp)
    print(f"{label}: {len(problems)} problems x {repeats}")
    print(
        f"  iterations cold: median {np.median(cold):.0f}, p99 {np.percentile(cold, 99):.0f}, "
        f"max {max(cold)}; warm-started from the solution's active set: max {max(warm)}"
    )
    print(
        f"  time per solve (us): box_qp median {np.median(tb):.2f} p99 {np.percentile(tb, 99):.2f}"
        f" | daqp via qpsolvers median {np.median(td):.2f} p99 {np.percentile(td, 99):.2f}"
    )
    print(f"  max |x - x_daqp| / max(1, |x_daqp|): {diff:.2e}")
    print(f"  KKT residual (scaled): box_qp {kkt_box:.2e}, daqp {kkt_daqp:.2e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    rng = np.random.default_rng(7)
    run([random_problem(rng, k) for k in range(COUNT)], args.repeats, "random box QPs")
    run(resolver_problems(), args.repeats, "QP resolver problems (WAM, H = J^T J + 1e-6 I)")


if __name__ == "__main__":
    main()
