"""Auxiliary positive functions and the APF subtask input (paper Section 3).

y_i = exp(-k_s beta_i(q))                         (22)
J_si = d y_i / d q = -k_s y_i d beta_i / d q      (27)
g = -k_s sum_i [J_si N]^T y_i = -k_s N^T JJ^T y   (26) with W = I, (45) with fuzzy W
e_N = N (g - qd)                                   (20)

N = I - J_w+ J. For W = I, N is symmetric and (26), (28) and Section 5.1's
form g = -k_s sum_i N J_si^T y_i coincide. For a weighted N they differ:
(45) as printed has N^T, Section 5.1 writes N. ``projection="eq45"`` (default)
follows (45), the form whose Lyapunov argument (51) is a negative
semi-definite term; ``projection="sec51"`` follows Section 5.1.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray

__all__ = [
    "Projection",
    "apf_jacobians",
    "auxiliary_signals",
    "auxiliary_signals_compiled",
    "null_space_velocity_error",
    "subtask_input",
    "subtask_input_compiled",
]

Projection = Literal["eq45", "sec51"]


def auxiliary_signals(beta: FloatArray, ks: float) -> FloatArray:
    """y_i = exp(-k_s beta_i) (22), dimensionless."""
    y: FloatArray = auxiliary_signals_compiled(np.ascontiguousarray(beta, dtype=float), float(ks))
    return y


def apf_jacobians(y: FloatArray, beta_gradient: FloatArray, ks: float) -> FloatArray:
    """J_si = -k_s y_i d beta_i/dq (27), stacked as the rows of JJ, shape (j, n)."""
    return -ks * y[:, None] * beta_gradient


def subtask_input(
    y: FloatArray,
    js: FloatArray,
    projector: FloatArray,
    ks: float,
    projection: Projection = "eq45",
) -> FloatArray:
    """g = -k_s sum_i [J_si N]^T y_i (26)/(45), rad/s.

    ``projection="sec51"`` uses -k_s sum_i N J_si^T y_i (Section 5.1's form).
    """
    if projection not in ("eq45", "sec51"):
        raise SelfmotionError(f"unknown projection {projection!r}: use 'eq45' or 'sec51'")
    g: FloatArray = subtask_input_compiled(
        np.ascontiguousarray(y), np.ascontiguousarray(js), projector, ks, projection == "eq45"
    )
    return g


def null_space_velocity_error(projector: FloatArray, g: FloatArray, qd: FloatArray) -> FloatArray:
    """e_N = N (g - qd) (20), rad/s."""
    return projector @ (g - qd)


@njit(cache=True, error_model="numpy")
def subtask_input_compiled(
    y: np.ndarray, js: np.ndarray, proj: np.ndarray, ks: float, transpose: bool
) -> np.ndarray:
    """g = -k_s N^T JJ^T y (45) if transpose, else -k_s N JJ^T y (Section 5.1)."""
    h = js.T @ y
    if transpose:
        return -ks * (proj.T @ h)
    return -ks * (proj @ h)


@njit(cache=True, error_model="numpy")
def auxiliary_signals_compiled(beta: np.ndarray, ks: float) -> np.ndarray:
    """y_i = exp(-k_s beta_i) (22), dimensionless."""
    return np.exp(-ks * beta)
