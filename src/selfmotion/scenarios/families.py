"""The names of the seeded generator's scenario families (docs/benchmark.md).

Kept apart from :mod:`selfmotion.scenarios.generate` so that the command line
can offer them as choices without importing the generator (and with it
Pinocchio and numba).
"""

from __future__ import annotations

__all__ = ["FAMILIES", "KNOWN_FAMILIES", "OBSTACLE", "POSE_FAMILIES"]

OBSTACLE = "obstacle"
FAMILIES = ("figure8", "line", "toward_limit", "near_singular", "large_error")
# Families one may ask for: the default cycle above plus the obstacle family
# (selfmotion.bench.obstacle_family), which is not in the cycle so the default
# benchmark does not change.
# The pose families (selfmotion.scenarios.pose_families, docs/tasks.md): the pose
# task, drawn with `--task pose`; not in the cycle either.
POSE_FAMILIES = ("pose_hold", "pose_path")
KNOWN_FAMILIES = (*FAMILIES, OBSTACLE, *POSE_FAMILIES)
