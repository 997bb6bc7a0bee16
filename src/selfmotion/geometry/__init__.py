"""Collision geometry of arms, scenes of obstacles, distances with witness points."""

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
