"""Run every controller on every scenario, on an engine, with a progress bar.

Runs are jobs on :mod:`selfmotion.core.engines` (``map(fn, xs, on_done)``): in
this process, on local processes, on Dask distributed or on Ray. A job is
(config, scenario index, method name) (:mod:`selfmotion.bench.jobs`: the
scenarios are regenerated and cached inside each worker, so only names and
numbers cross process boundaries; one run is
:func:`selfmotion.bench.single_run.run_single`). Local workers
are forked, so methods a user registered in the parent process
(selfmotion.methods.registry.register) are available in them; Dask and Ray
workers are separate interpreters and only know the methods registered when
selfmotion is imported. A pool never has more workers than there are runs.
Before local workers are forked, the compiled loop is compiled (or loaded)
once in this process, so they inherit it.

With ``feasibility`` options (the command's default), the oracle's job of
every scenario (selfmotion.bench.feasibility) is queued first in the same
batch, on the same workers, and each row gets its scenario's verdict in
``feasible`` ("" without).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from selfmotion.bench import feasibility as feas
from selfmotion.bench.config import BenchmarkConfig
from selfmotion.bench.feasibility import FeasibilityOptions, FeasibilityResult, feasibility_job
from selfmotion.bench.jobs import _arm, _job, _scenario, jobs_of
from selfmotion.bench.scenarios import benchmark_scenario
from selfmotion.bench.single_run import _warm_up, no_compiled_form
from selfmotion.core.engine_factory import make_engine
from selfmotion.core.engines import Engine, ProcessEngine
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import check_horizon

__all__ = ["BenchmarkResult", "make_benchmark_engine", "preflight", "run_benchmark"]


def _compile_before_fork(cfg: BenchmarkConfig) -> None:
    """Compile (or load) the compiled loop in this process before the workers are
    forked, so they inherit it instead of each compiling it again (about a
    minute per process with an empty numba cache). Every built-in method runs
    through the same loop, so one short run of the first compiled method does it."""
    scenario = _scenario(cfg, 0)
    for name in cfg.controller_names():
        if no_compiled_form(scenario, name, cfg.mode) is None:
            _warm_up(scenario, name, cfg.mode)
            return


def _check_compiled(cfg: BenchmarkConfig) -> None:
    """With ``loop="compiled"``, fail here (once) for methods with no compiled form."""
    scenario = benchmark_scenario(_arm(cfg), cfg.seed, 0, cfg.generator)
    missing = {c: no_compiled_form(scenario, c, cfg.mode) for c in cfg.controller_names()}
    bad = [f"{c} ({why})" for c, why in missing.items() if why is not None]
    if bad:
        raise SelfmotionError(
            "--loop compiled, but these methods have no compiled loop: " + "; ".join(bad)
            + " (use --loop auto to run them on the Python loop)"
        )


def preflight(config: BenchmarkConfig) -> BenchmarkConfig:
    """Every check of ``config`` that needs no run (the fields; the robot loads;
    the horizon's log fits in memory; with ``loop="compiled"`` every method has
    a compiled loop); the validated config. Raises :class:`SelfmotionError`."""
    cfg = config.validated()
    robot = _arm(cfg)  # fail early, in the parent, on a bad robot
    gen = cfg.generator
    check_horizon(gen.t_final, gen.dt, robot.n, "--t-final", "--dt")
    cfg.arm_limits(robot)  # a limit override of the wrong length fails here
    if cfg.loop == "compiled":
        _check_compiled(cfg)
    return cfg


def make_benchmark_engine(cfg: BenchmarkConfig, jobs: int) -> Engine:
    """The engine of ``cfg``: local processes are forked (so registered methods
    carry over); every engine is sized min(workers, jobs), ``jobs`` being the
    runs (the oracle's jobs share those workers, they never add any)."""
    workers = min(cfg.workers, jobs) if cfg.engine == "local" and jobs >= 1 else cfg.workers
    return make_engine(cfg.engine, workers, cfg.address, start_method="fork", jobs=jobs)


def _work(item: tuple[str, Any]) -> dict[str, Any]:
    """One job of either kind: ("run", (config, index, controller)) or
    ("feasibility", an oracle BatchJob)."""
    kind, payload = item
    if kind == "feasibility":
        return feasibility_job(payload)
    return _job(payload)


@dataclass
class BenchmarkResult:
    """The per-run rows (in scenario, controller order), the wall time (s), the
    engine's name and worker count, and whether Ctrl-C stopped it early (then
    ``rows`` holds the runs that finished, of ``total``); the oracle's verdicts
    when they were asked for (None with ``feasibility=None``)."""

    rows: list[dict[str, Any]]
    wall_time: float
    engine: str = "serial"
    workers: int = 1
    total: int = 0
    interrupted: bool = False
    feasibility: FeasibilityResult | None = None
    resumed: int = 0  # rows taken from ``done`` (an earlier, interrupted run)


def run_benchmark(
    config: BenchmarkConfig,
    progress: bool = True,
    engine: Engine | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
    feasibility: FeasibilityOptions | None = None,
    done: Mapping[tuple[int, str], dict[str, Any]] | None = None,
    on_run: Callable[[int, dict[str, Any]], None] | None = None,
) -> BenchmarkResult:
    """Run everything on ``engine`` (default: the one ``config`` names, started
    and closed here); call ``on_row`` with each row as its run finishes and show
    a tqdm bar advancing per run when ``progress``. On Ctrl-C while runs are
    going, return the finished rows with ``interrupted`` set.

    With ``feasibility`` (the command's default), the oracle's job of every
    scenario goes first in the same batch on the same engine
    (selfmotion.bench.feasibility) and each returned row gets its scenario's
    verdict in ``feasible`` (rows given to ``on_row`` get it only at the end,
    when every verdict is in); without, ``feasible`` is "" in every row.

    Resuming: ``done`` maps (scenario index, controller) to the row of a run
    that already finished (``selfmotion benchmark --resume``); those runs are
    not run again, and their rows are returned with the new ones as if they
    had just been run (runs are deterministic: same config, same row but for
    the timing columns). ``on_run(scenario index, row)`` is called like
    ``on_row``, with the scenario's index (what the command streams)."""
    from tqdm import tqdm

    cfg = preflight(config)
    every = jobs_of(cfg)
    wanted = {(j[1], j[2]) for j in every}
    kept = {k: r for k, r in (done or {}).items() if k in wanted}
    jobs = [j for j in every if (j[1], j[2]) not in kept]
    reason = None if feasibility is None else feas.casadi_missing()
    fjobs = (
        feas.feasibility_jobs(cfg, feasibility)
        if feasibility is not None and reason is None else []
    )
    items: list[tuple[str, Any]] = [("feasibility", j) for j in fjobs]
    items += [("run", j) for j in jobs]
    nf = len(fjobs)
    start = time.perf_counter()
    rows: list[dict[str, Any]] = [dict(r) for _, r in sorted(kept.items())]
    run_index: list[int] = [k[0] for k in sorted(kept)]
    verdict_rows: list[dict[str, Any]] = []
    own = engine is None
    interrupted = False
    workers = 0
    name = "serial" if engine is None else engine.name
    if items:
        if own and cfg.engine == "local" and cfg.loop != "python" and jobs:
            _compile_before_fork(cfg)
        eng = make_benchmark_engine(cfg, max(1, len(jobs))) if engine is None else engine
        name = eng.name
        try:
            # the bar starts once the engine is up, so an engine error prints alone
            bar = tqdm(total=len(every), initial=len(kept), unit="run", desc="benchmark",
                       disable=not progress)
            if nf:
                bar.set_postfix_str(f"feasibility 0 of {nf}")

            def on_done(i: int, row: dict[str, Any]) -> None:
                if i < nf:
                    verdict_rows.append(row)
                    bar.set_postfix_str(f"feasibility {len(verdict_rows)} of {nf}")
                    return
                index = jobs[i - nf][1]
                rows.append(row)
                run_index.append(index)
                bar.update(1)
                if on_run is not None:
                    on_run(index, row)
                if on_row is not None:
                    on_row(row)

            try:
                eng.map(_work, items, on_done)
            except KeyboardInterrupt:
                interrupted = True
            finally:
                bar.close()
            workers = eng.pool_size if isinstance(eng, ProcessEngine) else eng.workers
        finally:
            if own:
                eng.close()
    verdicts: FeasibilityResult | None = None
    if feasibility is not None:
        verdicts = (
            feas.unavailable(cfg, reason) if reason is not None
            else feas.collect(cfg, feasibility, verdict_rows, interrupted)
        )
    for row, index in zip(rows, run_index, strict=True):
        row["feasible"] = "" if verdicts is None else verdicts.verdicts[index]
    order = {c: k for k, c in enumerate(cfg.controller_names())}
    rows.sort(key=lambda r: (r["scenario"], order[r["controller"]]))
    return BenchmarkResult(
        rows=rows,
        wall_time=time.perf_counter() - start,
        engine=name,
        workers=workers,
        total=len(every),
        interrupted=interrupted,
        feasibility=verdicts,
        resumed=len(kept),
    )
