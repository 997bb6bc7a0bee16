"""Finite differences for every gradient and Jacobian test.

``central_difference(f, x, h)`` is d f / d x by central differences with
the coordinate as the *last* axis: for f: R^n -> R^(a, b, ...) it has shape
(a, b, ..., n), so a Jacobian of a vector function is (m, n) and the
derivative of a matrix function is (a, b, n). ``assert_gradient`` compares
an analytic derivative with it. The error of a central difference is
O(h^2 f''') plus round-off O(eps |f| / h): h = 1e-6 balances the two for
functions of order one, where 1e-7 is a safe absolute tolerance.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

H = 1e-6

Function = Callable[[np.ndarray], "np.ndarray | float"]


def central_difference(f: Function, x: np.ndarray, h: float = H) -> np.ndarray:
    """(f(x + h e_k) - f(x - h e_k)) / 2h for each coordinate k, stacked on the last axis."""
    x = np.asarray(x, dtype=float)
    columns = [
        (np.asarray(f(x + h * e)) - np.asarray(f(x - h * e))) / (2.0 * h)
        for e in np.eye(x.size)
    ]
    return np.stack(columns, axis=-1)


def directional_difference(f: Function, x: np.ndarray, v: np.ndarray, h: float = H) -> np.ndarray:
    """(f(x + h v) - f(x - h v)) / 2h: the derivative of f along v (e.g. dJ/dt for qd = v)."""
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    return (np.asarray(f(x + h * v)) - np.asarray(f(x - h * v))) / (2.0 * h)


def assert_gradient(
    f: Function,
    grad: np.ndarray,
    x: np.ndarray,
    h: float = H,
    atol: float = 1e-7,
    rtol: float = 0.0,
) -> None:
    """``grad`` equals :func:`central_difference` of ``f`` at ``x`` within atol, rtol."""
    np.testing.assert_allclose(grad, central_difference(f, x, h), rtol=rtol, atol=atol)
