"""Obstacles of a scene become visual geoms of the generated MJCF."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from selfmotion.geometry import Obstacle, Scene
from selfmotion.mujoco.mjcf import build_wam7_model
from selfmotion.scenarios.files import load_scenario


def test_scene_geoms_in_the_mjcf() -> None:
    scene = Scene([
        Obstacle.sphere((0.4, 0.1, 0.5), 0.05, name="ball"),
        Obstacle.box((0.5, -0.3, 0.2), (0.2, 0.1, 0.3), rpy=(0.0, 0.0, 0.5), name="crate"),
        Obstacle.capsule((0.0, 0.5, 0.3), 0.03, 0.4, name="pole"),
    ])
    model = build_wam7_model(scene=scene)
    plain = build_wam7_model()
    assert model.ngeom == plain.ngeom + 3 and model.nq == plain.nq
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    ball = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle:ball")
    crate = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle:crate")
    pole = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle:pole")
    assert min(ball, crate, pole) >= 0
    assert model.geom_type[ball] == mujoco.mjtGeom.mjGEOM_SPHERE
    assert model.geom_size[ball][0] == pytest.approx(0.05)
    assert model.geom_size[crate] == pytest.approx([0.1, 0.05, 0.15])  # half-edges
    assert model.geom_size[pole][:2] == pytest.approx([0.03, 0.2])  # radius, half-length
    assert data.geom_xpos[crate] == pytest.approx([0.5, -0.3, 0.2])
    rot = data.geom_xmat[crate].reshape(3, 3)
    assert rot == pytest.approx(scene.obstacles[1].placement().rotation, abs=1e-9)
    for g in (ball, crate, pole):  # visual only: the plant stays contact-free
        assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
        assert model.geom_bodyid[g] == 0


def test_example_scene_file() -> None:
    path = Path(__file__).resolve().parents[1] / "examples" / "obstacle_scene.toml"
    sc = load_scenario(path)
    assert sc.scene is not None and sc.scene.names == ["ball", "table"]
    x0 = sc.robot.kinematics(sc.q0).x
    assert np.linalg.norm(np.asarray(sc.trajectory(0.0)[0]) - x0) < 1e-5
    assert build_wam7_model(scene=sc.scene).ngeom == build_wam7_model().ngeom + 2
