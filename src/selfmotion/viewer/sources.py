"""The viewer's one door into the rest of selfmotion.

Every name the viewer takes from another selfmotion module is imported here
and nowhere else in :mod:`selfmotion.viewer`, so that when the package's
layout changes (modules moving between sub-packages) only this file changes.
The functions below wrap the few multi-step things the viewer needs (reading
a folder's manifest, building an arm's collision geometry, re-running one
benchmark run) so the rest of the viewer sees plain data.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.manifest import read_manifest
from selfmotion.core.validation import FloatArray
from selfmotion.geometry.collision import CollisionModel, collision_model
from selfmotion.geometry.scene import Obstacle, Scene
from selfmotion.robot.catalogue import load_arm, urdf_path
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import chain_locks
from selfmotion.robot.wam import FAULT_CURRENT_A, joint_to_motor_current
from selfmotion.scenarios.paper import Scenario, paper_scenario
from selfmotion.sim.log import RunLog

__all__ = [
    "FAULT_CURRENT_A",
    "CollisionModel",
    "FloatArray",
    "Obstacle",
    "RobotModel",
    "RunLog",
    "Scenario",
    "Scene",
    "SelfmotionError",
    "arm_collision_model",
    "arm_urdf",
    "benchmark_rows",
    "chain_locks",
    "load_arm",
    "load_run_log",
    "load_scenario_file",
    "motor_currents",
    "paper_scenario",
    "read_manifest",
    "rerun_benchmark",
    "simulate_method",
]


def load_run_log(path: Path) -> RunLog:
    """A run log (.npz of :meth:`RunLog.save`); SelfmotionError if it cannot be read."""
    try:
        log = RunLog.load(path)
    except SelfmotionError:
        raise
    except Exception as exc:  # a zip that is not an npz, a truncated file, bad JSON
        raise SelfmotionError(f"cannot read run log {path}: {exc}") from None
    if log.t.size == 0 or log.q.ndim != 2 or log.q.shape[0] != log.t.size:
        raise SelfmotionError(f"run log {path} holds no steps (or its arrays disagree)")
    return log


def load_scenario_file(path: Path) -> Scenario:
    """A TOML scenario file, validated (selfmotion.scenarios.files)."""
    from selfmotion.scenarios.files import load_scenario

    return load_scenario(path)


def arm_collision_model(robot: RobotModel) -> CollisionModel | None:
    """The arm's collision geometry (WAM capsules, Panda URDF), None for other arms."""
    try:
        return collision_model(robot)
    except SelfmotionError:
        return None


def arm_urdf(spec: str) -> Path | None:
    """The URDF file of an arm spec ("panda" or a path), None for the WAM (built from DH)."""
    if spec == "wam":
        return None
    try:
        return urdf_path(spec)
    except SelfmotionError:
        p = Path(spec)
        return p if p.suffix.lower() == ".urdf" else None


def motor_currents(tau: FloatArray) -> FloatArray:
    """The WAM's motor currents (A) for joint torques (rows of N m)."""
    out = np.full_like(tau, np.nan)
    finite = np.isfinite(tau).all(axis=1)
    if finite.any():
        out[finite] = np.stack([joint_to_motor_current(row) for row in tau[finite]])
    return out


def benchmark_rows(folder: Path) -> list[dict[str, Any]]:
    """The per-run rows of a benchmark folder (runs.csv, else runs.partial.csv)."""
    from selfmotion.bench.run_table import STREAM, read_stream, read_table

    if (folder / "runs.csv").is_file():
        return read_table(folder / "runs.csv")
    if (folder / STREAM).is_file():
        return [row for _, row in read_stream(folder / STREAM)]
    return []


@dataclass
class Rerun:
    """One benchmark run recomputed: its scenario and its log."""

    scenario: Scenario
    log: RunLog


def _generator(settings: dict[str, Any]) -> Any:
    from selfmotion.scenarios.generate import GeneratorSettings, ObstacleSettings

    data = dict(settings)
    if isinstance(data.get("obstacle"), dict):
        data["obstacle"] = ObstacleSettings(**data["obstacle"])
    for key, value in list(data.items()):
        if isinstance(value, list):
            data[key] = tuple(value)
    return GeneratorSettings(**data)


def rerun_benchmark(identity: dict[str, Any], scenario_name: str, method: str) -> Rerun:
    """Run ``method`` on the benchmark scenario ``scenario_name`` again.

    ``identity`` is the ``benchmark`` entry of the folder's manifest.json (robot,
    seed, scenario count, generator settings, mode, loop): the scenarios are
    regenerated from it exactly as the benchmark's workers did, and the run is
    the same closed loop (selfmotion.bench.runner), so its log is the run the
    table's row scored.
    """
    from selfmotion.bench.single_run import _setup
    from selfmotion.scenarios.generate import generate_scenario
    from selfmotion.sim.loop import simulate_scenario

    try:
        gen = _generator(identity["generator"])
        robot = load_arm(identity["robot"], identity.get("ee_frame"))
        count, seed, mode = int(identity["scenarios"]), int(identity["seed"]), identity["mode"]
    except (KeyError, TypeError, ValueError) as exc:
        raise SelfmotionError(f"the benchmark's manifest cannot be read back: {exc}") from None
    for index in range(count):
        scenario = generate_scenario(robot, seed, index, gen)
        if scenario.name == scenario_name:
            break
    else:
        raise SelfmotionError(f"scenario {scenario_name!r} is not one of this benchmark's")
    ctrl, plant, monitor = _setup(scenario, method, mode)
    loop = identity.get("loop", "auto")
    result = simulate_scenario(
        scenario, ctrl, plant, monitor, mode, engine=loop if loop != "auto" else "auto"
    )
    result.log.meta["controller"] = method
    return Rerun(scenario, result.log)


def simulate_method(scenario: Scenario, method: str, mode: str = "dynamic") -> RunLog:
    """One run of registered method ``method`` on ``scenario`` (the benchmark's set-up:
    obstacle subtask and collision monitor when the scenario has a scene)."""
    from selfmotion.bench.single_run import _setup
    from selfmotion.sim.loop import simulate_scenario

    ctrl, plant, monitor = _setup(scenario, method, mode)
    log = simulate_scenario(scenario, ctrl, plant, monitor, mode).log
    log.meta["controller"] = method
    return log
