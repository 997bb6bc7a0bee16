"""The oracle on scenarios 0..N-1 of a seed, cached, optionally in worker processes."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from selfmotion.bench.robots import load_robot
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.core.engines import Engine, ProcessEngine, SerialEngine
from selfmotion.feasibility.cache import ResultCache, scenario_key
from selfmotion.feasibility.oracle import Oracle
from selfmotion.feasibility.oracle_result import STATUSES, OracleResult
from selfmotion.feasibility.oracle_settings import OracleSettings
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.generate import GeneratorSettings

__all__ = ["BatchJob", "BatchResult", "check_one", "check_scenarios", "make_jobs"]

_ORACLES: dict[tuple[str, str | None, OracleSettings, str | None], Oracle] = {}
_ROBOTS: dict[tuple[str, str | None, str | None], RobotModel] = {}


@dataclass(frozen=True)
class BatchJob:
    """What a worker needs for one scenario."""

    robot: str
    ee_frame: str | None
    seed: int
    index: int
    generator: GeneratorSettings
    settings: OracleSettings
    cache: str | None
    use_cache: bool
    base_frame: str | None = None


def _oracle(
    robot: str, ee_frame: str | None, settings: OracleSettings, base_frame: str | None = None
) -> Oracle:
    key = (robot, ee_frame, settings, base_frame)
    if key not in _ORACLES:
        _ORACLES[key] = Oracle(_robot(robot, ee_frame, base_frame), settings)
    return _ORACLES[key]


def _robot(robot: str, ee_frame: str | None, base_frame: str | None = None) -> RobotModel:
    key = (robot, ee_frame, base_frame)
    if key not in _ROBOTS:
        _ROBOTS[key] = load_robot(robot, ee_frame, base_frame)
    return _ROBOTS[key]


def check_one(job: BatchJob) -> dict[str, Any]:
    """The verdict row of one scenario: from the cache if it is there, else solved and stored.

    The cache is read before the oracle is built, so a hit costs only the
    scenario's generation (no casadi function is built)."""
    robot = _robot(job.robot, job.ee_frame, job.base_frame)
    scenario = benchmark_scenario(robot, job.seed, job.index, job.generator)
    cache = ResultCache(job.cache)
    key = scenario_key(scenario, job.seed, job.index, job.generator, job.settings)
    if job.use_cache:
        row = cache.get(key)
        if row is not None:
            row["cached"] = True
            return {"index": job.index, **row}
    oracle = _oracle(job.robot, job.ee_frame, job.settings, job.base_frame)
    result: OracleResult = oracle.check(scenario)
    row = result.row()
    if job.use_cache:
        cache.put(key, row)
    return {"index": job.index, **row}


@dataclass(frozen=True)
class BatchResult:
    """The rows that finished (index order), their counts by status, the wall time;
    ``interrupted``: a Ctrl-C ended the batch, so ``rows`` may be fewer than the jobs."""

    rows: list[dict[str, Any]]
    counts: dict[str, int]
    wall_time: float
    interrupted: bool = False
    total: int = 0


def check_scenarios(jobs: list[BatchJob], workers: int = 1) -> BatchResult:
    """Run ``jobs`` (in ``workers`` processes when > 1); rows in index order.

    On Ctrl-C the batch stops (a solve in progress is abandoned, not cached:
    ``surfaced_sigint`` in the solvers) and the rows that had finished are
    returned with ``interrupted`` set; each of them is in the cache already,
    so the same command continues from there."""
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    interrupted = False
    engine: Engine = (
        ProcessEngine(workers, start_method="fork") if workers > 1 and len(jobs) > 1
        else SerialEngine()
    )
    with engine:
        try:
            engine.map(check_one, jobs, lambda i, row: rows.append(row))
        except KeyboardInterrupt:
            interrupted = True
    rows.sort(key=lambda r: int(r["index"]))
    counts = {s: sum(r["status"] == s for r in rows) for s in STATUSES}
    return BatchResult(
        rows=rows, counts=counts, wall_time=time.perf_counter() - t0,
        interrupted=interrupted, total=len(jobs),
    )


def make_jobs(
    robot: str,
    ee_frame: str | None,
    count: int,
    seed: int,
    generator: GeneratorSettings,
    settings: OracleSettings,
    cache: str | Path | None,
    use_cache: bool,
    base_frame: str | None = None,
) -> list[BatchJob]:
    return [
        BatchJob(
            robot=robot,
            ee_frame=ee_frame,
            seed=seed,
            index=i,
            generator=generator,
            settings=settings,
            cache=None if cache is None else str(cache),
            use_cache=use_cache,
            base_frame=base_frame,
        )
        for i in range(count)
    ]
