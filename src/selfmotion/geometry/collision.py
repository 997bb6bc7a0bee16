"""Collision geometry of an arm as a Pinocchio ``GeometryModel`` on the arm's joints.

* WAM (:func:`wam_collision_model`): primitives transcribed from the MuJoCo
  visuals of :mod:`selfmotion.mujoco.mjcf` (the table :data:`WAM_GEOMETRY`,
  one row per geometry with where its numbers come from); a test compares
  every row with the compiled MJCF model.
* URDF arms (:func:`urdf_collision_model`, :func:`panda_collision_model`): the
  file's ``<collision>`` elements through ``pin.buildGeomFromUrdf``, reduced
  to the same chain as :func:`selfmotion.robot.urdf.load_urdf` (geometry on a
  locked joint, e.g. the Panda's fingers, rides on the joint it is locked to).
  Meshes are replaced by their convex hulls (coal's
  ``buildConvexRepresentation``; the Panda's collision meshes have 102-152
  vertices each and are convex already), so that coal's GJK/EPA returns a
  signed distance with witness points also in penetration.

Self-collision pairs (:func:`self_collision_pairs`), in the spirit of
MoveIt's setup assistant: every pair of geometries on two different bodies,
except (1) bodies joined by one joint (parent and child), (2) pairs already in
contact at the reference configuration (structural overlaps at the joints,
e.g. the WAM's shoulder, where joints 1-3 share one origin), (3) pairs
listed as ``<disable_collisions>`` in an SRDF file, when one is given.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import RobotModel
from selfmotion.robot.urdf import chain_locks, packaged_urdf

__all__ = [
    "BASE",
    "WAM_GEOMETRY",
    "CollisionModel",
    "WamGeometry",
    "collision_model",
    "panda_collision_model",
    "reference_configuration",
    "self_collision_pairs",
    "urdf_collision_model",
    "wam_collision_model",
]

BASE = "base"


@dataclass(frozen=True)
class WamGeometry:
    """One collision primitive of the WAM, in the frame of Pinocchio joint ``joint``
    (= MJCF body ``link{joint}``; 0 = the world).

    kind "capsule": segment from ``start`` to ``end`` (m), radius (m).
    kind "sphere": centre ``start``, radius. kind "cylinder": along z, centred
    at ``start``, radius and full height ``length``.
    """

    name: str
    joint: int
    kind: str
    radius: float
    start: tuple[float, float, float]
    end: tuple[float, float, float] = (0.0, 0.0, 0.0)
    length: float = 0.0
    source: str = ""


_SQRT2 = float(np.sqrt(2.0))


def _wam_table() -> tuple[WamGeometry, ...]:
    """The WAM's collision geometry, from ``selfmotion.mujoco.mjcf._link_visuals``.

    In the MJCF, body ``link{i+1}`` carries, for DH row i (0-based), with
    r = 0.05 m for i < 4 and 0.035 m otherwise:

    * ``motor{i+1}``: a cylinder on the joint axis, radius r, half-height r.
      We cover it with a sphere of radius sqrt(2) r about the joint origin
      (the sphere through the cylinder's rim; it overestimates the radius
      by 0.41 r, 2 cm at the shoulder, 1.4 cm at the wrist), so that every
      motor is a smooth shape with one centre.
    * ``link{i+1}_d``: a capsule from (0, 0, 0) to (0, 0, d_i), radius 0.8 r,
      copied as is;
    * ``link{i+1}_a``: a capsule from (0, 0, d_i) to (a_i, 0, d_i), radius 0.8 r,
      copied as is.

    The world has the ``base`` cylinder (radius 0.09 m, half-height 0.17 m at
    z = -0.18 m), copied as is (it never moves, so its exact shape costs
    nothing in gradients). d_i, a_i: the paper's Table III
    (:mod:`selfmotion.robot.wam`).
    """
    from selfmotion.robot.wam import DH_A, DH_D

    rows = [
        WamGeometry(
            BASE, 0, "cylinder", 0.09, (0.0, 0.0, -0.18), length=0.34,
            source="mjcf.py worldbody geom 'base': size 0.09 0.17, pos 0 0 -0.18",
        )
    ]  # fmt: skip
    for i in range(7):
        r = 0.05 if i < 4 else 0.035
        rows.append(
            WamGeometry(
                f"motor{i + 1}", i + 1, "sphere", _SQRT2 * r, (0.0, 0.0, 0.0),
                source=f"mjcf.py motor{i + 1}: cylinder r = h/2 = {r} m -> sphere sqrt(2) r",
            )
        )  # fmt: skip
        d, a = DH_D[i], DH_A[i]
        if abs(d) > 1e-9:
            rows.append(
                WamGeometry(
                    f"link{i + 1}_d", i + 1, "capsule", 0.8 * r, (0.0, 0.0, 0.0), (0.0, 0.0, d),
                    source=f"mjcf.py link{i + 1}_d: fromto 0 0 0 0 0 d{i + 1}, size 0.8 r",
                )
            )  # fmt: skip
        if abs(a) > 1e-9:
            rows.append(
                WamGeometry(
                    f"link{i + 1}_a", i + 1, "capsule", 0.8 * r, (0.0, 0.0, d), (a, 0.0, d),
                    source=f"mjcf.py link{i + 1}_a: fromto 0 0 d{i + 1} a{i + 1} 0 d{i + 1}, "
                    "size 0.8 r",
                )
            )  # fmt: skip
    return tuple(rows)


WAM_GEOMETRY: tuple[WamGeometry, ...] = _wam_table()


def _segment_placement(start: FloatArray, end: FloatArray) -> tuple[pin.SE3, float]:
    """The placement of a z-axis shape centred between start and end, and its length."""
    axis = end - start
    length = float(np.linalg.norm(axis))
    z = axis / length
    # any rotation taking e_z to z
    rot = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), z).toRotationMatrix()
    return pin.SE3(rot, 0.5 * (start + end)), length


@dataclass
class CollisionModel:
    """An arm's collision geometries on the joints of ``robot.model``.

    ``links[g]`` names the body geometry g belongs to (used in labels and stop
    messages; the WAM's bodies are ``base``, ``link1`` .. ``link7``).
    ``self_pairs`` are the geometry pairs checked for self-collision
    (:func:`self_collision_pairs`).
    """

    robot: RobotModel
    geometry: pin.GeometryModel
    links: list[str]
    source: str
    self_pairs: list[tuple[int, int]]

    @property
    def names(self) -> list[str]:
        return [g.name for g in self.geometry.geometryObjects]

    def joint_of(self, g: int) -> int:
        return int(self.geometry.geometryObjects[g].parentJoint)

    def link_names(self) -> list[str]:
        """The distinct bodies with geometry, in kinematic order."""
        out: list[str] = []
        for name in self.links:
            if name not in out:
                out.append(name)
        return out


def wam_collision_model(robot: RobotModel) -> CollisionModel:
    """The WAM's capsules and spheres (:data:`WAM_GEOMETRY`) on ``robot`` (a :func:`wam7`)."""
    if robot.n != 7 or not robot.model.existFrame("link7"):
        raise SelfmotionError("the WAM collision model needs the 7-DOF WAM (robot.wam.wam7())")
    geom = pin.GeometryModel()
    links: list[str] = []
    for row in WAM_GEOMETRY:
        start = np.asarray(row.start, dtype=float)
        shape: coal.ShapeBase
        if row.kind == "capsule":
            placement, length = _segment_placement(start, np.asarray(row.end, dtype=float))
            shape = coal.Capsule(row.radius, length)
        elif row.kind == "sphere":
            placement, shape = pin.SE3(np.eye(3), start), coal.Sphere(row.radius)
        else:
            placement, shape = pin.SE3(np.eye(3), start), coal.Cylinder(row.radius, row.length)
        obj = pin.GeometryObject(row.name, row.joint, placement, shape)
        geom.addGeometryObject(obj)
        links.append(BASE if row.joint == 0 else f"link{row.joint}")
    model = CollisionModel(robot, geom, links, "WAM: MuJoCo visuals (mjcf.py)", [])
    model.self_pairs = self_collision_pairs(model)
    return model


def _package_dirs(urdf: Path) -> list[str]:
    """The URDF's ancestors: one of them resolves ``package://`` mesh paths."""
    return [str(p) for p in urdf.resolve().parents][:6]


def _srdf_disabled(srdf: Path) -> set[frozenset[str]]:
    try:
        root = ET.parse(srdf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise SelfmotionError(f"cannot read SRDF {srdf}: {exc}") from None
    return {
        frozenset((e.get("link1", ""), e.get("link2", ""))) for e in root.iter("disable_collisions")
    }


def urdf_collision_model(
    robot: RobotModel,
    urdf: str | Path,
    srdf: str | Path | None = None,
    convex: bool = True,
) -> CollisionModel:
    """The URDF's collision geometry on ``robot`` (loaded from the same file by
    :func:`selfmotion.robot.urdf.load_urdf` with the same end-effector frame).

    ``convex``: replace meshes by their convex hulls (needed for a signed
    distance in penetration). ``srdf``: drop its ``<disable_collisions>`` pairs.
    """
    path = Path(urdf)
    try:
        full = pin.buildModelFromUrdf(str(path))
        geom_full = pin.buildGeomFromUrdf(
            full, str(path), pin.GeometryType.COLLISION, package_dirs=_package_dirs(path)
        )
    except (RuntimeError, ValueError) as exc:
        raise SelfmotionError(f"cannot read the collision geometry of {path}: {exc}") from None
    lock, q_ref = chain_locks(full, robot.ee_frame, path)
    if lock:
        reduced, geom = pin.buildReducedModel(full, geom_full, lock, q_ref)
    else:
        reduced, geom = full, geom_full
    if list(reduced.names) != list(robot.model.names):
        raise SelfmotionError(
            f"the collision geometry of {path} is not on the joints of robot {robot.name!r}"
        )
    links: list[str] = []
    for obj in geom.geometryObjects:
        if convex and isinstance(obj.geometry, coal.BVHModelBase):
            obj.geometry.buildConvexRepresentation(False)
            obj.geometry = obj.geometry.convex
        links.append(str(reduced.frames[obj.parentFrame].name))
    model = CollisionModel(robot, geom, links, f"URDF collision geometry of {path}", [])
    disabled = _srdf_disabled(Path(srdf)) if srdf is not None else set()
    model.self_pairs = [
        (a, b)
        for a, b in self_collision_pairs(model)
        if frozenset((links[a], links[b])) not in disabled
    ]
    return model


def panda_collision_model(robot: RobotModel) -> CollisionModel:
    """The Panda's collision geometry and SRDF from example-robot-data."""
    urdf, _ = packaged_urdf("panda")
    srdf = urdf.parents[1] / "srdf" / "panda.srdf"
    return urdf_collision_model(robot, urdf, srdf if srdf.is_file() else None)


def collision_model(robot: RobotModel) -> CollisionModel:
    """The collision model of a known arm: the WAM (``wam7``) or the Panda."""
    if robot.name == "wam7":
        return wam_collision_model(robot)
    if robot.name == "panda":
        return panda_collision_model(robot)
    raise SelfmotionError(
        f"no built-in collision model for robot {robot.name!r}: use urdf_collision_model "
        "with its URDF file"
    )


def reference_configuration(robot: RobotModel) -> FloatArray:
    """q = 0 clipped into the joint limits (the WAM's straight-up pose)."""
    return np.clip(np.zeros(robot.n), robot.lower, robot.upper)


def self_collision_pairs(
    model: CollisionModel, q_ref: FloatArray | None = None, margin: float = 1e-3
) -> list[tuple[int, int]]:
    """Geometry pairs to check for self-collision (rules in the module docstring).

    A pair counts as in contact at ``q_ref`` (default
    :func:`reference_configuration`) when its distance is below ``margin`` (m).
    """
    robot, geom = model.robot, model.geometry
    parents = robot.model.parents
    q = reference_configuration(robot) if q_ref is None else q_ref
    data = robot.model.createData()
    gdata = pin.GeometryData(geom)
    pin.updateGeometryPlacements(robot.model, data, geom, gdata, q)
    req = coal.DistanceRequest()
    out: list[tuple[int, int]] = []
    objs = geom.geometryObjects
    for a in range(len(objs)):
        for b in range(a + 1, len(objs)):
            ja, jb = int(objs[a].parentJoint), int(objs[b].parentJoint)
            if model.links[a] == model.links[b] or ja == jb:
                continue
            if parents[ja] == jb or parents[jb] == ja:
                continue
            res = coal.DistanceResult()
            d = coal.distance(
                objs[a].geometry,
                coal.Transform3s(gdata.oMg[a].rotation, gdata.oMg[a].translation),
                objs[b].geometry,
                coal.Transform3s(gdata.oMg[b].rotation, gdata.oMg[b].translation),
                req,
                res,
            )
            if d < margin:
                continue
            out.append((a, b))
    return out
