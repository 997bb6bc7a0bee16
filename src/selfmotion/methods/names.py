"""The names of the built-in methods, in registration order.

The command line lists them in ``--help`` without importing the registry (which
imports every method, and with them numba and Pinocchio).
``tests/baselines/test_registry.py`` checks this list against the registry.
"""

from __future__ import annotations

__all__ = ["BUILTIN_METHODS"]

BUILTIN_METHODS = (
    "conventional",
    "proposed",
    "proposed_sec51",
    "gradient_projection",
    "wln",
    "wln_nullspace",
    "dls",
    "task_priority",
    "qp",
    "safe_qp",
    "sns",
    "safe_wln",
    "safe_proposed",
    "fuzzy_limits",
    "lookahead",
    "pink",
    "mink",
    "torque_qp",
    "torque_lookahead",
)
