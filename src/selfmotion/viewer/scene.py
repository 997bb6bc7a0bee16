"""The 3-D scene of a :class:`Recording` on a viser server: arms, paths, obstacles.

The first track's arm is opaque (blue); a second track's arm is translucent
(orange). Each arm shape is a scene frame whose pose is updated per frame;
its children (cylinder and end spheres of a capsule, a mesh, ...) never change.
The desired path is green, each track's actual hand path has its arm's colour,
and with a scene the closest arm-obstacle segment of the first track is a red line.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from selfmotion.viewer.geometry import ArmShapes, Shape
from selfmotion.viewer.recording import Recording

__all__ = ["ARM_COLOURS", "ArmNodes", "SceneView", "add_arm"]

ARM_COLOURS = ((60, 110, 200), (240, 140, 0))
ARM_OPACITY = (None, 0.35)
DESIRED = (30, 160, 60)


def _segments(points: np.ndarray) -> np.ndarray:
    return np.stack([points[:-1], points[1:]], axis=1) if points.shape[0] > 1 else np.zeros(
        (0, 2, 3)
    )


def _shape(server: Any, name: str, s: Shape, colour: tuple[int, int, int],
           opacity: float | None) -> None:  # fmt: skip
    sc = server.scene
    kw: dict[str, Any] = {"color": colour, "opacity": opacity, "cast_shadow": False,
                          "receive_shadow": False}  # fmt: skip
    if s.kind in ("capsule", "cylinder"):
        sc.add_cylinder(f"{name}/body", radius=s.radius, height=s.length, **kw)
        if s.kind == "capsule":
            for end, z in (("a", -0.5), ("b", 0.5)):
                sc.add_icosphere(f"{name}/{end}", radius=s.radius, subdivisions=2,
                                 position=(0.0, 0.0, z * s.length), **kw)  # fmt: skip
    elif s.kind == "sphere":
        sc.add_icosphere(f"{name}/body", radius=s.radius, subdivisions=2, **kw)
    elif s.kind == "box":
        sc.add_box(f"{name}/body", dimensions=s.size, **kw)
    elif s.kind == "mesh" and s.faces.size:
        sc.add_mesh_simple(f"{name}/body", vertices=s.vertices.astype(np.float32),
                           faces=s.faces.astype(np.uint32), **kw)  # fmt: skip


class ArmNodes:
    """An arm on the server: every capsule body and cylinder in ONE batched
    cylinder mesh, every sphere (capsule ends included) in one batched sphere
    mesh, boxes and meshes as frame nodes. A frame then costs the browser two
    instance-array updates instead of one pose message per shape (measured:
    the per-node updates held software-rendered Chromium to ~3 frames/s)."""

    def __init__(self, server: Any, arm: ArmShapes, prefix: str, colour: tuple[int, int, int],
                 opacity: float | None = None) -> None:  # fmt: skip
        import trimesh

        self.arm = arm
        self.cyl: list[tuple[int, float, float]] = []  # (shape, radius, length)
        self.sph: list[tuple[int, float, float]] = []  # (shape, radius, offset along z)
        self.other: list[tuple[int, Any]] = []
        for i, s in enumerate(arm.shapes):
            if s.kind in ("capsule", "cylinder"):
                self.cyl.append((i, s.radius, s.length))
                if s.kind == "capsule":
                    self.sph += [(i, s.radius, -0.5 * s.length), (i, s.radius, 0.5 * s.length)]
            elif s.kind == "sphere":
                self.sph.append((i, s.radius, 0.0))
            else:
                name = f"{prefix}/s{i}"
                self.other.append((i, server.scene.add_frame(name, show_axes=False)))
                _shape(server, name, s, colour, opacity)
        kw: dict[str, Any] = {"batched_colors": colour, "opacity": opacity,
                              "cast_shadow": False, "receive_shadow": False}  # fmt: skip
        self.cyl_node = self.sph_node = None
        zero = self._instances(np.tile([1.0, 0, 0, 0, 0, 0, 0], (len(arm.shapes), 1)))
        if self.cyl:
            unit = trimesh.creation.cylinder(radius=1.0, height=1.0, sections=24)
            self.cyl_node = server.scene.add_batched_meshes_simple(
                f"{prefix}/cylinders", unit.vertices.astype(np.float32),
                unit.faces.astype(np.uint32), zero[0][0], zero[0][1], batched_scales=zero[0][2],
                lod="off", **kw)  # fmt: skip
        if self.sph:
            unit = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
            self.sph_node = server.scene.add_batched_meshes_simple(
                f"{prefix}/spheres", unit.vertices.astype(np.float32),
                unit.faces.astype(np.uint32), zero[1][0], zero[1][1], batched_scales=zero[1][2],
                lod="off", **kw)  # fmt: skip

    def _instances(self, poses: np.ndarray) -> list[tuple[np.ndarray, ...]]:
        """(wxyz, position, scale) arrays of the cylinder and the sphere batch."""
        out: list[tuple[np.ndarray, ...]] = []
        rots = [_rotation(p[:4]) for p in poses]
        cyl_w = np.array([poses[i, :4] for i, _, _ in self.cyl]).reshape(-1, 4)
        cyl_p = np.array([poses[i, 4:] for i, _, _ in self.cyl]).reshape(-1, 3)
        cyl_s = np.array([(r, r, L) for _, r, L in self.cyl]).reshape(-1, 3)
        out.append((cyl_w, cyl_p, cyl_s))
        sph_w = np.tile([1.0, 0.0, 0.0, 0.0], (len(self.sph), 1))
        sph_p = np.array([poses[i, 4:] + z * rots[i][:, 2] for i, _, z in self.sph]).reshape(-1, 3)
        sph_s = np.array([(r, r, r) for _, r, _ in self.sph]).reshape(-1, 3)
        out.append((sph_w, sph_p, sph_s))
        return out

    def set(self, poses: np.ndarray) -> None:
        """Put the arm at ``poses`` ((shapes, 7) rows of ArmShapes.poses)."""
        (cw, cp, _), (sw, sp, _) = self._instances(poses)
        if self.cyl_node is not None:
            self.cyl_node.batched_wxyzs, self.cyl_node.batched_positions = cw, cp
        if self.sph_node is not None:
            self.sph_node.batched_wxyzs, self.sph_node.batched_positions = sw, sp
        for i, node in self.other:
            node.wxyz, node.position = poses[i, :4], poses[i, 4:]


def _rotation(wxyz: np.ndarray) -> np.ndarray:
    w, x, y, z = wxyz
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def add_arm(server: Any, arm: ArmShapes, prefix: str, colour: tuple[int, int, int],
            opacity: float | None = None) -> ArmNodes:  # fmt: skip
    """The arm's nodes under ``prefix`` (their poses are set with ``.set(poses)``)."""
    return ArmNodes(server, arm, prefix, colour, opacity)


