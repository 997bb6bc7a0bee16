"""``selfmotion reproduce``: the paper's Section 5.1 simulation, both controllers."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from selfmotion.commands.common import (
    add_controller_options,
    add_force_argument,
    controller_options,
    load_z,
    open_run,
    parse_vector,
)
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import DT, cli_number
from selfmotion.sim.compile_note import announce_compile
from selfmotion.studies.defaults import REPRODUCTION_DT

if TYPE_CHECKING:
    from selfmotion.studies.reproduction import (
        ReproductionSettings,
    )

__all__ = [
    "HELP",
    "NAME",
    "add_arguments",
    "run",
    "settings_from",
]

NAME = "reproduce"
HELP = "Reproduce the paper's simulation (Section 5.1): Figs. 4(a), 4(b), 5 and a summary."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", default="reproduction", help="output folder (default ./reproduction)"
    )
    parser.add_argument(
        "--mode", default="dynamic", help="dynamic (torque-level, default) or kinematic (qd = q_r)"
    )
    parser.add_argument("--z", metavar="FILE", help="JSON file with z1..z6 (e.g. tuning.json)")
    parser.add_argument(
        "--scenario",
        metavar="FILE",
        help="a TOML scenario file (format: docs/usage.md, 'Scenario files') instead of "
        "the paper's Section 5",
    )
    parser.add_argument(
        "--dt", type=cli_number(DT), default=REPRODUCTION_DT,
        help=f"control period in s (default 1e-3; allowed {DT.describe()})",
    )
    parser.add_argument(
        "--torque-limit",
        metavar="TAU",
        help="also stop a run when |tau_i| exceeds these limits: comma-separated N m, "
        "one per joint (--mode dynamic only; refused in kinematic mode, which forms no torque)",
    )
    parser.add_argument(
        "--q0",
        metavar="Q",
        help="start configuration instead of (64): comma-separated joint angles in rad",
    )
    add_controller_options(parser)
    add_force_argument(parser)


def settings_from(args: argparse.Namespace) -> ReproductionSettings:
    """The study's settings from the parsed arguments (reads the --z file)."""
    from selfmotion.studies.reproduction import ReproductionSettings

    return ReproductionSettings(
        mode=args.mode,
        options=controller_options(args),
        scenario_file=Path(args.scenario) if args.scenario else None,
        dt=args.dt,
        z=tuple(float(v) for v in load_z(args.z)) if args.z else None,
        q0=(
            tuple(float(v) for v in parse_vector(args.q0, "--q0"))
            if args.q0 is not None
            else None
        ),
        torque_limit=(
            tuple(float(v) for v in parse_vector(args.torque_limit, "--torque-limit"))
            if args.torque_limit is not None
            else None
        ),
    )


def run(args: argparse.Namespace) -> int:
    from selfmotion.report.reproduction import write_reproduction
    from selfmotion.studies.reproduction import check_settings, reproduce

    if args.mode not in ("dynamic", "kinematic"):
        raise SelfmotionError(f"unknown --mode {args.mode!r}: use 'dynamic' or 'kinematic'")
    settings = settings_from(args)  # reads --z: a bad file fails before the folder is touched
    check_settings(settings)  # every input checked before the output folder is made
    with open_run(args, NAME) as run_out:
        # after the folder's rerun policy, so a refused folder prints one line
        announce_compile(
            "python" if settings.options.loop == "python" else "compiled", prewarm=True
        )
        out = run_out.folder
        result = reproduce(settings)
        md = write_reproduction(result, out)
    print(md)
    scene = ", clearance.png" if result.clearance is not None else ""
    print(
        f"wrote {out}/fig4a.png, fig4b.png, fig5.png, weights.png{scene}, summary.json, summary.md"
    )
    print(f"view the runs: selfmotion view {out}")
    return 0
