"""A vectorised Mamdani engine for two inputs and one output (paper Table II).

And = min, implication = product, aggregation = max, defuzzification =
centroid (32) on a uniform grid of the output universe. All joints are
evaluated at once: input 1 is a vector (one value per joint), input 2 is
shared.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from selfmotion.errors import SelfmotionError
from selfmotion.fuzzy.membership import FuzzySets
from selfmotion.validation import FloatArray


@dataclass(frozen=True)
class Rule:
    """IF input1 is sets.error[a] AND input2 is sets.total[b] THEN output is sets.weight[c]."""

    error: int
    total: int
    weight: int


class MamdaniEngine:
    """Min / prod / max / centroid inference over a fixed rule base.

    Product implication followed by max aggregation equals scaling each output
    set by the largest strength among the rules that name it, so the engine
    works per output set: (n, n_out, grid) instead of (n, n_rules, grid).
    """

    def __init__(self, sets: FuzzySets, rules: Sequence[Rule], grid_points: int = 401) -> None:
        if grid_points < 3:
            raise SelfmotionError("the centroid grid needs at least 3 points")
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
        self._out_mu = np.vstack([mu(self.grid) for mu in sets.weight])  # (n_out, G)
        self._rule_err = np.array([r.error for r in self.rules])
        self._rule_tot = np.array([r.total for r in self.rules])
        self._rule_out = np.array([r.weight for r in self.rules])
        self._rules_by_output = [
            (o, np.flatnonzero(self._rule_out == o))
            for o in range(len(sets.weight))
            if np.any(self._rule_out == o)
        ]

    def strengths(self, x1: FloatArray, x2: float) -> FloatArray:
        """Rule firing strengths min(mu_a(x1), mu_b(x2)), shape (len(x1), n_rules)."""
        mu1 = np.array([mu(x1) for mu in self.sets.error])  # (n_err, n)
        mu2 = np.array([mu(x2) for mu in self.sets.total])  # (n_tot,)
        return np.minimum(mu1[self._rule_err].T, mu2[self._rule_tot])

    def infer(self, x1: FloatArray, x2: float) -> FloatArray:
        """Crisp output for every entry of x1 (shared x2), by the centroid (32)."""
        fire = self.strengths(x1, x2)
        agg: FloatArray | None = None
        for o, rules in self._rules_by_output:
            scaled = np.multiply.outer(fire[:, rules].max(axis=1), self._out_mu[o])
            agg = scaled if agg is None else np.maximum(agg, scaled, out=agg)
        if agg is None:
            raise SelfmotionError("the rule base is empty")
        area = agg.sum(axis=1)
        if not area.min() > 0.0:
            raise SelfmotionError("no fuzzy rule fired: the input sets do not cover the input")
        crisp: FloatArray = (agg @ self.grid) / area
        return crisp
