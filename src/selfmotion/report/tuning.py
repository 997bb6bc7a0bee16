"""Writing ``selfmotion tune``: ``tuning.json``, ``runs.csv`` and ``convergence.png``."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

import matplotlib

__all__ = [
    "convergence_plot",
    "tuning_dict",
    "write_runs_csv",
    "write_tuning",
    "write_tuning_study",
]

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from selfmotion.core.output import save_figure, write_csv, write_json
from selfmotion.fuzzy.membership import PAPER_Z, Z_LOWER, Z_UPPER
from selfmotion.studies.tuning import TuningStudy
from selfmotion.tune.cost import CostSpec
from selfmotion.tune.robustness import Robustness
from selfmotion.tune.tuner import TuningResult


def _finite(v: float) -> float | None:
    return v if v == v and abs(v) != float("inf") else None


def tuning_dict(result: TuningResult, spec: CostSpec, engine: str, workers: int) -> dict[str, Any]:
    """The content of tuning.json (``best_z`` is what ``reproduce --z`` reads).

    ``best_z`` is the best z that was evaluated: a tuning interrupted before
    its first run finished has no ``best_z`` key at all (not the middle of the
    box with a null cost), and ``reproduce --z`` refuses such a file."""
    best = result.best
    at_bound = None if best is None else [
        "lower" if abs(z - lo) < 1e-12 else "upper" if abs(z - hi) < 1e-12 else None
        for z, lo, hi in zip(result.best_z, Z_LOWER, Z_UPPER, strict=True)
    ]
    head: dict[str, Any] = {} if best is None else {"best_z": [float(v) for v in result.best_z]}
    return {
        **head,
        "cost": None if best is None else _finite(best.value),
        "cost_C": None if best is None else best.cost_c,
        "feasible": None if best is None else best.feasible,
        "outcome": None if best is None else best.outcome,
        "final_error_m": None if best is None else best.final_error,
        "stop_time_s": None if best is None else best.stop_time,
        "z_at_bound": at_bound,
        "paper_z": PAPER_Z.tolist(),
        "z_lower": Z_LOWER.tolist(),
        "z_upper": Z_UPPER.tolist(),
        "status": result.status,
        "evaluations": result.evaluations,
        "requests": result.requests,
        "wall_time_s": result.wall_time,
        "run_cpu_time_s": sum(r.cpu_time for r in result.runs),
        "run_wall_time_s": sum(r.wall_time for r in result.runs),
        "feasible_runs": sum(r.feasible for r in result.runs),
        "runs": len(result.runs),
        "history": [[h.evaluations, _finite(h.best_f)] for h in result.history],
        "restarts": [
            {
                "index": r.index,
                "seed": r.seed,
                "spawn_key": list(r.spawn_key),
                "status": r.status,
                "best_z": None if r.best_x is None else r.best_x.tolist(),
                "best_cost": _finite(r.best_f),
                "requests": r.evaluations,
                "final_length": r.final_length,
            }
            for r in result.restarts
        ],
        "settings": asdict(result.settings),
        "cost_spec": spec.describe(),
        "engine": engine,
        "workers": workers,
    }


def write_runs_csv(result: TuningResult, path: Path) -> Path:
    """One row per simulation, in completion order."""
    fields = ["z1", "z2", "z3", "z4", "z5", "z6", "value", "cost_C", "outcome",
              "stop_time", "stop_reason", "final_error", "t_end", "wall_time", "cpu_time"]
    rows = (
        [*r.z, r.value, r.cost_c, r.outcome, r.stop_time, r.stop_reason,
         r.final_error, r.t_end, r.wall_time, r.cpu_time]
        for r in result.runs
    )
    return write_csv(path, fields, rows)


def convergence_plot(result: TuningResult, spec: CostSpec, path: Path, title: str) -> Path:
    """Top: C (33) of every feasible run and the best feasible C so far, against
    the evaluation count. Bottom: every run's tuner cost on a log scale with the
    penalty bands [B, 2B) lost task and (2B, 3B] stopped (docs/tuning.md §3)."""
    fig, (top, bottom) = plt.subplots(
        2, 1, figsize=(7.5, 6.2), sharex=True, gridspec_kw={"height_ratios": [3, 2]}
    )
    k = list(range(1, len(result.runs) + 1))
    feas = [(i, r.cost_c) for i, r in zip(k, result.runs, strict=True) if r.feasible]
    if feas:
        top.scatter(*zip(*feas, strict=True), s=5, color="0.6", label="feasible run")
        best, xs, ys = float("inf"), [], []
        for i, c in feas:
            if c < best:
                best = c
                xs.append(i)
                ys.append(c)
        xs.append(len(result.runs))
        ys.append(best)
        top.step(xs, ys, where="post", color="tab:blue", lw=1.8, label="best feasible so far")
        top.set_title(f"{title}: best C = {best:.5g}, {len(feas)}/{len(result.runs)} feasible")
        top.legend(loc="upper right", fontsize=8)
    else:
        top.text(0.5, 0.5, "no feasible run", ha="center", va="center", transform=top.transAxes)
        top.set_title(f"{title}: no feasible run in {len(result.runs)}")
    top.set_ylabel("C (33) of feasible runs")
    top.grid(True, alpha=0.3)
    colours = {"feasible": "tab:blue", "lost_task": "tab:orange", "stopped": "tab:red"}
    for outcome, colour in colours.items():
        pts = [(i, r.value) for i, r in zip(k, result.runs, strict=True) if r.outcome == outcome]
        if pts:
            bottom.scatter(*zip(*pts, strict=True), s=4, color=colour, label=outcome)
    b = spec.penalty_base
    for m in (1, 2, 3):
        bottom.axhline(m * b, color="0.3", lw=0.7, ls=":")
    bottom.set_yscale("log")
    bottom.set_ylabel("tuner cost (penalty if infeasible)")
    bottom.set_xlabel("distinct cost evaluations (closed-loop runs)")
    bottom.grid(True, which="major", alpha=0.3)
    if bottom.get_legend_handles_labels()[0]:  # no run (interrupted at once): no legend
        bottom.legend(loc="center right", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def write_tuning(
    result: TuningResult,
    spec: CostSpec,
    out: Path,
    engine: str,
    workers: int,
    robustness: Robustness | None = None,
    interrupted: bool = False,
) -> dict[str, Any]:
    """tuning.json, runs.csv, convergence.png in ``out``, each atomically and
    tuning.json first; returns the JSON dict.

    ``robustness`` (the best z re-run from perturbed starts) goes into
    tuning.json as "robustness" (null when not measured); "interrupted" says
    whether Ctrl-C ended the command (the search's own "status" says whether
    it ended the search).
    """
    data = tuning_dict(result, spec, engine, workers)
    data["robustness"] = None if robustness is None else robustness.to_dict()
    data["interrupted"] = interrupted or result.status == "interrupted"
    write_json(out / "tuning.json", data)
    write_runs_csv(result, out / "runs.csv")
    convergence_plot(result, spec, out / "convergence.png", f"uDEAS ({result.status})")
    return data


def write_tuning_study(study: TuningStudy, out: Path) -> dict[str, Any]:
    """:func:`write_tuning` of a :class:`~selfmotion.studies.tuning.TuningStudy`."""
    s = study.settings
    return write_tuning(
        study.result, study.spec, out, s.engine, study.workers, study.robustness,
        study.interrupted,
    )
