"""What the viewer draws, without a browser: the per-link arm meshes and the
simplified paths (the geometry behind the frame-rate work of docs/viewer.md)."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin

from selfmotion.robot.wam import wam7
from selfmotion.viewer.arm_mesh import as_linear_look, link_meshes, shape_mesh
from selfmotion.viewer.geometry import arm_shapes
from selfmotion.viewer.polyline import point_segment_distance, simplify


def _volume(v: np.ndarray, f: np.ndarray) -> float:
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def _world(pose: np.ndarray, v: np.ndarray) -> np.ndarray:
    rot = pin.Quaternion(pose[0], pose[1], pose[2], pose[3]).toRotationMatrix()
    return v @ rot.T + pose[4:]


def test_link_meshes_put_every_shape_where_its_own_pose_puts_it() -> None:
    """A link mesh placed at its anchor shape's pose holds every shape of the link at
    that shape's own pose (independent: each shape's mesh moved by its own row)."""
    arm = arm_shapes(wam7())
    rng = np.random.default_rng(3)
    q = rng.uniform(np.asarray(arm.robot.lower), np.asarray(arm.robot.upper))
    poses = arm.poses(q)
    links = link_meshes(arm)
    assert sorted({s.joint for s in arm.shapes}) == sorted(arm.shapes[a].joint for a, _, _ in links)
    for anchor, v, f in links:
        drawn = _world(poses[anchor], v)
        joint = arm.shapes[anchor].joint
        expect = []
        for i, s in enumerate(arm.shapes):
            if s.joint == joint:
                got = shape_mesh(s)
                assert got is not None
                expect.append(_world(poses[i], got[0]))
        np.testing.assert_allclose(drawn, np.concatenate(expect), atol=1e-9)
        assert f.min() == 0 and f.max() == v.shape[0] - 1


def test_shape_meshes_face_outward_with_their_volume() -> None:
    """Every face is counter-clockwise seen from outside (its normal points away from
    a capsule's axis, the segment z = -L/2..L/2, and from any other shape's centre),
    and a closed shape's signed volume
    is near the primitive's (an icosphere of 80 faces holds 87 % of its ball)."""
    arm = arm_shapes(wam7())
    for s in arm.shapes:
        got = shape_mesh(s)
        assert got is not None
        v, f = got
        a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
        normal = np.cross(b - a, c - a)
        centre = (a + b + c) / 3.0
        half = 0.5 * s.length if s.kind == "capsule" else 0.0
        axis = np.zeros_like(centre)
        axis[:, 2] = np.clip(centre[:, 2], -half, half)
        assert (np.einsum("ij,ij->i", normal, centre - axis) > 0.0).all(), s.kind
        r = s.radius
        if s.kind in ("sphere", "cylinder"):
            exact = 4.0 / 3.0 * np.pi * r**3 if s.kind == "sphere" else np.pi * r**2 * s.length
            assert 0.85 * exact < _volume(v, f) < 1.0001 * exact, (s.kind, _volume(v, f), exact)


def test_simplified_path_stays_within_its_tolerance() -> None:
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 2.0, 2000)
    pts = np.stack([0.3 * np.cos(3 * t), 0.2 * np.sin(5 * t), 0.1 * t], axis=1)
    pts += 1e-5 * rng.standard_normal(pts.shape)
    tol = 5e-4
    kept = simplify(pts, tol)
    assert 2 < kept.shape[0] < pts.shape[0] // 4
    np.testing.assert_array_equal(kept[0], pts[0])
    np.testing.assert_array_equal(kept[-1], pts[-1])
    # every original point within tol of the drawn polyline (all its segments)
    d = np.min([point_segment_distance(pts, a, b) for a, b in itertools.pairwise(kept)], axis=0)
    assert d.max() <= tol
    line = np.outer(np.linspace(0.0, 1.0, 50), [1.0, 2.0, 3.0])
    assert simplify(line, tol).shape[0] == 2


def test_linear_look_decodes_back_to_the_colour() -> None:
    """The material colour, decoded from sRGB as the browser does, is the colour
    the batched meshes used as linear values (to 1/255)."""
    for colour in ((60, 110, 200), (240, 140, 0), (0, 0, 0), (255, 255, 255)):
        c = np.asarray(as_linear_look(colour), dtype=float) / 255.0
        lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
        np.testing.assert_allclose(255.0 * lin, colour, atol=1.5)
