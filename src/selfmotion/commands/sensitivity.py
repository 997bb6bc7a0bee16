"""``selfmotion sensitivity``: which documented choice decides the paper's outcome."""

from __future__ import annotations

import argparse
import json

from selfmotion.commands.common import prepare_output_dir
from selfmotion.sensitivity import default_variants, markdown_table, run_variant

NAME = "sensitivity"
HELP = "Run both controllers under each documented choice and tabulate the outcome."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", default="sensitivity", help="output folder (default ./sensitivity)"
    )


def run(args: argparse.Namespace) -> int:
    out = prepare_output_dir(args.out)
    rows = []
    for variant in default_variants():
        rows.append(run_variant(variant))
        print(f"  {variant.name}: done", flush=True)
    (out / "sensitivity.json").write_text(json.dumps(rows, indent=2))
    table = markdown_table(rows)
    (out / "sensitivity.md").write_text(table)
    print(table)
    return 0
