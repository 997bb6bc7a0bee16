"""The arms a benchmark can run on: re-exported from :mod:`selfmotion.robot.catalogue`."""

from __future__ import annotations

from selfmotion.robot.catalogue import BUILTIN, load_arm

load_robot = load_arm

__all__ = ["BUILTIN", "load_robot"]
