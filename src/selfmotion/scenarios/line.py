"""A straight-line, there-and-back task trajectory."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.errors import SelfmotionError
from selfmotion.validation import FloatArray, as_vector, check_positive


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
        w = 2.0 * np.pi / self.period
        s = 0.5 * (1.0 - np.cos(w * t))
        sd = 0.5 * w * np.sin(w * t)
        return self._a + self._d * s, self._d * sd  # type: ignore[attr-defined]
