"""``selfmotion tune``: uDEAS tuning of z1..z6 (paper Section 5.1), in parallel."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from tqdm import tqdm

from selfmotion.commands.common import (
    add_controller_options,
    add_force_argument,
    check_engine_flags,
    controller_options,
    open_run,
)
from selfmotion.core.validation import (
    AVERAGE_STARTS,
    BITS,
    BUDGET,
    DT,
    PENALTY_BASE,
    RESTARTS,
    ROBUSTNESS_RUNS,
    SEED,
    START_SIGMA,
    T_FINAL,
    TOLERANCE,
    WORKERS,
    cli_number,
)
from selfmotion.sim.compile_note import announce_compile
from selfmotion.tune.defaults import (
    DEFAULT_ERROR_TOLERANCE,
    DEFAULT_PENALTY_BASE,
    DEFAULT_PERTURBATION,
    DEFAULT_START_SIGMA,
)

if TYPE_CHECKING:
    from selfmotion.studies.tuning import TuningSettings
    from selfmotion.tune.cost import CostResult

__all__ = [
    "HELP",
    "NAME",
    "add_arguments",
    "run",
    "settings_from",
]

NAME = "tune"
HELP = "Tune the fuzzy membership parameters z1..z6 with uDEAS (minimise C (33))."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario", metavar="FILE",
        help="TOML scenario file (format: docs/usage.md, 'Scenario files'; default: the paper's)",
    )
    parser.add_argument(
        "--restarts", type=cli_number(RESTARTS), default=10, help="multistarts (default 10)"
    )
    parser.add_argument(
        "--initial-length", type=cli_number(BITS), default=2, help="m0 in bits (default 2)"
    )
    parser.add_argument(
        "--max-length", type=cli_number(BITS), default=16, help="m_max in bits (default 16)"
    )
    parser.add_argument(
        "--budget", type=cli_number(BUDGET), help="cap on distinct simulations (default none)"
    )
    parser.add_argument(
        "--history-depth", type=cli_number(BITS), help="history check at this depth (default off)"
    )
    parser.add_argument(
        "--workers", type=cli_number(WORKERS), help="parallel workers (default: all cores)"
    )
    parser.add_argument(
        "--engine", choices=["local", "dask", "ray"], default="local",
        help="local processes (default), Dask distributed, or Ray",
    )
    parser.add_argument("--address", help="scheduler/cluster address for --engine dask|ray")
    parser.add_argument(
        "--seed", type=cli_number(SEED), default=0, help="random seed (default 0)"
    )
    parser.add_argument(
        "--dt", type=cli_number(DT), help="control period in s (default: the scenario's)"
    )
    parser.add_argument(
        "--t-final", type=cli_number(T_FINAL),
        help="run length in s (default: the scenario's; paper: 10 s)",
    )
    parser.add_argument(
        "--error-tolerance", type=cli_number(TOLERANCE), default=DEFAULT_ERROR_TOLERANCE,
        help=f"final tracking error (m) above which a run is infeasible "
        f"(default {DEFAULT_ERROR_TOLERANCE:g})",
    )
    parser.add_argument(
        "--penalty-base", type=cli_number(PENALTY_BASE), default=DEFAULT_PENALTY_BASE,
        help=f"B of the infeasibility penalty (default {DEFAULT_PENALTY_BASE:g})",
    )
    parser.add_argument(
        "--average-starts", type=cli_number(AVERAGE_STARTS), default=1, metavar="K",
        help="cost of z = mean over K runs: the scenario's start and K-1 starts moved by "
        "N(0, sigma^2) per joint, the same for every z (default 1 = one run; "
        "docs/tuning.md §5.3)",
    )
    parser.add_argument(
        "--average-sigma", type=cli_number(START_SIGMA), default=DEFAULT_START_SIGMA,
        metavar="SIGMA",
        help=f"std of those start offsets in rad (default {DEFAULT_START_SIGMA:g})",
    )
    parser.add_argument(
        "--robustness-runs", type=cli_number(ROBUSTNESS_RUNS), default=10,
        help="re-run the best z this many times from minutely moved starts and report the "
        "spread of its cost (default 10; 0 = off; docs/tuning.md §5.3)",
    )
    parser.add_argument(
        "--robustness-perturbation", type=cli_number(START_SIGMA), default=DEFAULT_PERTURBATION,
        help=f"std of the q0 offsets in rad (default {DEFAULT_PERTURBATION:g})",
    )
    parser.add_argument("--out", default="tuning", help="output folder (default ./tuning)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_controller_options(parser)
    add_force_argument(parser)


def settings_from(args: argparse.Namespace) -> TuningSettings:
    """The study's settings from the parsed arguments."""
    from selfmotion.studies.tuning import TuningSettings
    from selfmotion.tune.udeas import UdeasSettings

    return TuningSettings(
        scenario_file=Path(args.scenario) if args.scenario else None,
        dt=args.dt,
        t_final=args.t_final,
        options=controller_options(args),
        error_tolerance=args.error_tolerance,
        penalty_base=args.penalty_base,
        average_starts=args.average_starts,
        average_sigma=args.average_sigma,
        udeas=UdeasSettings(
            initial_length=args.initial_length,
            max_length=args.max_length,
            restarts=args.restarts,
            budget=args.budget,
            seed=args.seed,
            history_depth=args.history_depth,
        ),
        engine=args.engine,
        workers=args.workers,
        address=args.address,
        robustness_runs=args.robustness_runs,
        robustness_perturbation=args.robustness_perturbation,
    )


