"""Scenes: fixed obstacles made of primitives, validated on construction.

An :class:`Obstacle` is a sphere, box, capsule or cylinder with a pose in the
world frame (the arm's base frame): ``position`` (m) and a rotation, given as
roll-pitch-yaw (rad, R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention) or as
a unit quaternion (w, x, y, z), the MuJoCo order. Sizes (m):

* sphere: ``radius``;
* box: ``size`` = full edge lengths (lx, ly, lz) along the obstacle's axes;
* capsule, cylinder: ``radius`` and ``length``, the length of the axis segment
  (the cylinder's height; the capsule's segment between its two sphere
  centres), centred on ``position``, along the obstacle's local z axis.

Every number is checked: NaN or infinite values, sizes <= 0, sizes or
positions beyond :data:`MAX_SIZE_M` (a 300 m box is a unit mistake, mm for m)
and roll-pitch-yaw angles beyond 2 pi (degrees for rad) raise a
:class:`SelfmotionError` that names the obstacle, the field and the value.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import coal
import numpy as np
import pinocchio as pin

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray

__all__ = [
    "KINDS",
    "MAX_SIZE_M",
    "Kind",
    "Obstacle",
    "Scene",
    "rpy_to_quaternion",
]

Kind = Literal["sphere", "box", "capsule", "cylinder"]
KINDS: tuple[str, ...] = ("sphere", "box", "capsule", "cylinder")
# Sizes and positions beyond this are taken for a unit mistake (the scenario
# files use the same 10 m bound for lengths).
MAX_SIZE_M = 10.0


def rpy_to_quaternion(rpy: Sequence[float]) -> tuple[float, float, float, float]:
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    quat = pin.Quaternion(pin.rpy.rpyToMatrix(*(float(a) for a in rpy)))
    return (float(quat.w), float(quat.x), float(quat.y), float(quat.z))


def _finite(name: str, field_: str, values: Sequence[float], unit: str) -> FloatArray:
    arr = np.asarray(values, dtype=float).reshape(-1)
    if not np.all(np.isfinite(arr)):
        raise SelfmotionError(
            f"obstacle {name!r}: {field_} = {list(map(float, arr))} {unit} has NaN or "
            "infinite entries"
        )
    return arr


@dataclass(frozen=True)
class Obstacle:
    """One fixed primitive. Build with :meth:`sphere`, :meth:`box`, :meth:`capsule`
    or :meth:`cylinder` (the constructor takes the raw fields and checks them).

    Attributes:
        kind: "sphere", "box", "capsule" or "cylinder".
        name: used in labels and stop messages.
        position: centre in the world frame (m).
        quaternion: orientation (w, x, y, z), unit norm.
        radius: sphere, capsule and cylinder radius (m); 0 for a box.
        length: capsule/cylinder axis length (m); 0 otherwise.
        size: box edge lengths (m); (0, 0, 0) otherwise.
    """

    kind: str
    name: str
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    radius: float = 0.0
    length: float = 0.0
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise SelfmotionError(
                f"obstacle {self.name!r}: kind = {self.kind!r} is not one of {', '.join(KINDS)}"
            )
        if not isinstance(self.name, str) or not self.name:
            raise SelfmotionError(f"an obstacle name must be a non-empty string, got {self.name!r}")
        pos = _finite(self.name, "position", self.position, "m")
        if pos.size != 3:
            raise SelfmotionError(f"obstacle {self.name!r}: position needs 3 entries (m)")
        if np.any(np.abs(pos) > MAX_SIZE_M):
            raise SelfmotionError(
                f"obstacle {self.name!r}: position = {pos.tolist()} m is more than "
                f"{MAX_SIZE_M} m from the base: lengths are in m (not mm)"
            )
        quat = _finite(self.name, "quaternion", self.quaternion, "")
        norm = float(np.linalg.norm(quat)) if quat.size == 4 else 0.0
        if quat.size != 4 or abs(norm - 1.0) > 1e-3:
            raise SelfmotionError(
                f"obstacle {self.name!r}: quaternion = {quat.tolist()} must be 4 numbers "
                f"(w, x, y, z) of unit norm (norm {norm:.6g})"
            )
        object.__setattr__(self, "position", (float(pos[0]), float(pos[1]), float(pos[2])))
        q = quat / norm
        object.__setattr__(self, "quaternion", (float(q[0]), float(q[1]), float(q[2]), float(q[3])))
        if self.kind == "box":
            size = _finite(self.name, "size", self.size, "m")
            if size.size != 3:
                raise SelfmotionError(f"obstacle {self.name!r}: size needs 3 edge lengths (m)")
            for axis, v in zip("xyz", size, strict=True):
                self._check_length(f"size[{axis}]", float(v))
            object.__setattr__(self, "size", (float(size[0]), float(size[1]), float(size[2])))
        else:
            self._check_length("radius", self.radius)
            if self.kind in ("capsule", "cylinder"):
                self._check_length("length", self.length)

    def _check_length(self, field_: str, value: float) -> None:
        v = float(value)
        if not np.isfinite(v) or v <= 0.0:
            raise SelfmotionError(
                f"obstacle {self.name!r} ({self.kind}): {field_} = {value!r} m must be a "
                "positive finite number"
            )
        if v > MAX_SIZE_M:
            raise SelfmotionError(
                f"obstacle {self.name!r} ({self.kind}): {field_} = {value!r} m is over "
                f"{MAX_SIZE_M} m: lengths are in m (not mm)"
            )

    # ---------------------------------------------------------------- builders
    @staticmethod
    def _rotation(
        name: str,
        rpy: Sequence[float] | None,
        quaternion: Sequence[float] | None,
    ) -> tuple[float, float, float, float]:
        if rpy is not None and quaternion is not None:
            raise SelfmotionError(f"obstacle {name!r}: give rpy or quaternion, not both")
        if quaternion is not None:
            q = tuple(float(v) for v in quaternion)
            if len(q) != 4:
                raise SelfmotionError(
                    f"obstacle {name!r}: quaternion = {list(q)} must be 4 numbers (w, x, y, z)"
                )
            return (q[0], q[1], q[2], q[3])
        if rpy is None:
            return (1.0, 0.0, 0.0, 0.0)
        angles = _finite(name, "rpy", rpy, "rad")
        if angles.size != 3:
            raise SelfmotionError(f"obstacle {name!r}: rpy needs 3 angles (rad)")
        if np.any(np.abs(angles) > 2.0 * np.pi):
            raise SelfmotionError(
                f"obstacle {name!r}: rpy = {angles.tolist()} has angles beyond 2 pi: rpy is in rad"
            )
        return rpy_to_quaternion([float(a) for a in angles])

    @classmethod
    def sphere(cls, position: Sequence[float], radius: float, name: str = "sphere") -> Obstacle:
        return cls("sphere", name, _triple(position), radius=float(radius))

    @classmethod
    def box(
        cls,
        position: Sequence[float],
        size: Sequence[float],
        rpy: Sequence[float] | None = None,
        quaternion: Sequence[float] | None = None,
        name: str = "box",
    ) -> Obstacle:
        return cls(
            "box", name, _triple(position), cls._rotation(name, rpy, quaternion), size=_triple(size)
        )

    @classmethod
    def capsule(
        cls,
        position: Sequence[float],
        radius: float,
        length: float,
        rpy: Sequence[float] | None = None,
        quaternion: Sequence[float] | None = None,
        name: str = "capsule",
    ) -> Obstacle:
        rot = cls._rotation(name, rpy, quaternion)
        return cls("capsule", name, _triple(position), rot, float(radius), float(length))

    @classmethod
    def cylinder(
        cls,
        position: Sequence[float],
        radius: float,
        length: float,
        rpy: Sequence[float] | None = None,
        quaternion: Sequence[float] | None = None,
        name: str = "cylinder",
    ) -> Obstacle:
        rot = cls._rotation(name, rpy, quaternion)
        return cls("cylinder", name, _triple(position), rot, float(radius), float(length))

    # ------------------------------------------------------------------- coal
    def geometry(self) -> coal.ShapeBase:
        """The coal shape (coal's Capsule/Cylinder take the radius and the full length)."""
        if self.kind == "sphere":
            return coal.Sphere(self.radius)
        if self.kind == "box":
            return coal.Box(*self.size)
        if self.kind == "capsule":
            return coal.Capsule(self.radius, self.length)
        return coal.Cylinder(self.radius, self.length)

    def placement(self) -> pin.SE3:
        """The obstacle's pose in the world frame."""
        w, x, y, z = self.quaternion
        rot = pin.Quaternion(w, x, y, z).toRotationMatrix()
        return pin.SE3(rot, np.asarray(self.position, dtype=float))


def _triple(v: Sequence[float]) -> tuple[float, float, float]:
    vals = tuple(float(x) for x in v)
    if len(vals) != 3:
        raise SelfmotionError(f"expected 3 numbers, got {list(vals)}")
    return (vals[0], vals[1], vals[2])


@dataclass(frozen=True)
class Scene:
    """Fixed obstacles around the arm (world frame = the arm's base frame)."""

    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)

    def __init__(self, obstacles: Iterable[Obstacle] = ()) -> None:
        obs = tuple(obstacles)
        for o in obs:
            if not isinstance(o, Obstacle):
                raise SelfmotionError(f"a scene holds Obstacle objects, got {o!r}")
        names = [o.name for o in obs]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise SelfmotionError(f"obstacle names must be unique; repeated: {', '.join(dup)}")
        object.__setattr__(self, "obstacles", obs)

    def __len__(self) -> int:
        return len(self.obstacles)

    @property
    def names(self) -> list[str]:
        return [o.name for o in self.obstacles]
