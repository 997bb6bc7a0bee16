"""Membership functions for |e_N(i)|, sum_i |e_N(i)| and w_i (paper Fig. 2).

Fig. 2 is not in the text; only the ranges of z1..z6 (Section 5.1) and the
rule semantics of Section 4.1 are. Our reading (docs/fuzzy.md):

* z1 in [0.1, 2] rad/s: where |e_N(i)| stops being Small and is fully Large.
* z2 in [0.1, 4], z3 in [8, 15] rad/s: the peaks of Medium and Large for
  sum |e_N(i)| (Small peaks at 0).
* z4 in [0.1, 0.2], z5 in [0.3, 0.5], z6 in [0.6, 1]: the peaks of the
  output sets Small, Medium and Large for w_i.

Every set is a piecewise-linear function (breakpoints, values), evaluated with
linear interpolation and constant beyond its ends (so the outermost input sets
are shoulders). A *family* maps z to the sets; the default is triangular, a
Gaussian family is offered to test how much the shape decides.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray

__all__ = [
    "PAPER_Z",
    "Z_LOWER",
    "Z_UPPER",
    "FuzzySets",
    "MembershipFamily",
    "PiecewiseLinear",
    "check_z",
    "family_by_name",
    "gaussian_family",
    "triangular_family",
]

# Section 5.1: ranges of z and the published optimum.
Z_LOWER = np.array([0.1, 0.1, 8.0, 0.1, 0.3, 0.6])
Z_UPPER = np.array([2.0, 4.0, 15.0, 0.2, 0.5, 1.0])
PAPER_Z = np.array([1.8959, 0.1002, 8.0866, 0.1508, 0.3145, 0.6014])


@dataclass(frozen=True)
class PiecewiseLinear:
    """mu(x) by linear interpolation through (xs, ys); constant outside [xs[0], xs[-1]]."""

    xs: FloatArray
    ys: FloatArray

    def __post_init__(self) -> None:
        if self.xs.shape != self.ys.shape or self.xs.ndim != 1 or self.xs.size < 2:
            raise SelfmotionError("a membership function needs >= 2 matching breakpoints")
        if np.any(np.diff(self.xs) < 0.0):
            raise SelfmotionError(f"membership breakpoints must increase: {self.xs}")
        if np.any(self.ys < 0.0) or np.any(self.ys > 1.0):
            raise SelfmotionError("membership values must lie in [0, 1]")

    def __call__(self, x: FloatArray | float) -> FloatArray:
        return np.asarray(np.interp(x, self.xs, self.ys), dtype=float)


def _pl(xs: list[float], ys: list[float]) -> PiecewiseLinear:
    return PiecewiseLinear(np.asarray(xs, dtype=float), np.asarray(ys, dtype=float))


@dataclass(frozen=True)
class FuzzySets:
    """The sets of Fig. 2 for one z, plus the output universe for the centroid.

    ``error`` = (Small, Large) for |e_N(i)|; ``total`` = (Small, Medium, Large)
    for sum |e_N(i)|; ``weight`` = (Small, Medium, Large) for w_i on
    ``universe`` = (w_min, w_max).
    """

    error: tuple[PiecewiseLinear, PiecewiseLinear]
    total: tuple[PiecewiseLinear, PiecewiseLinear, PiecewiseLinear]
    weight: tuple[PiecewiseLinear, PiecewiseLinear, PiecewiseLinear]
    universe: tuple[float, float]


MembershipFamily = Callable[[FloatArray], FuzzySets]


def check_z(z: FloatArray, lower: FloatArray = Z_LOWER, upper: FloatArray = Z_UPPER) -> FloatArray:
    """Return z as a float vector of 6 inside [lower, upper], or raise."""
    try:
        zz = np.asarray(z, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        raise SelfmotionError(f"z must be 6 finite numbers, got {z!r:.80}") from None
    if zz.shape != (6,) or not np.all(np.isfinite(zz)):
        raise SelfmotionError(f"z must be 6 finite numbers, got {zz.tolist()}")
    bad = np.flatnonzero((zz < lower - 1e-12) | (zz > upper + 1e-12))
    if bad.size:
        p = int(bad[0])
        raise SelfmotionError(
            f"z{p + 1} = {zz[p]} is outside its range [{lower[p]}, {upper[p]}] (paper Section 5.1)"
        )
    if not (zz[1] < zz[2] and zz[3] < zz[4] < zz[5]):
        raise SelfmotionError("z must satisfy z2 < z3 and z4 < z5 < z6")
    return zz


def triangular_family(z: FloatArray) -> FuzzySets:
    """Default reading of Fig. 2: triangles and shoulders (a partition of unity).

    |e_N(i)|: Small falls 1 -> 0 on [0, z1]; Large rises 0 -> 1 on [0, z1].
    sum: Small falls on [0, z2]; Medium rises on [0, z2], falls on [z2, z3];
    Large rises on [z2, z3]. w: triangles with peaks z4, z5, z6 and feet at the
    neighbouring peaks; Small's left foot at 0, Large's right foot at 2 z6 - z5.
    """
    z1, z2, z3, z4, z5, z6 = (float(v) for v in z)
    top = 2.0 * z6 - z5
    return FuzzySets(
        error=(_pl([0.0, z1], [1.0, 0.0]), _pl([0.0, z1], [0.0, 1.0])),
        total=(
            _pl([0.0, z2], [1.0, 0.0]),
            _pl([0.0, z2, z3], [0.0, 1.0, 0.0]),
            _pl([z2, z3], [0.0, 1.0]),
        ),
        weight=(
            _pl([0.0, z4, z5], [0.0, 1.0, 0.0]),
            _pl([z4, z5, z6], [0.0, 1.0, 0.0]),
            _pl([z5, z6, top], [0.0, 1.0, 0.0]),
        ),
        universe=(0.0, top),
    )


def _gauss(centre: float, sigma: float, lo: float, hi: float, n: int = 41) -> PiecewiseLinear:
    xs = np.linspace(lo, hi, n)
    return PiecewiseLinear(xs, np.exp(-0.5 * ((xs - centre) / sigma) ** 2))


def _shoulder(centre: float, sigma: float, lo: float, hi: float, rising: bool) -> PiecewiseLinear:
    """Half-Gaussian that saturates at 1 beyond its centre."""
    xs = np.linspace(lo, hi, 41)
    dist = (xs - centre) if rising else (centre - xs)
    ys = np.where(dist >= 0.0, 1.0, np.exp(-0.5 * (dist / sigma) ** 2))
    return PiecewiseLinear(xs, ys)


def gaussian_family(z: FloatArray) -> FuzzySets:
    """Alternative reading: Gaussian sets at the same peaks as the triangular family.

    Each sigma is half the distance to the neighbouring peak, so neighbouring
    sets cross near 0.6 instead of 0.5.
    """
    z1, z2, z3, z4, z5, z6 = (float(v) for v in z)
    top = 2.0 * z6 - z5
    return FuzzySets(
        error=(
            _shoulder(0.0, z1 / 2.0, 0.0, 2.0 * z1, rising=False),
            _shoulder(z1, z1 / 2.0, 0.0, 2.0 * z1, rising=True),
        ),
        total=(
            _shoulder(0.0, z2 / 2.0, 0.0, 2.0 * z3, rising=False),
            _gauss(z2, min(z2, z3 - z2) / 2.0, 0.0, 2.0 * z3),
            _shoulder(z3, (z3 - z2) / 2.0, 0.0, 2.0 * z3, rising=True),
        ),
        weight=(
            _gauss(z4, (z5 - z4) / 2.0, 0.0, top),
            _gauss(z5, (z5 - z4) / 2.0, 0.0, top),
            _gauss(z6, (z6 - z5) / 2.0, 0.0, top),
        ),
        universe=(0.0, top),
    )


_FAMILIES: dict[str, MembershipFamily] = {
    "triangular": triangular_family,
    "gaussian": gaussian_family,
}


def family_by_name(name: str) -> MembershipFamily:
    """Look up a membership family by name ('triangular' or 'gaussian')."""
    try:
        return _FAMILIES[name]
    except KeyError:
        raise SelfmotionError(
            f"unknown membership family {name!r}; choose one of {sorted(_FAMILIES)}"
        ) from None
