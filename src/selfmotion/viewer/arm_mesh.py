"""The arm on a viser server as ONE mesh per link, each moved by one pose per frame.

Every shape of the arm that rides on the same joint (the capsules, spheres,
cylinders, boxes and URDF meshes of :class:`~selfmotion.viewer.geometry.ArmShapes`)
is merged into one triangle mesh, expressed in the frame of the link's first
shape; a frame then costs one pose update per link, and the browser one draw
call per link.

Why not instanced (batched) meshes: a software-rendered browser (Chromium's
SwiftShader, what the browser tests and any machine without a GPU use) draws
an instanced draw call as one draw per instance. Measured on this project's
2-core test machine (docs/viewer.md, "Measured"): one render of a batched mesh
of 40 spheres took 90 ms against 53 ms for 40 separate spheres and ~40 ms for
an empty scene, so the arm's two batches (46 instances for two WAMs) cost more
than the whole 33 ms budget of 30 frames per second.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from selfmotion.viewer.geometry import ArmShapes, Shape

__all__ = ["ArmNodes", "add_arm", "as_linear_look", "link_meshes", "shape_mesh"]

CYLINDER_SECTIONS = 24
SPHERE_SUBDIVISIONS = 1


def as_linear_look(colour: tuple[int, int, int]) -> tuple[int, int, int]:
    """The material colour that looks like ``colour`` taken as LINEAR values, as the
    batched (instanced) meshes this module replaced took their per-instance colours
    (the browser converts a material colour from sRGB to linear, an instance colour
    not): the arm keeps the look of the docs' screenshots and of the colour tests."""
    c = np.asarray(colour, dtype=float) / 255.0
    enc = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1.0 / 2.4) - 0.055)
    r, g, b = (round(255.0 * float(v)) for v in enc)
    return r, g, b


Mesh = tuple[np.ndarray, np.ndarray]
"""(vertices (k, 3) m, faces (j, 3) vertex indices, counter-clockwise from outside)."""


def _cylinder(radius: float, length: float, caps: bool) -> Mesh:
    """A cylinder along z, centred, whose side and caps do NOT share vertices: the
    browser shades with vertex normals averaged over the faces at a vertex, and
    shared rim vertices tilt every side normal by 45 degrees (drawn near-black)."""
    n = CYLINDER_SECTIONS
    ang = 2.0 * np.pi * np.arange(n) / n
    ring = np.stack([radius * np.cos(ang), radius * np.sin(ang), np.zeros(n)], axis=1)
    h = 0.5 * length
    up = np.array([0.0, 0.0, 1.0])
    verts = [ring - h * up, ring + h * up]
    i, j = np.arange(n), (np.arange(n) + 1) % n
    faces = [np.stack([i, j, n + j], 1), np.stack([i, n + j, n + i], 1)]
    if caps:
        for k, z in enumerate((-h, h)):
            base = 2 * n + k * (n + 1)
            verts += [ring + z * up, (z * up)[None, :]]
            fan = np.stack([base + i, base + j, np.full(n, base + n)], 1)
            faces.append(fan[:, ::-1] if z < 0 else fan)  # outward: down, then up
    return np.concatenate(verts), np.concatenate(faces)


def _middle(verts: list[np.ndarray], mid: dict[tuple[int, int], int], a: int, b: int) -> int:
    """Index of the unit vertex half-way between vertices a and b (added once)."""
    key = (min(a, b), max(a, b))
    if key not in mid:
        m = verts[a] + verts[b]
        verts.append(m / np.linalg.norm(m))
        mid[key] = len(verts) - 1
    return mid[key]


def _icosphere(radius: float, subdivisions: int = SPHERE_SUBDIVISIONS) -> Mesh:
    """An icosahedron with each triangle split in four ``subdivisions`` times,
    projected onto the sphere of ``radius`` (m)."""
    t = (1.0 + 5.0**0.5) / 2.0
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]],
                 dtype=float)  # fmt: skip
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]])  # fmt: skip
    verts = list(v / np.linalg.norm(v, axis=1)[:, None])
    faces = f
    for _ in range(subdivisions):
        mid: dict[tuple[int, int], int] = {}
        out = []
        for a, b, c in faces:
            ab, bc, ca = (_middle(verts, mid, x, y) for x, y in ((a, b), (b, c), (c, a)))
            out += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        faces = np.array(out)
    return radius * np.array(verts), np.asarray(faces)


