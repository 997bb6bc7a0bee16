"""Distances between geometry pairs, their witness points and gradients d d/dq.

For a pair (1, 2) coal returns the distance d, witness points p1 on object
1 and p2 on object 2 (world frame, m) and the unit normal n pointing from
object 1 to object 2, with

    d = n . (p2 - p1)

both when the objects are apart (d = |p2 - p1| > 0) and in penetration
(d < 0: minus the penetration depth, from EPA; p1, p2 are the deepest points
and n still points from 1 towards 2). Away from switches of the witness
features d is differentiable, and with p1, p2 taken as points fixed to their
bodies,

    d d/dq = n^T (J_p2(q) - J_p1(q))

(the change of n does not enter: n . dn = 0 when apart; in penetration the
same formula is the derivative of the signed distance). J_p is the
world-aligned (LOCAL_WORLD_ALIGNED) Jacobian of the body point p, formed from
the world-frame joint Jacobians of ``pin.computeJointJacobians``:
J_p = J_v + [J_w] x p, i.e. n^T J_p = n^T J_v + (p x n)^T J_w over the columns
of the joints that move the body; an obstacle (joint 0) has J_p = 0. With
n' = -n (from object 2 to object 1) this is n'^T (J_p1 - J_p2).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from selfmotion.errors import SelfmotionError
from selfmotion.geometry.collision import CollisionModel
from selfmotion.geometry.scene import Scene
from selfmotion.validation import FloatArray

# GJK/EPA tolerances for pairs coal does not solve in closed form (box,
# cylinder, convex hulls): tight, so that finite differences and the
# gradient agree; sphere and capsule pairs are solved exactly anyway.
GJK_TOLERANCE = 1e-10
EPA_TOLERANCE = 1e-10


@dataclass(frozen=True)
class PairResult:
    """Distances at one configuration for k pairs.

    distance (k,) m (negative in penetration); p1, p2 (k, 3) witness points
    (world, m); normal (k, 3) unit, from object 1 to object 2.
    """

    distance: FloatArray
    p1: FloatArray
    p2: FloatArray
    normal: FloatArray


class PairDistances:
    """Distances and d d/dq for a fixed list of geometry pairs of an arm and a scene.

    Builds one Pinocchio ``GeometryModel``: the arm's geometries (indices as in
    ``collision.geometry``) followed by the scene's obstacles, fixed to the
    world (joint 0), named ``obstacle:<name>``. ``pairs`` index that combined
    model; :meth:`obstacle_index` gives an obstacle's index.
    """

    def __init__(
        self,
        collision: CollisionModel,
        scene: Scene | None,
        pairs: Sequence[tuple[int, int]],
    ) -> None:
        self.collision = collision
        self.robot = collision.robot
        model = self.robot.model
        geom = collision.geometry.clone()
        self.n_arm = len(geom.geometryObjects)
        self.names = list(collision.links)
        for obs in scene.obstacles if scene is not None else ():
            geom.addGeometryObject(
                pin.GeometryObject(f"obstacle:{obs.name}", 0, obs.placement(), obs.geometry())
            )
            self.names.append(obs.name)
        n_geom = len(geom.geometryObjects)
        for a, b in pairs:
            if not (0 <= a < n_geom and 0 <= b < n_geom) or a == b:
                raise SelfmotionError(f"invalid geometry pair ({a}, {b}) of {n_geom} geometries")
            geom.addCollisionPair(pin.CollisionPair(int(a), int(b)))
        self.pairs = [(int(a), int(b)) for a, b in pairs]
        self.geom = geom
        self.data = model.createData()
        self.gdata = pin.GeometryData(geom)
        for req in self.gdata.distanceRequests:
            req.gjk_tolerance = GJK_TOLERANCE
            req.epa_tolerance = EPA_TOLERANCE
        objs = geom.geometryObjects
        self.joint1 = np.array([objs[a].parentJoint for a, _ in self.pairs], dtype=np.int64)
        self.joint2 = np.array([objs[b].parentJoint for _, b in self.pairs], dtype=np.int64)
        # columns of the joints that move each joint's body (supports)
        n = self.robot.n
        mask = np.zeros((model.njoints, n))
        for j in range(1, model.njoints):
            for s in model.supports[j]:
                if s > 0:
                    idx = model.joints[s].idx_v
                    mask[j, idx : idx + model.joints[s].nv] = 1.0
        self._mask = mask
        self.k = len(self.pairs)

    def obstacle_index(self, name: str) -> int:
        """The combined-model index of obstacle ``name``."""
        for g in range(self.n_arm, len(self.names)):
            if self.names[g] == name:
                return g
        raise SelfmotionError(f"no obstacle named {name!r}")

    def pair_label(self, i: int) -> tuple[str, str]:
        """(body or obstacle name, body or obstacle name) of pair i."""
        a, b = self.pairs[i]
        return self.names[a], self.names[b]

    def compute(self, q: FloatArray) -> PairResult:
        """Distances and witness points of every pair at q (one pass of
        ``pin.computeJointJacobians`` + ``pin.computeDistances``)."""
        model, data = self.robot.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateGeometryPlacements(model, data, self.geom, self.gdata)
        pin.computeDistances(self.geom, self.gdata)
        k = self.k
        dist = np.empty(k)
        p1 = np.empty((k, 3))
        p2 = np.empty((k, 3))
        normal = np.empty((k, 3))
        for i, res in enumerate(self.gdata.distanceResults):
            dist[i] = res.min_distance
            p1[i] = res.getNearestPoint1()
            p2[i] = res.getNearestPoint2()
            normal[i] = res.normal
        return PairResult(dist, p1, p2, normal)

    def gradient(self, result: PairResult, rows: NDArray[np.int64] | None = None) -> FloatArray:
        """d d_i / dq = n^T (J_p2 - J_p1) for the pairs ``rows`` (default all), shape (r, n).

        Uses the joint Jacobians of the last :meth:`compute` (world frame,
        ``data.J``).
        """
        idx = np.arange(self.k) if rows is None else np.asarray(rows, dtype=np.int64)
        jac = np.asarray(self.data.J)  # (6, n): [v at the world origin; omega] per column
        jv, jw = jac[:3], jac[3:]
        n = result.normal[idx]
        g2 = (n @ jv + np.cross(result.p2[idx], n) @ jw) * self._mask[self.joint2[idx]]
        g1 = (n @ jv + np.cross(result.p1[idx], n) @ jw) * self._mask[self.joint1[idx]]
        out: FloatArray = g2 - g1
        return out


def point_jacobian(
    robot_model: pin.Model, q: FloatArray, joint: int, point: FloatArray
) -> FloatArray:
    """The LOCAL_WORLD_ALIGNED linear Jacobian (3, n) at q of the body point ``point``
    (world coordinates, m) fixed to ``joint``, through a Pinocchio frame placed at
    that point and ``pin.getFrameJacobian``. Slow (copies the model): for tests."""
    if joint == 0:
        return np.zeros((3, robot_model.nv))
    frame_model = robot_model.copy()
    fdata = frame_model.createData()
    pin.computeJointJacobians(frame_model, fdata, q)
    offset = fdata.oMi[joint].actInv(np.asarray(point, dtype=float))
    fid = frame_model.addFrame(
        pin.Frame("witness", joint, pin.SE3(np.eye(3), offset), pin.FrameType.OP_FRAME)
    )
    fdata = frame_model.createData()
    pin.computeJointJacobians(frame_model, fdata, q)
    pin.updateFramePlacements(frame_model, fdata)
    jac = pin.getFrameJacobian(frame_model, fdata, fid, pin.LOCAL_WORLD_ALIGNED)
    return np.array(jac[:3])


def coal_pair_distance(
    geom: pin.GeometryModel, gdata: pin.GeometryData, a: int, b: int
) -> tuple[float, FloatArray, FloatArray, FloatArray]:
    """coal.distance called directly on geometries a and b at their current placements."""
    objs = geom.geometryObjects
    req = coal.DistanceRequest()
    req.gjk_tolerance = GJK_TOLERANCE
    req.epa_tolerance = EPA_TOLERANCE
    res = coal.DistanceResult()
    ta = coal.Transform3s(gdata.oMg[a].rotation, gdata.oMg[a].translation)
    tb = coal.Transform3s(gdata.oMg[b].rotation, gdata.oMg[b].translation)
    d = coal.distance(objs[a].geometry, ta, objs[b].geometry, tb, req, res)
    return (
        float(d),
        np.array(res.getNearestPoint1()),
        np.array(res.getNearestPoint2()),
        np.array(res.normal),
    )
