"""Comparison plots of a benchmark: success rates and error distributions."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

__all__ = [
    "clearance_distributions",
    "error_distributions",
    "margin_distributions",
    "success_rates",
]

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from selfmotion.core.output import save_figure


def success_rates(summary: dict[str, Any], path: Path, title: str) -> Path:
    """Bar chart: success and completed rate per controller, and the feasibility
    ceiling (dashed) when the summary has one."""
    cs = summary["controllers"]
    names = list(cs)
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(names)), 4.0))
    ax.bar(x - 0.2, [cs[n]["success_rate"] * 100 for n in names], 0.4, label="success")
    ax.bar(x + 0.2, [cs[n]["completed_rate"] * 100 for n in names], 0.4, label="completed")
    ceiling = summary.get("feasibility", {}).get("ceiling")
    if ceiling is not None:
        ax.axhline(100 * ceiling, color="k", ls="--", lw=1.0,
                   label=f"feasible ({100 * ceiling:.1f}%)")
    ax.set_xticks(x, names, rotation=30, ha="right")
    ax.set_ylabel("% of scenarios")
    ax.set_ylim(0, 128)  # room above the 100 % bars for the legend
    ax.set_yticks(range(0, 101, 20))
    ax.set_title(title)
    ax.legend(loc="upper right", ncol=3)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def error_distributions(
    rows: Sequence[dict[str, Any]], controllers: Sequence[str], path: Path, title: str
) -> Path:
    """Box plots (log scale) of RMS and final tracking error per controller.

    Errors below 1e-6 m are drawn at 1e-6 m (the plot's floor).
    """
    fig, axes = plt.subplots(1, 2, figsize=(max(8.0, 1.4 * len(controllers)), 4.2), sharey=True)
    for ax, key, label in zip(
        axes, ("rms_error", "final_error"), ("RMS error (m)", "final error (m)"), strict=True
    ):
        data = [
            np.clip(
                [r[key] for r in rows if r["controller"] == c and np.isfinite(r[key])], 1e-6, None
            )
            for c in controllers
        ]
        ax.boxplot(data, tick_labels=list(controllers), showfliers=True)
        ax.set_yscale("log")
        ax.set_title(label)
        ax.tick_params(axis="x", rotation=45)
        for lbl in ax.get_xticklabels():
            lbl.set_horizontalalignment("right")
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def margin_distributions(
    rows: Sequence[dict[str, Any]], controllers: Sequence[str], path: Path, title: str
) -> Path:
    """Box plots of the minimum joint-limit margin (rad) per controller."""
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(controllers)), 4.0))
    data = [[r["min_limit_margin"] for r in rows if r["controller"] == c] for c in controllers]
    ax.boxplot(data, tick_labels=list(controllers))
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_ylabel("min limit margin (rad)")
    ax.set_title(title)
    ax.tick_params(axis="x", rotation=30)
    for lbl in ax.get_xticklabels():
        lbl.set_horizontalalignment("right")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def clearance_distributions(
    rows: Sequence[dict[str, Any]],
    controllers: Sequence[str],
    path: Path,
    title: str,
    d_safe: float | None = None,
) -> Path:
    """Per controller, every run's minimum link-obstacle clearance (m) on the
    scenarios feasible by construction (box plot with the runs as dots; contact
    runs, clearance <= 0, in red), with 0 and ``d_safe`` as lines. Only runs
    with a scene (``obstacle_feasible`` set) are drawn."""
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(controllers)), 4.2))
    data = []
    for i, c in enumerate(controllers):
        vals = np.array([
            r["min_clearance"] for r in rows
            if r["controller"] == c and r.get("obstacle_feasible") == "feasible"
            and isinstance(r["min_clearance"], int | float) and np.isfinite(r["min_clearance"])
        ])
        data.append(vals)
        if vals.size:
            jitter = np.random.default_rng(i).uniform(-0.18, 0.18, vals.size)
            hit = vals <= 0.0
            ax.plot(i + 1 + jitter[~hit], vals[~hit], ".", color="tab:blue", ms=3, alpha=0.5)
            ax.plot(i + 1 + jitter[hit], vals[hit], ".", color="tab:red", ms=3, alpha=0.7)
    ax.boxplot(data, tick_labels=list(controllers), showfliers=False)
    ax.axhline(0.0, color="tab:red", lw=0.9, label="contact (0 m)")
    if d_safe is not None:
        ax.axhline(d_safe, color="k", ls="--", lw=0.8, label=f"d_safe ({d_safe} m)")
    ax.set_ylabel("min clearance over the run (m)")
    ax.set_title(title)
    ax.tick_params(axis="x", rotation=30)
    for lbl in ax.get_xticklabels():
        lbl.set_horizontalalignment("right")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
