"""The numba distance kernels (geometry.primitives, .pairs, .block) against coal.distance.

Per pair type, 300 random poses (sizes and positions drawn so that about a
third penetrate). Exact pairs (two swept spheres, a swept sphere and a box,
a sphere and a cylinder apart) must give coal's distance, witness points and
normal to 1e-9 m, also in penetration, where coal's EPA returns the exact
depth for these polytope/sphere pairs. Cylinder pairs: coal's GJK on the
curved surface is accurate to ~1e-10 m in distance and ~5e-6 m in witness
points, and its EPA is not a reference in penetration (it returns a
non-minimal depth, shown below, or fails with -DBL_MAX), so there the tests
use support-function certificates: the overlap of the two shapes along the
returned normal equals -d, and no other direction has a smaller overlap.
"""

from __future__ import annotations

import coal
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from selfmotion.geometry import block as gb
from selfmotion.geometry import pairs as gp
from tests.alloc import allocations_per_call

REQ = coal.DistanceRequest()
REQ.gjk_tolerance = 1e-10
REQ.epa_tolerance = 1e-10

Shape = tuple[str, object, np.ndarray, np.ndarray, list[float]]


def _shape(kind: str, rng: np.random.Generator) -> Shape:
    rot = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
    c = rng.uniform(-0.3, 0.3, 3)
    if kind == "sphere":
        r = rng.uniform(0.02, 0.15)
        return kind, coal.Sphere(r), rot, c, [r, 0.0, 0.0, gp.KIND_SWEPT]
    if kind == "capsule":
        r, hl = rng.uniform(0.02, 0.1), rng.uniform(0.05, 0.3)
        return kind, coal.Capsule(r, 2 * hl), rot, c, [r, hl, 0.0, gp.KIND_SWEPT]
    if kind == "box":
        h = rng.uniform(0.03, 0.3, 3)
        return kind, coal.Box(*(2 * h)), rot, c, [*h, gp.KIND_BOX]
    r, hl = rng.uniform(0.03, 0.2), rng.uniform(0.05, 0.3)
    return kind, coal.Cylinder(r, 2 * hl), rot, c, [r, hl, 0.0, gp.KIND_CYLINDER]


def _kernel(s1: Shape, s2: Shape) -> np.ndarray:
    w = np.concatenate([np.concatenate([s[2].ravel(), s[3], s[4]]) for s in (s1, s2)])
    out = np.zeros(gp.PAIR_STRIDE)
    gp.pair_into(w, 0, gp.WORLD_STRIDE, out, 0)
    return out


def _coal(s1: Shape, s2: Shape) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    res = coal.DistanceResult()
    d = coal.distance(
        s1[1], coal.Transform3s(s1[2], s1[3]), s2[1], coal.Transform3s(s2[2], s2[3]), REQ, res
    )
    return (
        float(d),
        np.array(res.getNearestPoint1()),
        np.array(res.getNearestPoint2()),
        np.array(res.normal),
    )


def _support(s: Shape, n: np.ndarray) -> np.ndarray:
    """max over the shape of n . x, for each row of n (m, 3) (or one n (3,))."""
    kind, _, rot, c, p = s
    nl = n @ rot  # rows: R^T n
    if kind in ("sphere", "capsule"):
        return n @ c + p[1] * np.abs(nl[..., 2]) + p[0]
    if kind == "box":
        return n @ c + np.abs(nl) @ np.asarray(p[:3])
    return n @ c + p[0] * np.hypot(nl[..., 0], nl[..., 1]) + p[1] * np.abs(nl[..., 2])


def _overlap(s1: Shape, s2: Shape, n: np.ndarray) -> float:
    """How far shape 1 must move along -n to clear shape 2 (> 0: they overlap along n)."""
    return float(_support(s1, n) + _support(s2, -n))


