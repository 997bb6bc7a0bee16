"""What success means, shared by the scoring of a run and the feasibility oracle.

Light on purpose (no numpy): the CLI parses ``--limits``, ``--velocity-limit`` and
``--effort-limit`` with these before any heavy layer is imported.
"""

from __future__ import annotations

from selfmotion.core.errors import SelfmotionError

__all__ = [
    "DEFAULT_ORIENTATION_TOLERANCE",
    "DEFAULT_TOLERANCE",
    "LIMIT_CRITERIA",
    "check_criterion",
    "parse_limit_values",
]

DEFAULT_TOLERANCE = 0.01  # m: final tracking error under which a run counts as successful
DEFAULT_ORIENTATION_TOLERANCE = 1.0  # deg: the same for the orientation of a pose task

# What a run's success counts (``--limits``, docs/benchmark.md "Success counts the
# arm's limits"): the joint position limits only (the criterion of every table before
# issue 21), those and the joint velocity limits, or those and the effort limits too
# (dynamic mode; the default).
LIMIT_CRITERIA = ("position", "position+velocity", "all")


def check_criterion(name: str) -> str:
    """``name`` if it is one of ``LIMIT_CRITERIA``, else a one-line SelfmotionError."""
    if name not in LIMIT_CRITERIA:
        raise SelfmotionError(f"unknown --limits {name!r}: use {', '.join(LIMIT_CRITERIA)}")
    return name


def parse_limit_values(text: str, flag: str) -> tuple[float, ...]:
    """Comma-separated limit values of a CLI flag (``"87,87,87,87,12,12,12"`` or ``"50"``);
    a one-line SelfmotionError for anything that is not a positive number or ``inf``."""
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise SelfmotionError(
            f"{flag} takes numbers separated by commas (e.g. 87,87,12), got {text!r}"
        ) from None
    bad = [x for x in values if not x > 0.0]
    if bad:
        raise SelfmotionError(f"{flag} values must be > 0 (inf: no limit), got {bad[0]:g}")
    return values
