"""``selfmotion experiment``: the paper's Section 5.2 on a MuJoCo WAM with its
safety system (docs/experiment.md)."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from selfmotion.commands.common import (
    add_controller_options,
    add_force_argument,
    controller_options,
    load_z,
    open_run,
)
from selfmotion.core.validation import (
    COAST,
    DT,
    FILTER_TIME,
    FRACTION,
    GAIN_CAP,
    PAYLOAD,
    SUBSTEPS,
    T_FINAL,
    check_render_environment,
    cli_number,
)
from selfmotion.sim.compile_note import announce_compile

if TYPE_CHECKING:
    from selfmotion.studies.experiment import ExperimentSettings

__all__ = [
    "HELP",
    "NAME",
    "add_arguments",
    "run",
    "settings_from",
]

NAME = "experiment"
HELP = (
    "The paper's experiment (Section 5.2) on a MuJoCo WAM with a 3.91 A current fault: "
    "Figs. 6, 7, 8, a motion GIF and a summary."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="experiment", help="output folder (default ./experiment)")
    parser.add_argument("--z", metavar="FILE", help="JSON file with z1..z6 (e.g. tuning.json)")
    parser.add_argument(
        "--dt", type=cli_number(DT), default=2e-3,
        help="control period in s (default 2e-3: 500 Hz)",
    )
    parser.add_argument(
        "--t-final", type=cli_number(T_FINAL), default=10.0, help="run length in s (default 10)"
    )
    g = parser.add_argument_group("the MuJoCo arm (docs/experiment.md)")
    g.add_argument(
        "--substeps", type=cli_number(SUBSTEPS), default=4,
        help="physics steps per control period (default 4)",
    )
    g.add_argument(
        "--velocity-loop",
        choices=["analog", "digital"],
        default="analog",
        help="K r of (41) as a fast inner servo (analog, default) or held for dt (digital)",
    )
    g.add_argument(
        "--gain-cap",
        type=cli_number(GAIN_CAP),
        metavar="F",
        help="cap K of (41) per joint at F M_ii(q0) / dt (for the digital loop; changes the "
        "paper's K at the wrist)",
    )
    g.add_argument(
        "--payload", type=cli_number(PAYLOAD), default=0.3,
        help="unmodelled tool mass in kg (default 0.3)",
    )
    g.add_argument(
        "--coulomb-fraction",
        type=cli_number(FRACTION),
        default=0.03,
        help="Coulomb friction as a fraction of motor continuous torque (default 0.03)",
    )
    g.add_argument(
        "--fault-filter",
        type=cli_number(FILTER_TIME),
        default=0.05,
        help="time constant (s) of the filter on |I| for the 3.91 A rule; 0 = instantaneous "
        "(default 0.05)",
    )
    g.add_argument(
        "--coast",
        type=cli_number(COAST),
        default=1.0,
        help="after a safety stop, simulate the arm with motors off for this many s (Fig. 6a; "
        "default 1)",
    )
    g.add_argument("--no-current-fault", action="store_true", help="disable the 3.91 A rule")
    g.add_argument("--no-joint-limit-stop", action="store_true", help="disable the limit stop")
    g.add_argument(
        "--no-render", action="store_true", help="skip fig8.png and motion.gif (no OpenGL needed)"
    )
    add_controller_options(parser)
    add_force_argument(parser)


def settings_from(args: argparse.Namespace) -> ExperimentSettings:
    """The study's settings from the parsed arguments (reads the --z file)."""
    from selfmotion.studies.experiment import ExperimentSettings

    return ExperimentSettings(
        options=controller_options(args),
        dt=args.dt,
        t_final=args.t_final,
        z=tuple(float(v) for v in load_z(args.z)) if args.z else None,
        substeps=args.substeps,
        velocity_loop=args.velocity_loop,
        gain_cap=args.gain_cap,
        payload=args.payload,
        coulomb_fraction=args.coulomb_fraction,
        fault_filter=args.fault_filter,
        current_fault=not args.no_current_fault,
        joint_limit_stop=not args.no_joint_limit_stop,
        coast=args.coast,
    )


def run(args: argparse.Namespace) -> int:
    from selfmotion.report.experiment import write_experiment
    from selfmotion.studies.experiment import check_settings, experiment

    check_render_environment()  # before anything imports mujoco, which would fail on it
    settings = settings_from(args)
    check_settings(settings)  # every input checked before the output folder is made
    with open_run(args, NAME) as run_out:
        announce_compile("python")  # after the folder's rerun policy: a refusal is one line
        out = run_out.folder
        result = experiment(settings)
        report = write_experiment(result, out, render=not args.no_render)
    render = report.summary["render"]
    if render["status"] not in ("ok", "skipped"):
        print(
            f"selfmotion: warning: {render['message']}; "
            "fig8.png and motion.gif were not written, everything else was",
            file=sys.stderr,
        )
    print(report.markdown)
    print(f"wrote {out}/" + ", ".join(report.written))
    return 0
