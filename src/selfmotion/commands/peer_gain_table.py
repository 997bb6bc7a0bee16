"""``selfmotion tables peer-gain``: the peers' frame-task gain sweep
(:mod:`selfmotion.studies.peer_gain`, docs/benchmark.md)."""

from __future__ import annotations

import argparse
from dataclasses import asdict
from typing import Any

from selfmotion.commands.common import add_force_argument
from selfmotion.core.validation import GAIN, SCENARIOS, SEED, T_FINAL, cli_number

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="wam", help="wam (default), panda or a catalogue name")
    p.add_argument("--peer", default="pink", choices=("pink", "mink"), help="(pink)")
    p.add_argument("--gains", type=cli_number(GAIN), nargs="+", default=[1.0, 0.3, 0.1, 0.03],
                   help="frame-task gains (1 0.3 0.1 0.03; 1 is the benchmark's)")  # fmt: skip
    p.add_argument("--scenarios", type=cli_number(SCENARIOS), default=20, help="(20)")
    p.add_argument("--seed", type=cli_number(SEED), default=0, help="(0, a development seed)")
    p.add_argument("--task", default="pose", choices=("position", "pose"), help="(pose)")
    p.add_argument("--t-final", type=cli_number(T_FINAL), default=4.0, help="s (4)")
    p.add_argument("--out", metavar="DIR", help="also write peer-gain.md and peer-gain.json here")
    add_force_argument(p)


def run(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    """The table's Markdown and its data."""
    from selfmotion.report.peer_gain import peer_gain_table
    from selfmotion.studies.peer_gain import peer_gain_sweep

    sweep = peer_gain_sweep(args.robot, args.peer, args.gains, args.scenarios, args.seed,
                            args.task, args.t_final)  # fmt: skip
    return peer_gain_table(sweep), asdict(sweep)
