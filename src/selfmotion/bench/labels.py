"""What a benchmark's rows are labelled with, so no later run replaces an earlier one.

The held-out protocol (docs/benchmark.md, "Development and test seeds"):
seeds ``DEVELOPMENT_SEEDS`` are for development (look, diagnose, tune), seeds
``TEST_SEEDS`` are run once per method with the final code and are the only
source of headline success rates. Every benchmark's summary.json meta carries
:func:`run_labels`: the success criterion (``limits``), the ``split`` its seed
belongs to, the code version and the date, and the result tables
(selfmotion.studies.results_tables) keep each folder's rows under those labels.
"""

from __future__ import annotations

import math
import subprocess
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import selfmotion
from selfmotion.robot.limits import ArmLimits

__all__ = [
    "DEVELOPMENT_SEEDS",
    "TEST_SEEDS",
    "code_version",
    "limits_meta",
    "run_labels",
    "split_of",
]

DEVELOPMENT_SEEDS = (0, 1, 2)
# Chosen before any run on them (issue 21): run once, with the final code, by the lead.
TEST_SEEDS = (100, 101, 102)


def split_of(seed: int) -> str:
    """``development``, ``test`` or ``other`` (a seed outside the protocol)."""
    if seed in TEST_SEEDS:
        return "test"
    if seed in DEVELOPMENT_SEEDS:
        return "development"
    return "other"


def code_version() -> str:
    """The package version, with the git commit of its source tree when it is a
    checkout (``0.1.0+3f2a9c1d0b7e``, ``-dirty`` for uncommitted edits)."""
    version = selfmotion.__version__
    src = Path(selfmotion.__file__).resolve().parent
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short=12", "HEAD"], cwd=src, capture_output=True,
            text=True, timeout=10, check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "."], cwd=src,
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return version  # an installed copy: no checkout to ask
    return f"{version}+{commit}{'-dirty' if dirty else ''}" if commit else version


def run_labels(seed: int, limits: str) -> dict[str, Any]:
    """The labels of one benchmark run (module docstring)."""
    return {
        "limits": limits,
        "split": split_of(seed),
        "code_version": code_version(),
        "date": datetime.now(UTC).date().isoformat(),
    }


def _json_list(values: Any) -> list[float | None]:
    return [float(v) if math.isfinite(float(v)) else None for v in values]


def limits_meta(limits: ArmLimits) -> dict[str, Any]:
    """The limits a run was scored on, for summary.json (null: no limit)."""
    out: dict[str, Any] = {
        name: _json_list(getattr(limits, name))
        for name in ("lower", "upper", "velocity", "effort", "acceleration")
    }
    out["current"] = None if limits.current is None else _json_list(limits.current)
    out["current_filter_s"] = limits.current_filter if limits.current is not None else None
    out["sources"] = dict(limits.sources)
    return out
