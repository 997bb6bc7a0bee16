"""Weight policies: where W = diag(w) of the pseudo-inverse (6) comes from."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from selfmotion.core.validation import FloatArray

__all__ = ["IdentityWeights", "WeightPolicy"]


class WeightPolicy(Protocol):
    """Maps the null-space velocity error e_N (20) to the diagonal of W."""

    adaptive: bool

    def __call__(self, e_n: FloatArray) -> FloatArray: ...


class IdentityWeights:
    """W = I: the conventional APF controller (26)."""

    adaptive = False

    def __call__(self, e_n: FloatArray) -> FloatArray:
        return np.ones_like(e_n)
