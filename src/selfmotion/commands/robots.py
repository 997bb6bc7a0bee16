"""``selfmotion robots``: the arms ``--robot NAME`` knows, with their joints and task frame."""

from __future__ import annotations

import argparse

from selfmotion.core.errors import SelfmotionError

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "robots"
HELP = "List the built-in arms (--robot NAME): joints, joint kinds, end-effector frame."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = "kinds: one letter per joint, r revolute, c continuous, p prismatic"


def run(args: argparse.Namespace) -> int:
    from selfmotion.robot.catalogue import BUILTIN, describe

    print(f"{'name':8s} {'joints':>6s}  {'kinds':9s} {'ee frame':24s} description")
    for name in BUILTIN:
        try:
            d = describe(name)
        except SelfmotionError as exc:  # e.g. example-robot-data missing: say so, go on
            print(f"{name:8s} {'-':>6s}  {'-':9s} {'-':24s} unavailable: {exc}")
            continue
        print(
            f"{d['name']!s:8s} {d['joints']!s:>6s}  {d['kinds']!s:9s} {d['ee_frame']!s:24s} "
            f"{d['description']}"
        )
    return 0
