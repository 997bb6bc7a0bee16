"""The state panel of the live viewer (same colour rules as :mod:`selfmotion.viewer.panels`)."""

from __future__ import annotations

import math

import numpy as np

from selfmotion.viewer.panels import STYLE, bar, margin_levels, ratio_levels
from selfmotion.viewer.sources import FAULT_CURRENT_A, FloatArray, RobotModel, motor_currents

__all__ = ["live_panel_html"]


def live_panel_html(robot: RobotModel, s: dict[str, FloatArray], frame: int) -> str:
    """The panel of one pushed state ``s`` (the fields of ``live.Slot``)."""
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    q = s["q"]
    t = float(s["t"][0])
    out = [f'<div class="sm-panel" data-frame="{frame}" data-t="{t:.4f}">',
           f'<div class="sm-h">t = {t:.3f} s (live)</div>',
           '<div class="sm-h">joints (rad)</div>']  # fmt: skip
    for i, level in enumerate(margin_levels(q, lower, upper)):
        frac = float((q[i] - lower[i]) / (upper[i] - lower[i]))
        out.append(bar("joint", i + 1, frac, level, f"q{i + 1}", f"{q[i]:+.3f}"))
    tau = s["tau"]
    if np.isfinite(tau).all():
        if robot.name == "wam7":
            cur = motor_currents(tau[None, :])[0]
            load, unit, vals = np.abs(cur) / FAULT_CURRENT_A, "A", cur
            out.append(f'<div class="sm-h">motor current / {FAULT_CURRENT_A:g} A fault</div>')
        else:
            lim = np.asarray(robot.model.effortLimit, dtype=float)
            load, unit, vals = np.abs(tau) / lim, "Nm", tau
            out.append('<div class="sm-h">torque / effort limit</div>')
        for i, level in enumerate(ratio_levels(load)):
            out.append(bar("torque", i + 1, float(load[i]), level, f"j{i + 1}",
                            f"{vals[i]:+.2f} {unit}"))  # fmt: skip
    e = s["e"]
    if np.isfinite(e).all():
        out.append(f'<div class="sm-row" data-kind="error">|e| = {1e3 * np.linalg.norm(e):.2f}'
                   " mm</div>")  # fmt: skip
    w = s["w"]
    if np.isfinite(w).all():
        out.append('<div class="sm-h">W (diagonal)</div>')
        wmax = float(np.max(np.abs(w))) or 1.0
        out += [bar("w", i + 1, float(w[i] / wmax), "green", f"w{i + 1}", f"{w[i]:.3f}")
                for i in range(w.size)]  # fmt: skip
    beta = s["beta"]
    if beta.size and np.isfinite(beta).all():
        out.append('<div class="sm-h">beta</div>')
        bmax = float(np.max(np.abs(beta))) or 1.0
        for i, b in enumerate(beta):
            level = "red" if b <= 0.0 or not math.isfinite(b) else "green"
            out.append(bar("beta", i + 1, float(b / bmax), level, f"b{i + 1}", f"{b:.4f}"))
    out.append("</div>")
    return STYLE + "".join(out)
