"""The benchmark's flags for what success counts (docs/benchmark.md, "Success counts
the arm's limits"): ``--limits``, ``--velocity-limit``, ``--effort-limit``,
``--fault-filter``. Parsed with the light checks of selfmotion.core.criteria, so a
bad value is refused while the command line is read."""

from __future__ import annotations

import argparse
from collections.abc import Callable

from selfmotion.core.criteria import check_criterion, parse_limit_values
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FILTER_TIME, cli_number

__all__ = ["add_limit_arguments"]


def _criterion(text: str) -> str:
    try:
        return check_criterion(text)
    except SelfmotionError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _values(flag: str) -> Callable[[str], tuple[float, ...]]:
    def parse(text: str) -> tuple[float, ...]:
        try:
            return parse_limit_values(text, flag)
        except SelfmotionError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


def add_limit_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the four flags to the benchmark's ``parser``."""
    parser.add_argument(
        "--limits", default="all", type=_criterion,
        help="what success counts: position (the joint limits only, the criterion before "
        "issue 21), position+velocity, or all (default: also the effort limits, dynamic mode)",
    )
    parser.add_argument(
        "--velocity-limit", metavar="V[,V...]", type=_values("--velocity-limit"),
        help="joint speed limits for scoring, rad/s: one for every joint or one per joint "
        "(default: the arm's, docs/model.md 'Limits')",
    )
    parser.add_argument(
        "--effort-limit", metavar="T[,T...]", type=_values("--effort-limit"),
        help="joint torque limits for scoring, N m: one for every joint or one per joint "
        "(default: the arm's; replaces the WAM's motor-current check)",
    )
    parser.add_argument(
        "--fault-filter", type=cli_number(FILTER_TIME), metavar="S",
        help="time constant of the lag the WAM's motor currents pass through before the "
        "3.91 A fault level, s (default 0.05, as `selfmotion experiment`; 0: instantaneous)",
    )
