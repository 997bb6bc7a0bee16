"""The ``obstacle`` benchmark family: a task and one fixed obstacle near the
elbow or wrist path, feasible without touching it by construction, or (one
scenario in ``infeasible_every``) certified infeasible.

Scenario i is drawn from ``np.random.default_rng([seed, i])`` like the other
families (selfmotion.scenarios.generate), so it does not depend on how many
scenarios are asked for.

**Feasible scenarios** (docs/obstacles.md, section 8):

1. A task is drawn as in the ``figure8`` or ``line`` family (alternating with
   i), q0 inside the limits, a start error, the reach check.
2. A *reference run* of registered method ``reference`` (default ``qp``, the
   pink/mink QP with hard position and velocity limits) is made on the task
   **without** an obstacle, kinematic plant, the scenario's dt and t_final.
   It must succeed by the benchmark's rule (completed, every q inside its
   limits, every beta_i > 0, final |e| < ``tolerance``); otherwise the task is
   redrawn (up to 50 times).
3. A body geometry of the elbow (joint ceil(n/2)) or the wrist (joint n - 1)
   is picked, and an instant t_k in the middle 60 % of the run; the obstacle
   (sphere, box or capsule, random size and orientation) is centred at that
   geometry's centre at t_k moved by s along a random direction u
   perpendicular to the geometry's velocity there. s is found by bisection so
   that the clearance of the whole reference path,

       c(s) = min over logged steps k and moving arm geometries g of d(g(q_k), obstacle),

   equals a target clearance drawn from ``clearance`` (m); the bisection runs
   on every ``stride``-th step and the result is then re-measured on every
   logged step (``ObstacleCertificate.clearance``, required > 0.5 x the target).

The reference run is then a contact-free, limit-respecting, velocity-bounded
solution of the scenario *with* its obstacle: the scenario is feasible by
construction (in the kinematic sense of the joint-limit oracle; a dynamic run
lags its reference, which the benchmark scores). Between two logged steps
(1 ms) an arm point moves by at most |J_p| qd_max dt, under 4 mm on both arms.

**Infeasible scenarios** (i % infeasible_every == infeasible_every - 1): the
obstacle is a sphere centred on the final target x_d(t_final) with radius

    R = tolerance + delta + extra,  extra ~ U(extra_range) m,

where delta >= 0 is the distance from the end-effector point to the nearest
collision geometry of the end-effector's body (0 when the point is inside one,
as on the WAM and the Panda). A run that ends with |e| < tolerance has a point
of that geometry within tolerance + delta < R of the centre, i.e. inside the
sphere: it is in contact at t_final, so no run can succeed (certified
infeasible).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from selfmotion.control.build import build_controller
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.geometry.collision import CollisionModel, collision_model
from selfmotion.geometry.scene import Obstacle, Scene
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.generate import OBSTACLE, GeneratorSettings, ObstacleSettings, _draw
from selfmotion.scenarios.paper import Scenario
from selfmotion.scenarios.reach import check_reachable

__all__ = [
    "ObstacleCase",
    "ObstacleCertificate",
    "PathGeometry",
    "ee_point_gap",
    "generate_obstacle_case",
    "is_infeasible_index",
]

_MAX_TRIES = 50
_REACH_MARGIN = 0.9
_KINDS = ("sphere", "box", "capsule")




@dataclass(frozen=True)
class ObstacleCertificate:
    """Why a scenario of the family is feasible or not.

    feasible: by construction (reference run) or certified infeasible;
    clearance: the reference path's clearance to the obstacle (m; NaN when
    infeasible); body: the body the obstacle was placed near ("" when
    infeasible); kind: the obstacle's kind; reference_final_error: the
    reference run's final |e| (m); plain_clearance: the plain QP path's
    clearance on the bisection's samples (m; < 0: the obstacle is on that
    path, a trap for methods that ignore it); radius_margin: for infeasible
    ones, R - (tolerance + delta) (m), else NaN.
    """

    feasible: bool
    clearance: float
    body: str
    kind: str
    reference_final_error: float
    plain_clearance: float
    radius_margin: float

    @property
    def verdict(self) -> str:
        return "feasible" if self.feasible else "infeasible"


@dataclass(frozen=True)
class ObstacleCase:
    """A scenario of the family with its certificate."""

    scenario: Scenario
    certificate: ObstacleCertificate


def is_infeasible_index(index: int, settings: ObstacleSettings | None = None) -> bool:
    """Whether scenario ``index`` is one of the certified-infeasible ones."""
    s = settings or ObstacleSettings()
    return index % s.infeasible_every == s.infeasible_every - 1


def _transform(m: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(np.array(m.rotation), np.array(m.translation))


class PathGeometry:
    """World placements of an arm's moving collision geometries along a joint path,
    and their distances to a candidate obstacle (coal, signed)."""

    def __init__(self, collision: CollisionModel, qs: FloatArray) -> None:
        robot = collision.robot
        geom = collision.geometry
        data = robot.model.createData()
        gdata = pin.GeometryData(geom)
        self.moving = [g for g in range(len(geom.geometryObjects)) if collision.joint_of(g) > 0]
        self.shapes = [geom.geometryObjects[g].geometry for g in self.moving]
        self.placements: list[list[coal.Transform3s]] = []
        self.centres = np.empty((len(qs), len(self.moving), 3))
        for k, q in enumerate(qs):
            pin.updateGeometryPlacements(robot.model, data, geom, gdata, np.asarray(q))
            row = []
            for j, g in enumerate(self.moving):
                row.append(_transform(gdata.oMg[g]))
                self.centres[k, j] = gdata.oMg[g].translation
            self.placements.append(row)
        self._req = coal.DistanceRequest()
        self._req.gjk_tolerance = 1e-8
        self._req.epa_tolerance = 1e-8

    def clearance(self, obstacle: Obstacle, steps: range | None = None) -> float:
        """min over ``steps`` (default all) and moving geometries of d(geometry, obstacle), m."""
        shape = obstacle.geometry()
        tf = _transform(obstacle.placement())
        best = math.inf
        for k in steps if steps is not None else range(len(self.placements)):
            for j, sh in enumerate(self.shapes):
                res = coal.DistanceResult()
                d = coal.distance(sh, self.placements[k][j], shape, tf, self._req, res)
                best = min(best, float(d))
        return best


def _random_rpy(rng: np.random.Generator) -> tuple[float, float, float]:
    r = rng.uniform(-np.pi, np.pi, 3)
    return (float(r[0]), float(r[1]) / 2.0, float(r[2]))


def _obstacle(
    kind: str, centre: FloatArray, size: tuple[float, ...], rpy: tuple[float, float, float]
) -> Obstacle:
    pos = (float(centre[0]), float(centre[1]), float(centre[2]))
    if kind == "sphere":
        return Obstacle.sphere(pos, size[0], name="obstacle")
    if kind == "box":
        return Obstacle.box(pos, (size[0], size[1], size[2]), rpy=rpy, name="obstacle")
    return Obstacle.capsule(pos, size[0], size[1], rpy=rpy, name="obstacle")


def _draw_size(kind: str, rng: np.random.Generator, s: ObstacleSettings) -> tuple[float, ...]:
    if kind == "sphere":
        return (float(rng.uniform(*s.sphere_radius)),)
    if kind == "box":
        return tuple(float(v) for v in rng.uniform(*s.box_edge, 3))
    return (float(rng.uniform(*s.capsule_radius)), float(rng.uniform(*s.capsule_length)))


def _perpendicular(v: FloatArray, rng: np.random.Generator) -> FloatArray:
    """A random unit vector perpendicular to v (any direction if v ~ 0)."""
    u = rng.normal(size=3)
    nv = float(np.linalg.norm(v))
    if nv > 1e-9:
        z = v / nv
        u = u - (u @ z) * z
    out: FloatArray = u / np.linalg.norm(u)
    return out


def ee_point_gap(collision: CollisionModel, q: FloatArray) -> float:
    """delta: distance (m, >= 0) from the end-effector point to the nearest collision
    geometry of the end-effector's body (0 when the point is inside one). It is a
    constant of the body, so any q gives it."""
    robot = collision.robot
    model = robot.model
    fid = model.getFrameId(robot.ee_frame)
    joint = int(model.frames[fid].parentJoint)
    data = model.createData()
    geom = collision.geometry
    gdata = pin.GeometryData(geom)
    pin.framesForwardKinematics(model, data, np.asarray(q))
    pin.updateGeometryPlacements(model, data, geom, gdata, np.asarray(q))
    p = np.array(data.oMf[fid].translation)
    point = coal.Sphere(1e-9)
    tp = coal.Transform3s(np.eye(3), p)
    req = coal.DistanceRequest()
    best = math.inf
    for g, obj in enumerate(geom.geometryObjects):
        if int(obj.parentJoint) != joint:
            continue
        res = coal.DistanceResult()
        best = min(best, float(coal.distance(obj.geometry, _transform(gdata.oMg[g]), point, tp,
                                             req, res)))
    if not math.isfinite(best):
        raise SelfmotionError(f"the end-effector body of {robot.name!r} has no collision geometry")
    return max(0.0, best)


def _run(scenario: Scenario, method: str, tolerance: float):  # type: ignore[no-untyped-def]
    """A kinematic run (no obstacle) of registered method ``method`` and its score."""
    from selfmotion.bench.metrics import score_run
    from selfmotion.sim.loop import simulate_scenario
    from selfmotion.sim.plant import KinematicPlant
    from selfmotion.sim.safety import SafetyMonitor

    robot = scenario.robot
    ctrl = build_controller(scenario, method)
    result = simulate_scenario(
        scenario, ctrl, KinematicPlant(robot.n), SafetyMonitor(robot.lower, robot.upper),
        "kinematic", engine="auto",
    )
    m = score_run(result, robot.lower, robot.upper, scenario=scenario.name, family=OBSTACLE,
                  controller=method, mode="kinematic", tolerance=tolerance)
    return result, m


def _place(
    collision: CollisionModel,
    ref: PathGeometry,
    plain: PathGeometry,
    rng: np.random.Generator,
    s: ObstacleSettings,
) -> tuple[Obstacle, str, float, float] | None:
    """An obstacle at the drawn clearance from the reference path, on the side of
    the plain path (module docstring), or None: (obstacle, body, reference
    clearance, plain clearance)."""
    robot = collision.robot
    n = robot.n
    joints = ((n + 1) // 2, n - 1)
    joint = joints[int(rng.integers(2))]
    cands = [j for j, g in enumerate(ref.moving) if collision.joint_of(g) == joint]
    if not cands:
        cands = list(range(len(ref.moving)))
    j = cands[int(rng.integers(len(cands)))]
    body = collision.links[ref.moving[j]]
    steps = min(len(ref.placements), len(plain.placements))
    lo_k, hi_k = int(0.2 * steps), max(int(0.9 * steps), int(0.2 * steps) + 1)
    gap = np.linalg.norm(plain.centres[lo_k:hi_k, j] - ref.centres[lo_k:hi_k, j], axis=1)
    k = lo_k + int(np.argmax(gap))
    sep = float(gap[k - lo_k])
    if sep > 1e-3:
        u = (plain.centres[k, j] - ref.centres[k, j]) / sep
    else:
        k0, k1 = max(k - 1, 0), min(k + 1, steps - 1)
        u = _perpendicular(ref.centres[k1, j] - ref.centres[k0, j], rng)
    centre = ref.centres[k, j]
    kind = _KINDS[int(rng.integers(len(_KINDS)))]
    size = _draw_size(kind, rng, s)
    rpy = _random_rpy(rng)
    target = float(rng.uniform(*s.clearance))
    coarse = range(0, len(ref.placements), s.stride)

    def clear(dist: float) -> float:
        return ref.clearance(_obstacle(kind, centre + dist * u, size, rpy), coarse)

    lo, hi = 0.0, 0.8
    if clear(lo) >= target or clear(hi) <= target:
        return None
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if clear(mid) < target:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-5:
            break
    obs = _obstacle(kind, centre + hi * u, size, rpy)
    full = ref.clearance(obs)
    if full < 0.5 * target:
        return None
    return obs, body, full, plain.clearance(obs, coarse)


def generate_obstacle_case(
    robot: RobotModel,
    seed: int,
    index: int,
    t_final: float = 4.0,
    dt: float = 1e-3,
    settings: ObstacleSettings | None = None,
    collision: CollisionModel | None = None,
) -> ObstacleCase:
    """Scenario ``index`` of the obstacle family for ``seed`` (module docstring)."""


    s = settings or ObstacleSettings()
    gen = GeneratorSettings(t_final=t_final, dt=dt)
    cm = collision if collision is not None else collision_model(robot)
    rng = np.random.default_rng([seed, index])
    infeasible = is_infeasible_index(index, s)
    base_family = ("figure8", "line")[index % 2]
    name = f"{robot.name}-{index:04d}-{OBSTACLE}"
    for _ in range(_MAX_TRIES):
        q0, traj = _draw(robot, base_family, rng, gen)
        try:
            check_reachable(robot, traj, t_final, margin=_REACH_MARGIN)
        except SelfmotionError:
            continue
        plain = Scenario(name=name, robot=robot, trajectory=traj, q0=q0, qd0=np.zeros(robot.n),
                         t_final=t_final, dt=dt).validated()
        if infeasible:
            delta = ee_point_gap(cm, q0)
            extra = float(rng.uniform(*s.extra_range))
            x_end = np.asarray(traj(t_final)[0], dtype=float)
            ball = Obstacle.sphere(
                (float(x_end[0]), float(x_end[1]), float(x_end[2])),
                s.tolerance + delta + extra, name="obstacle",
            )
            nan = float("nan")
            cert = ObstacleCertificate(False, nan, "", "sphere", nan, nan, extra)
            return ObstacleCase(plain.with_(scene=Scene([ball])), cert)
        result, m = _run(plain, s.reference, s.tolerance)
        if not m.success:
            continue
        other, _ = _run(plain, s.plain, s.tolerance)
        path = PathGeometry(cm, result.log.q)
        plain_path = PathGeometry(cm, other.log.q)
        placed = None
        for _ in range(4):
            placed = _place(cm, path, plain_path, rng, s)
            if placed is not None:
                break
        if placed is None:
            continue
        obs, body, clearance, plain_clearance = placed
        cert = ObstacleCertificate(
            True, clearance, body, obs.kind, m.final_error, plain_clearance, float("nan")
        )
        return ObstacleCase(plain.with_(scene=Scene([obs])), cert)
    raise SelfmotionError(
        f"could not draw a feasible obstacle scenario {index} for {robot.name} in {_MAX_TRIES} "
        "tries"
    )
