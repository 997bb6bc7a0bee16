"""The feasibility oracle inside a benchmark: one verdict per scenario.

``selfmotion benchmark`` asks the oracle (:mod:`selfmotion.feasibility`,
docs/feasibility.md) about every scenario it runs, with the same robot, seed, index
and generator settings, and the benchmark's success tolerances as the oracle's (the
position tolerance, and the angle tolerance that a pose scenario's verdict is judged
on: the pose oracle, docs/feasibility.md "Pose tasks"). The jobs are the oracle's
own :class:`~selfmotion.feasibility.batch.BatchJob` s, run on the benchmark's engine
next to the runs, through the oracle's per-scenario cache (``--feasibility-cache``,
else ``$SELFMOTION_CACHE``, else ``~/.cache/selfmotion/feasibility``), so a rerun
reads the verdicts back and solves nothing.

Nothing here makes the benchmark fail: without casadi (the ``feasibility``
extra) every scenario is ``unknown`` and :attr:`FeasibilityResult.reason`
says why; a job that raises (casadi missing on a cluster worker, a cache that
cannot be written) gives ``unknown`` with the error in its ``note``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from selfmotion.bench.config import BenchmarkConfig
from selfmotion.core.errors import SelfmotionError

if TYPE_CHECKING:
    from selfmotion.bench.feasibility_batch import BatchJob
    from selfmotion.feasibility.oracle_settings import OracleSettings

__all__ = [
    "VERDICTS",
    "FeasibilityOptions",
    "FeasibilityResult",
    "casadi_missing",
    "collect",
    "feasibility_job",
    "feasibility_jobs",
    "oracle_settings",
    "unavailable",
]

VERDICTS = ("feasible", "infeasible", "unknown")


@dataclass(frozen=True)
class FeasibilityOptions:
    """How the benchmark asks the oracle: ``cache`` folder (None: $SELFMOTION_CACHE,
    else ~/.cache/selfmotion/feasibility), ``use_cache``, and ``settings``
    (None: the oracle's defaults with the benchmark's tolerance; a given
    ``settings``' tolerance is replaced by the benchmark's too)."""

    cache: str | None = None
    use_cache: bool = True
    settings: OracleSettings | None = None


@dataclass
class FeasibilityResult:
    """Per scenario index its verdict; the oracle's rows (index order, each with
    ``cached``); ``reason`` when the oracle could not run at all (then every
    verdict is ``unknown``); the cache folder and the oracle settings used."""

    verdicts: dict[int, str]
    rows: list[dict[str, Any]] = field(default_factory=list)
    reason: str | None = None
    cache_dir: str | None = None
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def cached(self) -> int:
        return sum(bool(r.get("cached")) for r in self.rows)

    @property
    def solve_time(self) -> float:
        """Oracle seconds spent on the verdicts that were not in the cache (summed over jobs)."""
        return float(sum(float(r.get("solve_time", 0.0) or 0.0)
                         for r in self.rows if not r.get("cached")))

    def counts(self) -> dict[str, int]:
        return {v: sum(s == v for s in self.verdicts.values()) for v in VERDICTS}

    def summary_fields(self) -> dict[str, Any]:
        """What summary.json records about the oracle itself."""
        notes = sorted({str(r["note"]) for r in self.rows
                        if r.get("status") == "unknown" and r.get("note")})
        return {
            "reason": self.reason,
            "cache_dir": self.cache_dir,
            "cached": self.cached,
            "solved": len(self.rows) - self.cached,
            "infeasible_proved": sum(
                r.get("status") == "infeasible" and bool(r.get("proved")) for r in self.rows
            ),
            "solve_time_s": self.solve_time,
            "oracle": self.settings,
            "unknown_notes": notes,
        }


def casadi_missing() -> str | None:
    """Why the oracle cannot run here (casadi missing), or None when it can."""
    from selfmotion.feasibility import _casadi

    try:
        _casadi.require_casadi()
    except SelfmotionError as exc:
        return str(exc)
    return None


def oracle_settings(config: BenchmarkConfig, options: FeasibilityOptions) -> OracleSettings:
    """The oracle's settings for ``config``: ``options.settings`` if given, else the
    oracle's defaults judged on the limits the runs' success counts (``--limits``,
    the mode, the arm's limits with this run's overrides:
    :func:`selfmotion.feasibility.arm_settings.arm_oracle_settings`); the
    benchmark's tolerance in either case."""
    from dataclasses import replace

    if options.settings is not None:
        return replace(
            options.settings,
            tolerance=config.tolerance,
            orientation_tolerance=config.orientation_tolerance,
        )
    from selfmotion.bench.robots import load_robot
    from selfmotion.feasibility.arm_settings import arm_oracle_settings

    robot = load_robot(config.robot, config.ee_frame, config.base_frame)
    base = arm_oracle_settings(robot, config.arm_limits(robot), config.limits, config.mode)
    return replace(
        base, tolerance=config.tolerance, orientation_tolerance=config.orientation_tolerance
    )


def feasibility_jobs(config: BenchmarkConfig, options: FeasibilityOptions) -> list[BatchJob]:
    """One oracle job per scenario of ``config`` (the cache folder resolved here,
    in the calling process, so workers elsewhere use the same one)."""
    from selfmotion.bench.feasibility_batch import make_jobs
    from selfmotion.feasibility.cache import cache_dir

    return make_jobs(
        config.robot,
        config.ee_frame,
        config.scenarios,
        config.seed,
        config.generator,
        oracle_settings(config, options),
        str(cache_dir(options.cache).resolve()),
        options.use_cache,
        config.base_frame,
    )


def feasibility_job(job: BatchJob) -> dict[str, Any]:
    """The oracle's row for one scenario; ``unknown`` (error in ``note``) if it raises."""
    from selfmotion.bench.feasibility_batch import check_one

    try:
        return check_one(job)
    except Exception as exc:  # the oracle must never stop the benchmark
        return {"index": job.index, "status": "unknown", "cached": False,
                "note": f"oracle failed: {type(exc).__name__}: {exc}"}


def unavailable(config: BenchmarkConfig, reason: str) -> FeasibilityResult:
    """Every scenario ``unknown`` because of ``reason``."""
    return FeasibilityResult(
        verdicts={i: "unknown" for i in range(config.scenarios)}, reason=reason
    )


def collect(
    config: BenchmarkConfig, options: FeasibilityOptions, rows: list[dict[str, Any]],
    interrupted: bool,
) -> FeasibilityResult:
    """The result of the oracle rows that came back (missing ones, after Ctrl-C, ``unknown``)."""
    from selfmotion.feasibility.cache import cache_dir
    from selfmotion.scenarios.families import POSE_FAMILIES

    rows = sorted(rows, key=lambda r: int(r["index"]))
    verdicts = {i: "unknown" for i in range(config.scenarios)}
    for r in rows:
        status = str(r.get("status", "unknown"))
        verdicts[int(r["index"])] = status if status in VERDICTS else "unknown"
    missing = config.scenarios - len(rows)
    reason = None
    if missing and interrupted:
        reason = f"interrupted: {missing} of {config.scenarios} scenarios have no verdict"
    return FeasibilityResult(
        verdicts=verdicts,
        rows=rows,
        reason=reason,
        cache_dir=str(cache_dir(options.cache).resolve()),
        settings=oracle_settings(config, options).as_dict(
            pose=any(f in POSE_FAMILIES for f in config.generator.families)
        ),
    )