class SceneView:
    """Scene nodes for ``rec`` on ``server`` (a ``viser.ViserServer``)."""

    def __init__(self, server: Any, rec: Recording) -> None:
        self.server = server
        self.rec = rec
        self.arms: list[ArmNodes] = []
        self.hands: list[Any] = []
        self.targets: list[Any] = []
        self.extra: list[Any] = []
        self.closest: Any = None
        self.tracks: list[int] = list(range(min(2, len(rec.tracks))))
        self._build()

    def _build(self) -> None:
        sc, rec = self.server.scene, self.rec
        sc.add_grid("/grid", width=2.0, height=2.0, cell_size=0.1, position=(0.0, 0.0, -0.35))
        for k, ti in enumerate(self.tracks):
            tr = rec.tracks[ti]
            colour, opacity = ARM_COLOURS[k], ARM_OPACITY[k]
            self.arms.append(add_arm(self.server, rec.arm, f"/arm{k}", colour, opacity))
            sc.add_line_segments(f"/path{k}", _segments(tr.path), colour, thickness=0.004)
            self.hands.append(sc.add_icosphere(f"/hand{k}", radius=0.015, color=colour))
        first = rec.tracks[self.tracks[0]]
        sc.add_line_segments("/desired", _segments(first.path_d), DESIRED, thickness=0.004)
        self.targets.append(sc.add_icosphere("/target", radius=0.012, color=DESIRED))
        for j, ob in enumerate(rec.obstacles):
            self._obstacle(j, ob)
        if first.closest:
            self.closest = sc.add_line_segments(
                "/closest", np.zeros((1, 2, 3)), (220, 30, 30), thickness=0.006
            )

    def _obstacle(self, j: int, ob: Any) -> None:
        sc = self.server.scene
        w, x, y, z = ob.quaternion
        kw: dict[str, Any] = {"color": (200, 60, 60), "opacity": 0.5,
                              "wxyz": (w, x, y, z), "position": tuple(ob.position)}  # fmt: skip
        name = f"/obstacles/{j}"
        if ob.kind == "sphere":
            sc.add_icosphere(name, radius=ob.radius, **kw)
        elif ob.kind == "box":
            sc.add_box(name, dimensions=tuple(ob.size), **kw)
        else:
            sc.add_cylinder(name, radius=ob.radius, height=ob.length, **kw)
            if ob.kind == "capsule":
                for end, sign in (("a", -1.0), ("b", 1.0)):
                    rot = np.asarray(ob.placement().rotation)
                    centre = np.asarray(ob.position) + sign * 0.5 * ob.length * rot[:, 2]
                    sc.add_icosphere(f"{name}{end}", radius=ob.radius, color=(200, 60, 60),
                                     opacity=0.5, position=tuple(centre))  # fmt: skip

    def show(self, frame: int) -> None:
        """Put every moving node at ``frame``."""
        rec = self.rec
        with self.server.atomic():
            for k, ti in enumerate(self.tracks):
                tr = rec.tracks[ti]
                f = min(frame, tr.frames - 1)
                self.arms[k].set(tr.poses[f])
                if np.isfinite(tr.x[f]).all():
                    self.hands[k].position = tr.x[f]
            first = rec.tracks[self.tracks[0]]
            f = min(frame, first.frames - 1)
            if np.isfinite(first.x_d[f]).all():
                self.targets[0].position = first.x_d[f]
            if self.closest is not None:
                c = first.closest[f]
                if c is not None:
                    self.closest.points = np.array([[c[0], c[1]]], dtype=np.float32)

    def remove(self) -> None:
        """Take every node of this scene off the server."""
        self.server.scene.reset()
