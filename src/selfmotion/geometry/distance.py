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

Two backends compute d, p1, p2, n (docs/obstacles.md section 1):

* ``"kernel"`` (whenever every pair has a sphere or capsule on one side and a
  sphere, capsule, box or cylinder on the other: the WAM and any scene): the
  allocation-free numba kernels of :mod:`selfmotion.geometry.primitives`,
  :mod:`~selfmotion.geometry.pairs` and :mod:`~selfmotion.geometry.block`, the
  same ones the compiled loop runs; coal is their test reference.
* ``"coal"`` (meshes and convex hulls, e.g. the Panda's URDF geometry, or a
  pair of two boxes/cylinders): ``pin.computeDistances``; such a model runs on
  the Python loop only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray
from selfmotion.geometry import block as gb
from selfmotion.geometry import pairs as gp
from selfmotion.geometry.collision import CollisionModel
from selfmotion.geometry.scene import Scene

__all__ = [
    "EPA_TOLERANCE",
    "GJK_TOLERANCE",
    "PairDistances",
    "PairResult",
    "coal_pair_distance",
    "point_jacobian",
    "shape_row",
    "shape_table",
]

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
    model; :meth:`obstacle_index` gives an obstacle's index. ``backend``: "auto"
    (the kernels when they handle every pair, else coal) or "coal".
    """

    def __init__(
        self,
        collision: CollisionModel,
        scene: Scene | None,
        pairs: Sequence[tuple[int, int]],
        backend: str = "auto",
    ) -> None:
        if backend not in ("auto", "coal"):
            raise SelfmotionError(f"backend must be 'auto' or 'coal', got {backend!r}")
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
        self.table, self.kernel_reason = shape_table(geom, self.pairs)
        if backend == "coal":  # coal even for primitives (benchmarks, cross-checks)
            self.table, self.kernel_reason = None, "backend='coal' was asked for"
        self.backend = "kernel" if self.table is not None else "coal"
        self.nj = int(model.njoints)
        self._frames = np.zeros(gb.FRAME_STRIDE * self.nj)
        self._frames[0:9] = np.eye(3).ravel()
        self._jac6 = np.zeros(6 * n)
        self._pair_block: np.ndarray | None = None
        self._ws = np.zeros(0)
        self._res = np.zeros((self.k, gp.PAIR_STRIDE))
        if self.table is not None:
            self._pair_block = self.pack_block(np.arange(self.k + 1), 0.0, 1.0)
            self._ws = np.zeros(gb.block_scratch_size(len(geom.geometryObjects), self.k, self.k))

    def pack_block(self, starts: NDArray[np.int64], d_safe: float, scale: float) -> np.ndarray:
        """The flat distance block (geometry.block, ``distance_block_into``) of these
        pairs, grouped into contiguous runs ``starts`` (g + 1 entries), with
        beta_g = (d_g - d_safe) / scale. Raises if the backend is coal."""
        if self.table is None:
            raise SelfmotionError(f"no distance kernel for this geometry: {self.kernel_reason}")
        ng, nk, nbg = self.table.shape[0], self.k, int(len(starts) - 1)
        n = self.robot.n
        header = np.zeros(gb.BLOCK_HEADER)
        header[gb.B_G], header[gb.B_K], header[gb.B_B] = ng, nk, nbg
        header[gb.B_NJ], header[gb.B_N] = self.nj, n
        header[gb.B_D_SAFE], header[gb.B_SCALE] = d_safe, scale
        blk = np.concatenate(
            [
                header,
                self.table.ravel(),
                np.asarray(self.pairs, dtype=float).reshape(-1),
                np.asarray(starts, dtype=float),
                self._mask.ravel(),
            ]
        )
        assert blk.size == gb.block_size(ng, nk, nbg, self.nj, n)
        return blk

    def frames(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(joint frames, joint Jacobian columns) at q in the kernels' flat layout, from
        Pinocchio (``computeJointJacobians``: oMi and the world-frame data.J)."""
        model, data = self.robot.model, self.data
        pin.computeJointJacobians(model, data, q)
        fr = self._frames
        for j in range(1, self.nj):
            m = data.oMi[j]
            o = gb.FRAME_STRIDE * j
            fr[o : o + 9] = m.rotation.reshape(-1)
            fr[o + 9 : o + 12] = m.translation
        self._jac6[:] = np.asarray(data.J).reshape(-1)
        return fr, self._jac6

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
        if self._pair_block is not None:
            frames, _ = self.frames(q)
            gb.pair_distances_into(self._pair_block, 0, frames, 0, self._ws, 0)
            o = gp.WORLD_STRIDE * self.table.shape[0]  # type: ignore[union-attr]
            self._res = self._ws[o : o + gp.PAIR_STRIDE * self.k].reshape(self.k, gp.PAIR_STRIDE)
            self._dist = self._res[:, 0].copy()
            return self._dist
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
        if self._pair_block is not None:
            res = self._res[idx]
            return PairResult(self._dist, idx, res[:, 1:4], res[:, 4:7], res[:, 7:10])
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
        res = np.empty((result.rows.size, gp.PAIR_STRIDE))
        res[:, 0] = result.distance[result.rows]
        res[:, 1:4], res[:, 4:7], res[:, 7:10] = result.p1, result.p2, result.normal
        _gradient_rows(
            np.ascontiguousarray(self.data.J).reshape(-1),
            res.reshape(-1),
            self.joint1[result.rows],
            self.joint2[result.rows],
            self._mask.reshape(-1),
            out,
        )
        return out


