"""The 3-D scene of a :class:`Recording` on a viser server: arms, paths, obstacles.

The first track's arm is opaque (blue); a second track's arm is translucent
(orange). Each arm link is one mesh whose pose is updated per frame
(:mod:`selfmotion.viewer.arm_mesh`). The desired path is green, each track's
actual hand path has its arm's colour, and with a scene the closest
arm-obstacle segment of the first track is a red line.

What the browser draws per frame is kept to few draw calls, because a
software-rendered browser pays per draw and per instance (docs/viewer.md,
"Measured"): all paths are ONE line-segment node (simplified,
:mod:`selfmotion.viewer.polyline`), the floor grid another, both with
screen-space thickness (world-space lines are drawn twice, a core and an
antialiasing fringe); viser's shader grid, which shades most of the canvas,
is not used.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from selfmotion.viewer.arm_mesh import ArmNodes, add_arm
from selfmotion.viewer.polyline import simplify
from selfmotion.viewer.recording import Recording

__all__ = ["ARM_COLOURS", "DESIRED", "SceneView", "add_grid", "add_paths"]

ARM_COLOURS = ((60, 110, 200), (240, 140, 0))
ARM_OPACITY = (None, 0.6)
DESIRED = (30, 160, 60)
GRID_COLOUR = (185, 185, 185)
PATH_PIXELS = 2.0
"""Width of a drawn path, in screen pixels (about the old 4 mm at the default view)."""


def _segments(points: np.ndarray) -> np.ndarray:
    return np.stack([points[:-1], points[1:]], axis=1) if points.shape[0] > 1 else np.zeros(
        (0, 2, 3)
    )


def add_grid(server: Any, width: float = 2.0, cell: float = 0.1, z: float = -0.35) -> Any:
    """A square floor grid of ``width`` (m) with ``cell`` (m) cells at height ``z``,
    as one line-segment node of 1-pixel lines."""
    ticks = np.linspace(-0.5 * width, 0.5 * width, round(width / cell) + 1)
    h = 0.5 * width
    seg = [((t, -h, z), (t, h, z)) for t in ticks] + [((-h, t, z), (h, t, z)) for t in ticks]
    return server.scene.add_line_segments("/grid", np.array(seg, dtype=np.float32), GRID_COLOUR,
                                          thickness=1.0, thickness_units="screen")  # fmt: skip


def add_paths(server: Any, name: str, paths: list[tuple[np.ndarray, tuple[int, int, int]]]) -> Any:
    """All ``(points, colour)`` paths as ONE line-segment node (module docstring),
    each simplified to :data:`~selfmotion.viewer.polyline.PATH_TOLERANCE`."""
    segs, cols = [], []
    for points, colour in paths:
        seg = _segments(simplify(points))
        segs.append(seg)
        cols.append(np.tile(np.asarray(colour, dtype=np.uint8), (seg.shape[0], 2, 1)))
    if not segs or sum(s.shape[0] for s in segs) == 0:
        return None
    return server.scene.add_line_segments(
        name, np.concatenate(segs).astype(np.float32), np.concatenate(cols),
        thickness=PATH_PIXELS, thickness_units="screen")  # fmt: skip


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
        add_grid(self.server)
        paths = []
        for k, ti in enumerate(self.tracks):
            tr = rec.tracks[ti]
            colour, opacity = ARM_COLOURS[k], ARM_OPACITY[k]
            self.arms.append(add_arm(self.server, rec.arm, f"/arm{k}", colour, opacity))
            paths.append((tr.path, colour))
            self.hands.append(sc.add_icosphere(f"/hand{k}", radius=0.015, subdivisions=2,
                                               color=colour))  # fmt: skip
        first = rec.tracks[self.tracks[0]]
        add_paths(self.server, "/paths", [(first.path_d, DESIRED), *paths])
        self.targets.append(sc.add_icosphere("/target", radius=0.012, subdivisions=2,
                                             color=DESIRED))  # fmt: skip
        for j, ob in enumerate(rec.obstacles):
            self._obstacle(j, ob)
        if first.closest:
            self.closest = sc.add_line_segments(
                "/closest", np.zeros((1, 2, 3)), (220, 30, 30), thickness=3.0,
                thickness_units="screen")  # fmt: skip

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
