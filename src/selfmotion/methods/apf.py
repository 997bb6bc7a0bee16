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

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.pinv import SingularJacobianError, WeightedPinv, weighted_pinv
from selfmotion.core.status import NO_RULE, SINGULAR
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.core.workspace import workspace, workspace_size
from selfmotion.fuzzy.engine import MamdaniEngine
from selfmotion.fuzzy.membership import family_by_name
from selfmotion.fuzzy.weights import FuzzyWeights
from selfmotion.methods.apf_kernel import PRODUCTS_BLAS, PRODUCTS_LOOPS, pack_params, resolve_apf
from selfmotion.methods.base import Resolution, ResolverInput, StepStatus
from selfmotion.methods.common import task_gain
from selfmotion.methods.kernel import KernelSpec
from selfmotion.methods.options import ControllerOptions, Kind
from selfmotion.methods.weights import IdentityWeights, WeightPolicy
from selfmotion.scenarios.paper import Scenario
from selfmotion.subtasks.apf import (
    Projection,
    apf_jacobians,
    auxiliary_signals,
    null_space_velocity_error,
    subtask_input,
)

__all__ = ["ApfResolver", "ApfSettings", "apf_resolver"]


@dataclass(frozen=True)
class ApfSettings:
    """Gains of the APF resolver.

    alpha: task gain alpha_k (1/s), diagonal, shape (m,) or scalar; ks: APF gain
    k_s (22); projection: "eq45" or "sec51" (see selfmotion.subtasks.apf);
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
        # Memory of resolve_apf: [has previous W, previous diagonal of W] (n + 1),
        # sized at the first step; the compiled loop hands its final memory back here.
        self.memory = np.zeros(0)
        self._params: dict[tuple[object, ...], np.ndarray] = {}
        self._ws = np.zeros(0)

    def reset(self) -> None:
        self.memory[:] = 0.0

    @property
    def w_prev(self) -> FloatArray | None:
        """The previous step's diagonal of W (read-only), None before the first step."""
        if self.memory.size == 0 or self.memory[0] == 0.0:
            return None
        w = self.memory[1:].copy()
        w.flags.writeable = False
        return w

    def _ensure_memory(self, n: int) -> None:
        if self.memory.size != n + 1:
            self.memory = np.zeros(n + 1)

    def _adaptive_engine(self) -> MamdaniEngine | None:
        """The fuzzy engine the kernel evaluates, None for W kept (W = I)."""
        if not self.weights.adaptive:
            return None
        engine = getattr(self.weights, "engine", None)
        if engine is None:
            raise SelfmotionError(
                f"the weight policy {type(self.weights).__name__} has no compiled form"
            )
        return engine

    def kernel_spec(self, n: int, products: int = PRODUCTS_LOOPS) -> KernelSpec | None:
        """The compiled form: ``apf_kernel.resolve_apf`` with its p (layout there), memory n + 1.

        ``products``: PRODUCTS_LOOPS (default: the compiled loop and the real-time
        step, faster) or PRODUCTS_BLAS (what ``resolve`` runs: the products
        through BLAS as the earlier allocating kernel did, bit for bit); the two
        agree to 1e-13 per step.
        """
        if self.weights.adaptive and getattr(self.weights, "engine", None) is None:
            return None  # a user's weight policy: the Python loop calls it
        return KernelSpec(resolve_apf, self._kernel_params(n, products), n + 1)

    def _kernel_params(self, n: int, products: int = PRODUCTS_BLAS) -> np.ndarray:
        s = self.settings
        engine = self._adaptive_engine()
        scale = float(getattr(self.weights, "input_scale", 1.0))
        # keyed on everything p is made of, so a changed policy or setting is seen
        key = (n, products, s, engine, scale)
        p = self._params.get(key)
        if p is None:
            p = pack_params(
                n,
                s.ks,
                s.projection == "eq45",
                s.w_iterations,
                scale,
                None if engine is None else engine.packed,
                products,
            )
            self._params = {key: p}
        return p

    def _terms(self, inp: ResolverInput, y: FloatArray, js: FloatArray, w: FloatArray) -> _ApfTerms:
        s = self.settings
        pw = weighted_pinv(inp.kin.jacobian, w)
        g = subtask_input(y, js, pw.projector, s.ks, s.projection)
        v = inp.xd_d + task_gain(self._alpha, inp.e.size) * inp.e
        qd_ref = pw.pinv @ v + pw.projector @ g
        return _ApfTerms(pinv=pw, g=g, qd_ref=qd_ref)

    def resolve(self, inp: ResolverInput) -> Resolution:
        """qd_ref through ``apf_kernel.resolve_apf`` (the generic path for other policies)."""
        n = inp.q.size
        if self.weights.adaptive and getattr(self.weights, "engine", None) is None:
            y = auxiliary_signals(inp.subtasks.beta, self.settings.ks)
            w = self.w_prev
            return self._resolve_generic(inp, y, np.ones(n) if w is None else w.copy())
        self._ensure_memory(n)
        beta = np.ascontiguousarray(inp.subtasks.beta, dtype=float).reshape(-1)
        grad = np.ascontiguousarray(inp.subtasks.gradient, dtype=float).reshape(beta.size, n)
        if self._ws.size < workspace_size(n, beta.size):
            self._ws = workspace(n, beta.size)
        qd_ref = np.empty(n)
        w = np.empty(n)
        e_n = np.empty(n)
        status = resolve_apf(
            self._kernel_params(n),
            self.memory,
            self._ws,
            np.ascontiguousarray(inp.q, dtype=float),
            np.ascontiguousarray(inp.qd, dtype=float),
            np.ascontiguousarray(inp.kin.jacobian, dtype=float),
            np.ascontiguousarray(inp.kin.axes, dtype=float),
            beta,
            grad,
            np.ascontiguousarray(
                inp.xd_d + task_gain(self._alpha, inp.e.size) * inp.e, dtype=float
            ),
            float(inp.dt),
            qd_ref,
            w,
            e_n,
        )
        if status == SINGULAR:
            return Resolution(
                qd_ref=qd_ref,
                w=w,
                e_n=e_n,
                status=StepStatus.SINGULAR,
                message="the Jacobian is singular: J W^-1 J^T is not positive definite",
            )
        if status == NO_RULE:
            raise SelfmotionError("no fuzzy rule fired: the input sets do not cover the input")
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n)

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
        self._ensure_memory(n)
        self.memory[0] = 1.0
        self.memory[1:] = w
        e_n = null_space_velocity_error(terms.pinv.projector, terms.g, inp.qd)
        return Resolution(qd_ref=terms.qd_ref, w=w, e_n=e_n)


@functools.cache
def _identity_engine() -> MamdaniEngine:
    """A fuzzy engine whose arrays fill the kernel's slot when W = I (never evaluated)."""
    return FuzzyWeights().engine


def apf_resolver(scenario: Scenario, kind: Kind, options: ControllerOptions) -> ApfResolver:
    """The conventional APF resolver (W = I, (26)) or the proposed one (fuzzy W, (45)) on
    ``scenario``'s gains alpha, k_s and z, with ``options`` (validated) choosing the
    projection, the W iterations and the fuzzy engine."""
    settings = ApfSettings(
        alpha=tuple(scenario.alpha),
        ks=scenario.ks,
        projection=options.projection,
        w_iterations=options.w_iterations,
    )
    weights: WeightPolicy
    if kind == "conventional":
        weights = IdentityWeights()
    elif kind == "proposed":
        weights = FuzzyWeights(
            scenario.z,
            family_by_name(options.membership),
            options.grid_points,
            options.fuzzy_input_scale,
        )
    else:
        raise SelfmotionError(f"unknown APF controller {kind!r}: use 'conventional' or 'proposed'")
    return ApfResolver(settings, weights, name=kind)
