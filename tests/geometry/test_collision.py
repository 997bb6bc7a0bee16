"""Collision models: the WAM's primitives against the MJCF, the Panda's URDF
geometry, distances against coal and gradients against finite differences."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from selfmotion.geometry import (
    WAM_GEOMETRY,
    Obstacle,
    PairDistances,
    Scene,
    wam_collision_model,
)
from selfmotion.geometry.distance import coal_pair_distance, point_jacobian
from selfmotion.mujoco.mjcf import build_wam7_model
from selfmotion.robot.wam import wam7

SCENE = Scene(
    [
        Obstacle.sphere((0.3, 0.2, 0.5), 0.1, name="ball"),
        Obstacle.box((0.45, -0.3, 0.25), (0.2, 0.1, 0.3), rpy=(0.1, 0.2, 0.3), name="crate"),
        Obstacle.capsule((-0.3, 0.3, 0.6), 0.04, 0.5, rpy=(1.2, 0.0, 0.4), name="pole"),
    ]
)


@pytest.fixture(scope="module")
def wam_collision():  # type: ignore[no-untyped-def]
    return wam_collision_model(wam7())


def test_wam_geometry_matches_the_mjcf_visuals() -> None:
    """Every capsule is an MJCF capsule; every motor sphere covers its MJCF cylinder."""
    m = build_wam7_model()
    data = mujoco.MjData(m)
    robot = wam7()
    q = np.array([0.4, -0.7, 0.9, 1.3, -0.6, 0.8, -1.1])
    data.qpos[:] = q
    mujoco.mj_kinematics(m, data)
    cm = wam_collision_model(robot)
    gdata = pin.GeometryData(cm.geometry)
    pin.updateGeometryPlacements(robot.model, robot.model.createData(), cm.geometry, gdata, q)
    for g, row in enumerate(WAM_GEOMETRY):
        gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, row.name)
        assert gid >= 0, row.name
        pos, size = data.geom_xpos[gid], m.geom_size[gid]
        assert np.allclose(gdata.oMg[g].translation, pos, atol=1e-9), row.name
        shape = cm.geometry.geometryObjects[g].geometry
        if row.kind == "capsule":
            assert shape.radius == pytest.approx(size[0])
            assert shape.halfLength == pytest.approx(size[1])
            axis = data.geom_xmat[gid].reshape(3, 3)[:, 2]
            assert abs(gdata.oMg[g].rotation[:, 2] @ axis) == pytest.approx(1.0)
        elif row.kind == "sphere":  # covers the cylinder radius r, half-height r
            assert shape.radius == pytest.approx(np.hypot(size[0], size[1]))
        else:
            assert (shape.radius, shape.halfLength) == pytest.approx((size[0], size[1]))


def test_self_pairs_skip_adjacent_and_overlapping(wam_collision) -> None:  # type: ignore[no-untyped-def]
    names = wam_collision.names
    pairs = {(names[a], names[b]) for a, b in wam_collision.self_pairs}
    assert ("motor1", "motor3") not in pairs  # the shoulder: one origin, always overlapping
    assert ("base", "motor2") not in pairs
    assert ("link3_d", "link7_d") in pairs  # forearm folded back onto the upper arm
    assert ("base", "link7_d") in pairs
    for a, b in wam_collision.self_pairs:
        ja, jb = wam_collision.joint_of(a), wam_collision.joint_of(b)
        assert abs(ja - jb) >= 2


def _all_pairs(cm) -> list[tuple[int, int]]:  # type: ignore[no-untyped-def]
    n_arm = len(cm.links)
    obs = [(g, n_arm + o) for g in range(n_arm) if cm.joint_of(g) > 0 for o in range(len(SCENE))]
    return obs + list(cm.self_pairs)


def test_distances_match_coal_called_directly(wam_collision) -> None:  # type: ignore[no-untyped-def]
    """PairDistances (the numba kernels on the WAM) against coal.distance on the same
    placements. Cylinder pairs in penetration: coal's EPA is not a reference there
    (tests/geometry/test_kernels.py shows it off by centimetres), and the kernel's
    value is exact only while the capsule's axis stays outside: sign only."""
    rng = np.random.default_rng(3)
    robot = wam_collision.robot
    penetrating = 0
    # q = 0 puts the forearm (link5_d) through the sphere "ball" moved onto it
    moved = Scene([Obstacle.sphere((0.03, 0.0, 0.7), 0.1, name="ball"), *SCENE.obstacles[1:]])
    straight = np.zeros(robot.n)
    for q in [straight, *rng.uniform(robot.lower, robot.upper, (5, robot.n))]:
        scene = moved if q is straight else SCENE
        pd = PairDistances(wam_collision, scene, _all_pairs(wam_collision))
        assert pd.backend == "kernel"
        res = pd.compute(q)
        pin.updateGeometryPlacements(robot.model, pd.data, pd.geom, pd.gdata, q)
        for i, (a, b) in enumerate(pd.pairs):
            d, p1, p2, _ = coal_pair_distance(pd.geom, pd.gdata, a, b)
            cyl = "Cylinder" in {
                type(pd.geom.geometryObjects[g].geometry).__name__ for g in (a, b)
            }
            if d < 0 and cyl:
                assert res.distance[i] < 0
                continue
            assert res.distance[i] == pytest.approx(d, abs=1e-9)
            # the sign convention: d = n . (p2 - p1), n a unit vector from 1 to 2
            n_i = res.normal[i]
            assert np.linalg.norm(n_i) == pytest.approx(1.0)
            assert np.allclose(res.p2[i] - res.p1[i], d * n_i, atol=1e-9)
            # coal's GJK on the base cylinder leaves ~5e-6 m in its witness points;
            # parallel features (a capsule over the base's flat top) have many
            # witness pairs: then coal's is another one along the same normal
            same = np.allclose(res.p1[i], p1, atol=1e-5) and np.allclose(res.p2[i], p2, atol=1e-5)
            assert same or np.allclose(p2 - p1, d * n_i, atol=1e-5), (pd.pair_label(i), q)
            penetrating += d < 0
    assert penetrating > 0  # random poses include penetrations: the signed distance is used


