"""Fewer points for a drawn path: Ramer-Douglas-Peucker simplification.

A drawn path is one line-segment node whose segments the browser draws as
instances of one quad; in a software-rendered browser each instance costs
like a small draw call (docs/viewer.md, "Measured": 2000 segments took
~70 ms of a 33 ms frame budget). The simplified path keeps every point of the
original within ``tolerance`` (m) of it, so at the viewer's scale (a 2 m
grid over ~800 px, ~3 mm per pixel) it looks the same.
"""

from __future__ import annotations

import numpy as np

from selfmotion.viewer.sources import FloatArray

__all__ = ["PATH_TOLERANCE", "point_segment_distance", "simplify"]

PATH_TOLERANCE = 5e-4
"""Largest distance (m) of an original path point from the drawn path."""


def point_segment_distance(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distances (m) of the points ``p`` (k, 3) from the segment a-b."""
    ab = b - a
    den = float(ab @ ab)
    s = np.zeros(p.shape[0]) if den == 0.0 else np.clip((p - a) @ ab / den, 0.0, 1.0)
    return np.asarray(np.linalg.norm(p - (a + s[:, None] * ab), axis=1))


def simplify(points: FloatArray, tolerance: float = PATH_TOLERANCE) -> FloatArray:
    """The points of ``points`` (k, 3) that Ramer-Douglas-Peucker keeps at
    ``tolerance`` (m): the first and last always, and, within a kept pair, the
    farthest point from their chord while it is farther than ``tolerance``."""
    pts = np.asarray(points, dtype=float)
    if pts.shape[0] <= 2:
        return pts.copy()
    keep = np.zeros(pts.shape[0], dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, pts.shape[0] - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        d = point_segment_distance(pts[i + 1 : j], pts[i], pts[j])
        k = int(np.argmax(d))
        if d[k] > tolerance:
            m = i + 1 + k
            keep[m] = True
            stack += [(i, m), (m, j)]
    return pts[keep]

