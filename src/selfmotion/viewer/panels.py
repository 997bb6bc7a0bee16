"""The state panel of one instant, as an HTML fragment (the same in the live
viewer and in the exported page).

Colour rules (written down in docs/viewer.md):

* joint angle bar: the margin m = min(q - q_min, q_max - q) / (q_max - q_min);
  red at or past the limit (m <= 2 %), orange near it (m < 10 %), green otherwise;
* torque bar: |tau_i| / effort limit, or for the WAM (whose model has no effort
  limit) the motor current |I_i| / 3.91 A, the WAM's fault current (paper,
  Section 5.2); red >= 100 %, orange >= 80 %, green otherwise;
* beta_i: red when beta_i <= 0 (the subtask's constraint is not met).
"""

from __future__ import annotations

import html
import math

import numpy as np

from selfmotion.viewer.recording import Recording, Track
from selfmotion.viewer.sources import FloatArray

__all__ = ["COLOURS", "STYLE", "bar", "margin_levels", "panel_html", "ratio_levels"]

COLOURS = {"green": "#2f9e44", "orange": "#f08c00", "red": "#e03131", "grey": "#adb5bd"}
LIMIT_MARGIN = 0.02
NEAR_MARGIN = 0.10


def margin_levels(q: FloatArray, lower: FloatArray, upper: FloatArray) -> list[str]:
    """The colour level of every joint angle against its limits."""
    span = np.asarray(upper) - np.asarray(lower)
    m = np.minimum(q - lower, upper - q) / span
    return ["red" if v <= LIMIT_MARGIN else "orange" if v < NEAR_MARGIN else "green" for v in m]


def ratio_levels(ratio: FloatArray) -> list[str]:
    """The colour level of a load ratio (|tau| / limit); grey when unknown."""
    out = []
    for v in ratio:
        if not math.isfinite(float(v)):
            out.append("grey")
        else:
            out.append("red" if v >= 1.0 else "orange" if v >= 0.8 else "green")
    return out


def bar(kind: str, index: int, fraction: float, level: str, label: str, value: str) -> str:
    width = 100.0 * min(max(fraction, 0.0), 1.0) if math.isfinite(fraction) else 0.0
    width = max(width, 4.0)  # a joint at its lower limit still shows its colour
    return (
        f'<div class="sm-row"><span class="sm-lab">{label}</span>'
        f'<span class="sm-track"><span class="sm-bar" data-kind="{kind}" data-index="{index}"'
        f' data-level="{level}" style="width:{width:.1f}%;background:{COLOURS[level]}"></span>'
        f'</span><span class="sm-val">{value}</span></div>'
    )


STYLE = (
    "<style>.sm-panel{font:12px/1.35 system-ui,sans-serif;color:#222}"
    ".sm-row{display:flex;align-items:center;gap:4px;margin:1px 0}"
    ".sm-lab{width:34px}.sm-val{width:78px;text-align:right;font-variant-numeric:tabular-nums}"
    ".sm-track{flex:1;height:9px;background:#e9ecef;border-radius:3px;overflow:hidden}"
    ".sm-bar{display:block;height:100%}"
    ".sm-h{font-weight:600;margin:6px 0 2px}"
    ".sm-stop{padding:3px 5px;border-radius:4px;background:#fff3bf;margin:3px 0}"
    ".sm-stop[data-reached=true]{background:#ffc9c9;font-weight:600}</style>"
)


def _track_html(rec: Recording, tr: Track, f: int) -> list[str]:
    f = min(f, tr.frames - 1)
    robot = rec.arm.robot
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    q = tr.q[f]
    label = html.escape(tr.label)
    out = [f'<div class="sm-h">{label}: joints (rad, bar = position in range)</div>']
    for i, level in enumerate(margin_levels(q, lower, upper)):
        frac = float((q[i] - lower[i]) / (upper[i] - lower[i]))
        out.append(bar("joint", i + 1, frac, level, f"q{i + 1}", f"{q[i]:+.3f}"))
    if tr.current is not None and rec.current_limit is not None:
        load = np.abs(tr.current[f]) / rec.current_limit
        out.append(f'<div class="sm-h">motor current |I| / {rec.current_limit:g} A fault</div>')
        unit, values = "A", tr.current[f]
    else:
        lim = rec.effort_limit
        load = np.abs(tr.tau[f]) / lim if lim is not None else np.full(robot.n, np.nan)
        out.append('<div class="sm-h">torque |tau| / effort limit</div>')
        unit, values = "Nm", tr.tau[f]
    for i, level in enumerate(ratio_levels(load)):
        v = "n/a" if not math.isfinite(float(values[i])) else f"{values[i]:+.2f} {unit}"
        out.append(bar("torque", i + 1, float(load[i]), level, f"j{i + 1}", v))
    out.append('<div class="sm-h">task</div>')
    out.append(f'<div class="sm-row" data-kind="error">|e| = {1e3 * tr.error[f]:.2f} mm, '
               f"|e_N| = {tr.e_n[f]:.3f} rad/s</div>")  # fmt: skip
    w = tr.w[f]
    if np.isfinite(w).all():
        wmax = float(np.nanmax(np.abs(tr.w))) or 1.0
        out.append('<div class="sm-h">fuzzy weights W (diagonal)</div>')
        for i in range(w.size):
            out.append(bar("w", i + 1, float(w[i] / wmax), "green", f"w{i + 1}", f"{w[i]:.3f}"))
    beta = tr.beta[f]
    if beta.size and np.isfinite(beta).any():
        out.append('<div class="sm-h">subtask functions beta</div>')
        bmax = float(np.nanmax(np.abs(tr.beta))) or 1.0
        for i in range(beta.size):
            level = "red" if beta[i] <= 0.0 else "green"
            out.append(bar("beta", i + 1, float(beta[i] / bmax), level, f"b{i + 1}",
                            f"{beta[i]:.4f}"))  # fmt: skip
    reached = tr.stop is not None and tr.t[f] >= float(tr.stop["time"]) - 1e-9
    out.append(f'<div class="sm-stop" data-kind="stop" data-reached="{str(reached).lower()}">'
               f"{html.escape(tr.stop_text())}</div>")  # fmt: skip
    close = tr.closest[f] if tr.closest else None
    if close is not None:
        out.append(f'<div class="sm-row" data-kind="clearance">closest: '
                   f"{html.escape(close[3])} {1e3 * close[2]:.1f} mm</div>")  # fmt: skip
    return out


def panel_html(rec: Recording, f: int, tracks: list[int] | None = None) -> str:
    """The panel of frame ``f`` for the tracks at ``tracks`` (default: all)."""
    chosen = [rec.tracks[i] for i in (tracks if tracks is not None else range(len(rec.tracks)))]
    t = f / rec.rate
    body = [f'<div class="sm-panel" data-frame="{f}" data-t="{t:.4f}">',
            f'<div class="sm-h">t = {t:.3f} s of {rec.duration:.3f} s</div>']  # fmt: skip
    for tr in chosen:
        body += _track_html(rec, tr, f)
    body.append("</div>")
    return STYLE + "".join(body)
