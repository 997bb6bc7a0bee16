"""The runs behind docs/experiment.md's tables and the metrics each table quotes.

:func:`run_case` runs one controller on one :class:`~selfmotion.studies.experiment_cases.Case`
through the experiment study and returns its metrics (a dict, JSON-able);
:func:`run_all` runs every case, in processes; :func:`ideal_runs` gives
``selfmotion reproduce``'s rigid-body runs the doc quotes for comparison.
:mod:`selfmotion.report.experiment_table` renders the tables.

Metrics: the stop (rule, time, joint or motor) as the safety system logged
it; min beta over the run and its index; the smallest joint-limit margin of
the measured q (rad) and its joint; |e| at the last sample (m); "past the
limit" = the largest overshoot of a limit (rad) and the time spent beyond it;
the peak instantaneous |I| after the start-up transient (t >= 0.1 s) and in
0.45 to 0.8 s (A, per control step the largest magnitude over its physics
steps, as the safety system records them).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np

from selfmotion.methods.options import ControllerOptions, Kind
from selfmotion.robot.wam import FAULT_CURRENT_A, joint_to_motor_current
from selfmotion.studies.experiment import experiment
from selfmotion.studies.experiment_cases import KINDS, Case, cases, settings
from selfmotion.studies.reproduction import ReproductionSettings, reproduce
from selfmotion.subtasks.apf import Projection

__all__ = [
    "STARTUP_END",
    "STOP_WINDOW",
    "ExperimentTable",
    "ideal_runs",
    "run_all",
    "run_case",
]

STARTUP_END = 0.1  # s: the start-up current transient is over by then (docs/experiment.md)
STOP_WINDOW = (0.45, 0.8)  # s: around the q1 limit, for the joint-stop stiffness rows


def _peak(t: np.ndarray, current: np.ndarray, lo: float, hi: float) -> dict[str, Any] | None:
    """Largest |I| (A) with lo <= t < hi, its motor (1-based) and motor 1's peak."""
    rows = (t >= lo) & (t < hi)
    if not rows.any():
        return None
    window = np.abs(current[rows])
    motor = int(np.argmax(window.max(axis=0)))
    return {"value": float(window.max()), "motor": motor + 1, "motor1": float(window[:, 0].max())}


def run_case(case: Case, kind: Kind) -> dict[str, Any]:
    """One controller on one configuration, through the experiment study; its metrics."""
    start = time.perf_counter()
    try:
        study = experiment(settings(case, kind))
    except Exception as exc:  # a run that raises is an outcome to report, not to hide
        return {
            "case": case.key,
            "kind": kind,
            "status": "error",
            "stop": None,
            "error": f"{type(exc).__name__}: {exc}",
            "wall_time": time.perf_counter() - start,
        }
    wall = time.perf_counter() - start
    run = study.runs[kind]
    log, stop = run.result.log, run.result.stop
    robot = study.scenario.robot
    margin = np.minimum(log.q - robot.lower, robot.upper - log.q)  # (rows, n), rad
    worst = int(np.nanargmin(np.nanmin(margin, axis=0)))
    past = np.nanmax(-margin, axis=0)
    past_joint = int(np.nanargmax(past))
    beta_min = np.nanmin(log.beta, axis=0)
    t_i, current = run.current_t, run.current
    over = np.abs(current) > FAULT_CURRENT_A
    rows_over = over.any(axis=1)  # control steps with an instantaneous |I| > 3.91 A
    startup_over = rows_over.size if rows_over.all() else int(np.argmin(rows_over))
    command = joint_to_motor_current(log.tau[0])
    return {
        "case": case.key,
        "kind": kind,
        "engine": log.meta.get("engine"),
        "status": run.result.status,
        "stop": None if stop is None else stop.to_dict(),
        "t_end": float(log.t[-1]),
        "min_beta": float(np.nanmin(beta_min)),
        "min_beta_index": int(np.nanargmin(beta_min)) + 1,
        "min_margin": float(np.nanmin(margin)),
        "min_margin_joint": worst + 1,
        "past_limit": float(max(past[past_joint], 0.0)),
        "past_limit_joint": past_joint + 1,
        "time_past_limit": float(np.count_nonzero(margin[:, past_joint] < 0.0) * case.dt),
        "final_error": float(np.linalg.norm(log.e[-1])),
        "peak_after_startup": _peak(t_i, current, STARTUP_END, np.inf),
        "peak_stop_window": _peak(t_i, current, *STOP_WINDOW),
        "peak_overall": _peak(t_i, current, -np.inf, np.inf),
        "startup_time_above_fault": float(startup_over * case.dt),
        "first_overcurrent": run.first_overcurrent(),
        "tau0": [float(v) for v in log.tau[0]],
        "command_current0": [float(v) for v in command],
        "velocity_gain_K": study.summary["velocity_gain_K"] if case.gain_cap is not None else None,
        "wall_time": wall,
    }


def _job(job: tuple[Case, Kind]) -> dict[str, Any]:
    return run_case(*job)


def ideal_runs() -> dict[str, dict[str, Any]]:
    """``selfmotion reproduce``'s dynamic runs (dt = 1 ms), for the doc's comparison."""
    out: dict[str, dict[str, Any]] = {}
    projections: tuple[Projection, ...] = ("eq45", "sec51")
    for projection in projections:
        study = reproduce(ReproductionSettings(options=ControllerOptions(projection=projection)))
        robot = study.scenario.robot
        for kind in KINDS:
            res = study.runs[kind]
            margin = np.minimum(res.log.q - robot.lower, robot.upper - res.log.q)
            out[f"{projection}/{kind}"] = {
                "status": res.status,
                "stop": None if res.stop is None else res.stop.to_dict(),
                "min_margin": float(np.nanmin(margin)),
                "engine": res.log.meta.get("engine"),
            }
    return out


@dataclass(frozen=True)
class ExperimentTable:
    """Every run's metrics keyed by (case key, controller), the cases, the ideal runs
    (empty if skipped), the wall time (s) and the worker count."""

    results: dict[tuple[str, str], dict[str, Any]]
    cases: list[Case]
    ideal: dict[str, dict[str, Any]]
    wall_time: float
    workers: int

    def runs(self) -> list[dict[str, Any]]:
        """The runs' metrics, in the cases' order."""
        return [
            self.results[(c.key, k)]
            for c in self.cases
            for k in c.kinds
            if (c.key, k) in self.results
        ]


def run_all(
    workers: int = 2,
    ideal: bool = True,
    selected: Sequence[Case] | None = None,
    progress: Callable[[dict[str, Any], int, int], None] | None = None,
) -> ExperimentTable:
    """Every case (or ``selected``) with each of its controllers, on ``workers``
    processes (1: in this one); ``progress(metrics, done, total)`` after each run."""
    all_cases = list(cases() if selected is None else selected)
    jobs = [(c, k) for c in all_cases for k in c.kinds]
    start = time.perf_counter()
    runs: list[dict[str, Any]] = []

    def done(r: dict[str, Any]) -> None:
        runs.append(r)
        if progress is not None:
            progress(r, len(runs), len(jobs))

    if workers == 1:
        for j in jobs:
            done(_job(j))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for future in as_completed([pool.submit(_job, j) for j in jobs]):
                done(future.result())
    results = {(r["case"], r["kind"]): r for r in runs}
    ideal_data = ideal_runs() if ideal else {}
    return ExperimentTable(results, all_cases, ideal_data, time.perf_counter() - start, workers)
