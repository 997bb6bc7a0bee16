"""Defaults of the studies that the command line offers as flag defaults and
choices, importable without the studies themselves (which import the
simulation, and with it numba and Pinocchio): `selfmotion --help` and a
refused flag then answer in a fraction of a second."""

from __future__ import annotations

__all__ = ["DEFAULT_GAINS", "GAIN_METHODS", "REPRODUCTION_DT"]

REPRODUCTION_DT = 1e-3
"""s: the control period of the paper's simulation (Section 5.1: 1 ms)."""

GAIN_METHODS = ("gradient_projection", "wln_nullspace")
"""The methods with an obstacle push k_clear (studies.obstacle_gain)."""

DEFAULT_GAINS = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0)  # rad^2/(m s)
"""The k_clear values the obstacle-gain sweep tries by default."""
