"""Scenario files (TOML) that users write by hand, validated with clear errors.

The format, every table and key with its unit and allowed range, is
described once in docs/usage.md, "Scenario files"; the tables are
``[robot]``, ``[start]``, ``[trajectory]`` (lissajous or line), the optional
``[gains]``, ``[scene]`` (``[[scene.obstacles]]``), ``[task]`` and
``[orientation]`` (a pose task: selfmotion.scenarios.orientation_file), and the top-level keys
``name``, ``t_final``, ``dt``, ``plant_substeps``.

Checks: unknown keys and tables (with the allowed ones listed), wrong types
and lengths, the ranges of selfmotion.core.validation (dt, t_final, qd0, the
gains, the desired speed), q0 outside the joint limits, lengths that look like
millimetres (|value| > 10 m), angles that look like degrees, and targets
beyond the arm's reach (selfmotion.scenarios.reach); in the scene: unknown
kinds, keys another kind needs or does not take, sizes <= 0, NaN, lengths over
10 m, roll-pitch-yaw beyond 2 pi, non-unit quaternions; then
Scenario.validated (the memory a run's log needs, alpha dt < 1). Every
message names the file and the key; list entries count from 1.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import (
    DT,
    GAIN,
    JOINT_SPEED,
    SUBSTEPS,
    T_FINAL,
    TASK_SPEED_MAX,
    Bound,
    FloatArray,
    read_text,
)
from selfmotion.fuzzy.membership import PAPER_Z, check_z
from selfmotion.geometry.scene import KINDS, Obstacle, Scene
from selfmotion.robot.catalogue import builtin_names, is_builtin, load_arm
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.line import StraightLine
from selfmotion.scenarios.orientation import PoseTrajectory
from selfmotion.scenarios.orientation_file import (
    ORIENTATION_KEYS,
    TASK_KEYS,
    read_orientation,
    read_task,
)
from selfmotion.scenarios.paper import Scenario
from selfmotion.scenarios.reach import check_reachable
from selfmotion.scenarios.trajectory import Lissajous, Trajectory

__all__ = ["load_scenario"]

_TOP = {
    "name", "t_final", "dt", "plant_substeps", "robot", "start", "trajectory", "gains", "scene",
    "task", "orientation",
}  # fmt: skip
_ROBOT = {"name", "urdf", "ee_frame"}
_START = {"q0", "q0_deg", "qd0"}
_LISSAJOUS = {"type", "centre", "amplitude", "omega", "phase"}
_LINE = {"type", "start", "end", "period"}
_GAINS = {"alpha", "ks", "k_gain", "z"}
_SCENE = {"obstacles"}
_POSE = {"kind", "name", "position", "rpy", "quaternion"}
_OBSTACLE = {
    "sphere": _POSE | {"radius"},
    "box": _POSE | {"size"},
    "capsule": _POSE | {"radius", "length"},
    "cylinder": _POSE | {"radius", "length"},
}
_MAX_LENGTH_M = 10.0


class _Reader:
    """Typed access to one TOML table with errors that name the file and key."""

    def __init__(self, path: Path, table: dict[str, Any], prefix: str, allowed: set[str]) -> None:
        self.path, self.table, self.prefix = path, table, prefix
        unknown = sorted(set(table) - allowed)
        if unknown:
            where = f"[{prefix}]" if prefix else "the top level"
            raise self.error(
                f"unknown key {unknown[0]!r} in {where}; allowed: {', '.join(sorted(allowed))}"
            )

    def error(self, message: str) -> SelfmotionError:
        return SelfmotionError(f"{self.path}: {message}")

    def key(self, k: str) -> str:
        return f"{self.prefix}.{k}" if self.prefix else k

    def has(self, k: str) -> bool:
        return k in self.table

    def number(
        self,
        k: str,
        default: float | None = None,
        positive: bool = True,
        bound: Bound | None = None,
    ) -> float:
        if k not in self.table:
            if default is None:
                raise self.error(f"missing required key {self.key(k)!r}")
            return default
        v = self.table[k]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.error(f"{self.key(k)} must be a number, got {v!r}")
        if not np.isfinite(v) or (positive and v <= 0):
            raise self.error(f"{self.key(k)} must be a positive finite number, got {v!r}")
        if bound is not None and not bound.contains(float(v)):
            raise self.error(f"{self.key(k)} must be {bound.describe()}, got {v!r}")
        return float(v)

    def vector(
        self, k: str, size: int, default: FloatArray | None = None, bound: Bound | None = None
    ) -> FloatArray:
        if k not in self.table:
            if default is None:
                raise self.error(f"missing required key {self.key(k)!r}")
            return default
        v = self.table[k]
        if not isinstance(v, list) or not all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in v
        ):
            raise self.error(f"{self.key(k)} must be a list of {size} numbers, got {v!r}")
        if len(v) != size:
            raise self.error(f"{self.key(k)} must have {size} entries, got {len(v)}")
        arr = np.asarray(v, dtype=float)
        finite = np.isfinite(arr)
        if not finite.all():
            i = int(np.flatnonzero(~finite)[0])
            raise self.error(
                f"{self.key(k)} contains NaN or infinite entries ({self.key(k)}[{i + 1}] = "
                f"{arr[i]})"
            )
        if bound is not None:
            for i, x in enumerate(arr.tolist()):
                if not bound.contains(x):
                    raise self.error(
                        f"{self.key(k)}[{i + 1}] must be {bound.describe()}, got {x!r}"
                    )
        return arr

    def text(self, k: str, default: str | None = None) -> str:
        if k not in self.table:
            if default is None:
                raise self.error(f"missing required key {self.key(k)!r}")
            return default
        v = self.table[k]
        if not isinstance(v, str):
            raise self.error(f"{self.key(k)} must be a string, got {v!r}")
        return v

    def sub(self, k: str, allowed: set[str], required: bool = True) -> _Reader | None:
        if k not in self.table:
            if required:
                raise self.error(f"missing required table [{k}]")
            return None
        v = self.table[k]
        if not isinstance(v, dict):
            raise self.error(f"{k} must be a table ([{k}]), got {v!r}")
        return _Reader(self.path, v, k, allowed)


def _lengths(r: _Reader, k: str, v: FloatArray) -> FloatArray:
    if np.any(np.abs(v) > _MAX_LENGTH_M):
        raise r.error(
            f"{r.key(k)} = {v.tolist()} has entries over {_MAX_LENGTH_M} m: "
            "lengths are in m (not mm)"
        )
    return v


def _robot(r: _Reader, path: Path) -> RobotModel:
    if r.has("urdf"):
        if r.has("name"):
            raise r.error("give either robot.name or robot.urdf, not both")
        urdf = Path(r.text("urdf"))
        if not urdf.is_absolute():
            urdf = path.parent / urdf
        frame = r.text("ee_frame") if r.has("ee_frame") else None
        return load_arm(urdf, frame)
    if r.has("ee_frame"):
        raise r.error("robot.ee_frame is only used with robot.urdf")
    name = r.text("name")
    if not is_builtin(name):
        names = " or ".join(f"'{n}'" for n in builtin_names())
        raise r.error(f"robot.name must be {names} (or give robot.urdf), got {name!r}")
    return load_arm(name)


def _trajectory(r: _Reader) -> Trajectory:
    kind = r.text("type")
    if kind == "lissajous":
        _Reader(r.path, r.table, r.prefix, _LISSAJOUS)
        centre = _lengths(r, "centre", r.vector("centre", 3))
        amp = _lengths(r, "amplitude", r.vector("amplitude", 3))
        omega = r.vector("omega", 3)
        phase = r.vector("phase", 3, np.zeros(3))
        speed = np.abs(amp * omega)
        if float(speed.max()) > TASK_SPEED_MAX:
            i = int(np.argmax(speed))
            raise r.error(
                f"trajectory.omega[{i + 1}] = {omega[i]:g} rad/s with amplitude {amp[i]:g} m "
                f"asks for {speed[i]:.3g} m/s; at most {TASK_SPEED_MAX:g} m/s is allowed "
                "(omega is in rad/s, not Hz or deg/s)"
            )
        return Lissajous(
            centre=_triple(centre),
            amplitude=_triple(amp),
            omega=_triple(omega),
            phase=_triple(phase),
        )
    if kind == "line":
        _Reader(r.path, r.table, r.prefix, _LINE)
        start = _lengths(r, "start", r.vector("start", 3))
        end = _lengths(r, "end", r.vector("end", 3))
        period = r.number("period")
        peak = np.pi * float(np.linalg.norm(end - start)) / period
        if peak > TASK_SPEED_MAX:
            raise r.error(
                f"trajectory.period = {period:g} s asks for a peak speed of {peak:.3g} m/s; at "
                f"most {TASK_SPEED_MAX:g} m/s is allowed"
            )
        if np.allclose(start, end):
            raise r.error("trajectory.start and trajectory.end must differ")
        return StraightLine(start=_triple(start), end=_triple(end), period=period)
    raise r.error(f"trajectory.type must be 'lissajous' or 'line', got {kind!r}")


def _obstacle(path: Path, table: object, i: int) -> Obstacle:
    where = f"scene.obstacles[{i + 1}]"
    if not isinstance(table, dict):
        raise SelfmotionError(f"{path}: {where} must be a table ([[scene.obstacles]])")
    kind = table.get("kind")
    if kind not in KINDS:
        raise SelfmotionError(
            f"{path}: {where}.kind must be one of {', '.join(KINDS)}, got {kind!r}"
        )
    r = _Reader(path, table, where, _OBSTACLE[kind])
    name = r.text("name", f"{kind}{i + 1}")
    position = _lengths(r, "position", r.vector("position", 3)).tolist()
    rpy = r.vector("rpy", 3).tolist() if r.has("rpy") else None
    quat = r.vector("quaternion", 4).tolist() if r.has("quaternion") else None
    try:
        if kind == "sphere":
            return Obstacle.sphere(position, r.number("radius"), name=name)
        if kind == "box":
            size = _lengths(r, "size", r.vector("size", 3)).tolist()
            return Obstacle.box(position, size, rpy=rpy, quaternion=quat, name=name)
        radius, length = r.number("radius"), r.number("length")
        make = Obstacle.capsule if kind == "capsule" else Obstacle.cylinder
        return make(position, radius, length, rpy=rpy, quaternion=quat, name=name)
    except SelfmotionError as exc:
        if str(exc).startswith(str(path)):
            raise
        raise SelfmotionError(f"{path}: {where}: {exc}") from None


def _scene(r: _Reader) -> Scene:
    obstacles = r.table.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise r.error("scene.obstacles must be an array of tables ([[scene.obstacles]])")
    items = [_obstacle(r.path, t, i) for i, t in enumerate(obstacles)]
    try:
        return Scene(items)
    except SelfmotionError as exc:
        raise r.error(f"scene: {exc}") from None


def _triple(v: FloatArray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _start(r: _Reader, robot: RobotModel) -> tuple[FloatArray, FloatArray]:
    n = robot.n
    if r.has("q0") == r.has("q0_deg"):
        raise r.error("give exactly one of start.q0 (rad) and start.q0_deg (degrees)")
    if r.has("q0"):
        q0 = r.vector("q0", n)
        if np.any(np.abs(q0) > 2.0 * np.pi):
            raise r.error(
                f"start.q0 = {q0.tolist()} has entries beyond 2 pi: q0 is in rad "
                "(use start.q0_deg for degrees)"
            )
    else:
        q0 = np.deg2rad(r.vector("q0_deg", n))
    qd0 = r.vector("qd0", n, np.zeros(n), JOINT_SPEED)
    bad = np.flatnonzero((q0 < robot.lower) | (q0 > robot.upper))
    if bad.size:
        i = int(bad[0])
        key = "start.q0" if r.has("q0") else "start.q0_deg"
        raise r.error(
            f"{key}[{i + 1}] = {q0[i]:.4f} rad is outside joint {i + 1}'s limits "
            f"[{robot.lower[i]:.4f}, {robot.upper[i]:.4f}] rad"
        )
    return q0, qd0


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; raise SelfmotionError naming the problem."""
    p = Path(path)
    text = read_text(p, "scenario file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SelfmotionError(f"{p}: not valid TOML: {exc}") from None
    top = _Reader(p, data, "", _TOP)
    robot_r = top.sub("robot", _ROBOT)
    start_r = top.sub("start", _START)
    traj_r = top.sub("trajectory", _LISSAJOUS | _LINE)
    gains_r = top.sub("gains", _GAINS, required=False)
    scene_r = top.sub("scene", _SCENE, required=False)
    task_r = top.sub("task", TASK_KEYS, required=False)
    orient_r = top.sub("orientation", ORIENTATION_KEYS, required=False)
    assert robot_r is not None and start_r is not None and traj_r is not None
    t_final = top.number("t_final", bound=T_FINAL)
    dt = top.number("dt", 1e-3, bound=DT)
    if dt > t_final:
        raise top.error(f"dt = {dt} s must not exceed t_final = {t_final} s")
    substeps = top.number("plant_substeps", 1.0, bound=SUBSTEPS)
    robot = _robot(robot_r, p)
    q0, qd0 = _start(start_r, robot)
    trajectory: Trajectory = _trajectory(traj_r)
    try:
        check_reachable(robot, trajectory, t_final)
    except SelfmotionError as exc:
        raise top.error(str(exc)) from None
    task = read_task(task_r, orient_r is not None, top.error)
    if orient_r is not None:
        trajectory = PoseTrajectory(trajectory, read_orientation(orient_r))
    alpha: tuple[float, float, float] = (2.0, 2.0, 2.0)
    ks, k_gain, z = 5.0, 40.0, PAPER_Z.copy()
    if gains_r is not None:
        a = gains_r.vector("alpha", 3, np.array(alpha), GAIN)
        alpha = _triple(a)
        ks = gains_r.number("ks", ks, bound=GAIN)
        k_gain = gains_r.number("k_gain", k_gain, bound=GAIN)
        z = gains_r.vector("z", 6, z)
        try:
            z = check_z(z)
        except SelfmotionError as exc:
            raise gains_r.error(f"gains.z: {exc}") from None
    name = top.text("name", p.stem)
    scene = _scene(scene_r) if scene_r is not None else None
    scenario = Scenario(
        name=name,
        robot=robot,
        trajectory=trajectory,
        q0=q0,
        qd0=qd0,
        t_final=t_final,
        dt=dt,
        alpha=alpha,
        ks=ks,
        k_gain=k_gain,
        z=z,
        plant_substeps=int(substeps),
        scene=scene,
        task=task,
    )
    try:
        return scenario.validated()
    except SelfmotionError as exc:  # a check across keys (memory, alpha dt, the speed)
        raise top.error(str(exc)) from None
