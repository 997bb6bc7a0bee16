"""The arm's joint limits, in one place: position margins and velocity limits.

Position limits come with the arm's model (``RobotModel.lower``/``upper``,
rad); velocity limits from the robot description where it has them.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.validation import FloatArray

__all__ = ["DEFAULT_VELOCITY_LIMIT", "limit_margin", "velocity_limits"]

# Joint-velocity limit used when the robot description gives none (the WAM's
# manufacturer publishes none): rad/s. A documented choice, see docs/baselines.md.
DEFAULT_VELOCITY_LIMIT = 2.0


def velocity_limits(
    model_limits: FloatArray, default: float = DEFAULT_VELOCITY_LIMIT
) -> FloatArray:
    """Joint-velocity limits (rad/s): the model's where finite and positive, else ``default``."""
    v = np.asarray(model_limits, dtype=float).copy()
    bad = ~np.isfinite(v) | (v <= 0.0) | (v > 1e10)
    v[bad] = default
    return v


def limit_margin(q: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """Distance to the nearer joint limit (rad) per sample and joint; negative if crossed."""
    return np.minimum(q - lower, upper - q)
