"""The motor currents of the MuJoCo experiment against the 3.91 A fault level
(``currents.png``). Fig. 6(a) with the arm after a safety stop is
:func:`selfmotion.report.figures.joint_angles` with ``after_stop``."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

__all__ = ["motor_currents"]

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from selfmotion.core.output import save_figure
from selfmotion.core.validation import FloatArray
from selfmotion.report.figures import STYLE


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
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path
