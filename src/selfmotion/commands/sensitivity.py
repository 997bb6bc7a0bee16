"""``selfmotion sensitivity``: which documented choice decides the paper's outcome."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from selfmotion.commands.common import add_force_argument, open_run
from selfmotion.sim.compile_note import announce_compile

if TYPE_CHECKING:
    from selfmotion.studies.sensitivity import Variant

__all__ = [
    "HELP",
    "NAME",
    "add_arguments",
    "run",
]

NAME = "sensitivity"
HELP = "Run both controllers under each documented choice and tabulate the outcome."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", default="sensitivity", help="output folder (default ./sensitivity)"
    )
    add_force_argument(parser)


def _done(variant: Variant) -> None:
    print(f"  {variant.name}: done", flush=True)


def run(args: argparse.Namespace) -> int:
    from selfmotion.report.sensitivity import write_sensitivity
    from selfmotion.studies.sensitivity import SensitivitySettings, sensitivity

    with open_run(args, NAME) as run_out:
        announce_compile("compiled")  # after the folder's rerun policy: a refusal is one line
        result = sensitivity(SensitivitySettings(), progress=_done)
        table = write_sensitivity(result, run_out.folder)
    print(table)
    return 0
