"""Off-screen pictures of the MuJoCo WAM: a pose sequence (as the paper's
Fig. 8) and an animated GIF of the runs, with the target path x_d(t) drawn.

Rendering needs an OpenGL context; ``selfmotion.mujoco`` selects EGL
(``MUJOCO_GL=egl``) unless the user chose another backend (``osmesa``). If no
context can be made, :class:`RenderUnavailable` says so and the caller carries
on without pictures.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.output import save_image
from selfmotion.core.validation import FloatArray
from selfmotion.sim.log import RunLog

__all__ = [
    "PATH_RGBA",
    "TARGET_RGBA",
    "TRACE_RGBA",
    "ArmScene",
    "Frame",
    "RenderUnavailable",
    "RendererFactory",
    "View",
    "make_renderer",
    "pose_sequence",
    "target_path",
    "thin",
    "write_fig8",
    "write_motion_gif",
]

Frame = NDArray[np.uint8]
PATH_RGBA = (0.1, 0.75, 0.2, 1.0)
TARGET_RGBA = (0.1, 0.9, 0.2, 1.0)
TRACE_RGBA = (0.85, 0.1, 0.1, 1.0)


class RenderUnavailable(SelfmotionError, RuntimeError):
    """No OpenGL context (EGL / OSMesa) could be created for off-screen rendering."""


def make_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """``mujoco.Renderer`` or :class:`RenderUnavailable` with the backend named.

    A GLFW context without a display can abort the process rather than raise,
    so that case is refused up front (it happens when ``mujoco`` was imported
    before ``selfmotion.mujoco`` with ``MUJOCO_GL`` unset).
    """
    backend_module = getattr(getattr(mujoco, "GLContext", None), "__module__", "")
    if backend_module.endswith("glfw") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise RenderUnavailable(
            "off-screen rendering is unavailable: MuJoCo was loaded with its GLFW backend "
            "and there is no display; set MUJOCO_GL=egl (or osmesa) before starting"
        )
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # any GL/driver failure: report it, do not crash the run
        backend = os.environ.get("MUJOCO_GL", "(unset)")
        raise RenderUnavailable(
            f"off-screen rendering is unavailable (MUJOCO_GL={backend}): "
            f"{type(exc).__name__}: {exc}; install EGL or OSMesa, or set MUJOCO_GL=osmesa"
        ) from exc


# The renderer factory; tests replace it to simulate a machine without GL.
RendererFactory = Callable[[mujoco.MjModel, int, int], mujoco.Renderer]


@dataclass(frozen=True)
class View:
    """A free camera (m, degrees): looks at ``lookat`` from ``distance``."""

    lookat: tuple[float, float, float] = (-0.05, 0.12, 0.2)
    distance: float = 1.2
    azimuth: float = 100.0
    elevation: float = -18.0

    def camera(self) -> mujoco.MjvCamera:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = self.lookat
        cam.distance = self.distance
        cam.azimuth = self.azimuth
        cam.elevation = self.elevation
        return cam


class ArmScene:
    """Draws poses of the arm with the target path and the end-effector trace."""

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int = 480,
        height: int = 360,
        view: View | None = None,
        factory: RendererFactory = make_renderer,
    ) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.ghost = mujoco.MjData(model)
        self.renderer = factory(model, width, height)
        self.camera = (view or View()).camera()
        self.option = mujoco.MjvOption()
        self.perturb = mujoco.MjvPerturb()
        # Software GL (llvmpipe) is slow with shadows and reflections; neither is needed.
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False

    def close(self) -> None:
        self.renderer.close()

    def frame(
        self,
        q: FloatArray,
        ghosts: Sequence[FloatArray] = (),
        path: FloatArray | None = None,
        trace: FloatArray | None = None,
        target: FloatArray | None = None,
    ) -> Frame:
        """One image (height, width, 3): the arm at q, translucent ``ghosts``,
        ``path`` (k, 3) as a green line, ``trace`` (k, 3) red, ``target`` a dot."""
        self.data.qpos[:] = q
        mujoco.mj_kinematics(self.model, self.data)
        self.renderer.update_scene(self.data, self.camera)
        scene = self.renderer.scene
        for j, qg in enumerate(ghosts):
            start = scene.ngeom
            self.ghost.qpos[:] = qg
            mujoco.mj_kinematics(self.model, self.ghost)
            mujoco.mjv_addGeoms(
                self.model,
                self.ghost,
                self.option,
                self.perturb,
                mujoco.mjtCatBit.mjCAT_DYNAMIC,
                scene,
            )
            alpha = 0.15 + 0.45 * (j + 1) / (len(ghosts) + 1)
            for g in range(start, scene.ngeom):
                scene.geoms[g].rgba[3] = alpha
        if path is not None:
            self._polyline(scene, thin(path), 0.006, PATH_RGBA)
        if trace is not None:
            self._polyline(scene, thin(trace), 0.004, TRACE_RGBA)
        if target is not None:
            self._sphere(scene, target, 0.015, TARGET_RGBA)
        return np.array(self.renderer.render(), dtype=np.uint8)

    @staticmethod
    def _polyline(scene: mujoco.MjvScene, pts: FloatArray, width: float, rgba: tuple) -> None:
        for a, b in itertools.pairwise(pts):
            if scene.ngeom >= scene.maxgeom:
                return
            if np.linalg.norm(b - a) < 1e-9:
                continue
            geom = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(
                geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                np.asarray(rgba, dtype=np.float32),
            )  # fmt: skip
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, width, a, b)
            scene.ngeom += 1

    @staticmethod
    def _sphere(scene: mujoco.MjvScene, p: FloatArray, radius: float, rgba: tuple) -> None:
        if scene.ngeom >= scene.maxgeom:
            return
        mujoco.mjv_initGeom(
            scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, np.array([radius, 0, 0]),
            np.asarray(p, dtype=float), np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32),
        )  # fmt: skip
        scene.ngeom += 1


def thin(points: FloatArray, most: int = 150) -> FloatArray:
    """At most ``most`` of ``points`` (k, 3), evenly strided, the last one kept."""
    k = points.shape[0]
    if k <= most:
        return points
    idx = np.unique(np.append(np.linspace(0, k - 1, most).round().astype(int), k - 1))
    return points[idx]


def target_path(log: RunLog, t_final: float, points: int = 120) -> FloatArray:
    """x_d over [0, t_final] from the logged samples (m), ``points`` of them."""
    t = np.linspace(0.0, min(t_final, float(log.t[-1])), points)
    return np.stack([np.interp(t, log.t, log.x_d[:, i]) for i in range(3)], axis=1)


def _sample_rows(log: RunLog, times: FloatArray) -> list[int]:
    return [int(np.clip(np.searchsorted(log.t, t), 0, log.t.size - 1)) for t in times]


def _label(img: Frame, lines: Sequence[str]) -> Frame:
    pil = Image.fromarray(img)
    draw = ImageDraw.Draw(pil)
    for i, text in enumerate(lines):
        draw.text((8, 6 + 14 * i), text, fill=(10, 10, 10))
    return np.asarray(pil, dtype=np.uint8)


def pose_sequence(
    scene: ArmScene, log: RunLog, poses: int, path: FloatArray, title: str
) -> tuple[Frame, list[float]]:
    """Fig. 8: ``poses`` poses evenly spaced over the run in one picture (the last
    opaque, earlier ones translucent), the target path and the end-effector trace."""
    times = np.linspace(0.0, float(log.t[-1]), poses)
    rows = _sample_rows(log, times)
    ghosts = [log.q[r] for r in rows[:-1]]
    img = scene.frame(log.q[rows[-1]], ghosts=ghosts, path=path, trace=log.x)
    stamps = [float(log.t[r]) for r in rows]
    return _label(img, [title, "poses at t = " + ", ".join(f"{s:.2f}" for s in stamps) + " s"]), (
        stamps
    )


def write_fig8(
    scene: ArmScene,
    logs: Mapping[str, RunLog],
    t_final: float,
    out: Path,
    poses: int = 6,
) -> Path:
    """fig8.png: one pose-sequence panel per controller, side by side."""
    panels = []
    for name, log in logs.items():
        stop = log.meta.get("stop")
        ending = "completed" if not stop else f"stopped at {stop['time']:.3f} s ({stop['reason']})"
        img, _ = pose_sequence(scene, log, poses, target_path(log, t_final), f"{name}: {ending}")
        panels.append(img)
    save_image(Image.fromarray(np.concatenate(panels, axis=1)), out)
    return out


def write_motion_gif(
    scene: ArmScene,
    logs: Mapping[str, RunLog],
    t_final: float,
    out: Path,
    fps: float = 10.0,
    coasts: Mapping[str, RunLog] | None = None,
) -> tuple[Path, int]:
    """motion.gif: the controllers' runs side by side at ``fps`` frames per
    simulated second (real time), target path and target point drawn. After a
    stop the panel shows the reason and, if ``coasts`` has the run, the arm with
    its motors off until the coast ends (then its last pose). Returns (path, frames)."""
    frames_t = np.arange(0.0, t_final + 1e-9, 1.0 / fps)
    paths = {name: target_path(log, t_final) for name, log in logs.items()}
    images: list[Image.Image] = []
    for t in frames_t:
        panels = []
        for name, log in logs.items():
            row = _sample_rows(log, np.array([t]))[0]
            q = log.q[row]
            stop = log.meta.get("stop")
            lines = [f"{name}  t = {t:5.2f} s"]
            if stop and t >= stop["time"]:
                lines.append(f"STOPPED at {stop['time']:.3f} s: {stop['reason']}")
                coast = (coasts or {}).get(name)
                if coast is not None and coast.t.size:
                    q = coast.q[_sample_rows(coast, np.array([t]))[0]]
                    lines.append("motors off")
            x_d = np.array([np.interp(t, log.t, log.x_d[:, i]) for i in range(3)])
            img = scene.frame(q, path=paths[name], trace=log.x[: row + 1], target=x_d)
            panels.append(_label(img, lines))
        images.append(Image.fromarray(np.concatenate(panels, axis=1)))
    save_image(
        images[0], out, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
    )
    return out, len(images)
