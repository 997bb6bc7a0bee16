"""What the arm looks like: one shape per link geometry, and its world pose at q.

Sources, in order of preference (:func:`arm_shapes`):

1. the arm's URDF ``<visual>`` meshes, when the arm has a URDF (the Panda, a
   URDF file); a mesh file that cannot be read is bad input (SelfmotionError);
2. the arm's collision geometry (the WAM: the capsule, sphere and cylinder
   table of selfmotion.geometry.collision, the primitives of its MuJoCo model);
3. otherwise a skeleton: a capsule between consecutive joint origins.

Poses are (w, x, y, z) quaternions and positions in the base frame (m), from
Pinocchio's forward kinematics of the arm's own model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from selfmotion.viewer import sources
from selfmotion.viewer.sources import FloatArray, RobotModel, SelfmotionError

__all__ = ["ArmShapes", "Shape", "arm_shapes", "closest_segment"]


@dataclass
class Shape:
    """One drawable piece of the arm, attached to joint ``joint`` at ``placement``.

    kind "capsule" / "cylinder": along the local z axis, ``radius``, full
    ``length`` (m); "sphere": ``radius``; "box": ``size`` (full edges);
    "mesh": ``vertices`` (k x 3, m, local frame) and ``faces`` (j x 3).
    """

    name: str
    joint: int
    kind: str
    placement: pin.SE3
    radius: float = 0.0
    length: float = 0.0
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    vertices: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    faces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int32))


@dataclass
class ArmShapes:
    """The shapes of an arm and where they come from (``source``, for the docs/UI)."""

    robot: RobotModel
    shapes: list[Shape]
    source: str
    collision: sources.CollisionModel | None = None

    def poses(self, q: FloatArray) -> FloatArray:
        """(len(shapes), 7) rows of (w, x, y, z, px, py, pz) at configuration q."""
        model, data = self.robot.model, self.robot.model.createData()
        pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
        out = np.zeros((len(self.shapes), 7))
        for i, s in enumerate(self.shapes):
            m = data.oMi[s.joint] * s.placement
            quat = pin.Quaternion(m.rotation)
            out[i, :4] = (quat.w, quat.x, quat.y, quat.z)
            out[i, 4:] = m.translation
        return out

    def joint_origins(self, q: FloatArray) -> FloatArray:
        """(n + 1, 3) positions of the base and of every joint (m)."""
        model, data = self.robot.model, self.robot.model.createData()
        pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
        return np.array([data.oMi[j].translation for j in range(model.njoints)])


def _from_coal(name: str, joint: int, placement: pin.SE3, geom: object) -> Shape:
    import coal

    if isinstance(geom, coal.Capsule):
        return Shape(name, joint, "capsule", placement, geom.radius, 2.0 * geom.halfLength)
    if isinstance(geom, coal.Sphere):
        return Shape(name, joint, "sphere", placement, geom.radius)
    if isinstance(geom, coal.Cylinder):
        return Shape(name, joint, "cylinder", placement, geom.radius, 2.0 * geom.halfLength)
    if isinstance(geom, coal.Box):
        half = np.asarray(geom.halfSide, dtype=float)
        size = (float(2 * half[0]), float(2 * half[1]), float(2 * half[2]))
        return Shape(name, joint, "box", placement, size=size)
    if isinstance(geom, coal.BVHModelBase):
        verts = np.asarray(geom.vertices(), dtype=float).reshape(-1, 3)
        faces = np.array(
            [[t[0], t[1], t[2]] for t in (geom.tri_indices(i) for i in range(geom.num_tris))],
            dtype=np.int32,
        ).reshape(-1, 3)
        return Shape(name, joint, "mesh", placement, vertices=verts, faces=faces)
    raise SelfmotionError(f"cannot draw geometry {name!r} of type {type(geom).__name__}")


def _visual_shapes(robot: RobotModel, urdf: Path) -> list[Shape]:
    """The URDF's visual meshes on the joints of ``robot`` (same reduction as the
    collision model: geometry of a locked joint rides on the joint it is locked to)."""
    dirs = [str(p) for p in urdf.resolve().parents][:6]
    try:
        full = pin.buildModelFromUrdf(str(urdf))
        geom = pin.buildGeomFromUrdf(full, str(urdf), pin.GeometryType.VISUAL, package_dirs=dirs)
    except (RuntimeError, ValueError, OSError) as exc:
        raise SelfmotionError(f"missing or unreadable mesh in {urdf}: {exc}") from None
    lock, q_ref = sources.chain_locks(full, robot.ee_frame, urdf)
    if lock:
        _, geom = pin.buildReducedModel(full, geom, lock, q_ref)
    out = []
    for obj in geom.geometryObjects:
        shape = _from_coal(obj.name, int(obj.parentJoint), obj.placement, obj.geometry)
        if shape.kind == "mesh":
            shape.vertices = shape.vertices * np.asarray(obj.meshScale, dtype=float)
        out.append(shape)
    return out


def _skeleton(robot: RobotModel) -> list[Shape]:
    """A capsule from each joint's origin to the next one's (any serial arm)."""
    model, data = robot.model, robot.model.createData()
    q = np.clip(np.zeros(robot.n), robot.lower, robot.upper)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    shapes = []
    points = [data.oMi[j] for j in range(model.njoints)] + [data.oMf[robot.ee_id]]
    for j in range(len(points) - 1):
        parent = j if j < model.njoints else model.njoints - 1
        local = points[parent].actInv(points[j + 1].translation)
        length = float(np.linalg.norm(local))
        if length < 1e-6:
            continue
        axis = local / length
        rot = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis).toRotationMatrix()
        shapes.append(
            Shape(f"segment{j}", parent, "capsule", pin.SE3(rot, 0.5 * local), 0.035, length)
        )
    return shapes


def arm_shapes(robot: RobotModel, urdf: Path | None = None) -> ArmShapes:
    """The drawable shapes of ``robot`` (module docstring for the order of sources)."""
    collision = sources.arm_collision_model(robot)
    if urdf is not None:
        return ArmShapes(robot, _visual_shapes(robot, urdf), f"URDF visual meshes of {urdf.name}",
                         collision)  # fmt: skip
    if collision is not None:
        shapes = [
            _from_coal(o.name, int(o.parentJoint), o.placement, o.geometry)
            for o in collision.geometry.geometryObjects
        ]
        return ArmShapes(robot, shapes, collision.source, collision)
    return ArmShapes(robot, _skeleton(robot), "skeleton (no geometry known for this arm)")


def closest_segment(
    arm: ArmShapes, q: FloatArray, obstacles: list[sources.Obstacle]
) -> tuple[FloatArray, FloatArray, float, str] | None:
    """The closest (arm point, obstacle point, signed distance m, pair label) at q,
    over every collision geometry of the arm and every obstacle; None without either."""
    import coal

    cm = arm.collision
    if cm is None or not obstacles:
        return None
    model, data = arm.robot.model, arm.robot.model.createData()
    gdata = pin.GeometryData(cm.geometry)
    pin.updateGeometryPlacements(model, data, cm.geometry, gdata, np.asarray(q, dtype=float))
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    best: tuple[FloatArray, FloatArray, float, str] | None = None
    for g, obj in enumerate(cm.geometry.geometryObjects):
        if int(obj.parentJoint) == 0:
            continue  # the fixed base
        tf = coal.Transform3s(gdata.oMg[g].rotation, gdata.oMg[g].translation)
        for ob in obstacles:
            pl = ob.placement()
            res = coal.DistanceResult()
            d = coal.distance(obj.geometry, tf, ob.geometry(), coal.Transform3s(pl.rotation,
                              pl.translation), req, res)  # fmt: skip
            if best is None or d < best[2]:
                best = (np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()),
                        float(d), f"{cm.links[g]}-{ob.name}")  # fmt: skip
    return best
