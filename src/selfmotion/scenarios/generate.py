"""Seeded random scenarios: start configurations inside the limits and
reachable task trajectories around them.

Scenario i of a benchmark is drawn from its own generator
``np.random.default_rng([seed, i])``, so it does not depend on how many
scenarios are asked for. Families, in turn (i mod 5):

* ``figure8``: a figure-eight x_a = A sin(w t), x_b = B sin(2 w t) in a random
  axis plane around x(q_c) for a random q_c;
* ``line``: a there-and-back straight line (StraightLine) from near x(q_c) in
  a random direction;
* ``toward_limit``: q_c with one joint 2-10 % of its range from a limit and a
  line (2-3 x size long) along that joint's Jacobian column in the direction
  that drives the joint toward the limit (the minimum-norm solution moves it
  there);
* ``near_singular``: q_c the lowest-manipulability of 32 random
  configurations (above 5 % of their median, so J is not singular at t = 0)
  and a line pointing away from the first joint (stretching the arm);
* ``large_error``: a figure-eight as above whose start lies 0.2-0.45 m from
  x(q0) (``large_error_range``), the regime of the paper's Section 5 scenario
  (0.458 m): the initial transient is fast and drives joints hard.

The pose families ``pose_hold`` and ``pose_path``
(selfmotion.scenarios.pose_families: targets that are the FK of in-limit
configurations, the pose task) are not in the default cycle either: ask for
them with ``families=POSE_FAMILIES`` (``selfmotion benchmark --task pose``).

``obstacle`` (selfmotion.bench.obstacle_family) is not in the default cycle: ask
for it with ``families=("obstacle",)`` (``selfmotion benchmark --family
obstacle``); it adds one obstacle near the elbow or wrist path and certifies
each scenario feasible or infeasible.

Every other trajectory starts ``start_error`` (uniform in [0, start_error_max],
m) away from x(q0) in a random direction, so the controller has an initial
error to close. Sizes (m) and periods (s, hence speeds) are uniform in the
settings' ranges. A draw whose trajectory leaves 0.9 x the reach bound
(selfmotion.scenarios.reach) is redrawn, up to 50 times.

That bound only tests the outer reach. With ``limit_reach_check`` (off by
default, so the benchmark's scenarios do not change) a draw is also redrawn
when some x_d(t) at ``limit_reach_samples`` instants in [0, t_final] is at
least ``limit_reach_tolerance`` (m) from every configuration inside the
joint limits shrunk by ``limit_reach_margin`` (rad): the multi-start static
bound of selfmotion.feasibility.static_bound, which needs casadi. This
catches targets in the hole a joint limit leaves (the WAM's elbow limit
q4 <= 3.1 rad leaves one around the shoulder).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.families import FAMILIES, KNOWN_FAMILIES, OBSTACLE, POSE_FAMILIES
from selfmotion.scenarios.line import StraightLine
from selfmotion.scenarios.paper import Scenario
from selfmotion.scenarios.pose_families import draw_pose
from selfmotion.scenarios.reach import check_reachable, reach_bound
from selfmotion.scenarios.trajectory import Lissajous, Trajectory
from selfmotion.subtasks.manipulability import manipulability
from selfmotion.tasks.pose import PoseTask

__all__ = [
    "FAMILIES",
    "KNOWN_FAMILIES",
    "OBSTACLE",
    "POSE_FAMILIES",
    "GeneratorSettings",
    "ObstacleSettings",
    "generate_scenario",
    "generate_scenarios",
]


@dataclass(frozen=True)
class ObstacleSettings:
    """How the obstacle family is drawn (module docstring).

    clearance: target clearance of the reference path (m); reference: the
    registered method of the reference run; plain: the method whose path the
    obstacle is pushed toward; tolerance: the benchmark's
    final-error tolerance (m), used by the reference run and the infeasibility
    certificate; infeasible_every: one scenario in this many is infeasible;
    extra_range: how much larger than needed the swallowing sphere is (m);
    stride: steps between the samples the bisection uses.
    """

    clearance: tuple[float, float] = (0.01, 0.06)
    reference: str = "gradient_projection"
    plain: str = "qp"
    tolerance: float = 0.01
    infeasible_every: int = 14
    extra_range: tuple[float, float] = (0.03, 0.08)
    sphere_radius: tuple[float, float] = (0.03, 0.08)
    box_edge: tuple[float, float] = (0.04, 0.15)
    capsule_radius: tuple[float, float] = (0.02, 0.05)
    capsule_length: tuple[float, float] = (0.1, 0.3)
    stride: int = 10

    def __post_init__(self) -> None:
        for lo_hi, what in (
            (self.clearance, "clearance"),
            (self.extra_range, "extra_range"),
            (self.sphere_radius, "sphere_radius"),
            (self.box_edge, "box_edge"),
            (self.capsule_radius, "capsule_radius"),
            (self.capsule_length, "capsule_length"),
        ):
            if not 0.0 < lo_hi[0] <= lo_hi[1]:
                raise SelfmotionError(f"{what} range must satisfy 0 < low <= high, got {lo_hi}")
        if self.infeasible_every < 2:
            raise SelfmotionError("infeasible_every must be >= 2")
        if self.stride < 1:
            raise SelfmotionError("stride must be >= 1")
        if not self.tolerance > 0.0:
            raise SelfmotionError("tolerance must be > 0 m")


# Draws per scenario before giving up. A near_singular draw (q_c near full stretch,
# a radial line outward) passes the reach check rarely: WAM seed 101, scenarios 158
# and 163, first pass at the 60th and 59th draw, so 50 failed a whole 200-scenario
# benchmark. The draws are one rng stream, so every scenario that passed within 50
# draws before is the same scenario now.
_MAX_TRIES = 500
_REACH_MARGIN = 0.9


@dataclass(frozen=True)
class GeneratorSettings:
    """Ranges the scenarios are drawn from.

    t_final, dt: horizon and control period (s); size: figure-eight amplitude
    or line length range (m); period: trajectory period range (s);
    start_error_max: largest initial task error (m) except for the
    ``large_error`` family, whose start error is drawn from large_error_range
    (m); inner: fraction of each joint range q_c is drawn from (centred).
    """

    t_final: float = 4.0
    dt: float = 1e-3
    size: tuple[float, float] = (0.03, 0.15)
    period: tuple[float, float] = (3.0, 12.0)
    start_error_max: float = 0.05
    large_error_range: tuple[float, float] = (0.2, 0.45)
    inner: float = 0.8
    families: tuple[str, ...] = FAMILIES
    limit_reach_check: bool = False
    limit_reach_samples: int = 9
    limit_reach_tolerance: float = 0.01
    limit_reach_margin: float = 1e-3
    obstacle: ObstacleSettings = field(default_factory=ObstacleSettings)

    def __post_init__(self) -> None:
        check_positive(self.t_final, "t_final")
        check_positive(self.dt, "dt")
        for lo_hi, what in (
            (self.size, "size"),
            (self.period, "period"),
            (self.large_error_range, "large_error_range"),
        ):
            if not 0.0 < lo_hi[0] <= lo_hi[1]:
                raise SelfmotionError(f"{what} range must satisfy 0 < low <= high, got {lo_hi}")
        if self.start_error_max < 0.0:
            raise SelfmotionError("start_error_max must be >= 0")
        if not 0.0 < self.inner <= 1.0:
            raise SelfmotionError("inner must be in (0, 1]")
        if self.limit_reach_samples < 1:
            raise SelfmotionError("limit_reach_samples must be >= 1")
        check_positive(self.limit_reach_tolerance, "limit_reach_tolerance")
        if not np.isfinite(self.limit_reach_margin) or self.limit_reach_margin < 0.0:
            raise SelfmotionError("limit_reach_margin must be a finite number >= 0")
        unknown = [f for f in self.families if f not in KNOWN_FAMILIES]
        if unknown or not self.families:
            raise SelfmotionError(f"unknown scenario families {unknown}; known: {KNOWN_FAMILIES}")


def _unit(rng: np.random.Generator) -> FloatArray:
    v = rng.normal(size=3)
    u: FloatArray = v / np.linalg.norm(v)
    return u


def _inner_configuration(robot: RobotModel, rng: np.random.Generator, inner: float) -> FloatArray:
    mid = 0.5 * (robot.lower + robot.upper)
    half = 0.5 * inner * (robot.upper - robot.lower)
    q: FloatArray = mid + half * rng.uniform(-1.0, 1.0, robot.n)
    return q


def _triple(v: FloatArray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _line(x0: FloatArray, direction: FloatArray, length: float, period: float) -> StraightLine:
    end = x0 + length * direction
    return StraightLine(start=_triple(x0), end=_triple(end), period=period)


def _draw(
    robot: RobotModel, family: str, rng: np.random.Generator, s: GeneratorSettings
) -> tuple[FloatArray, Trajectory]:
    size = float(rng.uniform(*s.size))
    period = float(rng.uniform(*s.period))
    if family == "large_error":
        offset = float(rng.uniform(*s.large_error_range)) * _unit(rng)
    else:
        offset = float(rng.uniform(0.0, s.start_error_max)) * _unit(rng)
    if family == "near_singular":
        cands = np.array([_inner_configuration(robot, rng, s.inner) for _ in range(32)])
        w = np.array([manipulability(robot.kinematics(q).jacobian) for q in cands])
        ok = w > 0.05 * np.median(w)
        q0 = cands[ok][int(np.argmin(w[ok]))]
    else:
        q0 = _inner_configuration(robot, rng, s.inner)
    kin = robot.kinematics(q0)
    x0 = kin.x + offset
    if family in ("figure8", "large_error"):
        a, b = rng.choice(3, size=2, replace=False)
        amp = np.zeros(3)
        omega = np.zeros(3)
        amp[a], amp[b] = size, size * float(rng.uniform(0.5, 1.0))
        omega[a] = 2.0 * np.pi / period
        omega[b] = 2.0 * omega[a]
        traj: Trajectory = Lissajous(
            centre=_triple(x0),
            amplitude=_triple(amp),
            omega=_triple(omega),
        )
    elif family == "line":
        traj = _line(x0, _unit(rng), size, period)
    elif family == "toward_limit":
        i = int(rng.integers(robot.n))
        span = robot.upper[i] - robot.lower[i]
        frac = float(rng.uniform(0.02, 0.10))
        to_lower = bool(rng.integers(2))
        q0[i] = robot.lower[i] + frac * span if to_lower else robot.upper[i] - frac * span
        kin = robot.kinematics(q0)
        x0 = kin.x + offset
        col = kin.jacobian[:, i] * (-1.0 if to_lower else 1.0)
        norm = float(np.linalg.norm(col))
        direction = col / norm if norm > 1e-9 else _unit(rng)
        traj = _line(x0, direction, float(rng.uniform(2.0, 3.0)) * size, period)
    elif family == "near_singular":
        base, _ = reach_bound(robot)
        radial = kin.x - base
        direction = radial / max(float(np.linalg.norm(radial)), 1e-9)
        traj = _line(x0, direction, size, period)
    else:  # pragma: no cover - families are validated
        raise SelfmotionError(f"unknown family {family!r}")
    return q0, traj


def _reachable_within_limits(
    robot: RobotModel, traj: Trajectory, q0: FloatArray, s: GeneratorSettings
) -> bool:
    """True if every sampled x_d(t) is within limit_reach_tolerance of a configuration
    inside the (margin-shrunk) joint limits (see the module docstring)."""
    from selfmotion.feasibility.static_bound import unreachable_targets

    times = np.linspace(0.0, s.t_final, s.limit_reach_samples)
    targets = np.array([traj(float(t))[0] for t in times])
    bad = unreachable_targets(
        robot, targets, q0, margin=s.limit_reach_margin, tolerance=s.limit_reach_tolerance
    )
    return not bad


def generate_scenario(
    robot: RobotModel, seed: int, index: int, settings: GeneratorSettings | None = None
) -> Scenario:
    """Scenario ``index`` of the seeded family cycle (see the module docstring)."""
    s = settings or GeneratorSettings()
    family = s.families[index % len(s.families)]
    if family == OBSTACLE:
        # Drawing one runs two controllers to place the obstacle, which this layer
        # cannot: the benchmark's scenario source does it.
        raise SelfmotionError(
            "the obstacle family is drawn by selfmotion.bench.scenarios.benchmark_scenario"
        )
    rng = np.random.default_rng([seed, index])
    if family in POSE_FAMILIES:
        q_c = _inner_configuration(robot, rng, s.inner)
        q0, pose = draw_pose(robot, family, rng, q_c, float(rng.uniform(*s.period)), s.inner)
        return Scenario(
            name=f"{robot.name}-{index:04d}-{family}",
            robot=robot,
            trajectory=pose,
            q0=q0,
            qd0=np.zeros(robot.n),
            t_final=s.t_final,
            dt=s.dt,
            task=PoseTask("pose"),
        ).validated()
    for _ in range(_MAX_TRIES):
        q0, traj = _draw(robot, family, rng, s)
        try:
            check_reachable(robot, traj, s.t_final, margin=_REACH_MARGIN)
        except SelfmotionError:
            continue
        if s.limit_reach_check and not _reachable_within_limits(robot, traj, q0, s):
            continue
        return Scenario(
            name=f"{robot.name}-{index:04d}-{family}",
            robot=robot,
            trajectory=traj,
            q0=q0,
            qd0=np.zeros(robot.n),
            t_final=s.t_final,
            dt=s.dt,
        ).validated()
    raise SelfmotionError(
        f"could not draw a reachable {family} scenario for {robot.name} in {_MAX_TRIES} tries"
    )


def generate_scenarios(
    robot: RobotModel, count: int, seed: int, settings: GeneratorSettings | None = None
) -> list[Scenario]:
    """Scenarios 0..count-1 for ``seed``."""
    if count < 1:
        raise SelfmotionError(f"need at least one scenario, got {count}")
    return [generate_scenario(robot, seed, i, settings) for i in range(count)]
