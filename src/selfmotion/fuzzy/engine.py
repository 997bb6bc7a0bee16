"""A vectorised Mamdani engine for two inputs and one output (paper Table II).

And = min, implication = product, aggregation = max, defuzzification =
centroid (32), computed exactly for the piecewise-linear sets (default) or on
a uniform grid of the output universe (``grid_points`` >= 3). All joints are
evaluated at once: input 1 is a vector (one value per joint), input 2 is
shared.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.fuzzy import compiled as fz
from selfmotion.fuzzy.membership import FuzzySets, PiecewiseLinear
from selfmotion.fuzzy.packed import pack_engine

__all__ = ["MamdaniEngine", "Rule"]


@dataclass(frozen=True)
class Rule:
    """IF input1 is sets.error[a] AND input2 is sets.total[b] THEN output is sets.weight[c]."""

    error: int
    total: int
    weight: int


def _pad(sets: Sequence[PiecewiseLinear]) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """Breakpoints of several sets as padded rows, with each row's length."""
    width = max(mu.xs.size for mu in sets)
    xs = np.zeros((len(sets), width))
    ys = np.zeros((len(sets), width))
    for i, mu in enumerate(sets):
        xs[i, : mu.xs.size] = mu.xs
        ys[i, : mu.ys.size] = mu.ys
    return xs, ys, np.array([mu.xs.size for mu in sets], dtype=np.int64)


class MamdaniEngine:
    """Min / prod / max / centroid inference over a fixed rule base.

    Product implication followed by max aggregation equals scaling each output
    set by the largest strength among the rules that name it; the compiled
    kernel (``fuzzy.compiled.mamdani_into`` on ``packed``; ``tests.reference_kernels.mamdani`` on
    ``arrays`` is the allocating original) aggregates that way, one joint at a
    time.
    """

    def __init__(self, sets: FuzzySets, rules: Sequence[Rule], grid_points: int = 0) -> None:
        if grid_points != 0 and grid_points < 3:
            raise SelfmotionError(
                "grid_points must be 0 (exact centroid) or at least 3 (centroid on a grid)"
            )
        self.sets = sets
        self.rules = list(rules)
        for r in self.rules:
            if not (
                0 <= r.error < len(sets.error)
                and 0 <= r.total < len(sets.total)
                and 0 <= r.weight < len(sets.weight)
            ):
                raise SelfmotionError(f"rule {r} names a set that does not exist")
        lo, hi = sets.universe
        self.grid: FloatArray = np.linspace(lo, hi, grid_points)
        self._out_mu = np.ascontiguousarray(
            np.vstack([mu(self.grid) for mu in sets.weight]).reshape(len(sets.weight), -1)
        )
        self._rule_err = np.array([r.error for r in self.rules], dtype=np.int64)
        self._rule_tot = np.array([r.total for r in self.rules], dtype=np.int64)
        self._rule_out = np.array([r.weight for r in self.rules], dtype=np.int64)
        err_xs, err_ys, err_len = _pad(sets.error)
        tot_xs, tot_ys, tot_len = _pad(sets.total)
        # Breakpoints of all output sets inside the universe, and each set's values there.
        inner = [x for mu in sets.weight for x in mu.xs if lo < x < hi]
        out_pts = np.unique(np.concatenate([[lo, hi], inner]))
        out_vals = np.ascontiguousarray(np.vstack([mu(out_pts) for mu in sets.weight]))
        # The engine as plain arrays, the form tests.reference_kernels.mamdani takes.
        self.arrays = (
            err_xs,
            err_ys,
            err_len,
            tot_xs,
            tot_ys,
            tot_len,
            out_pts,
            out_vals,
            self._out_mu,
            self.grid,
            self._rule_err,
            self._rule_tot,
            self._rule_out,
        )
        # The same arrays as one float64 vector (layout fuzzy.packed.ENG_*), the form
        # the allocation-free kernels (fz.mamdani_into, resolve_apf) read.
        self.packed: FloatArray = pack_engine(self.arrays)
        self._scratch_size = fz.mamdani_scratch(
            len(sets.weight), len(sets.error), len(sets.total), self.grid.size
        )

    def strengths(self, x1: FloatArray, x2: float) -> FloatArray:
        """Rule firing strengths min(mu_a(x1), mu_b(x2)), shape (len(x1), n_rules)."""
        mu1 = np.array([mu(x1) for mu in self.sets.error])  # (n_err, n)
        mu2 = np.array([mu(x2) for mu in self.sets.total])  # (n_tot,)
        return np.minimum(mu1[self._rule_err].T, mu2[self._rule_tot])

    def infer(self, x1: FloatArray, x2: float) -> FloatArray:
        """Crisp output for every entry of x1 (shared x2), by the centroid (32)."""
        x = np.ascontiguousarray(x1, dtype=float).reshape(-1)
        crisp = np.empty(x.size)
        if not fz.mamdani_into(x, float(x2), self.packed, crisp, np.empty(self._scratch_size)):
            raise SelfmotionError("no fuzzy rule fired: the input sets do not cover the input")
        result: FloatArray = crisp
        return result
