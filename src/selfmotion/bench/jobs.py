"""The benchmark's runs as jobs, and the state each process keeps for them.

A job is (config, scenario index, method name), a picklable tuple given to the
module-level :func:`_job`, which returns the run's row of the per-run table
(with ``obstacle_feasible`` for a scenario with a scene). Scenarios are
regenerated inside each worker from (robot, seed, index) (see
selfmotion.scenarios.generate) and cached per process, with the arm loaded once
per process, so only names and numbers cross process boundaries."""

from __future__ import annotations

from typing import Any

from selfmotion.bench.config import BenchmarkConfig
from selfmotion.bench.obstacles import obstacle_verdict
from selfmotion.bench.robots import load_robot
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.bench.single_run import run_single
from selfmotion.robot.limits import ArmLimits
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.paper import Scenario

__all__ = ["jobs_of", "scenario_names"]


# Per-process state: the config and the scenarios built so far.
_STATE: dict[str, Any] = {}


def _arm(config: BenchmarkConfig) -> RobotModel:
    """The arm of ``config``, loaded once per process (preflight, the parent's
    scenario names and every worker's scenarios share it)."""
    arms: dict[tuple[str, str | None, str | None], RobotModel] = _STATE.setdefault("arms", {})
    key = (config.robot, config.ee_frame, config.base_frame)
    if key not in arms:
        arms[key] = load_robot(*key)
    return arms[key]


def _limits(config: BenchmarkConfig) -> ArmLimits:
    """The limits of ``config``'s runs (its arm's, with its overrides), once per process."""
    cache: dict[BenchmarkConfig, ArmLimits] = _STATE.setdefault("limits", {})
    if config not in cache:
        cache[config] = config.arm_limits(_arm(config))
    return cache[config]


def _scenario(config: BenchmarkConfig, index: int) -> Scenario:
    cache: dict[int, Scenario] = _STATE.setdefault("scenarios", {})
    if _STATE.get("config") != config:
        _STATE["config"] = config
        cache.clear()
    if index not in cache:
        cache[index] = benchmark_scenario(_arm(config), config.seed, index, config.generator)
    return cache[index]


def _job(args: tuple[BenchmarkConfig, int, str]) -> dict[str, Any]:
    """One run, as a row of the per-run table (module-level, so any engine can ship it)."""
    config, index, controller = args
    scenario = _scenario(config, index)
    loop = config.loop
    row = run_single(
        scenario, controller, config.mode, config.tolerance, loop,
        config.orientation_tolerance, limits=config.limits, arm=_limits(config),
    ).row()
    if scenario.scene is not None:
        row["obstacle_feasible"] = obstacle_verdict(config.generator, index)
    return row


def scenario_names(config: BenchmarkConfig) -> list[str]:
    """The name of every scenario of ``config``, by index (generated here)."""
    robot = _arm(config)
    return [
        benchmark_scenario(robot, config.seed, i, config.generator).name
        for i in range(config.scenarios)
    ]


def jobs_of(config: BenchmarkConfig) -> list[tuple[BenchmarkConfig, int, str]]:
    """Every (config, scenario index, controller) run, in table order."""
    return [(config, i, c) for i in range(config.scenarios) for c in config.controller_names()]
