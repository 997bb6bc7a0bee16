"""The WAM on the MuJoCo physics engine: model, plant, safety system, rendering.

This is the stand-in for the paper's Section 5.2 experiment on a real arm (see
docs/experiment.md). MuJoCo picks its OpenGL backend when it is first
imported, so this package sets ``MUJOCO_GL=egl`` (headless) unless the user
already chose one.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from selfmotion.core.lazy import lazy_exports

os.environ.setdefault("MUJOCO_GL", "egl")

if TYPE_CHECKING:
    from selfmotion.mujoco.mjcf import PlantDifferences, build_wam7_model, wam7_mjcf
    from selfmotion.mujoco.plant import EncoderModel, MujocoPlant
    from selfmotion.mujoco.safety import SafetyStop, WamSafetySystem

__all__ = [
    "EncoderModel",
    "MujocoPlant",
    "PlantDifferences",
    "SafetyStop",
    "WamSafetySystem",
    "build_wam7_model",
    "wam7_mjcf",
]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "EncoderModel": "selfmotion.mujoco.plant",
        "MujocoPlant": "selfmotion.mujoco.plant",
        "PlantDifferences": "selfmotion.mujoco.mjcf",
        "SafetyStop": "selfmotion.mujoco.safety",
        "WamSafetySystem": "selfmotion.mujoco.safety",
        "build_wam7_model": "selfmotion.mujoco.mjcf",
        "wam7_mjcf": "selfmotion.mujoco.mjcf",
    },
)
