"""The paper's Figs. 4(a), 4(b) and 5 from two run logs."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from selfmotion.sim.log import RunLog
from selfmotion.validation import FloatArray

STYLE = {"conventional": dict(color="tab:red", ls="--"), "proposed": dict(color="tab:blue", ls="-")}


def _style(name: str) -> dict[str, Any]:
    return dict(STYLE.get(name, dict(color="k", ls="-")))


def _horizon(logs: Mapping[str, RunLog]) -> float:
    """The planned horizon of the runs (s), so stopped runs show how early they stopped."""
    return max(float(log.meta.get("t_final", log.t[-1])) for log in logs.values())


def _stop_mark(ax: plt.Axes, log: RunLog, name: str) -> None:
    stop = log.meta.get("stop")
    if stop:
        ax.axvline(stop["time"], color=_style(name)["color"], lw=0.8, alpha=0.6, ls=":")


def joint_angles(
    logs: Mapping[str, RunLog], lower: FloatArray, upper: FloatArray, path: Path, title: str
) -> Path:
    """Fig. 4(a): q_1..q_n of each controller with the joint limits drawn."""
    n = lower.size
    fig, axes_ = plt.subplots(n, 1, figsize=(7, 1.35 * n + 0.8), sharex=True)
    axes: Any = axes_
    for i, ax in enumerate(axes):
        for name, log in logs.items():
            ax.plot(log.t, log.q[:, i], label=name, lw=1.3, **_style(name))
            _stop_mark(ax, log, name)
        for bound in (lower[i], upper[i]):
            ax.axhline(bound, color="0.3", lw=0.8, ls="-.")
        ax.set_ylabel(f"$q_{i + 1}$ (rad)", fontsize=8)
        ax.tick_params(labelsize=7)
        pad = 0.08 * (upper[i] - lower[i])
        ax.set_ylim(lower[i] - pad, upper[i] + pad)
    axes[0].legend(fontsize=7, loc="upper right", ncol=3)
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(0.0, _horizon(logs))
    fig.suptitle(title + " (dash-dot: joint limits, dotted: stop)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def subtask_functions(logs: Mapping[str, RunLog], path: Path, title: str) -> Path:
    """Fig. 4(b): beta_1..beta_8 of each controller; the objective is beta_i > 0."""
    first = next(iter(logs.values()))
    j = first.beta.shape[1]
    fig, axes_ = plt.subplots(j, 1, figsize=(7, 1.2 * j + 0.8), sharex=True)
    axes: Any = axes_
    for i, ax in enumerate(axes):
        for name, log in logs.items():
            ax.plot(log.t, log.beta[:, i], label=name, lw=1.3, **_style(name))
            _stop_mark(ax, log, name)
        ax.axhline(0.0, color="0.3", lw=0.8, ls="-.")
        label = f"$\\beta_{i + 1}$" + (r" (m$^3$)" if i == j - 1 else "")
        ax.set_ylabel(label, fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=7, loc="upper right", ncol=3)
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(0.0, _horizon(logs))
    fig.suptitle(
        title + r" ($\beta_1..\beta_7$ joint limits (62), $\beta_8$ manipulability (63))",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def tracking_errors(logs: Mapping[str, RunLog], path: Path, title: str) -> Path:
    """Fig. 5: e_1, e_2, e_3 = x_d - x (m) of each controller."""
    fig, axes_ = plt.subplots(3, 1, figsize=(7, 5.2), sharex=True)
    axes: Any = axes_
    for i, ax in enumerate(axes):
        for name, log in logs.items():
            ax.plot(log.t, log.e[:, i], label=name, lw=1.3, **_style(name))
            _stop_mark(ax, log, name)
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_ylabel(f"$e_{i + 1}$ (m)")
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(0.0, _horizon(logs))
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
