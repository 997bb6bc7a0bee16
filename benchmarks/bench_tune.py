"""uDEAS vs differential evolution vs CMA-ES at equal evaluation budgets.

    python benchmarks/bench_tune.py functions [--seeds 5]
    flock /tmp/selfmotion-heavy.lock python benchmarks/bench_tune.py controller \
        [--budget 150] [--workers 2] [--projection sec51] [--seed 0] [--controller-seeds 1]

"functions": sphere, Rosenbrock, Rastrigin in 2, 4 and 6 dimensions, several
seeds; prints the median and worst final value and the median number of
evaluations to reach f <= 1e-6 (docs/tuning.md §4). "controller": the tuning
cost of selfmotion.tune.cost on the paper's scenario, one or more seeds, every method
on the same local process pool; prints the best cost each method reached and
the wall time, and writes the traces to --json.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from selfmotion.core.engine_factory import make_engine
from selfmotion.core.validation import FloatArray
from selfmotion.fuzzy.membership import PAPER_Z, Z_LOWER, Z_UPPER
from selfmotion.methods.options import ControllerOptions
from selfmotion.tune.baselines import (
    MethodResult,
    evaluations_to_reach,
    run_cmaes,
    run_de,
    run_udeas,
)
from selfmotion.tune.cost import ControllerCost, CostSpec, ScenarioSource
from selfmotion.tune.functions import problems

TARGET = 1e-6


def _batch(f: Callable[[FloatArray], float]) -> Callable[[Sequence[FloatArray]], list[float]]:
    return lambda xs: [f(x) for x in xs]


def functions(seeds: int, budgets: dict[int, int]) -> None:
    print(f"| function | n | budget | method | median f | worst f | runs with f <= {TARGET:g} "
          "| median evals to f <= 1e-6 |")
    print("|---|---|---|---|---|---|---|---|")
    for n, budget in budgets.items():
        for prob in problems(n):
            lb, ub = prob.bounds()
            for name in ("uDEAS", "DE (scipy)", "CMA-ES (cma)"):
                res: list[MethodResult] = []
                for seed in range(seeds):
                    obj = _batch(prob)
                    if name == "uDEAS":
                        per = 1 + 3 * n * 14
                        r = run_udeas(obj, lb, ub, budget, seed, restarts=max(1, budget // per))
                    elif name == "DE (scipy)":
                        r = run_de(obj, lb, ub, budget, seed)
                    else:
                        r = run_cmaes(obj, lb, ub, budget, seed)
                    res.append(r)
                fs = [r.f for r in res]
                hits = [evaluations_to_reach(r.trace, TARGET) for r in res]
                ok = [h for h in hits if h is not None]
                med_hit = f"{statistics.median(ok):.0f}" if len(ok) * 2 > len(hits) else "-"
                print(f"| {prob.name} | {n} | {budget} | {name} | {statistics.median(fs):.3g} "
                      f"| {max(fs):.3g} | {len(ok)}/{len(hits)} | {med_hit} |")
        sys.stdout.flush()


def controller(
    budget: int,
    workers: int,
    projection: str,
    seeds: list[int],
    out: Path | None,
    methods: list[str],
) -> None:
    """Every method at ``budget`` evaluations of the tuning cost, once per seed.

    uDEAS gets ceil(budget / (1 + 3 n 14)) restarts, enough to spend the budget
    (one restart from m0 = 2 to 16 takes about 230 evaluations in 6-D). The
    best cost after half the budget is read off the same run's best-so-far
    trace.
    """
    spec = CostSpec(source=ScenarioSource(), options=ControllerOptions(projection=projection))  # type: ignore[arg-type]
    fn = ControllerCost(spec)
    n = len(Z_LOWER)
    restarts = -(-budget // (1 + 3 * n * 14))
    report: dict[str, object] = {"budget": budget, "workers": workers, "projection": projection,
                                 "seeds": seeds, "udeas_restarts": restarts}
    finals: dict[str, list[float]] = {m: [] for m in methods}
    halves: dict[str, list[float]] = {m: [] for m in methods}
    with make_engine("local", workers) as engine:
        def obj(xs: Sequence[FloatArray]) -> list[float]:
            return [r.value for r in engine.map(fn, xs)]

        paper = obj([PAPER_Z])[0]
        report["paper_z_cost"] = paper
        print(f"paper z* cost: {paper:.6g}")
        print(f"| method | seed | best after {budget // 2} | best after {budget} | best z "
              "| evaluations | wall time (s) |")
        print("|---|---|---|---|---|---|---|")
        runs: list[dict[str, object]] = []
        for seed in seeds:
            for name in methods:
                t0 = time.perf_counter()
                if name == "uDEAS":
                    r = run_udeas(obj, Z_LOWER, Z_UPPER, budget, seed, restarts=restarts)
                elif name == "DE (scipy)":
                    r = run_de(obj, Z_LOWER, Z_UPPER, budget, seed)
                else:
                    r = run_cmaes(obj, Z_LOWER, Z_UPPER, budget, seed)
                wall = time.perf_counter() - t0
                half = r.trace[min(budget // 2, len(r.trace)) - 1]
                finals[name].append(r.f)
                halves[name].append(half)
                z = ", ".join(f"{v:.4f}" for v in r.x)
                print(f"| {name} | {seed} | {half:.6g} | {r.f:.6g} | [{z}] | {r.evaluations} "
                      f"| {wall:.0f} |")
                sys.stdout.flush()
                runs.append({"method": name, "seed": seed, "f": r.f, "f_half_budget": half,
                             "x": np.asarray(r.x).tolist(), "evaluations": r.evaluations,
                             "wall_time_s": wall, "trace": r.trace})
        report["runs"] = runs
    print(f"\n| method | median after {budget // 2} | median after {budget} | min | max |")
    print("|---|---|---|---|---|")
    for name in methods:
        f = finals[name]
        print(f"| {name} | {statistics.median(halves[name]):.4f} | {statistics.median(f):.4f} "
              f"| {min(f):.4f} | {max(f):.4f} |")
    if out is not None:
        out.write_text(json.dumps(report, indent=1))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("which", choices=["functions", "controller"])
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--budget", type=int, default=150)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--projection", default="sec51", choices=["eq45", "sec51"])
    p.add_argument("--seed", type=int, default=0, help="controller: the first seed")
    p.add_argument("--controller-seeds", type=int, default=1, help="controller: how many seeds")
    p.add_argument("--json", type=Path)
    p.add_argument(
        "--methods", nargs="+", default=["uDEAS", "DE (scipy)", "CMA-ES (cma)"],
        choices=["uDEAS", "DE (scipy)", "CMA-ES (cma)"],
    )
    a = p.parse_args()
    if a.which == "functions":
        functions(a.seeds, {2: 2000, 4: 5000, 6: 10000})
    else:
        seeds = list(range(a.seed, a.seed + a.controller_seeds))
        controller(a.budget, a.workers, a.projection, seeds, a.json, a.methods)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
