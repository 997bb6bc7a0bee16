"""The fuzzy weight matrix W = diag(w_1..w_n) of the paper's Section 4.1.

Inputs: |e_N(i)| and sum_i |e_N(i)| (rad/s), e_N from (20). Rules: Table I.
Operators: Table II. Output: w_i by the centroid (32).
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.fuzzy.engine import MamdaniEngine, Rule
from selfmotion.fuzzy.membership import (
    PAPER_Z,
    MembershipFamily,
    check_z,
    triangular_family,
)

__all__ = ["TABLE_I", "FuzzyWeights"]

S, M, L = 0, 1, 2
ERR_SMALL, ERR_LARGE = 0, 1

# Table I: rows |e_N(i)| Small / Large, columns sum |e_N| Small / Medium / Large.
TABLE_I: tuple[Rule, ...] = (
    Rule(ERR_SMALL, S, M),
    Rule(ERR_SMALL, M, S),
    Rule(ERR_SMALL, L, S),
    Rule(ERR_LARGE, S, L),
    Rule(ERR_LARGE, M, L),
    Rule(ERR_LARGE, L, M),
)


class FuzzyWeights:
    """w = fuzzy(e_N): Table I with the sets of ``family(z)``."""

    adaptive = True

    def __init__(
        self,
        z: FloatArray = PAPER_Z,
        family: MembershipFamily = triangular_family,
        grid_points: int = 0,
        input_scale: float = 1.0,
    ) -> None:
        self.z = check_z(z)
        self.engine = MamdaniEngine(family(self.z), TABLE_I, grid_points)
        self.input_scale = check_positive(input_scale, "fuzzy input scale")

    def __call__(self, e_n: FloatArray) -> FloatArray:
        """Diagonal of W for the null-space velocity error e_N (rad/s).

        The inputs are |e_N(i)| and sum |e_N(i)| multiplied by ``input_scale``
        (1 = rad/s, the default; 180/pi reads them in deg/s).
        """
        a = np.abs(e_n) * self.input_scale
        return self.engine.infer(a, float(a.sum()))
