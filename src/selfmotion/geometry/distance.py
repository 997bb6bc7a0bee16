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
from numba import njit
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
    """Distances at one configuration for k pairs, witness data for r of them.

    distance (k,) m (negative in penetration), every pair; rows (r,): the
    pairs whose witness data follow; p1, p2 (r, 3) witness points (world, m);
    normal (r, 3) unit, from object 1 to object 2.
    """

    distance: FloatArray
    rows: NDArray[np.int64]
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
        self._results: list[coal.DistanceResult] = []
        self._dist = np.zeros(self.k)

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

    def distances(self, q: FloatArray) -> FloatArray:
        """d of every pair at q, shape (k,), m (one pass of ``pin.computeJointJacobians``,
        ``pin.updateGeometryPlacements`` and ``pin.computeDistances``); the coal
        results are kept for :meth:`witnesses` and the Jacobians for :meth:`gradient`."""
        model, data = self.robot.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateGeometryPlacements(model, data, self.geom, self.gdata)
        pin.computeDistances(self.geom, self.gdata)
        self._results = list(self.gdata.distanceResults)
        dist = np.array([res.min_distance for res in self._results])
        self._dist = dist
        return dist

    def witnesses(self, rows: NDArray[np.int64] | None = None) -> PairResult:
        """Witness points and normals of the pairs ``rows`` (default all) from the
        last :meth:`distances` call. Reading them from coal costs about 0.7 us per
        pair, so callers that need only some pairs ask for those."""
        idx = np.arange(self.k) if rows is None else np.asarray(rows, dtype=np.int64)
        r = idx.size
        p1 = np.empty((r, 3))
        p2 = np.empty((r, 3))
        normal = np.empty((r, 3))
        results = self._results
        for j, i in enumerate(idx.tolist()):
            res = results[i]
            p1[j] = res.getNearestPoint1()
            p2[j] = res.getNearestPoint2()
            normal[j] = res.normal
        return PairResult(self._dist, idx, p1, p2, normal)

    def compute(self, q: FloatArray, rows: NDArray[np.int64] | None = None) -> PairResult:
        """:meth:`distances` at q, then :meth:`witnesses` of ``rows`` (default all)."""
        self.distances(q)
        return self.witnesses(rows)

    def gradient(self, result: PairResult) -> FloatArray:
        """d d_i / dq = n^T (J_p2 - J_p1) for the pairs ``result.rows``, shape (r, n).

        Uses the world-frame joint Jacobians ``data.J`` of the last
        :meth:`distances` call (module docstring).
        """
        out = np.empty((result.rows.size, self.robot.n))
        _gradient_kernel(
            np.asarray(self.data.J),
            result.normal,
            result.p1,
            result.p2,
            self.joint1[result.rows],
            self.joint2[result.rows],
            self._mask,
            out,
        )
        return out


@njit(cache=True)
def _gradient_kernel(
    jac: np.ndarray,
    normal: np.ndarray,
    p1: np.ndarray,
    p2: np.ndarray,
    joint1: np.ndarray,
    joint2: np.ndarray,
    mask: np.ndarray,
    out: np.ndarray,
) -> None:
    """out[r, c] = sum over the two bodies of +-mask (n . Jv_c + (p x n) . Jw_c)."""
    for r in range(out.shape[0]):
        nx, ny, nz = normal[r, 0], normal[r, 1], normal[r, 2]
        # p x n for both witness points
        a1 = p1[r, 1] * nz - p1[r, 2] * ny
        b1 = p1[r, 2] * nx - p1[r, 0] * nz
        c1 = p1[r, 0] * ny - p1[r, 1] * nx
        a2 = p2[r, 1] * nz - p2[r, 2] * ny
        b2 = p2[r, 2] * nx - p2[r, 0] * nz
        c2 = p2[r, 0] * ny - p2[r, 1] * nx
        j1, j2 = joint1[r], joint2[r]
        for c in range(out.shape[1]):
            lin = nx * jac[0, c] + ny * jac[1, c] + nz * jac[2, c]
            g2 = lin + a2 * jac[3, c] + b2 * jac[4, c] + c2 * jac[5, c]
            g1 = lin + a1 * jac[3, c] + b1 * jac[4, c] + c1 * jac[5, c]
            out[r, c] = mask[j2, c] * g2 - mask[j1, c] * g1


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