def _box(size: tuple[float, float, float]) -> Mesh:
    """A box of full edges ``size`` (m), centred, four vertices per face (sharp edges)."""
    half = 0.5 * np.asarray(size, dtype=float)
    verts: list[np.ndarray] = []
    faces: list[list[int]] = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, w = (axis + 1) % 3, (axis + 2) % 3
            quad = []
            for du, dw in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = np.zeros(3)
                p[axis], p[u], p[w] = sign * half[axis], du * half[u], dw * half[w]
                quad.append(p)
            base = len(verts)
            verts += quad
            tri = [[base, base + 1, base + 2], [base, base + 2, base + 3]]
            faces += tri if sign > 0 else [r[::-1] for r in tri]
    return np.array(verts), np.array(faces)


def shape_mesh(s: Shape) -> Mesh | None:
    """The mesh of one shape in its own frame; None for an empty mesh. Capsules and
    cylinders lie along the local z axis (full ``length``)."""
    parts: list[Mesh] = []
    if s.kind in ("capsule", "cylinder"):
        parts.append(_cylinder(s.radius, s.length, caps=s.kind == "cylinder"))
        if s.kind == "capsule":
            for z in (-0.5 * s.length, 0.5 * s.length):
                v, f = _icosphere(s.radius)
                parts.append((v + np.array([0.0, 0.0, z]), f))
    elif s.kind == "sphere":
        parts.append(_icosphere(s.radius))
    elif s.kind == "box":
        parts.append(_box(s.size))
    elif s.kind == "mesh" and s.faces.size:
        parts.append((np.asarray(s.vertices, dtype=float), np.asarray(s.faces)))
    if not parts:
        return None
    offsets = np.cumsum([0] + [v.shape[0] for v, _ in parts[:-1]])
    verts = np.concatenate([v for v, _ in parts])
    faces = np.concatenate([f + o for (_, f), o in zip(parts, offsets, strict=True)])
    return verts, faces.astype(np.int64)


def link_meshes(arm: ArmShapes) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """(anchor shape index, vertices, faces) per joint that carries shapes: the
    joint's shapes merged into one mesh in the frame of its first (anchor) shape,
    so that the mesh's world pose is the anchor's row of ``ArmShapes.poses``."""
    out = []
    for joint in sorted({s.joint for s in arm.shapes}):
        members = [i for i, s in enumerate(arm.shapes) if s.joint == joint]
        anchor = members[0]
        to_anchor = arm.shapes[anchor].placement.inverse()
        verts, faces, count = [], [], 0
        for i in members:
            got = shape_mesh(arm.shapes[i])
            if got is None:
                continue
            v, f = got
            rel: pin.SE3 = to_anchor * arm.shapes[i].placement
            verts.append(v @ np.asarray(rel.rotation).T + np.asarray(rel.translation))
            faces.append(f + count)
            count += v.shape[0]
        if verts:
            out.append((anchor, np.concatenate(verts), np.concatenate(faces)))
    return out


class ArmNodes:
    """An arm on the server: one mesh node per link (module docstring)."""

    def __init__(self, server: Any, arm: ArmShapes, prefix: str, colour: tuple[int, int, int],
                 opacity: float | None = None) -> None:  # fmt: skip
        self.arm = arm
        self.links: list[tuple[int, Any]] = []  # (anchor shape, mesh handle)
        self._last: list[np.ndarray | None] = []
        for anchor, v, f in link_meshes(arm):
            node = server.scene.add_mesh_simple(
                f"{prefix}/link{arm.shapes[anchor].joint}", v.astype(np.float32),
                f.astype(np.uint32), color=as_linear_look(colour), opacity=opacity,
                cast_shadow=False, receive_shadow=False)  # fmt: skip
            self.links.append((anchor, node))
            self._last.append(None)

    def set(self, poses: np.ndarray) -> None:
        """Put the arm at ``poses`` ((shapes, 7) rows of ArmShapes.poses). A link
        whose pose did not change (the base) sends nothing."""
        for k, (anchor, node) in enumerate(self.links):
            pose = poses[anchor]
            last = self._last[k]
            if last is not None and np.array_equal(last, pose):
                continue
            node.wxyz, node.position = pose[:4], pose[4:]
            self._last[k] = pose.copy()


def add_arm(server: Any, arm: ArmShapes, prefix: str, colour: tuple[int, int, int],
            opacity: float | None = None) -> ArmNodes:  # fmt: skip
    """The arm's nodes under ``prefix`` (their poses are set with ``.set(poses)``)."""
    return ArmNodes(server, arm, prefix, colour, opacity)
