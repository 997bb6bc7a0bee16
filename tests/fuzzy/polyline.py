"""The centroid of a sampled membership function, as scikit-fuzzy's ``defuzz(..., "centroid")``
computes it, vectorised.

skfuzzy's ``centroid`` treats the samples as a polyline and sums the exact
area and first moment of each segment (a rectangle plus a triangle), in a
Python loop: about 0.6 s for the 200,001-point grids of the fine-grid tests,
which made those three tests about four minutes of the suite's CPU time.
:func:`polyline_centroid` sums the same segment integrals with numpy,
``area = h (y1 + y2) / 2`` and ``moment = h (x1 (2 y1 + y2) + x2 (y1 + 2 y2)) / 6``;
:func:`test_it_is_scikit_fuzzy_s_centroid` (tests/fuzzy/test_polyline.py) ties
it to skfuzzy itself on aggregated sets of the kind the tests build.
"""

from __future__ import annotations

import numpy as np

__all__ = ["polyline_centroid"]


def polyline_centroid(x: np.ndarray, y: np.ndarray) -> float:
    """Centroid of the piecewise-linear function through (x, y), x increasing."""
    x1, x2, y1, y2 = x[:-1], x[1:], y[:-1], y[1:]
    h = x2 - x1
    area = float(np.sum(h * (y1 + y2))) / 2.0
    moment = float(np.sum(h * (x1 * (2.0 * y1 + y2) + x2 * (y1 + 2.0 * y2)))) / 6.0
    return moment / area
