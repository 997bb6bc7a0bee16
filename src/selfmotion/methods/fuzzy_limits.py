"""``fuzzy_limits``: the paper's fuzzy weighted APF controller with inputs that see the limits.

The paper's W (Section 4.1) is a function of the null-space velocity error
e_N alone, which carries no information about the joint limits; with the
published z it barely moves and the controller ends every WAM benchmark
scenario as W = I does (docs/benchmark.md). Here each w_i is inferred, with
the same Mamdani engine and operators (Table II: min, product, max,
centroid (32)), from two inputs that do carry it (``fuzzy_limits_kernel``):

* d_i, the distance of q_i to its nearer limit as a fraction of the half
  range (1 at mid-range, 0 at the limit);
* r_i (1/s), how fast the conventional (W = I) reference of this state would
  shrink d_i (> 0: the task drives joint i toward its nearer limit).

A heavy w_i takes joint i out of the task part J_w+ v of (16) (the other
joints take over the task); the APF subtask input N g (45) still acts on it,
so a weighted joint is held and pushed off the limit rather than driven into it.

Sets (z, 5 numbers; docs/fuzzy.md):

* d: Near falls 1 -> 0 on [0, z1]; Close rises on [0, z1] and falls on
  [z1, z1 + z2]; Far rises on [z1, z1 + z2] (shoulders beyond the ends);
* r: Steady is 1 for r <= 0 and falls to 0 at z3; Approaching rises from 0
  at r = 0 to 1 at z3 (leaving a limit counts as Steady);
* w: four narrow triangles (half-width 0.05) at the levels
  L_k = 1 + (10^z4 - 1) (k / 3)^z5, k = 0..3 (L_0 = 1: W = I; L_3 = 10^z4).
  The box of z keeps them apart (L_{k+1} - L_k >= 0.1), so the centroid (32)
  is exactly the firing-strength-weighted mean of the levels and w_i lies
  in [1, 10^z4]. z5 shapes the ladder: > 1 keeps the middle levels low, so
  only Near and Approaching makes a joint really heavy.

Rules (rows d_i, columns r_i; the level index k):

========  ===========  ===========
d \\ r     Steady       Approaching
========  ===========  ===========
Near      L_2          L_3
Close     L_1          L_2
Far       L_0          L_1
========  ===========  ===========

Why: the table is a discretised function of "distance minus approach" (one
step down or one step left lowers k by one), the way a time-to-limit reads.
A joint far from its limits that the task does not drive toward one is free
(W = I where no limit is near: the conventional controller); the nearer it is
and the more the task pushes it, the heavier it gets (L_3, like Chan-Dubey's
weight near a limit); a joint near a limit that the task moves away from
keeps L_2, not 1, so it is released gradually (Chan-Dubey's weight jumps
back to 1 there). Neighbouring cells never share an output set: with
min/max aggregation two rules with the same output in neighbouring cells make
that set's strength dip and rise across the boundary, and w non-monotone
(measured with a 3 x 3 table that had them: w rose by 1.2 % of its range
while d grew). With this table w_i is non-increasing in d_i and
non-decreasing in r_i (tested on a grid for the ends of the box).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.status import NO_RULE, SINGULAR
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.fuzzy import compiled as fz
from selfmotion.fuzzy.engine import MamdaniEngine, Rule
from selfmotion.fuzzy.membership import FuzzySets, PiecewiseLinear
from selfmotion.methods import apf_kernel
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.methods.common import (
    SINGULAR_MESSAGE,
    alpha_vector,
    call_kernel,
    check_limits,
    no_reference,
    task_velocity,
)
from selfmotion.methods.fuzzy_limits_kernel import (
    fuzzy_limit_weights_into,
    pack_params,
    resolve_fuzzy_limits,
)
from selfmotion.methods.kernel import KernelSpec

__all__ = [
    "APPROACHING",
    "CLOSE",
    "DEFAULT_Z",
    "FAR",
    "HAND_Z",
    "NEAR",
    "OUTPUT_HALF_WIDTH",
    "RULES",
    "STEADY",
    "Z_LOWER",
    "Z_UPPER",
    "FuzzyLimitsResolver",
    "FuzzyLimitsSettings",
    "check_limits_z",
    "limit_engine",
    "limit_levels",
    "limit_sets",
]

# Input sets: d Near / Close / Far; r Steady / Approaching; w the levels L_0..L_3.
NEAR, CLOSE, FAR = 0, 1, 2
STEADY, APPROACHING = 0, 1

RULES: tuple[Rule, ...] = (
    Rule(NEAR, STEADY, 2),
    Rule(NEAR, APPROACHING, 3),
    Rule(CLOSE, STEADY, 1),
    Rule(CLOSE, APPROACHING, 2),
    Rule(FAR, STEADY, 0),
    Rule(FAR, APPROACHING, 1),
)
"""The rule table of the module docstring: IF d is Rule.error AND r is Rule.total THEN L_k."""

# The box uDEAS searches (docs/fuzzy.md): z1 Near end, z2 Close->Far width
# (fractions of the half range), z3 rate scale (1/s), z4 log10 of the top
# level, z5 the ladder's exponent. With z4 >= 1 and z5 <= 3 the levels are at
# least (10 - 1) / 27 = 0.33 apart, more than the sets' width 0.1.
Z_LOWER = np.array([0.02, 0.05, 0.05, 1.0, 0.5])
Z_UPPER = np.array([0.40, 0.80, 2.00, 4.0, 3.0])

HAND_Z = np.array([0.10, 0.20, 0.50, 2.0, 1.0])
"""Chosen by hand before any tuning: Near below 10 % of the half range, Far beyond 30 %,
a command of half a half-range per second is fully Approaching, levels 1, 34, 67, 100."""

# The tuned z (docs/fuzzy.md, "fuzzy_limits"), obtained with
#   python -m selfmotion.tune.fuzzy_limits --out tune2 --restarts 2 --max-length 8 \
#       --budget 240 --workers 2 --seed 0
# (uDEAS seed 0; training set WAM seed 100, 40 toward_limit / large_error + 10 other
# scenarios, 4 s, dynamic; 114 evaluations, 1000 s wall on 2 shared cores), best cost
# C = 9.1676 (9 failed runs of 50, every one of the 114 z evaluated failed the same 9).
DEFAULT_Z = np.array([0.08109803921568629, 0.5874015748031496, 2.0, 1.0, 3.0])

OUTPUT_HALF_WIDTH = 0.05


def check_limits_z(z: FloatArray) -> FloatArray:
    """z as 5 finite numbers inside [Z_LOWER, Z_UPPER], or a SelfmotionError naming the entry."""
    zz = np.asarray(z, dtype=float).reshape(-1)
    if zz.shape != (5,) or not np.all(np.isfinite(zz)):
        raise SelfmotionError(f"fuzzy_limits z must be 5 finite numbers, got {z!r}")
    bad = np.flatnonzero((zz < Z_LOWER - 1e-12) | (zz > Z_UPPER + 1e-12))
    if bad.size:
        k = int(bad[0])
        raise SelfmotionError(
            f"fuzzy_limits z{k + 1} = {zz[k]} is outside its range [{Z_LOWER[k]:.4g}, "
            f"{Z_UPPER[k]:.4g}]"
        )
    return zz


def _pl(xs: list[float], ys: list[float]) -> PiecewiseLinear:
    return PiecewiseLinear(np.asarray(xs, dtype=float), np.asarray(ys, dtype=float))


def limit_levels(z: FloatArray) -> tuple[float, ...]:
    """The output levels L_k = 1 + (10^z4 - 1) (k / 3)^z5, k = 0..3."""
    zz = check_limits_z(z)
    top = 10.0 ** zz[3]
    return tuple(1.0 + (top - 1.0) * (k / 3.0) ** zz[4] for k in range(4))


def limit_sets(z: FloatArray) -> FuzzySets:
    """The sets of the module docstring for z. ``error`` holds d's sets, ``total`` r's."""
    zz = check_limits_z(z)
    z1, z2, z3 = (float(v) for v in zz[:3])
    far = z1 + z2
    levels = limit_levels(zz)
    h = OUTPUT_HALF_WIDTH
    # FuzzySets types the paper's set counts (2, 3, 3); the engine takes any counts.
    return FuzzySets(
        error=(  # type: ignore[arg-type]
            _pl([0.0, z1], [1.0, 0.0]),
            _pl([0.0, z1, far], [0.0, 1.0, 0.0]),
            _pl([z1, far], [0.0, 1.0]),
        ),
        total=(  # type: ignore[arg-type]
            _pl([0.0, z3], [1.0, 0.0]),
            _pl([0.0, z3], [0.0, 1.0]),
        ),
        weight=tuple(_pl([c - h, c, c + h], [0.0, 1.0, 0.0]) for c in levels),  # type: ignore[arg-type]
        universe=(levels[0] - h, levels[-1] + h),
    )


def limit_engine(z: FloatArray) -> MamdaniEngine:
    """The Mamdani engine (exact centroid) of ``fuzzy_limits`` for z."""
    return MamdaniEngine(limit_sets(z), RULES)


@dataclass(frozen=True)
class FuzzyLimitsSettings:
    """alpha: task gain (1/s); ks: APF gain k_s (22); z: the sets (module doc).

    The APF part is the proposed controller's: g as printed in (45); W does not
    depend on e_N here, so there is no W <-> e_N fixed point to iterate.
    """

    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    ks: float = 5.0
    z: tuple[float, ...] = tuple(float(v) for v in DEFAULT_Z)

    def __post_init__(self) -> None:
        alpha_vector(self.alpha)
        check_positive(self.ks, "k_s")
        check_limits_z(np.asarray(self.z))


class FuzzyLimitsResolver:
    """The APF controller (16), (26), (45) with W = fuzzy(d, r) of the joint limits."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        settings: FuzzyLimitsSettings | None = None,
        name: str = "fuzzy_limits",
    ) -> None:
        self.settings = settings or FuzzyLimitsSettings()
        self.lower, self.upper = check_limits(lower, upper)
        self.name = name
        self._alpha = alpha_vector(self.settings.alpha)
        self.engine = limit_engine(np.asarray(self.settings.z))
        n = self.lower.size
        self.memory = np.zeros(n + 1)
        self._blas = self._params(apf_kernel.PRODUCTS_BLAS)
        # ws of fuzzy_limit_weights_into: d_i, w_i, then the inference's scratch
        self._scratch = np.zeros(2 + fz.mamdani_scratch(4, 3, 2))

    def _params(self, products: int) -> np.ndarray:
        head = apf_kernel.pack_params(
            self.lower.size, self.settings.ks, True, 1, 1.0, None, products
        )
        return pack_params(head, self.lower, self.upper, self.engine.packed)

    def kernel_spec(self, n: int, products: int = apf_kernel.PRODUCTS_LOOPS) -> KernelSpec:
        """``resolve_fuzzy_limits`` with its p (layout there); memory n + 1.

        ``products`` as ``ApfResolver.kernel_spec``: loops on the compiled loop,
        BLAS on the Python path (``resolve``); they agree to 1e-13 per step.
        """
        if n != self.lower.size:
            raise SelfmotionError(f"the resolver has {self.lower.size} joints, not {n}")
        return KernelSpec(resolve_fuzzy_limits, self._params(products), n + 1)

    def reset(self) -> None:
        self.memory[:] = 0.0

    def weights(self, q: FloatArray, qd0: FloatArray) -> FloatArray:
        """The diagonal of W at q (rad) when the conventional (W = I) reference is qd0
        (rad/s), as the step computes it."""
        qq = np.ascontiguousarray(q, dtype=float).reshape(-1)
        qdd = np.ascontiguousarray(qd0, dtype=float).reshape(-1)
        if qq.size != self.lower.size or qdd.size != self.lower.size:
            raise SelfmotionError(f"q and qd must have {self.lower.size} entries")
        w = np.empty(qq.size)
        if not fuzzy_limit_weights_into(qq, qdd, self._blas, w, self._scratch):
            raise SelfmotionError(f"no fuzzy rule fired for q = {qq}, qd0 = {qdd} (not finite?)")
        return w

    def resolve(self, inp: ResolverInput) -> Resolution:
        """qd_ref through ``resolve_fuzzy_limits`` (BLAS products, as ``ApfResolver.resolve``)."""
        v = task_velocity(inp, self._alpha)
        status, qd_ref, w, e_n = call_kernel(resolve_fuzzy_limits, self._blas, self.memory, inp, v)
        if status == NO_RULE:
            raise SelfmotionError("no fuzzy rule fired: the state is not finite")
        if status == SINGULAR:  # the kernel's qd_ref and e_n are then 0 (apf_kernel)
            return no_reference(inp, SINGULAR_MESSAGE, w)
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n)