class _Bar:
    """A tqdm bar on stderr: one tick per run, the best value so far beside it."""

    def __init__(self, disable: bool) -> None:
        self.disable = disable
        self.bar: tqdm | None = None

    def start(self, total: int) -> None:
        self.bar = tqdm(
            total=total, unit="run", desc="tuning", disable=self.disable,
            file=sys.stderr, dynamic_ncols=True,
        )

    def update(self, run: CostResult, best: float) -> None:
        bar = self.bar
        assert bar is not None
        if bar.n + 1 > bar.total:
            bar.total = bar.n + 1
        bar.set_postfix_str(f"best {best:.5g}, last {run.outcome}", refresh=False)
        bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(args: argparse.Namespace) -> int:
    """Ctrl-C (exit 130) at any moment keeps what finished: ``interrupt`` is
    installed around the search and the writing, so the first SIGINT ends the
    search (or the robustness re-runs) and tuning.json, runs.csv and
    convergence.png are still written, tuning.json first, with the best
    evaluated z (no ``best_z`` if none finished); a second SIGINT aborts."""
    check_engine_flags(args.engine, args.address)  # before the heavy imports (seconds)
    from selfmotion.report.tuning import write_tuning_study
    from selfmotion.studies.tuning import tune_z
    from selfmotion.tune.tuner import GracefulInterrupt

    settings = settings_from(args)
    settings.check()  # bad input fails before the output folder is made
    with GracefulInterrupt() as interrupt, open_run(args, NAME) as run_out:
        # after the folder's rerun policy, so a refused folder prints one line
        announce_compile("python" if settings.options.loop == "python" else "compiled")
        out = run_out.folder
        study = tune_z(settings, _Bar(args.no_progress), interrupt)
        data = write_tuning_study(study, out)
        interrupted = study.interrupted or interrupt.requested
        if interrupted:
            run_out.status = "interrupted"
    result, spread = study.result, study.robustness
    print(f"status: {result.status}; {result.evaluations} runs in {result.wall_time:.1f} s")
    if "best_z" in data:
        z = ", ".join(f"{v:.4f}" for v in data["best_z"])
        print(f"best z = [{z}]")
        print(f"cost = {data['cost']}, outcome = {data['outcome']}, C = {data['cost_C']}")
    else:
        print("no run finished: tuning.json has no best_z")
    if spread is not None:
        print(
            f"cost over {len(spread.values)} runs from q0 + N(0, "
            f"({spread.perturbation:g} rad)^2): mean {spread.mean:.6g}, std {spread.std:.3g} "
            f"({100 * spread.relative_std:.2g} %), range [{min(spread.values):.6g}, "
            f"{max(spread.values):.6g}], {spread.feasible} feasible"
        )
    print(f"wrote {out}/tuning.json, runs.csv, convergence.png, manifest.json")
    if interrupted:
        print("selfmotion: interrupted: wrote the runs that had finished", file=sys.stderr)
        return 130
    return 0
