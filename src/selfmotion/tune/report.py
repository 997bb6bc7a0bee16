"""Writing a tuning: ``tuning.json``, ``runs.csv`` and ``convergence.png``."""

from __future__ import annotations

import csv
import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from selfmotion.fuzzy.membership import PAPER_Z, Z_LOWER, Z_UPPER
from selfmotion.tune.cost import CostSpec
from selfmotion.tune.tuner import TuningResult


def _finite(v: float) -> float | None:
    return v if v == v and abs(v) != float("inf") else None


def tuning_dict(result: TuningResult, spec: CostSpec, engine: str, workers: int) -> dict[str, Any]:
    """The content of tuning.json (``best_z`` is what ``reproduce --z`` reads)."""
    best = result.best
    at_bound = [
        "lower" if abs(z - lo) < 1e-12 else "upper" if abs(z - hi) < 1e-12 else None
        for z, lo, hi in zip(result.best_z, Z_LOWER, Z_UPPER, strict=True)
    ]
    return {
        "best_z": [float(v) for v in result.best_z],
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
              "stop_time", "stop_reason", "final_error", "t_end", "wall_time"]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(fields)
        for r in result.runs:
            w.writerow([*r.z, r.value, r.cost_c, r.outcome, r.stop_time, r.stop_reason,
                        r.final_error, r.t_end, r.wall_time])
    return path


def convergence_plot(result: TuningResult, spec: CostSpec, path: Path, title: str) -> Path:
    """Best cost against distinct evaluations, every run's cost behind it, and
    the penalty bands (B, 2B, 3B) marked."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    values = [r.value for r in result.runs]
    if values:
        ax.scatter(range(1, len(values) + 1), values, s=4, color="0.7", label="each run")
    if result.history:
        xs = [h.evaluations for h in result.history] + [max(result.evaluations, 1)]
        ys = [h.best_f for h in result.history] + [result.history[-1].best_f]
        ax.step(xs, ys, where="post", color="tab:blue", lw=1.8, label="best so far")
    b = spec.penalty_base
    for k, lab in ((1, "lost task"), (2, "stopped")):
        ax.axhline(k * b, color="tab:red", lw=0.8, ls=":")
        ax.text(1, k * b * 1.05, f"{lab} (>= {k}B)", color="tab:red", fontsize=8)
    ax.set_yscale("log")
    ax.set_xlabel("distinct cost evaluations (closed-loop runs)")
    ax.set_ylabel("cost: C (33) if feasible, else penalty")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write_tuning(
    result: TuningResult, spec: CostSpec, out: Path, engine: str, workers: int
) -> dict[str, Any]:
    """tuning.json, runs.csv, convergence.png in ``out``; returns the JSON dict."""
    data = tuning_dict(result, spec, engine, workers)
    (out / "tuning.json").write_text(json.dumps(data, indent=2))
    write_runs_csv(result, out / "runs.csv")
    convergence_plot(result, spec, out / "convergence.png",
                     f"uDEAS on {spec.source.name} ({result.status})")
    return data
