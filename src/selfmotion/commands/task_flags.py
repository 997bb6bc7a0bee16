"""``--task``, ``--family`` and ``--orientation-tolerance``: which task family a command
draws and the angle a pose task's success allows (``selfmotion benchmark``,
``selfmotion feasibility``). Light on purpose: no heavy layer at parse time."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from selfmotion.core.criteria import DEFAULT_ORIENTATION_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import Bound, cli_number
from selfmotion.scenarios.families import FAMILIES, POSE_FAMILIES

__all__ = ["ORIENTATION_TOLERANCE", "TASKS", "add_task_arguments", "task_families"]

TASKS = ("position", "pose")
ORIENTATION_TOLERANCE = Bound(0.0, 180.0, "deg", low_open=True)


def add_task_arguments(
    parser: argparse.ArgumentParser, families: Sequence[str], family_help: str
) -> None:
    """``--family`` (one of ``families``), ``--task`` and ``--orientation-tolerance``."""
    parser.add_argument("--family", choices=tuple(families), help=family_help)
    parser.add_argument(
        "--task", choices=TASKS,
        help="position or pose: with pose and no --family, the pose families "
        + ", ".join(POSE_FAMILIES) + " (docs/tasks.md); default: what the family defines",
    )  # fmt: skip
    parser.add_argument(
        "--orientation-tolerance", type=cli_number(ORIENTATION_TOLERANCE),
        default=DEFAULT_ORIENTATION_TOLERANCE,
        help=f"final orientation error for success on a pose task, deg "
        f"({DEFAULT_ORIENTATION_TOLERANCE:g})",
    )  # fmt: skip


def task_families(family: str | None, task: str | None) -> tuple[str, ...]:
    """The scenario families of --family and --task (a family defines its task)."""
    if family is None:
        return POSE_FAMILIES if task == "pose" else FAMILIES
    is_pose = family in POSE_FAMILIES
    if task is not None and (task == "pose") != is_pose:
        kinds = ", ".join(POSE_FAMILIES) if task == "pose" else "a position family"
        raise SelfmotionError(
            f"--family {family} is a {'pose' if is_pose else 'position'} family; "
            f"--task {task} needs {kinds}"
        )
    return (family,)
