"""The load a run puts on an arm's velocity and effort limits (:class:`LimitLoad`).

The load of joint i at step k is a ratio: |qd_i(k)| / velocity_i for speed,
|tau_i(k)| / effort_i for torque (dimensionless; above 1 the limit is
exceeded). For an arm with a motor-current limit (the WAM,
:class:`~selfmotion.robot.limits.ArmLimits` ``current_map``) the torque load
holds each motor's f_m(k) / current_m instead, where f is |I|, I = current_map
@ tau(k), through the first-order lag ``current_filter`` (f_k = f_(k-1) +
h / (tau_f + h) (|I_k| - f_(k-1)), f_(-1) = 0, h the log's step: the rule of
selfmotion.mujoco.safety); its "joint" is then the motor's number (on the WAM
motor i sits at joint i, and motors 2/3 and 5/6 drive the differential pairs
J2/J3 and J5/J6 together). A
joint without a limit (+inf) has load 0. Rows holding NaN (a kinematic run's
tau, the unwritten rows of a stopped run) are skipped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.robot.limits import ArmLimits

__all__ = ["LimitLoad", "lag", "torque_load", "velocity_load"]


@dataclass(frozen=True)
class LimitLoad:
    """The peak load over a run: ``ratio`` (max over steps and joints, NaN with no
    data or no finite limit), ``joint`` (1-based, where the peak is; 0 if none) and
    ``time`` (s, the first logged step whose load exceeds 1; NaN if none)."""

    ratio: float = float("nan")
    joint: int = 0
    time: float = float("nan")

    @property
    def exceeded(self) -> bool:
        return bool(np.isfinite(self.time))


def _load(t: FloatArray, ratios: FloatArray) -> LimitLoad:
    """LimitLoad of per-step, per-channel ratios (rows k, columns joints or motors)."""
    if ratios.size == 0:
        return LimitLoad()
    per_channel = ratios.max(axis=0)
    joint = int(np.argmax(per_channel))
    over = np.flatnonzero((ratios > 1.0).any(axis=1))
    return LimitLoad(
        ratio=float(per_channel[joint]),
        joint=joint + 1,
        time=float(t[over[0]]) if over.size else float("nan"),
    )


def _ratio(values: FloatArray, limit: FloatArray) -> FloatArray:
    lim = np.asarray(limit, dtype=float)
    return np.where(np.isfinite(lim), np.abs(values) / np.where(np.isfinite(lim), lim, 1.0), 0.0)


def velocity_load(limits: ArmLimits, t: FloatArray, qd: FloatArray) -> LimitLoad:
    """The load of the joint speeds ``qd`` (rad/s, rows at times ``t``) on ``limits.velocity``."""
    if not np.any(np.isfinite(limits.velocity)):
        return LimitLoad()
    rows = np.isfinite(qd).all(axis=1)
    return _load(np.asarray(t)[rows], _ratio(qd[rows], limits.velocity))


def torque_load(limits: ArmLimits, t: FloatArray, tau: FloatArray) -> LimitLoad:
    """The load of the joint torques ``tau`` (N m, rows at times ``t``) on ``limits.effort``
    and, where the arm has one, on its motor-current limit (module docstring)."""
    finite_effort = bool(np.any(np.isfinite(limits.effort)))
    has_current = limits.current_map is not None and limits.current is not None
    if not (finite_effort or has_current):
        return LimitLoad()
    rows = np.isfinite(tau).all(axis=1)
    tk, tau = np.asarray(t)[rows], tau[rows]
    if not has_current:
        return _load(tk, _ratio(tau, limits.effort))
    assert limits.current_map is not None and limits.current is not None
    # On an arm with motor-current data the current is the limit (the per-joint
    # effort is implied by it, robot/wam.py fault_torques).
    currents = np.abs(tau @ np.asarray(limits.current_map).T)
    return _load(tk, _ratio(lag(currents, tk, limits.current_filter), limits.current))


def lag(values: FloatArray, t: FloatArray, time_constant: float) -> FloatArray:
    """``values`` (rows at times ``t``) through a first-order lag of ``time_constant`` s,
    backward Euler from 0 (module docstring); 0 returns them unchanged."""
    if time_constant <= 0.0 or values.shape[0] == 0:
        return values
    h = float(t[1] - t[0]) if t.size > 1 else 0.0
    a = h / (time_constant + h)
    out = np.empty_like(values)
    f = np.zeros(values.shape[1])
    for k, row in enumerate(values):
        f = f + a * (row - f)
        out[k] = f
    return out