@njit(cache=True, error_model="numpy")
def _gradient_rows(
    jac6: np.ndarray,
    res: np.ndarray,
    joint1: np.ndarray,
    joint2: np.ndarray,
    mask: np.ndarray,
    out: np.ndarray,
) -> None:
    """out[r] = n^T (J_p2 - J_p1) of pair result r (geometry.block.pair_gradient_row)."""
    n = out.shape[1]
    for r in range(out.shape[0]):
        gb.pair_gradient_row(
            jac6, 0, n, mask, 0, joint1[r], joint2[r], res, gp.PAIR_STRIDE * r, 1.0, out, r
        )


def shape_row(obj: pin.GeometryObject) -> FloatArray | None:
    """The kernels' table row [kind, joint, R, t, s0, s1, s2] of a geometry, or None
    for a shape they do not handle (meshes, convex hulls, other coal shapes)."""
    g = obj.geometry
    sizes: tuple[float, float, float]
    if isinstance(g, coal.Sphere):
        kind, sizes = gp.KIND_SWEPT, (g.radius, 0.0, 0.0)
    elif isinstance(g, coal.Capsule):
        kind, sizes = gp.KIND_SWEPT, (g.radius, g.halfLength, 0.0)
    elif isinstance(g, coal.Box):
        h = [float(v) for v in g.halfSide]
        kind, sizes = gp.KIND_BOX, (h[0], h[1], h[2])
    elif isinstance(g, coal.Cylinder):
        kind, sizes = gp.KIND_CYLINDER, (g.radius, g.halfLength, 0.0)
    else:
        return None
    m = obj.placement
    return np.concatenate(
        [[float(kind), float(obj.parentJoint)], m.rotation.reshape(-1), m.translation, sizes]
    )


def shape_table(
    geom: pin.GeometryModel, pairs: Sequence[tuple[int, int]]
) -> tuple[FloatArray | None, str | None]:
    """(table, None) if the kernels handle every pair, else (None, why not)."""
    objs = geom.geometryObjects
    rows = [shape_row(o) for o in objs]
    for a, b in pairs:
        for g in (a, b):
            if rows[g] is None:
                return None, (
                    f"geometry {objs[g].name!r} is a {type(objs[g].geometry).__name__} "
                    "(the distance kernels take spheres, capsules, boxes and cylinders)"
                )
        ka, kb = int(rows[a][0]), int(rows[b][0])  # type: ignore[index]
        if ka != gp.KIND_SWEPT and kb != gp.KIND_SWEPT:
            return None, (
                f"the pair ({objs[a].name!r}, {objs[b].name!r}) has no sphere or capsule "
                "(the distance kernels need one on a side)"
            )
    table = np.zeros((len(objs), gb.TABLE_STRIDE))
    for g, r in enumerate(rows):
        if r is not None:
            table[g] = r
    return table, None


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
