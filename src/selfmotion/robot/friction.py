"""Joint friction F(qd) = B qd + F_c sign(qd) of the paper's model (3), N m.

``friction_term`` is the one place the law is written (one joint, inlined
into the compiled step and plant); ``friction`` applies it to every joint.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit

__all__ = ["friction", "friction_term"]


@njit(cache=True, inline="always", error_model="numpy")
def friction_term(viscous: float, coulomb: float, qd: float) -> float:
    """One joint's F(qd) = B qd + F_c sign(qd) of (3), N m: the one place it is written."""
    return viscous * qd + coulomb * np.sign(qd)


@njit(cache=True, error_model="numpy")
def friction(viscous: np.ndarray, coulomb: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """F(qd) = B qd + F_c sign(qd) of (3), N m."""
    out = np.empty(qd.size)
    for i in range(qd.size):
        out[i] = friction_term(viscous[i], coulomb[i], qd[i])
    return out
