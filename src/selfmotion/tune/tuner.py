"""Tuning z1..z6 of the proposed controller with uDEAS (paper Section 5.1).

Glue between :mod:`udeas` (the search), :mod:`cost` (C (33) with the
infeasibility penalty) and :mod:`selfmotion.core.engines` (where the runs happen). Every
distinct candidate is simulated once: uDEAS caches on the candidate's exact
value, and this module keeps each run's :class:`CostResult` for the report.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from selfmotion.core.engines import Engine, SerialEngine
from selfmotion.core.validation import FloatArray
from selfmotion.fuzzy.membership import Z_LOWER, Z_UPPER
from selfmotion.tune.cost import ControllerCost, CostResult, CostSpec
from selfmotion.tune.udeas import HistoryPoint, RestartRecord, UdeasSettings, minimize

__all__ = [
    "GracefulInterrupt",
    "Progress",
    "TuningResult",
    "estimated_evaluations",
    "tune",
]

Progress = Callable[[CostResult, float], None]
"""Called after every finished run with its result and the best value so far."""


@dataclass
class TuningResult:
    """Best z, its run, the search's status and statistics, every run made.

    evaluations = distinct simulations; wall_time in s; history = best value
    after each improving evaluation.
    """

    best_z: FloatArray
    best: CostResult | None
    status: str
    evaluations: int
    requests: int
    wall_time: float
    history: list[HistoryPoint]
    restarts: list[RestartRecord]
    runs: list[CostResult] = field(default_factory=list)
    settings: UdeasSettings = field(default_factory=UdeasSettings)


def estimated_evaluations(settings: UdeasSettings, n: int = 6) -> int:
    """A planning figure: 1 + 3 n evaluations per session per restart (2 for BSS,
    about 1 for UDS), capped by the budget."""
    s = settings
    per = 1 + 3 * n * (s.max_length - s.initial_length)
    est = per * s.restarts
    return est if s.budget is None else min(est, s.budget)


def tune(
    spec: CostSpec,
    settings: UdeasSettings,
    engine: Engine | None = None,
    progress: Progress | None = None,
    lower: FloatArray = Z_LOWER,
    upper: FloatArray = Z_UPPER,
    interrupt: GracefulInterrupt | None = None,
) -> TuningResult:
    """Minimise the penalised C over z in [lower, upper] (Section 5.1 ranges).

    With ``interrupt`` installed, Ctrl-C ends the search cleanly (status
    "interrupted") and the result holds the best run so far.
    """
    spec = spec.validated()
    eng = engine or SerialEngine()
    fn = ControllerCost(spec)
    runs: list[CostResult] = []
    best_value = math.inf

    def batch(points: Sequence[FloatArray]) -> list[float]:
        nonlocal best_value

        finished: dict[int, CostResult] = {}

        def done(i: int, r: CostResult) -> None:
            nonlocal best_value
            finished[i] = r
            best_value = min(best_value, r.value)
            if progress is not None:
                progress(r, best_value)

        if interrupt is not None:
            if interrupt.requested:
                raise KeyboardInterrupt
            interrupt.in_batch = True
        try:
            results = eng.map(fn, points, done)
        finally:
            if interrupt is not None:
                interrupt.in_batch = False
            # In evaluation (input) order, so runs[k] is evaluation k + 1.
            runs.extend(finished[i] for i in sorted(finished))
        return [r.value for r in results]

    start = time.perf_counter()
    res = minimize(batch, np.asarray(lower), np.asarray(upper), settings)
    by_z = {r.z: r for r in runs}
    best = by_z.get(tuple(float(v) for v in res.x))
    best_z = res.x
    if res.status == "interrupted" and runs:
        # Runs that finished in the interrupted round count too.
        late = min(runs, key=lambda r: r.value)
        if best is None or late.value < best.value:
            best, best_z = late, np.asarray(late.z)
    # uDEAS counts the rounds it completed; runs that finished inside an
    # interrupted round were simulated and kept, so they count too.
    evaluations = len(runs) if res.status == "interrupted" else res.evaluations
    return TuningResult(
        best_z=best_z,
        best=best,
        status=res.status,
        evaluations=evaluations,
        requests=res.requests,
        wall_time=time.perf_counter() - start,
        history=res.history,
        restarts=res.restarts,
        runs=runs,
        settings=res.settings,
    )


class GracefulInterrupt:
    """Ctrl-C handling for a tuning in the main thread.

    While installed, the first SIGINT sets ``requested``; if it arrives while a
    batch is being evaluated it raises KeyboardInterrupt there (the engine
    cancels the queued runs and uDEAS returns the best so far), otherwise the
    next batch raises it before starting. A second SIGINT aborts at once.
    """

    def __init__(self) -> None:
        self.requested = False
        self.in_batch = False
        self._previous: object = None

    def _handler(self, signum: int, frame: object) -> None:
        del signum, frame
        if self.requested or self.in_batch:
            self.requested = True
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> GracefulInterrupt:
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc: object) -> None:
        import signal

        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)  # type: ignore[arg-type]
            self._previous = None