def test_point_jacobian_matches_pinocchio_frame_jacobian(wam_collision) -> None:  # type: ignore[no-untyped-def]
    pd = PairDistances(wam_collision, SCENE, _all_pairs(wam_collision))
    robot = wam_collision.robot
    q = np.array([0.3, 0.5, -0.2, 1.2, 0.3, 0.4, 0.1])
    res = pd.compute(q)
    grad = pd.gradient(res)
    for i, (a, b) in enumerate(pd.pairs):
        ja = wam_collision.joint_of(a)
        jb = int(pd.geom.geometryObjects[b].parentJoint)
        j1 = point_jacobian(robot.model, q, ja, res.p1[i])
        j2 = point_jacobian(robot.model, q, jb, res.p2[i])
        assert np.allclose(grad[i], res.normal[i] @ (j2 - j1), atol=1e-12)


def test_gradient_matches_central_differences(wam_collision) -> None:  # type: ignore[no-untyped-def]
    """Away from witness-feature switches: a sample counts only where the witness
    points at q +- h stay close to those at q (the same feature)."""
    pd = PairDistances(wam_collision, SCENE, _all_pairs(wam_collision))
    robot = wam_collision.robot
    rng = np.random.default_rng(11)
    # h: GJK (the base cylinder, the box) leaves ~1e-11 m of noise in d, so h must
    # not be tiny; the O(h^2) truncation error is then ~1e-8 m/rad
    h = 1e-4
    checked = skipped = 0
    for _ in range(8):
        q = rng.uniform(robot.lower + 0.01, robot.upper - 0.01)
        res = pd.compute(q)
        grad = pd.gradient(res)
        for k in range(robot.n):
            e = np.zeros(robot.n)
            e[k] = h
            plus, minus = pd.compute(q + e), pd.compute(q - e)
            fd = (plus.distance - minus.distance) / (2 * h)
            jump = np.maximum(
                np.linalg.norm(plus.p1 - minus.p1, axis=1),
                np.linalg.norm(plus.p2 - minus.p2, axis=1),
            )
            ok = jump < 1e-2  # a feature switch moves a witness point by far more than h
            skipped += int((~ok).sum())
            checked += int(ok.sum())
            assert np.allclose(grad[ok, k], fd[ok], rtol=1e-3, atol=1e-5), (q, k)
    assert checked > 10 * max(skipped, 1)