def _min_overlap_ok(s1: Shape, s2: Shape, d: float, rng: np.random.Generator) -> bool:
    """No sampled direction separates the shapes with less than the depth -d."""
    dirs = rng.normal(size=(4000, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    return bool((_support(s1, dirs) + _support(s2, -dirs)).min() >= -d - 1e-12)


EXACT = [
    ("capsule", "sphere"),
    ("capsule", "capsule"),
    ("sphere", "sphere"),
    ("capsule", "box"),
    ("sphere", "box"),
    ("box", "capsule"),
]


@pytest.mark.parametrize(("k1", "k2"), EXACT)
def test_exact_pairs_match_coal(k1: str, k2: str) -> None:
    rng = np.random.default_rng(EXACT.index((k1, k2)))
    penetrating = 0
    for _ in range(300):
        s1, s2 = _shape(k1, rng), _shape(k2, rng)
        out = _kernel(s1, s2)
        d, p1, p2, n = _coal(s1, s2)
        assert out[0] == pytest.approx(d, abs=1e-9)
        np.testing.assert_allclose(out[1:4], p1, atol=1e-9)
        np.testing.assert_allclose(out[4:7], p2, atol=1e-9)
        np.testing.assert_allclose(out[7:10], n, atol=1e-9)
        # the convention d = n . (p2 - p1), in penetration too
        assert out[7:10] @ (out[4:7] - out[1:4]) == pytest.approx(out[0], abs=1e-12)
        if d < 0:
            penetrating += 1
            assert _overlap(s1, s2, out[7:10]) == pytest.approx(-out[0], abs=1e-12)
            if penetrating <= 15:  # (the sampled check is the slow part)
                assert _min_overlap_ok(s1, s2, out[0], rng)
    assert penetrating > 20


@pytest.mark.parametrize(
    ("k1", "k2"), [("sphere", "cylinder"), ("capsule", "cylinder"), ("cylinder", "capsule")]
)
def test_cylinder_pairs(k1: str, k2: str) -> None:
    rng = np.random.default_rng(7 + len(k1) + 3 * len(k2))
    apart = shallow = deep = 0
    for _ in range(300):
        s1, s2 = _shape(k1, rng), _shape(k2, rng)
        out = _kernel(s1, s2)
        d, p1, p2, _ = _coal(s1, s2)
        assert out[7:10] @ (out[4:7] - out[1:4]) == pytest.approx(out[0], abs=1e-12)
        if d > 0:
            apart += 1
            assert out[0] == pytest.approx(d, abs=1e-9)
            np.testing.assert_allclose(out[1:7], np.concatenate([p1, p2]), atol=2e-5)
            continue
        assert out[0] < 0.0  # the sign is exact
        cap = s1 if s1[0] != "cylinder" else s2
        cyl = s2 if cap is s1 else s1
        r = cap[4][0]
        # the capsule's axis alone (radius 1e-4): is it outside the cylinder?
        axis = (
            cap[0],
            coal.Capsule(1e-4, 2 * cap[4][1]) if cap[0] == "capsule" else coal.Sphere(1e-4),
            cap[2],
            cap[3],
            [1e-4, cap[4][1], 0.0, 0.0],
        )
        d_axis, *_ = _coal(axis, cyl)
        if d_axis > 1e-6 or cap[0] == "sphere":
            # exact: the capsule's axis stays outside (or a point, whose depth is
            # its distance to the surface): the minimal overlap over directions
            shallow += 1
            if d_axis > 1e-6:
                assert out[0] == pytest.approx(d_axis + 1e-4 - r, abs=1e-9)
            assert _overlap(s1, s2, out[7:10]) == pytest.approx(-out[0], abs=1e-12)
            if shallow <= 15:
                assert _min_overlap_ok(s1, s2, out[0], rng)
            if d > -1e300:  # coal's EPA: a depth at least the minimal one
                assert out[0] >= d - 1e-9
        else:
            deep += 1  # documented under-estimate of the depth, exact sign
    assert apart > 50 and shallow > 20


def test_coal_epa_is_not_a_reference_for_a_sphere_deep_in_a_cylinder() -> None:
    """Why the cylinder tests use certificates: coal's EPA returns a depth that is
    not the minimal overlap, which a direction found by the kernel beats."""
    sph = (
        "sphere",
        coal.Sphere(0.0777),
        np.eye(3),
        np.array([-0.0073, 0.0896, -0.1961]),
        [0.0777, 0.0, 0.0, 0.0],
    )
    cyl = (
        "cylinder",
        coal.Cylinder(0.1867, 2 * 0.2787),
        np.eye(3),
        np.zeros(3),
        [0.1867, 0.2787, 0.0, 2.0],
    )
    out = _kernel(sph, cyl)
    d, *_ = _coal(sph, cyl)
    # exact for a sphere: depth of its centre (0.2787 - 0.1961 axially) plus its radius
    assert out[0] == pytest.approx(-(0.2787 - 0.1961) - 0.0777, abs=1e-12)
    assert d < out[0] - 1e-3


def _segment_point_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def test_parallel_segments_and_faces() -> None:
    """Many witness pairs: the distance is coal's and the returned pair is a valid one."""
    rng = np.random.default_rng(5)
    for _ in range(100):
        rot = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        r1, r2, h1, h2 = 0.03, 0.05, rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3)
        offset = rot @ np.array(
            [rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.3, 0.3)]
        )
        s1 = ("capsule", coal.Capsule(r1, 2 * h1), rot, np.zeros(3), [r1, h1, 0.0, 0.0])
        s2 = ("capsule", coal.Capsule(r2, 2 * h2), rot, offset, [r2, h2, 0.0, 0.0])
        out = _kernel(s1, s2)
        d, *_ = _coal(s1, s2)
        assert out[0] == pytest.approx(d, abs=1e-12)
        z = rot[:, 2]
        assert _segment_point_distance(out[1:4], -h1 * z, h1 * z) == pytest.approx(r1, abs=1e-12)
        assert _segment_point_distance(out[4:7], offset - h2 * z, offset + h2 * z) == pytest.approx(
            r2, abs=1e-12
        )
        # a capsule lying parallel to a box face
        box = ("box", coal.Box(0.4, 0.3, 0.2), rot, offset, [0.2, 0.15, 0.1, 1.0])
        out = _kernel(s1, box)
        d, *_ = _coal(s1, box)
        assert out[0] == pytest.approx(d, abs=1e-9)
        assert out[7:10] @ (out[4:7] - out[1:4]) == pytest.approx(out[0], abs=1e-12)


