"""The tuning cost's default settings, importable without the cost itself (which
runs simulations), so the command line offers them at no import cost."""

from __future__ import annotations

__all__ = [
    "DEFAULT_ERROR_TOLERANCE",
    "DEFAULT_PENALTY_BASE",
    "DEFAULT_PERTURBATION",
    "DEFAULT_START_SIGMA",
]

DEFAULT_ERROR_TOLERANCE = 1e-3
"""m: the final tracking error a feasible run must not exceed (our choice)."""

DEFAULT_PENALTY_BASE = 1e4
"""B: above every feasible C we have seen on the paper's scenario (C ~ 1-10)."""

DEFAULT_START_SIGMA = 1e-12
"""rad: std of the start perturbations when the cost averages over starts."""

DEFAULT_PERTURBATION = DEFAULT_START_SIGMA
"""rad: the standard deviation of the robustness check's q0 offsets (round-off level)."""
