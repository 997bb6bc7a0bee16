"""uDEAS tuning of z1..z6 of the proposed controller (paper Section 5.1), in parallel.

:func:`tune_z` runs the search on an engine (local processes, Dask or Ray),
then re-runs the best z from minutely moved starts (docs/tuning.md §5.3),
and returns both; :mod:`selfmotion.report.tuning` writes ``tuning.json``,
``runs.csv`` and ``convergence.png``. Ctrl-C ends the search cleanly with
the best so far (status "interrupted").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from selfmotion.core.engine_factory import make_engine
from selfmotion.core.errors import SelfmotionError
from selfmotion.methods.options import ControllerOptions
from selfmotion.tune.cost import (
    DEFAULT_ERROR_TOLERANCE,
    DEFAULT_PENALTY_BASE,
    DEFAULT_START_SIGMA,
    CostResult,
    CostSpec,
    ScenarioSource,
    file_source,
)
from selfmotion.tune.robustness import DEFAULT_PERTURBATION, Robustness, robustness
from selfmotion.tune.tuner import (
    GracefulInterrupt,
    TuningResult,
    estimated_evaluations,
    tune,
)
from selfmotion.tune.udeas import UdeasSettings

__all__ = [
    "TuningProgress",
    "TuningSettings",
    "TuningStudy",
    "tune_z",
]


class TuningProgress(Protocol):
    """Told when the engine is up (with the planned number of runs), after every
    run (with the best value so far), and at the end of the search."""

    def start(self, total: int) -> None: ...

    def update(self, run: CostResult, best: float) -> None: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class TuningSettings:
    """A tuning: the scenario (a TOML file or the paper's, with ``dt`` and
    ``t_final`` overrides in s), the controller choices, the cost (33) with its
    infeasibility penalty, the start averaging, uDEAS, where the runs happen,
    and the robustness re-runs (0 = off, otherwise >= 2)."""

    scenario_file: Path | None = None
    dt: float | None = None
    t_final: float | None = None
    options: ControllerOptions = field(default_factory=ControllerOptions)
    error_tolerance: float = DEFAULT_ERROR_TOLERANCE
    penalty_base: float = DEFAULT_PENALTY_BASE
    average_starts: int = 1
    average_sigma: float = DEFAULT_START_SIGMA
    udeas: UdeasSettings = field(default_factory=UdeasSettings)
    engine: str = "local"
    workers: int | None = None
    address: str | None = None
    robustness_runs: int = 10
    robustness_perturbation: float = DEFAULT_PERTURBATION

    @property
    def seed(self) -> int:
        return self.udeas.seed

    def cost_spec(self) -> CostSpec:
        """The cost every candidate is scored with; builds the scenario once, so a
        bad scenario fails here with one message rather than in every worker."""
        if self.dt is not None and (not math.isfinite(self.dt) or self.dt <= 0.0):
            raise SelfmotionError(f"--dt must be a positive number, got {self.dt}")
        if self.t_final is not None and (not math.isfinite(self.t_final) or self.t_final <= 0.0):
            raise SelfmotionError(f"--t-final must be a positive number, got {self.t_final}")
        if self.scenario_file is not None:
            source = file_source(str(self.scenario_file), self.dt, self.t_final)
        else:
            source = ScenarioSource(kind="paper", dt=self.dt, t_final=self.t_final)
        spec = CostSpec(
            source=source,
            options=self.options,
            error_tolerance=self.error_tolerance,
            penalty_base=self.penalty_base,
            start_samples=self.average_starts,
            start_sigma=self.average_sigma,
            start_seed=self.seed,
        )
        source.build()
        return spec.validated()

    def check(self) -> CostSpec:
        """Every check that needs no run; returns the cost spec."""
        self.udeas.validated()
        if self.robustness_runs == 1 or self.robustness_runs < 0:
            raise SelfmotionError("--robustness-runs must be 0 (off) or at least 2")
        return self.cost_spec()


@dataclass(frozen=True)
class TuningStudy:
    """The search's result, the cost it minimised, the engine's worker count and,
    if measured, the spread of the best z's cost over perturbed starts.
    ``interrupted``: Ctrl-C ended the search (``result.status`` "interrupted")
    or the robustness re-runs (then ``robustness`` is None), or came after."""

    settings: TuningSettings
    spec: CostSpec
    result: TuningResult
    workers: int
    robustness: Robustness | None
    interrupted: bool = False


def tune_z(
    settings: TuningSettings,
    progress: TuningProgress | None = None,
    interrupt: GracefulInterrupt | None = None,
) -> TuningStudy:
    """Tune z1..z6 with uDEAS on ``settings.engine``; raises :class:`SelfmotionError`
    on bad settings before any run.

    Ctrl-C is handled by ``interrupt`` (installed here if None): it ends the
    search or the robustness re-runs cleanly, and the study keeps every run
    that finished. A caller that installs its own (``selfmotion tune``, around
    writing the files too) learns of a late Ctrl-C from ``interrupt.requested``.
    """
    if interrupt is None:
        with GracefulInterrupt() as own:
            return tune_z(settings, progress, own)
    spec = settings.check()
    udeas = settings.udeas.validated()
    spread: Robustness | None = None
    stopped = False
    with make_engine(settings.engine, settings.workers, settings.address) as engine:
        # progress starts once the engine is up, so an engine error prints alone
        if progress is not None:
            progress.start(estimated_evaluations(udeas))
        try:
            result = tune(
                spec,
                udeas,
                engine,
                None if progress is None else progress.update,
                interrupt=interrupt,
            )
        finally:
            if progress is not None:
                progress.close()
        workers = engine.workers
        wanted = settings.robustness_runs and result.status != "interrupted" and result.best
        if wanted and not interrupt.requested:
            interrupt.in_batch = True  # Ctrl-C raises here: the re-runs are optional
            try:
                spread = robustness(
                    spec,
                    result.best_z,
                    settings.robustness_runs,
                    settings.robustness_perturbation,
                    settings.seed,
                    engine,
                )
            except KeyboardInterrupt:
                stopped = True
            finally:
                interrupt.in_batch = False
    interrupted = stopped or result.status == "interrupted" or interrupt.requested
    return TuningStudy(
        settings=settings, spec=spec, result=result, workers=workers, robustness=spread,
        interrupted=interrupted,
    )
