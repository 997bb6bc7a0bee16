"""Which scenarios the lookahead's centred-rollout stage touches, and their runs.

    python benchmarks/lookahead_recheck.py --robot panda --seed 0 --t-final 4 \
        --old docs/results/issue10/bench_panda_s0_4s/runs.csv.gz

The global plan's extra stage (LookaheadSettings.centring, docs/baselines.md)
runs only when the first stage's plan leaves the path; on every other scenario
the lookahead's code path, and so its run, is unchanged. This solves the global
plan of every scenario, lists those where the stage ran, re-runs lookahead on
them in the benchmark's dynamic loop (selfmotion.bench.single_run.run_single) and
prints old and new outcome side by side.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import time
from pathlib import Path

from selfmotion.bench.robots import load_robot
from selfmotion.bench.single_run import run_single
from selfmotion.control.build import build_controller
from selfmotion.methods.lookahead import LookaheadResolver
from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario


def _old(path: Path | None) -> dict[str, dict[str, str]]:
    if path is None:
        return {}
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt") as f:
        return {r["scenario"]: r for r in csv.DictReader(f) if r["controller"] == "lookahead"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="wam")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scenarios", type=int, default=200)
    ap.add_argument("--t-final", type=float, default=4.0)
    ap.add_argument("--old", type=Path, default=None, help="an earlier runs.csv(.gz)")
    args = ap.parse_args()
    robot = load_robot(args.robot)
    gen = GeneratorSettings(t_final=args.t_final)
    old = _old(args.old)
    t0 = time.perf_counter()
    touched = []
    for i in range(args.scenarios):
        sc = generate_scenario(robot, args.seed, i, gen)
        r = build_controller(sc, "lookahead").resolver
        assert isinstance(r, LookaheadResolver)
        r.solve_global(0.0, sc.q0, sc.qd0)
        if r.global_centred:
            touched.append(sc)
    print(f"{args.robot} seed {args.seed}: the centred stage ran on {len(touched)} of "
          f"{args.scenarios} scenarios ({time.perf_counter() - t0:.0f} s)")
    print("| scenario | old: success / final error (m) / stop "
          "| new: success / final error (m) / stop |")
    print("|---|---|---|")
    for sc in touched:
        row = run_single(sc, "lookahead", "dynamic", 0.01, "auto").row()
        o = old.get(sc.name)
        before = (f"{o['success']} / {float(o['final_error']):.4f} / {o['stop_reason'] or '-'}"
                  if o else "?")
        after = f"{row['success']} / {row['final_error']:.4f} / {row['stop_reason'] or '-'}"
        print(f"| {sc.name} | {before} | {after} |", flush=True)
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
