"""A safety monitor: stops a run at the first joint-limit crossing (the paper's
"stops operation"), optionally at a torque limit, or on a non-finite state."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from selfmotion.core import status as S
from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray

if TYPE_CHECKING:
    from selfmotion.geometry.collision import CollisionModel
    from selfmotion.geometry.scene import Scene

__all__ = [
    "COLLISION",
    "RULE_LOWER",
    "RULE_NONE",
    "RULE_NON_FINITE",
    "RULE_TORQUE",
    "RULE_UPPER",
    "CollisionMonitor",
    "CollisionStop",
    "SafetyMonitor",
    "StopEvent",
    "check_step",
    "command_stop",
    "contact_rule",
    "input_stop",
    "stop_event",
]


@dataclass(frozen=True)
class StopEvent:
    """Why and when a run stopped.

    time: s (for a joint-limit crossing, interpolated linearly within the step
    where it happened); reason: "joint_limit", "torque_limit", "singular",
    "non_finite", "collision" (:class:`CollisionMonitor`), or another rule's
    name; joint: 1-based index or None; value: the offending quantity (rad,
    N m, ...); detail: free text.
    """

    time: float
    reason: str
    joint: int | None
    value: float | None = None
    detail: str = ""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class SafetyMonitor:
    """Checks every step; returns the first rule that trips, or None."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        torque_limit: FloatArray | None = None,
        stop_at_joint_limit: bool = True,
    ) -> None:
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.torque_limit = None if torque_limit is None else np.asarray(torque_limit, dtype=float)
        self.stop_at_joint_limit = stop_at_joint_limit

    def check(
        self, t0: float, q0: FloatArray, t1: float, q1: FloatArray, tau: FloatArray | None
    ) -> StopEvent | None:
        """Inspect the step from (t0, q0) to (t1, q1) under torque ``tau``."""
        inside = bool((q1 >= self.lower).all() and (q1 <= self.upper).all())
        if inside and (tau is None or self.torque_limit is None):
            return None  # the common case, decided in two comparisons (NaN fails both)
        check_torque = tau is not None and self.torque_limit is not None
        limit = self.torque_limit if self.torque_limit is not None else np.zeros(q1.size)
        tau_v = np.asarray(tau, dtype=float) if tau is not None else np.zeros(q1.size)
        rule, joint, value = check_step(
            np.asarray(q0, dtype=float),
            np.asarray(q1, dtype=float),
            tau_v,
            self.lower,
            self.upper,
            limit,
            check_torque,
            self.stop_at_joint_limit,
        )
        return stop_event(rule, joint, value, t0, t1, self.lower, self.upper, limit)


# The rules report the codes of the one status set (selfmotion.core.status).
RULE_NONE = S.OK
RULE_NON_FINITE = S.NON_FINITE
RULE_TORQUE = S.TORQUE_LIMIT
RULE_LOWER = S.JOINT_LIMIT_LOWER
RULE_UPPER = S.JOINT_LIMIT_UPPER


# Inlined into the compiled loop: a call passes and reference-counts its six
# arrays, which cost about as much as the checks themselves.
@njit(cache=True, inline="always", error_model="numpy")
def check_step(
    q0: np.ndarray,
    q1: np.ndarray,
    tau: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    torque_limit: np.ndarray,
    check_torque: bool,
    stop_at_joint_limit: bool,
) -> tuple[int, int, float]:
    """The first rule the step (q0 -> q1) under ``tau`` trips: (rule, joint, value).

    Rules in order: a non-finite q1; |tau_i| above its limit (value = tau_i,
    N m); a joint-limit crossing (value = the fraction of the step at which
    the earliest crossing happened, interpolated linearly). joint is 0-based
    (-1 if none). The compiled simulation calls this too.
    """
    n = q1.size
    for i in range(n):
        if not np.isfinite(q1[i]):
            return RULE_NON_FINITE, -1, np.nan
    if check_torque:
        for i in range(n):
            if abs(tau[i]) > torque_limit[i]:
                return RULE_TORQUE, i, tau[i]
    if stop_at_joint_limit:
        best = -1
        best_frac = 2.0
        rule = RULE_NONE
        for i in range(n):
            below = q1[i] < lower[i]
            if below or q1[i] > upper[i]:
                bound = lower[i] if below else upper[i]
                dq = q1[i] - q0[i]
                frac = (bound - q0[i]) / dq if dq != 0.0 else 0.0
                frac = min(max(frac, 0.0), 1.0)
                if frac < best_frac:
                    best, best_frac = i, frac
                    rule = RULE_LOWER if below else RULE_UPPER
        if best >= 0:
            return rule, best, best_frac
    return RULE_NONE, -1, 0.0


