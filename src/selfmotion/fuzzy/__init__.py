"""Fuzzy weights of the paper's Section 4.1 (Tables I and II, Fig. 2)."""

from selfmotion.fuzzy.engine import MamdaniEngine, Rule
from selfmotion.fuzzy.membership import (
    PAPER_Z,
    Z_LOWER,
    Z_UPPER,
    FuzzySets,
    MembershipFamily,
    PiecewiseLinear,
    family_by_name,
    gaussian_family,
    triangular_family,
)
from selfmotion.fuzzy.weights import TABLE_I, FuzzyWeights

__all__ = [
    "PAPER_Z",
    "TABLE_I",
    "Z_LOWER",
    "Z_UPPER",
    "FuzzySets",
    "FuzzyWeights",
    "MamdaniEngine",
    "MembershipFamily",
    "PiecewiseLinear",
    "Rule",
    "family_by_name",
    "gaussian_family",
    "triangular_family",
]
