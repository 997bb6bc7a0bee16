"""A straight-line, there-and-back task trajectory."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, as_vector, check_positive

__all__ = ["StraightLine"]


@dataclass(frozen=True)
class StraightLine:
    """x_d(t) = start + (end - start) s(t), s(t) = (1 - cos(2 pi t / period)) / 2.

    The point leaves ``start`` at rest, reaches ``end`` at t = period/2 and is
    back at ``start`` at t = period (m, s); peak speed pi |end - start| / period.
    """

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    period: float

    def __post_init__(self) -> None:
        a = as_vector(self.start, 3, "line start")
        b = as_vector(self.end, 3, "line end")
        check_positive(self.period, "line period")
        if np.allclose(a, b):
            raise SelfmotionError("line start and end must differ")
        object.__setattr__(self, "_a", a)
        object.__setattr__(self, "_d", b - a)

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray]:
        return self.sample(t)

    def sample(self, t: float | FloatArray) -> tuple[FloatArray, FloatArray]:
        """x_d and xd_d at a time (shape (3,)) or at each of an array of times (rows)."""
        w = 2.0 * np.pi / self.period
        s = 0.5 * (1.0 - np.cos(w * np.asarray(t, dtype=float)))
        sd = 0.5 * w * np.sin(w * np.asarray(t, dtype=float))
        return (
            self._a + np.multiply.outer(s, self._d),  # type: ignore[attr-defined]
            np.multiply.outer(sd, self._d),  # type: ignore[attr-defined]
        )
