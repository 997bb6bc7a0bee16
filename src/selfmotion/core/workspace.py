"""Scratch memory for the allocation-free step kernels.

Every stage kernel takes a float64 scratch vector ``ws`` and carves its
temporaries out of it as views (``ws[a:b].reshape((r, c))``), so a control
step makes no heap allocation. Its contents are undefined on entry. A kernel
that calls another hands it the part of ``ws`` it does not use itself.
"""

from __future__ import annotations

import numpy as np

__all__ = ["workspace", "workspace_size"]


def workspace_size(n: int, n_beta: int, m: int = 3) -> int:
    """Length of ``ws`` that every stage kernel may assume for n joints and n_beta subtasks."""
    side = n + n_beta + m
    return 24 * side * side + 256


def workspace(n: int, n_beta: int, m: int = 3) -> np.ndarray:
    """A fresh scratch vector of :func:`workspace_size`."""
    return np.zeros(workspace_size(n, n_beta, m))