def stop_event(
    rule: int,
    joint: int,
    value: float,
    t0: float,
    t1: float,
    lower: FloatArray,
    upper: FloatArray,
    torque_limit: FloatArray,
) -> StopEvent | None:
    """The StopEvent for a :func:`check_step` answer over the step [t0, t1] (s)."""
    if rule == RULE_NONE:
        return None
    if rule == RULE_NON_FINITE:
        return StopEvent(t1, "non_finite", None, None, "the state became NaN or infinite")
    if rule == RULE_TORQUE:
        return StopEvent(
            t0,
            "torque_limit",
            joint + 1,
            float(value),
            f"|tau_{joint + 1}| = {abs(value):.3f} N m > {torque_limit[joint]:.3f} N m",
        )
    side = "lower" if rule == RULE_LOWER else "upper"
    bound = float(lower[joint] if rule == RULE_LOWER else upper[joint])
    return StopEvent(
        t0 + float(value) * (t1 - t0),
        "joint_limit",
        joint + 1,
        bound,
        f"q_{joint + 1} crossed its {side} limit {bound:.4f} rad",
    )


def input_stop(
    t: float, q: FloatArray, qd: FloatArray, x_d: FloatArray, xd_d: FloatArray
) -> StopEvent | None:
    """INVALID_STATE when an input of the control step at t (s) is not finite, else None.

    Both loops check the step's inputs as the real-time step does
    (control.realtime_step.inputs_finite) and form no command from them: a
    trajectory that returns NaN stops the run at that step with this status,
    instead of a NaN command reaching the plant."""
    target = bool(np.isfinite(x_d).all() and np.isfinite(xd_d).all())
    state = bool(np.isfinite(q).all() and np.isfinite(qd).all())
    if target and state:
        return None
    what = "the desired trajectory (x_d, xd_d)" if not target else "the measured state (q, qd)"
    return StopEvent(t, S.Status.INVALID_STATE.reason, None, None,
                     f"{what} is not finite at t = {t:.4f} s: no command was formed")  # fmt: skip


def command_stop(t: float) -> StopEvent:
    """NON_FINITE for a step at t (s) whose command came out non-finite from finite inputs
    (the real-time step's output check, control.realtime_step.checked_output): the run
    stops there with a zero command and the controller's memory cleared."""
    return StopEvent(t, S.Status.NON_FINITE.reason, None, None,
                     f"the command came out non-finite at t = {t:.4f} s (an input far out of "
                     "range?); the run stopped with a zero command")  # fmt: skip


COLLISION = "collision"


@njit(cache=True, error_model="numpy")
def contact_rule(d0: np.ndarray, d1: np.ndarray, margin: float) -> tuple[int, float]:
    """The first contact of a step: (pair, fraction of the step), or (-1, 2.0) if none.

    A pair touches when d1 <= margin (m, distances at the end of the step); its
    contact time within the step is interpolated linearly in the distance,
    frac = (d0 - margin) / (d0 - d1) (0 if it already touched at the start).
    The earliest wins; ties go to the first pair. The compiled loop calls this too.
    """
    best = -1
    best_frac = 2.0
    for i in range(d1.size):
        if d1[i] <= margin:
            if d0[i] > margin and d0[i] != d1[i]:
                f = (d0[i] - margin) / (d0[i] - d1[i])
            elif d0[i] <= margin:
                f = 0.0
            else:
                f = 1.0
            if f < best_frac:
                best, best_frac = i, f
    if best >= 0:
        best_frac = min(max(best_frac, 0.0), 1.0)
    return best, best_frac


