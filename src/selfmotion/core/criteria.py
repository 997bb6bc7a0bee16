"""What success means, shared by the scoring of a run and the feasibility oracle."""

from __future__ import annotations

__all__ = ["DEFAULT_ORIENTATION_TOLERANCE", "DEFAULT_TOLERANCE"]

DEFAULT_TOLERANCE = 0.01  # m: final tracking error under which a run counts as successful
DEFAULT_ORIENTATION_TOLERANCE = 1.0  # deg: the same for the orientation of a pose task
