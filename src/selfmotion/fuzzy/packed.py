"""The fuzzy engine packed into one float64 vector: the ENG_* layout and pack_engine.

``MamdaniEngine.packed`` (selfmotion.fuzzy.engine) is this vector: the
compiled kernels (selfmotion.fuzzy.compiled, selfmotion.fuzzy.centroid, the
APF and fuzzy-limits step kernels) read the engine's sets and rules from it
at the offsets of its header, so an engine travels inside a kernel's
parameter vector with no array of its own.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "ENG_ERR_LEN",
    "ENG_ERR_XS",
    "ENG_ERR_YS",
    "ENG_GRID",
    "ENG_HEADER",
    "ENG_N_ERR",
    "ENG_N_GRID",
    "ENG_N_OUT",
    "ENG_N_PTS",
    "ENG_N_RULES",
    "ENG_N_TOT",
    "ENG_OUT_MU",
    "ENG_OUT_PTS",
    "ENG_OUT_VALS",
    "ENG_RULE_ERR",
    "ENG_RULE_OUT",
    "ENG_RULE_TOT",
    "ENG_TOT_LEN",
    "ENG_TOT_XS",
    "ENG_TOT_YS",
    "ENG_W_ERR",
    "ENG_W_TOT",
    "pack_engine",
]

# The fuzzy engine packed into one float64 vector (``MamdaniEngine.packed``).
# Header entries (counts as floats), then offsets of the blocks, relative to
# the start of the packed engine; 2-D blocks are row-major:
ENG_N_ERR = 0  # error-input sets
ENG_W_ERR = 1  # breakpoints per error set (padded row width)
ENG_N_TOT = 2  # total-input sets
ENG_W_TOT = 3  # breakpoints per total set (padded row width)
ENG_N_OUT = 4  # output sets
ENG_N_PTS = 5  # common output breakpoints
ENG_N_GRID = 6  # centroid grid points (0 = exact centroid)
ENG_N_RULES = 7
ENG_ERR_XS = 8  # (n_err, w_err) breakpoints
ENG_ERR_YS = 9  # (n_err, w_err) values
ENG_ERR_LEN = 10  # (n_err,) used length of each row
ENG_TOT_XS = 11  # (n_tot, w_tot)
ENG_TOT_YS = 12  # (n_tot, w_tot)
ENG_TOT_LEN = 13  # (n_tot,)
ENG_OUT_PTS = 14  # (n_pts,)
ENG_OUT_VALS = 15  # (n_out, n_pts)
ENG_OUT_MU = 16  # (n_out, n_grid)
ENG_GRID = 17  # (n_grid,)
ENG_RULE_ERR = 18  # (n_rules,) error-set index of each rule
ENG_RULE_TOT = 19  # (n_rules,)
ENG_RULE_OUT = 20  # (n_rules,)
ENG_HEADER = 21


def pack_engine(arrays: tuple) -> np.ndarray:
    """The 13 arrays of ``MamdaniEngine.arrays`` as one float64 vector (layout: ENG_*)."""
    (err_xs, err_ys, err_len, tot_xs, tot_ys, tot_len, out_pts, out_vals, out_mu, grid,
     rule_err, rule_tot, rule_out) = arrays  # fmt: skip
    blocks = (
        err_xs, err_ys, err_len, tot_xs, tot_ys, tot_len, out_pts, out_vals, out_mu, grid,
        rule_err, rule_tot, rule_out,
    )  # fmt: skip
    head = np.zeros(ENG_HEADER)
    head[ENG_N_ERR], head[ENG_W_ERR] = err_xs.shape
    head[ENG_N_TOT], head[ENG_W_TOT] = tot_xs.shape
    head[ENG_N_OUT], head[ENG_N_PTS] = out_vals.shape
    head[ENG_N_GRID] = grid.size
    head[ENG_N_RULES] = rule_err.size
    parts = [head]
    at = ENG_HEADER
    for k, b in enumerate(blocks):
        flat = np.ascontiguousarray(b, dtype=np.float64).reshape(-1)
        head[ENG_ERR_XS + k] = at
        parts.append(flat)
        at += flat.size
    return np.concatenate(parts)