@dataclass(frozen=True)
class CollisionStop(StopEvent):
    """A ``collision`` stop: ``pair`` names the two bodies (link or obstacle) that
    touched; ``value`` is their distance at the end of the step (m, <= margin)."""

    pair: tuple[str, str] | None = None


class CollisionMonitor(SafetyMonitor):
    """The :class:`SafetyMonitor` rules plus a contact rule: the run stops with
    reason ``collision`` at the first step after which a monitored body pair is
    closer than ``margin`` (m, default 0: touching or penetrating).

    Monitored: every moving link against every obstacle of ``scene`` and, with
    ``self_collision``, the collision model's self pairs. The stop time is
    interpolated linearly in the distance within the step, like the joint-limit
    crossing (:func:`contact_rule`); whichever rule trips first in time wins.
    Being a subclass, it leaves SafetyMonitor (and its compiled ``check_step``)
    unchanged. The compiled loop runs the same rule on the same distance
    kernels when the geometry has the kernels' primitives
    (``distances.backend == "kernel"``); otherwise the run takes the Python loop.
    """

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        collision: CollisionModel,
        scene: Scene | None = None,
        self_collision: bool = True,
        margin: float = 0.0,
        torque_limit: FloatArray | None = None,
        stop_at_joint_limit: bool = True,
    ) -> None:
        from selfmotion.core.errors import SelfmotionError
        from selfmotion.geometry.distance import PairDistances

        super().__init__(lower, upper, torque_limit, stop_at_joint_limit)
        if not np.isfinite(margin) or margin < 0.0:
            raise SelfmotionError(f"collision margin must be >= 0 m, got {margin!r}")
        n_arm = len(collision.links)
        n_obs = 0 if scene is None else len(scene)
        pairs = [
            (g, n_arm + o)
            for g in range(n_arm)
            if collision.joint_of(g) > 0
            for o in range(n_obs)
        ]
        if self_collision:
            pairs += list(collision.self_pairs)
        self.margin = float(margin)
        self.distances = PairDistances(collision, scene, pairs)
        self._q_prev: FloatArray | None = None
        self._d_prev: FloatArray | None = None

    def stop(self, pair: int, frac: float, distance: float, t0: float, t1: float) -> CollisionStop:
        """The stop for monitored pair ``pair`` touching at ``frac`` of the step [t0, t1]
        (:func:`contact_rule`) with ``distance`` (m) at its end; the compiled loop
        reports its contacts through this too."""
        a, b = self.distances.pair_label(pair)
        t_hit = t0 + frac * (t1 - t0)
        return CollisionStop(
            t_hit,
            COLLISION,
            None,
            distance,
            f"{a} touched {b} at t = {t_hit:.4f} s (distance {distance:.4f} m at the "
            "end of the step)",
            pair=(a, b),
        )

    def _distance(self, q: FloatArray) -> FloatArray:
        if self._q_prev is not None and np.array_equal(q, self._q_prev):
            assert self._d_prev is not None
            return self._d_prev
        return self.distances.distances(q)

    def check(
        self, t0: float, q0: FloatArray, t1: float, q1: FloatArray, tau: FloatArray | None
    ) -> StopEvent | None:
        """The core rules, then the contact rule on q1 (earliest in time wins)."""
        core = super().check(t0, q0, t1, q1, tau)
        if core is not None and core.reason == "non_finite":
            return core
        if self.distances.k == 0:
            return core
        q1v = np.asarray(q1, dtype=float)
        d1 = self.distances.distances(q1v)
        contact: StopEvent | None = None
        if bool((d1 <= self.margin).any()):
            d0 = self._distance(np.asarray(q0, dtype=float))
            i_hit, frac = contact_rule(d0, d1, self.margin)
            contact = self.stop(i_hit, frac, float(d1[i_hit]), t0, t1)
        self._q_prev, self._d_prev = q1v.copy(), d1
        if core is not None and (contact is None or core.time <= contact.time):
            return core
        return contact
