"""A rigorous lower bound on min_{q in B} |x(q) - x*| by branch and bound on a radius.

Let s be a point that the first k joint axes all pass through (the
intersection of axes 1 and 2 when they meet, e.g. a spherical shoulder, else
the origin of joint 1, k = 1). Rotations about lines through s keep s fixed,
so the radius rho(q) = |x(q) - s| does not depend on q_1..q_k, and for
r* = |x* - s| the triangle inequality gives, for every q,

    |x(q) - x*| >= |rho(q) - r*|.                                        (R)

On a box with centre c and half-widths w, |rho(q) - rho(c)| <= |x(q) - x(c)|
<= sum_i L_i w_i, where L_i bounds |dx/dq_i| = dist(x, axis_i) everywhere:

    L_i = dist(o_{i+1}, axis_i) + sum_{j > i} |o_{j+1} - o_j|,   o_{n+1} = x,

all distances between points and lines fixed in one body, hence the same at
every q (o_j: origin of joint j; L_i = 0 for joints after the one carrying
the end-effector frame). So |rho(c) - r*| - sum_i L_i w_i is a lower bound of
(R) on that box. Best-first branch and bound (split the box with the
smallest bound along the joint with the largest L_i w_i) raises the global
lower bound = the smallest bound over the open boxes; it stops when that is
>= the tolerance (proved) and close to a goal, when a centre comes within the tolerance (the
radius alone cannot prove it), or after ``max_evals`` evaluations. The bound
is rigorous up to floating-point round-off in x(c) (~1e-15 m); it ignores the
direction of x - s, so it can only prove targets that lie radially out of
reach (inside a hole around s, or beyond the outer reach).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from selfmotion.core.validation import FloatArray
from selfmotion.robot.model import RobotModel

__all__ = ["RadialCertificate", "radial_certificate", "radial_geometry"]

_ON_LINE = 1e-9  # m: a point this close to an axis lies on it
_TIGHT = 0.98  # stop refining once the bound is within 2 % of what is aimed at


@dataclass(frozen=True)
class RadialCertificate:
    """lower_bound (m): rigorous lower bound of min |x(q) - x*| over the box; proved:
    lower_bound >= tolerance; centre s (m); free: 1-based joints rho depends on;
    evaluations of x(q)."""

    lower_bound: float
    proved: bool
    centre: FloatArray
    free: tuple[int, ...]
    evaluations: int


def _line_distance(p: FloatArray, o: FloatArray, z: FloatArray) -> float:
    d = p - o
    return float(np.linalg.norm(d - np.dot(d, z) * z))


def radial_geometry(robot: RobotModel) -> tuple[FloatArray, int, FloatArray]:
    """(s, k, L): the common point of the first k axes and the Lipschitz bounds L_i (m/rad)."""
    m, d = robot.model, robot.data
    q = 0.5 * (robot.lower + robot.upper)
    kin = robot.kinematics(q)
    pin.forwardKinematics(m, d, q)
    ee_joint = int(m.frames[robot.ee_id].parentJoint)  # 1-based
    origins = [np.array(d.oMi[j].translation) for j in range(1, m.njoints)]
    axes = [
        kin.axes[:, i] / max(float(np.linalg.norm(kin.axes[:, i])), 1e-300) for i in range(robot.n)
    ]
    o1, z1 = origins[0], axes[0]
    s = o1
    if robot.n > 1:
        o2, z2 = origins[1], axes[1]
        cross = np.cross(z1, z2)
        if np.linalg.norm(cross) > 1e-9:
            # closest points of the two lines; they meet if the gap is ~0
            w0 = o1 - o2
            a, b, c = 1.0, float(np.dot(z1, z2)), 1.0
            dd, e = float(np.dot(z1, w0)), float(np.dot(z2, w0))
            den = a * c - b * b
            t1 = (b * e - c * dd) / den
            t2 = (a * e - b * dd) / den
            p1, p2 = o1 + t1 * z1, o2 + t2 * z2
            if np.linalg.norm(p1 - p2) < _ON_LINE:
                s = 0.5 * (p1 + p2)
    k = 0
    while k < ee_joint and _line_distance(s, origins[k], axes[k]) < _ON_LINE:
        k += 1
    pts = [*origins[:ee_joint], kin.x]
    seg = [float(np.linalg.norm(pts[j + 1] - pts[j])) for j in range(ee_joint)]
    lip = np.zeros(robot.n)
    for i in range(ee_joint):
        lip[i] = _line_distance(pts[i + 1], origins[i], axes[i]) + sum(seg[i + 1 :])
    return s, k, lip


def radial_certificate(
    robot: RobotModel,
    target: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    tolerance: float,
    goal: float | None = None,
    max_evals: int = 100_000,
) -> RadialCertificate:
    """Branch and bound on (R) over the box [lo, hi] (see the module docstring).

    It stops once the bound is >= tolerance and within 2 % of ``goal`` (m, e.g.
    the multi-start estimate; default: the tolerance), or of the smallest radial
    gap found at a box centre, whichever is smaller.
    """
    s, k, lip = radial_geometry(robot)
    r_star = float(np.linalg.norm(np.asarray(target, dtype=float) - s))
    free = np.array([i for i in range(robot.n) if i >= k and lip[i] > 0.0], dtype=int)
    base = lo.copy()

    def bound(centre: FloatArray, half: FloatArray) -> tuple[float, float]:
        q = base.copy()
        q[free] = centre
        gap = abs(float(np.linalg.norm(robot.forward_kinematics(q) - s)) - r_star)
        return gap - float(np.dot(lip[free], half)) - 1e-12, gap

    c0 = 0.5 * (lo[free] + hi[free])
    h0 = 0.5 * (hi[free] - lo[free])
    lb, gap = bound(c0, h0)
    evals = 1
    heap: list[tuple[float, int, FloatArray, FloatArray]] = [(lb, 0, c0, h0)]
    counter = 1
    aim = max(tolerance, goal) if goal is not None else tolerance
    while evals < max_evals:
        lower = heap[0][0]
        if gap < tolerance:  # a centre is within tolerance radially: (R) cannot prove it
            break
        if lower >= tolerance and lower >= _TIGHT * min(aim, gap):
            break
        _, _, c, h = heapq.heappop(heap)
        j = int(np.argmax(lip[free] * h))
        h2 = h.copy()
        h2[j] *= 0.5
        for sign in (-1.0, 1.0):
            c2 = c.copy()
            c2[j] += sign * h2[j]
            lb2, g2 = bound(c2, h2)
            evals += 1
            gap = min(gap, g2)
            heapq.heappush(heap, (lb2, counter, c2, h2))
            counter += 1
    lower = max(heap[0][0], 0.0)
    return RadialCertificate(
        lower_bound=float(lower),
        proved=bool(lower >= tolerance),
        centre=s,
        free=tuple(int(i) + 1 for i in free),
        evaluations=evals,
    )
