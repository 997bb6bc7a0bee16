"""APF redundancy resolution at the velocity level (paper (16), (26), (45)).

qd_ref = J_w+ (xd_d + alpha e) + N g,  g = -k_s N^T JJ^T y  (the q_r of (37), (40)).

With a fuzzy weight policy, W depends on e_N = N (g - qd) (20), which depends
on W. In discrete time we close that loop by fixed-point iteration starting
from the previous step's W: e_N is evaluated at the current state with
W_{k-1}, W_k = fuzzy(e_N), and this is repeated ``w_iterations`` times
(default 1: one pass, "e_N from the previous W"). See docs/discrete_time.md.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from selfmotion import kernels
from selfmotion.apf import (
    Projection,
    apf_jacobians,
    auxiliary_signals,
    null_space_velocity_error,
    subtask_input,
)
from selfmotion.control.base import Resolution, ResolverInput, StepStatus
from selfmotion.control.weights import IdentityWeights, WeightPolicy
from selfmotion.errors import SelfmotionError
from selfmotion.fuzzy.engine import MamdaniEngine
from selfmotion.fuzzy.weights import FuzzyWeights
from selfmotion.pinv import SingularJacobianError, WeightedPinv, weighted_pinv
from selfmotion.validation import FloatArray, check_positive


@dataclass(frozen=True)
class ApfSettings:
    """Gains of the APF resolver.

    alpha: task gain alpha_k (1/s), diagonal, shape (m,) or scalar; ks: APF gain
    k_s (22); projection: "eq45" or "sec51" (see selfmotion.apf);
    w_iterations: passes of the W <-> e_N fixed point per step (>= 1).
    """

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    ks: float = 5.0
    projection: Projection = "eq45"
    w_iterations: int = 1

    def __post_init__(self) -> None:
        for a in self.alpha:
            check_positive(a, "alpha")
        check_positive(self.ks, "k_s")
        if self.w_iterations < 1:
            raise SelfmotionError("w_iterations must be >= 1")
        if self.projection not in ("eq45", "sec51"):
            raise SelfmotionError(f"unknown projection {self.projection!r}")


@dataclass(frozen=True)
class _ApfTerms:
    pinv: WeightedPinv
    g: FloatArray
    qd_ref: FloatArray


class ApfResolver:
    """The conventional (W = I) or the fuzzy weighted (W = fuzzy(e_N)) APF controller."""

    def __init__(
        self, settings: ApfSettings, weights: WeightPolicy | None = None, name: str = "apf"
    ) -> None:
        self.settings = settings
        self.weights: WeightPolicy = weights if weights is not None else IdentityWeights()
        self.name = name
        self._alpha = np.asarray(settings.alpha, dtype=float)
        self._w_prev: FloatArray | None = None

    def reset(self) -> None:
        self._w_prev = None

    def _terms(self, inp: ResolverInput, y: FloatArray, js: FloatArray, w: FloatArray) -> _ApfTerms:
        s = self.settings
        pw = weighted_pinv(inp.kin.jacobian, w)
        g = subtask_input(y, js, pw.projector, s.ks, s.projection)
        qd_ref = pw.pinv @ (inp.xd_d + self._alpha * inp.e) + pw.projector @ g
        return _ApfTerms(pinv=pw, g=g, qd_ref=qd_ref)

    def resolve(self, inp: ResolverInput) -> Resolution:
        s = self.settings
        n = inp.q.size
        y = auxiliary_signals(inp.subtasks.beta, s.ks)
        w = np.ones(n) if self._w_prev is None else self._w_prev
        fuzzy = getattr(self.weights, "engine", None)
        if self.weights.adaptive and fuzzy is None:
            return self._resolve_generic(inp, y, w)
        engine = fuzzy if fuzzy is not None else _identity_engine()
        qd_ref, w_new, e_n, status = kernels.apf_resolve(
            inp.kin.jacobian,
            np.ascontiguousarray(inp.subtasks.gradient),
            y,
            np.ascontiguousarray(inp.qd, dtype=float),
            inp.xd_d + self._alpha * inp.e,
            s.ks,
            s.projection == "eq45",
            w,
            s.w_iterations,
            float(getattr(self.weights, "input_scale", 1.0)),
            engine.arrays,
            bool(self.weights.adaptive),
        )
        if status == 1:
            return Resolution(
                qd_ref=np.zeros(n),
                w=w,
                e_n=np.zeros(n),
                status=StepStatus.SINGULAR,
                message="the Jacobian is singular: J W^-1 J^T is not positive definite",
            )
        if status == 2:
            raise SelfmotionError("no fuzzy rule fired: the input sets do not cover the input")
        self._w_prev = w_new
        return Resolution(qd_ref=qd_ref, w=w_new, e_n=e_n)

    def _resolve_generic(self, inp: ResolverInput, y: FloatArray, w: FloatArray) -> Resolution:
        """The same steps for a user's weight policy, through the public functions."""
        s = self.settings
        n = inp.q.size
        js = apf_jacobians(y, inp.subtasks.gradient, s.ks)
        try:
            terms = self._terms(inp, y, js, w)
            for _ in range(s.w_iterations):
                e_n = null_space_velocity_error(terms.pinv.projector, terms.g, inp.qd)
                w = self.weights(e_n)
                terms = self._terms(inp, y, js, w)
        except SingularJacobianError as exc:
            return Resolution(
                qd_ref=np.zeros(n),
                w=w,
                e_n=np.zeros(n),
                status=StepStatus.SINGULAR,
                message=str(exc),
            )
        self._w_prev = w
        e_n = null_space_velocity_error(terms.pinv.projector, terms.g, inp.qd)
        return Resolution(qd_ref=terms.qd_ref, w=w, e_n=e_n)


@functools.cache
def _identity_engine() -> MamdaniEngine:
    """A fuzzy engine whose arrays fill the kernel's slot when W = I (never evaluated)."""
    return FuzzyWeights().engine