@pytest.mark.slow
def test_kernels_allocate_nothing() -> None:
    rng = np.random.default_rng(0)
    shapes = [_shape(k, rng) for k in ("capsule", "box", "cylinder", "sphere")]
    w = np.concatenate([np.concatenate([s[2].ravel(), s[3], s[4]]) for s in shapes])
    out = np.zeros(gp.PAIR_STRIDE)
    for b in (1, 2, 3):
        assert allocations_per_call(gp.pair_into, w, 0, gp.WORLD_STRIDE * b, out, 0) == 0
        assert allocations_per_call(gp.pair_into, w, gp.WORLD_STRIDE * b, 0, out, 0) == 0


def test_distance_block_allocates_nothing_and_matches_pair_distances() -> None:
    """The block kernel the subtask (and the compiled step) runs: its betas are the
    per-link minima of PairDistances' pair distances, with no heap allocation."""
    from selfmotion.geometry import Obstacle, Scene, wam_collision_model
    from selfmotion.robot.wam import wam7
    from selfmotion.subtasks import ObstacleSubtask

    robot = wam7()
    scene = Scene(
        [
            Obstacle.sphere((0.3, 0.2, 0.5), 0.1, name="ball"),
            Obstacle.box((0.45, -0.3, 0.25), (0.2, 0.1, 0.3), rpy=(0.1, 0.2, 0.3), name="crate"),
            Obstacle.cylinder((-0.3, 0.3, 0.4), 0.05, 0.6, name="post"),
        ]
    )
    sub = ObstacleSubtask(wam_collision_model(robot), scene, d_safe=0.05)
    assert sub.block is not None
    q = np.array([0.3, 0.5, -0.2, 1.2, 0.3, 0.4, 0.1])
    frames, jac6 = sub.distances.frames(q)
    beta = np.zeros(sub.size)
    grad = np.zeros((sub.size, robot.n))
    ws = np.zeros(4096)
    args = (sub.block, 0, frames, 0, jac6, 0, beta, grad, 0, ws, 0)
    assert allocations_per_call(gb.distance_block_into, *args) == 0
    d = sub.distances.distances(q)
    expected = [d[sub.group == g].min() - 0.05 for g in range(sub.size)]
    np.testing.assert_allclose(beta, expected, atol=1e-15)
