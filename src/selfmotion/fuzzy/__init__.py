"""Fuzzy weights of the paper's Section 4.1 (Tables I and II, Fig. 2)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from selfmotion.core.lazy import lazy_exports

if TYPE_CHECKING:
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

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "FuzzySets": "selfmotion.fuzzy.membership",
        "FuzzyWeights": "selfmotion.fuzzy.weights",
        "MamdaniEngine": "selfmotion.fuzzy.engine",
        "MembershipFamily": "selfmotion.fuzzy.membership",
        "PAPER_Z": "selfmotion.fuzzy.membership",
        "PiecewiseLinear": "selfmotion.fuzzy.membership",
        "Rule": "selfmotion.fuzzy.engine",
        "TABLE_I": "selfmotion.fuzzy.weights",
        "Z_LOWER": "selfmotion.fuzzy.membership",
        "Z_UPPER": "selfmotion.fuzzy.membership",
        "family_by_name": "selfmotion.fuzzy.membership",
        "gaussian_family": "selfmotion.fuzzy.membership",
        "triangular_family": "selfmotion.fuzzy.membership",
    },
)
