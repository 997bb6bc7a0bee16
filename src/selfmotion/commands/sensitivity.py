"""``selfmotion sensitivity``: which documented choice decides the paper's outcome."""

from __future__ import annotations

import argparse

from selfmotion.commands.common import prepare_output_dir
from selfmotion.compile_note import announce_compile
from selfmotion.report.sensitivity import write_sensitivity
from selfmotion.studies.sensitivity import SensitivitySettings, Variant, sensitivity

NAME = "sensitivity"
HELP = "Run both controllers under each documented choice and tabulate the outcome."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", default="sensitivity", help="output folder (default ./sensitivity)"
    )


def _done(variant: Variant) -> None:
    print(f"  {variant.name}: done", flush=True)


def run(args: argparse.Namespace) -> int:
    out = prepare_output_dir(args.out)
    announce_compile("compiled")
    result = sensitivity(SensitivitySettings(), progress=_done)
    print(write_sensitivity(result, out))
    return 0
