"""Run every controller on every scenario, in worker processes, with a progress bar.

Scenarios are regenerated inside each worker from (robot, seed, index) (see
selfmotion.scenarios.generate), so only names and numbers cross process
boundaries. Workers are forked, so methods a user registered in the parent
process (selfmotion.baselines.registry.register) are available in them.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from selfmotion.baselines import registry
from selfmotion.bench.metrics import DEFAULT_TOLERANCE, RunMetrics, score_run
from selfmotion.bench.robots import load_robot
from selfmotion.bench.timing import TimedResolver, median_p95_us, time_controller_steps
from selfmotion.errors import SelfmotionError
from selfmotion.scenarios.generate import GeneratorSettings, generate_scenario
from selfmotion.scenarios.paper import Scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import KinematicPlant, Plant, RigidBodyPlant
from selfmotion.sim.safety import SafetyMonitor

MODES = ("dynamic", "kinematic")


@dataclass(frozen=True)
class BenchmarkConfig:
    """What to run: robot spec, scenario count and seed, controllers, mode, workers."""

    robot: str = "wam"
    ee_frame: str | None = None
    scenarios: int = 200
    seed: int = 0
    controllers: tuple[str, ...] = ()
    mode: str = "dynamic"
    workers: int = 2
    tolerance: float = DEFAULT_TOLERANCE
    generator: GeneratorSettings = field(default_factory=GeneratorSettings)

    def validated(self) -> BenchmarkConfig:
        if self.mode not in MODES:
            raise SelfmotionError(f"unknown mode {self.mode!r}: use 'dynamic' or 'kinematic'")
        if self.scenarios < 1:
            raise SelfmotionError(f"--scenarios must be >= 1, got {self.scenarios}")
        if self.workers < 1:
            raise SelfmotionError(f"--workers must be >= 1, got {self.workers}")
        if not self.tolerance > 0.0:
            raise SelfmotionError(f"the success tolerance must be > 0 m, got {self.tolerance}")
        for name in self.controllers:
            registry.entry(name)
        return self

    def controller_names(self) -> tuple[str, ...]:
        return self.controllers or tuple(registry.names())


def run_single(scenario: Scenario, controller: str, mode: str, tolerance: float) -> RunMetrics:
    """One closed-loop run of registered method ``controller`` on ``scenario``."""
    ctrl = registry.build_task_controller(controller, scenario)
    timed = TimedResolver(ctrl.resolver)
    ctrl.resolver = timed
    robot = scenario.robot
    plant: Plant
    if mode == "dynamic":
        plant = RigidBodyPlant(robot, scenario.plant_substeps)
        step_samples = time_controller_steps(ctrl)
    else:
        plant = KinematicPlant(robot.n)
        step_samples = []
    monitor = SafetyMonitor(robot.lower, robot.upper)
    result = simulate_scenario(scenario, ctrl, plant, monitor, mode)
    family = scenario.name.rsplit("-", 1)[-1]
    return score_run(
        result,
        robot.lower,
        robot.upper,
        scenario=scenario.name,
        family=family,
        controller=controller,
        mode=mode,
        tolerance=tolerance,
        resolve_us=median_p95_us(timed.samples_ns),
        step_us=median_p95_us(step_samples),
    )


# Per-process state: the config and the scenarios built so far.
_STATE: dict[str, Any] = {}


def _scenario(config: BenchmarkConfig, index: int) -> Scenario:
    cache: dict[int, Scenario] = _STATE.setdefault("scenarios", {})
    if _STATE.get("config") != config:
        _STATE["config"] = config
        _STATE["robot"] = load_robot(config.robot, config.ee_frame)
        cache.clear()
    if index not in cache:
        cache[index] = generate_scenario(_STATE["robot"], config.seed, index, config.generator)
    return cache[index]


def _job(args: tuple[BenchmarkConfig, int, str]) -> dict[str, Any]:
    config, index, controller = args
    scenario = _scenario(config, index)
    return run_single(scenario, controller, config.mode, config.tolerance).row()


def iter_runs(config: BenchmarkConfig) -> Iterator[dict[str, Any]]:
    """Rows of the per-run table as runs finish (any order)."""
    cfg = config.validated()
    load_robot(cfg.robot, cfg.ee_frame)  # fail early, in the parent, on a bad robot
    jobs = [(cfg, i, c) for i in range(cfg.scenarios) for c in cfg.controller_names()]
    if cfg.workers == 1:
        for job in jobs:
            yield _job(job)
        return
    ctx = mp.get_context("fork")
    with ProcessPoolExecutor(max_workers=cfg.workers, mp_context=ctx) as pool:
        yield from pool.map(_job, jobs, chunksize=max(1, len(jobs) // (cfg.workers * 20)))


@dataclass
class BenchmarkResult:
    """The per-run rows (in scenario, controller order) and the wall time (s)."""

    rows: list[dict[str, Any]]
    wall_time: float


def run_benchmark(config: BenchmarkConfig, progress: bool = True) -> BenchmarkResult:
    """Run everything; show a tqdm progress bar when ``progress``."""
    cfg = config.validated()
    total = cfg.scenarios * len(cfg.controller_names())
    start = time.perf_counter()
    rows: list[dict[str, Any]] = []
    runs = iter_runs(cfg)
    if progress:
        from tqdm import tqdm

        for row in tqdm(runs, total=total, unit="run", desc="benchmark"):
            rows.append(row)
    else:
        rows.extend(runs)
    order = {c: k for k, c in enumerate(cfg.controller_names())}
    rows.sort(key=lambda r: (r["scenario"], order[r["controller"]]))
    return BenchmarkResult(rows=rows, wall_time=time.perf_counter() - start)


def controllers_for(names: Sequence[str] | None) -> tuple[str, ...]:
    """Validated controller names (all registered ones when ``names`` is empty)."""
    if not names:
        return tuple(registry.names())
    for n in names:
        registry.entry(n)
    return tuple(names)
