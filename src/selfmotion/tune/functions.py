"""Standard test functions for the optimisers, with their known minima.

sphere f(x) = sum (x_i - c)^2, min 0 at x = c (c = 0.3, off the box centre so
the grid has to find it); Rosenbrock f(x) = sum 100 (x_{i+1} - x_i^2)^2 +
(1 - x_i)^2, min 0 at x = 1; Rastrigin f(x) = 10 n + sum x_i^2 - 10 cos(2 pi x_i),
min 0 at x = 0, with a local minimum near every integer point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.core.validation import FloatArray

__all__ = [
    "SPHERE_CENTRE",
    "TestProblem",
    "problems",
    "rastrigin",
    "rosenbrock",
    "sphere",
]

SPHERE_CENTRE = 0.3


def sphere(x: FloatArray) -> float:
    return float(np.sum((np.asarray(x) - SPHERE_CENTRE) ** 2))


def rosenbrock(x: FloatArray) -> float:
    v = np.asarray(x, dtype=float)
    return float(np.sum(100.0 * (v[1:] - v[:-1] ** 2) ** 2 + (1.0 - v[:-1]) ** 2))


def rastrigin(x: FloatArray) -> float:
    v = np.asarray(x, dtype=float)
    return float(10.0 * v.size + np.sum(v**2 - 10.0 * np.cos(2.0 * np.pi * v)))


@dataclass(frozen=True)
class TestProblem:
    """A test function on a box [lower, upper]^n with its minimiser and minimum."""

    name: str
    fn: object
    n: int
    lower: float
    upper: float
    x_star: float
    f_star: float = 0.0

    def __call__(self, x: FloatArray) -> float:
        return float(self.fn(x))  # type: ignore[operator]

    def bounds(self) -> tuple[FloatArray, FloatArray]:
        return np.full(self.n, self.lower), np.full(self.n, self.upper)


def problems(n: int) -> list[TestProblem]:
    """Sphere on [-5, 5]^n, Rosenbrock on [-2, 2]^n, Rastrigin on [-5.12, 5.12]^n."""
    return [
        TestProblem("sphere", sphere, n, -5.0, 5.0, SPHERE_CENTRE),
        TestProblem("rosenbrock", rosenbrock, n, -2.0, 2.0, 1.0),
        TestProblem("rastrigin", rastrigin, n, -5.12, 5.12, 0.0),
    ]
