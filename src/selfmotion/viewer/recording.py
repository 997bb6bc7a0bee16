"""What the viewer shows, as plain arrays: an arm, a scene, one or more tracks.

A :class:`Track` is one run (one method) resampled onto the display clock:
frame f shows the last logged step at or before t_f = f / rate (a run that
stopped early holds its last step). Everything drawn or printed for frame f
is precomputed here, so playback only looks values up (the live viewer's
display thread and the HTML export both do).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from selfmotion.viewer.geometry import ArmShapes, closest_segment
from selfmotion.viewer.sources import FloatArray, Obstacle, RunLog, motor_currents

__all__ = ["DISPLAY_RATE", "BenchmarkTable", "Recording", "Track", "track_from_log"]

DISPLAY_RATE = 50.0
"""Frames per second of run time the viewer precomputes (and plays at speed 1)."""

PATH_POINTS = 2000
"""At most this many points per drawn path (desired and actual)."""


@dataclass
class Track:
    """One run on the display clock. Arrays have one row per frame; ``rows`` is
    the log row each frame shows. ``stop`` is the log's stop event (None: the
    run reached t_final)."""

    label: str
    rows: np.ndarray
    t: FloatArray
    q: FloatArray
    x: FloatArray
    x_d: FloatArray
    tau: FloatArray
    current: FloatArray | None
    w: FloatArray
    beta: FloatArray
    error: FloatArray
    e_n: FloatArray
    poses: FloatArray  # (frames, shapes, 7)
    path: FloatArray  # (k, 3) the hand's actual path over the whole run
    path_d: FloatArray  # (k, 3) the desired path over the whole run
    t_end: float
    stop: dict[str, Any] | None
    meta: dict[str, Any] = field(default_factory=dict)
    closest: list[tuple[FloatArray, FloatArray, float, str] | None] = field(default_factory=list)

    @property
    def frames(self) -> int:
        return int(self.t.size)

    def stop_text(self) -> str:
        """The stop reason and time in words ("completed" when the run reached t_final)."""
        if self.stop is None:
            return f"completed at t = {self.t_end:.3f} s"
        s = self.stop
        joint = f" joint {s['joint']}" if s.get("joint") is not None else ""
        detail = f" ({s['detail']})" if s.get("detail") else ""
        return f"stopped: {s.get('reason', '?')}{joint} at t = {float(s['time']):.3f} s{detail}"


@dataclass
class BenchmarkTable:
    """A benchmark folder's scenarios x methods: (success, stop reason) per cell."""

    scenarios: list[str]
    methods: list[str]
    cells: dict[tuple[str, str], dict[str, Any]]
    identity: dict[str, Any]


@dataclass
class Recording:
    """Everything one ``selfmotion view`` shows."""

    title: str
    arm: ArmShapes
    tracks: list[Track]
    obstacles: list[Obstacle]
    effort_limit: FloatArray | None
    current_limit: float | None
    rate: float = DISPLAY_RATE
    benchmark: BenchmarkTable | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def frames(self) -> int:
        return max(t.frames for t in self.tracks)

    @property
    def duration(self) -> float:
        return max(float(t.t[-1]) for t in self.tracks)

    def frame_at(self, time: float) -> int:
        return int(np.clip(round(time * self.rate), 0, self.frames - 1))


def _downsample(points: FloatArray, k: int = PATH_POINTS) -> FloatArray:
    finite = points[np.isfinite(points).all(axis=1)]
    if finite.shape[0] <= k:
        return finite
    idx = np.linspace(0, finite.shape[0] - 1, k).round().astype(int)
    return finite[idx]


def _norms(a: FloatArray) -> FloatArray:
    return np.linalg.norm(a, axis=1)


def track_from_log(
    log: RunLog,
    arm: ArmShapes,
    label: str | None = None,
    obstacles: list[Obstacle] | None = None,
    rate: float = DISPLAY_RATE,
    frames: int | None = None,
) -> Track:
    """``log`` resampled at ``rate`` frames per second of run time (``frames``, if
    given, pads the track to that many frames by holding the last step)."""
    t_log = np.asarray(log.t, dtype=float)
    t_end = float(t_log[-1])
    count = frames if frames is not None else int(np.floor(t_end * rate + 1e-9)) + 1
    t = np.arange(count) / rate
    rows = np.clip(np.searchsorted(t_log, t + 1e-9, side="right") - 1, 0, t_log.size - 1)
    q = np.asarray(log.q)[rows]
    tau = np.asarray(log.tau)[rows]
    is_wam = arm.robot.name == "wam7"
    poses = np.stack([arm.poses(qf) for qf in q])
    closest = [closest_segment(arm, qf, obstacles) for qf in q] if obstacles else []
    return Track(
        label=label or str(log.meta.get("controller", "run")),
        rows=rows,
        t=t,
        q=q,
        x=np.asarray(log.x)[rows],
        x_d=np.asarray(log.x_d)[rows],
        tau=tau,
        current=motor_currents(tau) if is_wam else None,
        w=np.asarray(log.w)[rows],
        beta=np.asarray(log.beta)[rows],
        error=_norms(np.asarray(log.e)[rows]),
        e_n=_norms(np.asarray(log.e_n)[rows]),
        poses=poses,
        path=_downsample(np.asarray(log.x)),
        path_d=_downsample(np.asarray(log.x_d)),
        t_end=t_end,
        stop=log.meta.get("stop"),
        meta=dict(log.meta),
        closest=closest,
    )
