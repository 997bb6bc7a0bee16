"""Collision geometry of arms, scenes of obstacles, distances with witness points."""

from __future__ import annotations

from typing import TYPE_CHECKING

from selfmotion.core.lazy import lazy_exports

if TYPE_CHECKING:
    from selfmotion.geometry.collision import (
        WAM_GEOMETRY,
        CollisionModel,
        collision_model,
        panda_collision_model,
        self_collision_pairs,
        urdf_collision_model,
        wam_collision_model,
    )
    from selfmotion.geometry.distance import PairDistances, PairResult
    from selfmotion.geometry.scene import Obstacle, Scene

__all__ = [
    "WAM_GEOMETRY",
    "CollisionModel",
    "Obstacle",
    "PairDistances",
    "PairResult",
    "Scene",
    "collision_model",
    "panda_collision_model",
    "self_collision_pairs",
    "urdf_collision_model",
    "wam_collision_model",
]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "CollisionModel": "selfmotion.geometry.collision",
        "Obstacle": "selfmotion.geometry.scene",
        "PairDistances": "selfmotion.geometry.distance",
        "PairResult": "selfmotion.geometry.distance",
        "Scene": "selfmotion.geometry.scene",
        "WAM_GEOMETRY": "selfmotion.geometry.collision",
        "collision_model": "selfmotion.geometry.collision",
        "panda_collision_model": "selfmotion.geometry.collision",
        "self_collision_pairs": "selfmotion.geometry.collision",
        "urdf_collision_model": "selfmotion.geometry.collision",
        "wam_collision_model": "selfmotion.geometry.collision",
    },
)
