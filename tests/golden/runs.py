"""The documented runs frozen as golden logs, and how to re-run each one.

``python -m tests.golden.runs --freeze`` writes ``tests/golden/data/*.npz``
from the current code; ``tests/test_golden.py`` re-runs every case and
requires the same log (see ``compare``). They were frozen before the control
step was refactored into stage functions (issue 9), so they pin the results
documented in docs/ to that earlier implementation.

Cases:

* the paper's scenario (Section 5.1) with the conventional and the proposed
  controller, dynamic and kinematic mode, (45) and Section 5.1's g;
* benchmark scenarios 0-4 of the WAM (one of each family) and 0-1 of the
  Panda, seed 0, 4 s, dynamic mode, every built-in method, on the loop the
  benchmark used (the Python loop).

Logs are stored every ``STRIDE``-th row (every 5 x ``STRIDE``-th for the
benchmark cases) plus the last row, which is enough to
catch any change in a closed loop and keeps the files small.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.control.build import build_controller

DATA = Path(__file__).with_name("data")
STRIDE = 10
SIGNALS = ("t", "q", "qd", "qd_ref", "tau", "w", "beta", "x", "e", "e_n")
BUILTINS = (
    "conventional",
    "proposed",
    "proposed_sec51",
    "gradient_projection",
    "wln",
    "wln_nullspace",
    "dls",
    "task_priority",
    "qp",
)


@dataclass(frozen=True)
class Case:
    name: str
    run: Callable[[], Any]  # -> RunResult
    stride: int = STRIDE


def _paper(kind: str, mode: str, projection: str) -> Callable[[], Any]:
    def run() -> Any:
        from selfmotion.methods.options import ControllerOptions
        from selfmotion.scenarios.paper import paper_scenario
        from selfmotion.sim.run import run_scenario

        return run_scenario(
            paper_scenario(), kind, mode, ControllerOptions(projection=projection)  # type: ignore[arg-type]
        )

    return run


def _bench(robot: str, index: int, method: str, loop: str = "python") -> Callable[[], Any]:
    def run() -> Any:
        from selfmotion.bench.robots import load_robot
        from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
        from selfmotion.sim.loop import simulate_scenario
        from selfmotion.sim.plant import RigidBodyPlant
        from selfmotion.sim.safety import SafetyMonitor

        arm = load_robot(robot)
        scenario = generate_scenario(arm, 0, index, GeneratorSettings())
        ctrl = build_controller(scenario, method)
        plant = RigidBodyPlant(arm, scenario.plant_substeps)
        monitor = SafetyMonitor(arm.lower, arm.upper)
        return simulate_scenario(scenario, ctrl, plant, monitor, "dynamic", loop)  # type: ignore[arg-type]

    return run


def cases() -> list[Case]:
    out = [
        Case("paper_conventional_dynamic", _paper("conventional", "dynamic", "eq45")),
        Case("paper_proposed_dynamic", _paper("proposed", "dynamic", "eq45")),
        Case("paper_proposed_sec51_dynamic", _paper("proposed", "dynamic", "sec51")),
        Case("paper_conventional_kinematic", _paper("conventional", "kinematic", "eq45")),
        Case("paper_proposed_sec51_kinematic", _paper("proposed", "kinematic", "sec51")),
    ]
    for robot, indices in (("wam", range(5)), ("panda", range(2))):
        for i in indices:
            for method in BUILTINS:
                out.append(
                    Case(f"bench_{robot}_{i:03d}_{method}", _bench(robot, i, method), 5 * STRIDE)
                )
    return out


def snapshot(result: Any, stride: int = STRIDE) -> dict[str, np.ndarray]:
    """The stored part of a RunResult: strided signals, the last row, the stop."""
    log = result.log
    rows = log.t.size
    keep = np.unique(np.r_[np.arange(0, rows, stride), rows - 1])
    out = {name: np.asarray(getattr(log, name))[keep] for name in SIGNALS}
    out["rows"] = np.array(rows)
    stop = None if result.stop is None else result.stop.to_dict()
    out["stop"] = np.array(json.dumps(stop, sort_keys=True))
    return out


def compare(new: dict[str, np.ndarray], old: dict[str, np.ndarray]) -> dict[str, float]:
    """Largest difference per signal, scaled by max(1, |old|); raises on a shape change."""
    if int(new["rows"]) != int(old["rows"]):
        raise AssertionError(f"rows {int(new['rows'])} != golden {int(old['rows'])}")
    diffs: dict[str, float] = {}
    for name in SIGNALS:
        a, b = new[name], old[name]
        if a.shape != b.shape:
            raise AssertionError(f"{name}: shape {a.shape} != golden {b.shape}")
        both_nan = np.isnan(a) & np.isnan(b)
        if np.any(np.isnan(a) != np.isnan(b)):
            raise AssertionError(f"{name}: NaN pattern differs from the golden log")
        d = np.where(both_nan, 0.0, np.abs(a - b) / np.maximum(1.0, np.abs(b)))
        diffs[name] = float(d.max()) if d.size else 0.0
    return diffs


def stop_of(snap: dict[str, np.ndarray]) -> Any:
    return json.loads(str(snap["stop"]))


def load(name: str) -> dict[str, np.ndarray]:
    with np.load(DATA / f"{name}.npz") as f:
        return {k: f[k] for k in f.files}


def freeze() -> None:
    DATA.mkdir(exist_ok=True)
    for case in cases():
        snap = snapshot(case.run(), case.stride)
        np.savez_compressed(DATA / f"{case.name}.npz", **snap)  # type: ignore[arg-type]
        print(case.name, int(snap["rows"]), stop_of(snap))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--freeze", action="store_true", help="write the golden logs")
    args = parser.parse_args()
    if args.freeze:
        freeze()
