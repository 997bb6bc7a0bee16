"""Experiment figures beyond report/figures.py: the motor currents against the
3.91 A fault level, and Fig. 6(a) with the arm after a safety stop."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from selfmotion.report.figures import STYLE
from selfmotion.sim.log import RunLog
from selfmotion.validation import FloatArray


def motor_currents(
    currents: Mapping[str, tuple[FloatArray, FloatArray]],
    level: float,
    path: Path,
    title: str,
    stops: Mapping[str, float | None] | None = None,
) -> Path:
    """I_1..I_n (A) per controller (per control step, the largest-magnitude value
    over its physics steps) with the fault level +-``level`` drawn."""
    first = next(iter(currents.values()))[1]
    n = first.shape[1] if first.ndim == 2 else 7
    fig, axes_ = plt.subplots(n, 1, figsize=(7, 1.2 * n + 0.8), sharex=True)
    axes: Any = axes_
    for i, ax in enumerate(axes):
        for name, (t, cur) in currents.items():
            style: dict[str, Any] = dict(lw=1.1)
            style.update(STYLE.get(name, dict(color="k", ls="-")))
            if cur.size:
                ax.plot(t, cur[:, i], label=name, **style)
            stop = (stops or {}).get(name)
            if stop is not None:
                ax.axvline(stop, color=style["color"], lw=0.8, alpha=0.6, ls=":")
        for sign in (-1.0, 1.0):
            ax.axhline(sign * level, color="0.3", lw=0.8, ls="-.")
        peaks = [np.nanmax(np.abs(c[:, i])) for _, c in currents.values() if c.size]
        top = 1.1 * max([level, *peaks])
        ax.set_ylim(-top, top)
        ax.set_ylabel(f"$I_{i + 1}$ (A)", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=7, loc="upper right", ncol=2)
    axes[-1].set_xlabel("t (s)")
    finite = [np.nanmax(np.abs(c)) for _, c in currents.values() if c.size]
    peak = max(finite) if finite else 0.0
    fig.suptitle(
        f"{title} (dash-dot: fault level {level:.2f} A; peak |I| {peak:.2f} A)", fontsize=9
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def joint_angles_after_stop(
    logs: Mapping[str, RunLog],
    coasts: Mapping[str, RunLog],
    lower: FloatArray,
    upper: FloatArray,
    path: Path,
    title: str,
) -> Path:
    """Fig. 6(a): q_1..q_n of each controller with the joint limits, and, for a run
    the safety system stopped, the arm after the stop with its motors off
    (thin dotted line in the controller's colour), as in the paper's Fig. 6(a)."""
    n = lower.size
    fig, axes_ = plt.subplots(n, 1, figsize=(7, 1.35 * n + 0.8), sharex=True)
    axes: Any = axes_
    horizon = max(float(log.meta.get("t_final", log.t[-1])) for log in logs.values())
    for i, ax in enumerate(axes):
        for name, log in logs.items():
            style = dict(STYLE.get(name, dict(color="k", ls="-", lw=1.3)))
            stop = log.meta.get("stop")
            label = f"{name} (stopped at {stop['time']:.3f} s)" if stop else f"{name} (completed)"
            ax.plot(log.t, log.q[:, i], label=label, **style)
            if stop:
                ax.axvline(stop["time"], color=style["color"], lw=0.8, alpha=0.6, ls=":")
            coast = coasts.get(name)
            if coast is not None:
                ax.plot(coast.t, coast.q[:, i], color=style["color"], ls=":", lw=1.2,
                        label=f"{name}, motors off after the stop")  # fmt: skip
        for bound in (lower[i], upper[i]):
            ax.axhline(bound, color="0.3", lw=0.8, ls="-.")
        ax.set_ylabel(f"$q_{i + 1}$ (rad)", fontsize=8)
        ax.tick_params(labelsize=7)
        pad = 0.08 * (upper[i] - lower[i])
        ax.set_ylim(lower[i] - pad, upper[i] + pad)
    axes[0].legend(fontsize=6.5, loc="upper right", ncol=2)
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(0.0, horizon)
    fig.suptitle(title + " (dash-dot: joint limits, dotted: stop)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
