"""The paper's Figs. 4(a), 4(b) and 5 from two run logs."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

__all__ = [
    "STYLE",
    "clearance_over_time",
    "joint_angles",
    "subtask_functions",
    "tracking_errors",
    "weights_and_null_space_error",
]

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from selfmotion.core.output import save_figure
from selfmotion.core.validation import FloatArray
from selfmotion.sim.log import RunLog

# The conventional run is drawn above the proposed one: until it stops the two
# often coincide, and a dashed line on top keeps both visible.
STYLE = {
    "conventional": dict(color="tab:red", ls="--", lw=1.8, zorder=3),
    "proposed": dict(color="tab:blue", ls="-", lw=1.3, zorder=2),
}


def _label(name: str, log: RunLog) -> str:
    stop = log.meta.get("stop")
    return f"{name} (stopped at {stop['time']:.3f} s)" if stop else f"{name} (completed)"


def _style(name: str) -> dict[str, Any]:
    return dict(STYLE.get(name, dict(color="k", ls="-", lw=1.3)))


def _horizon(logs: Mapping[str, RunLog]) -> float:
    """The planned horizon of the runs (s), so stopped runs show how early they stopped."""
    return max(float(log.meta.get("t_final", log.t[-1])) for log in logs.values())


def _stop_mark(ax: plt.Axes, log: RunLog, name: str) -> None:
    stop = log.meta.get("stop")
    if stop:
        ax.axvline(stop["time"], color=_style(name)["color"], lw=0.8, alpha=0.6, ls=":")


def joint_angles(
    logs: Mapping[str, RunLog],
    lower: FloatArray,
    upper: FloatArray,
    path: Path,
    title: str,
    after_stop: Mapping[str, RunLog] | None = None,
) -> Path:
    """Fig. 4(a) / 6(a): q_1..q_n of each controller with the joint limits drawn.

    ``after_stop`` maps a controller to the arm's motion after its run was
    stopped (motors off, as in the paper's Fig. 6(a)), drawn as a thin dotted
    line in the controller's colour.
    """
    n = lower.size
    coasts = after_stop or {}
    fig, axes_ = plt.subplots(n, 1, figsize=(7, 1.35 * n + 0.8), sharex=True)
    axes: Any = axes_
    for i, ax in enumerate(axes):
        for name, log in logs.items():
            style = _style(name)
            ax.plot(log.t, log.q[:, i], label=_label(name, log), **style)
            _stop_mark(ax, log, name)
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
    if coasts:
        axes[0].legend(fontsize=6.5, loc="upper right", ncol=2)
    else:
        axes[0].legend(fontsize=7, loc="upper right", ncol=3)
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(0.0, _horizon(logs))
    fig.suptitle(title + " (dash-dot: joint limits, dotted: stop)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def subtask_functions(
    logs: Mapping[str, RunLog], path: Path, title: str, count: int | None = None
) -> Path:
    """Fig. 4(b): beta_1..beta_8 of each controller; the objective is beta_i > 0.
    ``count``: plot the first ``count`` columns only (the paper's, when obstacle
    rows follow; clearance_over_time draws those)."""
    first = next(iter(logs.values()))
    j = first.beta.shape[1] if count is None else count
    fig, axes_ = plt.subplots(j, 1, figsize=(7, 1.2 * j + 0.8), sharex=True)
    axes: Any = axes_
    for i, ax in enumerate(axes):
        for name, log in logs.items():
            ax.plot(log.t, log.beta[:, i], label=_label(name, log), **_style(name))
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
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def tracking_errors(logs: Mapping[str, RunLog], path: Path, title: str) -> Path:
    """Fig. 5: e_1, e_2, e_3 = x_d - x (m) of each controller."""
    fig, axes_ = plt.subplots(3, 1, figsize=(7, 5.2), sharex=True)
    axes: Any = axes_
    for i, ax in enumerate(axes):
        for name, log in logs.items():
            ax.plot(log.t, log.e[:, i], label=_label(name, log), **_style(name))
            _stop_mark(ax, log, name)
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_ylabel(f"$e_{i + 1}$ (m)")
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(0.0, _horizon(logs))
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def weights_and_null_space_error(log: RunLog, path: Path, title: str) -> Path:
    """w_i(t) of W and |e_N(i)|(t) (20) for one run: what the fuzzy rules saw and did."""
    fig, axes_ = plt.subplots(2, 1, figsize=(7, 5.2), sharex=True)
    axes: Any = axes_
    n = log.w.shape[1]
    for i in range(n):
        axes[0].plot(log.t, log.w[:, i], lw=1.1, label=f"$w_{i + 1}$")
        axes[1].semilogy(log.t, np.abs(log.e_n[:, i]) + 1e-12, lw=1.1, label=f"$|e_{{N{i + 1}}}|$")
    axes[1].semilogy(log.t, np.abs(log.e_n).sum(axis=1) + 1e-12, "k--", lw=1.2, label="sum")
    axes[0].set_ylabel("$w_i$")
    axes[1].set_ylabel("$|\\dot e_N(i)|$ (rad/s)")
    axes[1].set_ylim(1e-6, None)
    axes[0].legend(fontsize=7, ncol=7, loc="upper right")
    axes[1].legend(fontsize=7, ncol=4, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(0.0, float(log.meta.get("t_final", log.t[-1])))
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def clearance_over_time(
    logs: Mapping[str, RunLog],
    columns: slice,
    labels: list[str],
    path: Path,
    title: str,
    d_safe: float,
    length_scale: float = 1.0,
) -> Path:
    """For runs with a scene: the link-obstacle distances d_k(t) (m) of each
    controller, read from the logged obstacle-subtask columns ``columns``
    (beta_k = (d_k - d_safe) / length_scale, so d_k = d_safe + length_scale beta_k).

    Top: min over the pairs, one line per controller, with 0 (contact) and
    d_safe; bottom: every pair of each controller, thin, labelled by the pair of
    the first controller's closest approach.
    """
    fig, axes_ = plt.subplots(2, 1, figsize=(7, 5.4), sharex=True)
    axes: Any = axes_
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for c, (name, log) in enumerate(logs.items()):
        d = d_safe + length_scale * log.beta[:, columns]
        style = _style(name) if name in STYLE else dict(color=colours[c % len(colours)], lw=1.3)
        axes[0].plot(log.t, d.min(axis=1), label=_label(name, log), **style)
        _stop_mark(axes[0], log, name)
        order = np.argsort(d.min(axis=0))
        for rank, k in enumerate(order[:4]):
            axes[1].plot(log.t, d[:, k], color=style["color"], lw=0.9, alpha=1.0 - 0.2 * rank,
                         label=f"{name}: {labels[k]}")  # fmt: skip
    for ax in axes:
        ax.axhline(0.0, color="tab:red", lw=0.8, ls="-.")
        ax.axhline(d_safe, color="0.3", lw=0.8, ls="--")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("min clearance (m)")
    axes[1].set_ylabel("closest pairs (m)")
    axes[0].legend(fontsize=7, loc="upper right")
    axes[1].legend(fontsize=6, loc="upper right", ncol=2)
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(0.0, _horizon(logs))
    fig.suptitle(title + f" (dash-dot: contact, dashed: d_safe = {d_safe} m)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
