"""Bit-for-bit checks of a refactor: full run logs and real-time outputs, frozen and compared.

The golden logs (tests/golden/runs.py) pin documented results to round-off
across machines. This script is the stricter check a refactor that "moves
code unchanged" must pass on one machine: every float of every log row and
every real-time step output equal, before and after.

    python -m tests.golden.bitwise --freeze DIR    # with the code before the change
    python -m tests.golden.bitwise --compare DIR   # with the code after it

Cases: the paper's scenario with both controllers, (45) and Section 5.1,
dynamic and kinematic, on the compiled and the Python loop; WAM scenarios
0-4 (one of each family) and Panda scenario 0 of seed 0, 2 s, every
registered method but the planners (``lookahead``, ``torque_lookahead``: their plans
arrive on the wall clock) on the loop the benchmark takes
("auto"); the obstacle example scene with four methods; and the real-time
step of every compiled method on a recorded state sequence. The data stay
outside the repository: bits depend on the machine's libraries and CPU.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

SIGNALS = ("t", "q", "qd", "qd_ref", "tau", "w", "beta", "x", "x_d", "e", "e_n")
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _paper(kind: str, mode: str, projection: str, engine: str) -> Callable[[], Any]:
    def run() -> Any:
        from selfmotion.methods.options import ControllerOptions
        from selfmotion.scenarios.paper import paper_scenario
        from selfmotion.sim.run import run_scenario

        options = ControllerOptions(projection=projection, loop=engine)  # type: ignore[arg-type]
        return run_scenario(paper_scenario(), kind, mode, options)  # type: ignore[arg-type]

    return run


def _bench(robot: str, index: int, method: str) -> Callable[[], Any]:
    def run() -> Any:
        from selfmotion.bench.robots import load_robot
        from selfmotion.bench.single_run import _setup
        from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
        from selfmotion.sim.loop import simulate_scenario

        arm = load_robot(robot)
        scenario = generate_scenario(arm, 0, index, GeneratorSettings(t_final=2.0))
        ctrl, plant, monitor = _setup(scenario, method, "dynamic")
        return simulate_scenario(scenario, ctrl, plant, monitor, "dynamic", "auto")

    return run


def _scene(method: str) -> Callable[[], Any]:
    def run() -> Any:
        from selfmotion.bench.single_run import _setup
        from selfmotion.scenarios.files import load_scenario
        from selfmotion.sim.loop import simulate_scenario

        scenario = load_scenario(EXAMPLES / "obstacle_scene.toml")
        ctrl, plant, monitor = _setup(scenario, method, "dynamic")
        return simulate_scenario(scenario, ctrl, plant, monitor, "dynamic", "auto")

    return run


def _methods() -> list[str]:
    from selfmotion.methods import registry

    return [m for m in registry.names() if m not in ("lookahead", "torque_lookahead")]


def run_cases() -> Iterator[tuple[str, Callable[[], Any]]]:
    for engine in ("compiled", "python"):
        for kind in ("conventional", "proposed"):
            for projection in ("eq45", "sec51"):
                for mode in ("dynamic", "kinematic"):
                    name = f"paper_{kind}_{projection}_{mode}_{engine}"
                    yield name, _paper(kind, mode, projection, engine)
    for robot, indices in (("wam", range(5)), ("panda", range(1))):
        for i in indices:
            for method in _methods():
                yield f"bench_{robot}_{i}_{method}", _bench(robot, i, method)
    for method in ("conventional", "proposed", "qp", "safe_qp"):
        yield f"scene_{method}", _scene(method)


def realtime_outputs(method: str) -> dict[str, np.ndarray]:
    """Every output of the real-time step (and its status) along the states of the
    paper's proposed run, every 10th row, kinematic and dynamic."""
    from selfmotion.control.realtime import RealtimeController
    from selfmotion.scenarios.paper import paper_scenario
    from selfmotion.sim.run import run_scenario

    scenario = paper_scenario()
    log = run_scenario(scenario, "proposed", "dynamic").log
    out: dict[str, np.ndarray] = {}
    for mode in ("dynamic", "kinematic"):
        rc = RealtimeController(scenario, method, mode=mode)  # type: ignore[arg-type]
        rc.reset(scenario.q0)
        rows, codes = [], []
        for k in range(0, log.t.size, 10):
            q = np.ascontiguousarray(log.q[k])
            qd = np.ascontiguousarray(log.qd[k])
            x_d = np.ascontiguousarray(log.x_d[k])
            xd_d = np.zeros(3)
            rows.append(np.array(rc.step(float(log.t[k]), q, qd, x_d, xd_d), copy=True))
            codes.append(int(rc.status.value) if hasattr(rc.status, "value") else int(rc.status))
        out[f"{mode}_out"] = np.array(rows)
        out[f"{mode}_status"] = np.array(codes)
    return out


def compiled_methods() -> list[str]:
    from selfmotion.control.realtime import RealtimeController
    from selfmotion.scenarios.paper import paper_scenario

    ok = []
    for m in _methods():
        try:
            RealtimeController(paper_scenario(), m)
        except Exception:
            continue
        ok.append(m)
    return ok


def snapshot(result: Any) -> dict[str, np.ndarray]:
    log = result.log
    out = {name: np.asarray(getattr(log, name)) for name in SIGNALS}
    stop = None if result.stop is None else result.stop.to_dict()
    out["stop"] = np.array(json.dumps(stop, sort_keys=True))
    return out


def digest(arrays: dict[str, np.ndarray]) -> dict[str, str]:
    return {
        k: hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest() for k, v in arrays.items()
    }


def all_snapshots(only: str | None = None) -> Iterator[tuple[str, dict[str, np.ndarray]]]:
    for name, run in run_cases():
        if only is None or only in name:
            yield name, snapshot(run())
    for m in compiled_methods():
        if only is None or only in f"realtime_{m}":
            yield f"realtime_{m}", realtime_outputs(m)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--freeze", type=Path, metavar="DIR")
    group.add_argument("--compare", type=Path, metavar="DIR")
    parser.add_argument(
        "--only", metavar="TEXT", help="compare only the cases whose name contains TEXT"
    )
    args = parser.parse_args()
    if args.freeze:
        args.freeze.mkdir(parents=True, exist_ok=True)
        index: dict[str, dict[str, str]] = {}
        for name, snap in all_snapshots():
            np.savez_compressed(args.freeze / f"{name}.npz", **snap)  # type: ignore[arg-type]
            index[name] = digest(snap)
            print(name, flush=True)
        (args.freeze / "index.json").write_text(json.dumps(index, indent=1, sort_keys=True))
        return 0
    index = json.loads((args.compare / "index.json").read_text())
    bad = 0
    seen = set()
    for name, snap in all_snapshots(args.only):
        seen.add(name)
        if name not in index:
            print(f"NEW   {name}")
            continue
        new = digest(snap)
        diff = [k for k in index[name] if new.get(k) != index[name][k]]
        if diff:
            bad += 1
            with np.load(args.compare / f"{name}.npz") as old:
                worst = {
                    k: float(np.nanmax(np.abs(snap[k] - old[k])))
                    if snap[k].dtype.kind == "f" and snap[k].shape == old[k].shape
                    else "shape/stop"
                    for k in diff
                }
            print(f"DIFF  {name}: {worst}")
        else:
            print(f"same  {name}", flush=True)
    for name in sorted(n for n in set(index) - seen if args.only is None or args.only in n):
        bad += 1
        print(f"GONE  {name}")
    print(f"{len(seen) - bad} same, {bad} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
