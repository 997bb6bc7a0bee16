"""Obstacle distances as linear inequalities on the joint velocity: the
velocity damper of Faverjon and Tournassoud (1987), in the form of Kanoun,
Lamiraux and Wieber (2011).

For every monitored body pair k with distance d_k (m) below the influence
distance d_i, the distance may shrink at most as fast as

    d_k' = grad d_k . qd  >=  -xi (d_k - d_s) / (d_i - d_s)          (m/s)

i.e. the linear inequality  -grad d_k . qd <= xi (d_k - d_s) / (d_i - d_s).
Pairs with d_k >= d_i are left out (no constraint). In continuous time the
worst case is d' = -(xi / (d_i - d_s)) (d - d_s): d approaches d_s
exponentially and never crosses it; if d_k < d_s already (lag of the dynamic
loop), the right-hand side is negative and the pair must separate.
Parameters (:class:`DamperSettings`): d_s = 0.03 m (the benchmark's
ObstacleSubtask d_safe), d_i = 0.15 m, xi = 0.5 m/s (rate xi / (d_i - d_s) =
4.2 1/s, so xi dt stays far below d_i - d_s at dt = 1 ms).

d_k and grad d_k are read from the subtask rows of an ObstacleSubtask
(selfmotion.subtasks.obstacles) in the resolver's input, beta_k = (d_k -
d_safe) / L, through :class:`ClearanceRows`; the resolvers (qp, safe_qp, the
safety layer) are given the rows with ``use_clearance``.

When the damper rows and the joint box leave no solution (the arm approaches an
obstacle faster than the box lets it brake, e.g. safe_qp's rate limit), the
QP methods solve :func:`solve_with_damper`'s sequence: the rows as they are,
then with h clipped at 0 (do not approach), then with a slack s >= 0 on each
row, G qd - s <= max(h, 0), at the cost (rho/2) |s|^2 (rho = SLACK_WEIGHT
times the largest diagonal entry of the QP's Hessian): the box is always
kept, the damper is violated as little as the box allows.

The null-space methods (gradient projection, WLN + null space) take the same
rows as a repulsive null-space term instead (:func:`clearance_push_into`):

    qd_c = k_c sum_{d_k < d_i} ((d_i - d_k) / (d_i - d_s))^2 grad d_k     (rad/s)

the negative gradient of the potential U = k_c (d_i - d_s)/3 sum_k ((d_i -
d_k)^+ / (d_i - d_s))^3 (rad^2/s), which is C1 at d_i (no jump when a pair
enters the influence zone) and pushes with k_c |grad d_k| at d_k = d_s.
k_c (rad^2 / (m s)) is the method's ``k_clear``; the row layout travels in
the kernel's parameters (:func:`clearance_params`), so the compiled loop and
the Python loop run the same term.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray
from selfmotion.subtasks.base import Subtask, SubtaskValues

__all__ = [
    "K_CLEAR",
    "OBSTACLE_BLOCK",
    "SLACK_WEIGHT",
    "ClearanceRows",
    "DamperSettings",
    "QpSolve",
    "check_clearance_rows",
    "clearance_params",
    "clearance_push_into",
    "damper_rows",
    "solve_with_damper",
]

# Name of the subtask block whose rows are clearances (ObstacleSubtask.name).
OBSTACLE_BLOCK = "obstacles"


@dataclass(frozen=True)
class ClearanceRows:
    """Where the obstacle clearances sit in the stacked subtask values.

    Rows [start, stop) of beta are beta_k = (d_k - d_safe) / length_scale, so
    d_k = d_safe + length_scale beta_k (m) and grad d_k = length_scale grad beta_k.
    labels: one per row, e.g. "d(link4,obstacle)".
    """

    start: int
    stop: int
    d_safe: float
    length_scale: float
    labels: tuple[str, ...]

    @staticmethod
    def of(subtasks: Sequence[Subtask]) -> ClearanceRows | None:
        """The rows of the first ObstacleSubtask block in ``subtasks`` (None if none)."""
        row = 0
        for s in subtasks:
            if getattr(s, "name", "") == OBSTACLE_BLOCK:
                return ClearanceRows(
                    row,
                    row + int(s.size),
                    float(getattr(s, "d_safe")),  # noqa: B009 - Subtask has no d_safe
                    float(getattr(s, "length_scale", 1.0)),
                    tuple(s.labels()),
                )
            row += int(s.size)
        return None

    @property
    def columns(self) -> slice:
        return slice(self.start, self.stop)

    def distances(self, beta: FloatArray) -> FloatArray:
        """d_k (m) from beta (any leading shape; the rows are the last axis)."""
        out: FloatArray = self.d_safe + self.length_scale * np.asarray(beta)[..., self.columns]
        return out

    def gradients(self, values: SubtaskValues) -> FloatArray:
        """grad d_k, shape (rows, n), 1/rad x m."""
        out: FloatArray = self.length_scale * np.asarray(values.gradient)[self.columns]
        return out


@dataclass(frozen=True)
class DamperSettings:
    """The velocity damper (module docstring): d_safe d_s (m), influence distance
    d_i (m, > d_s), xi (m/s, > 0)."""

    d_safe: float = 0.03
    d_influence: float = 0.15
    xi: float = 0.5

    def __post_init__(self) -> None:
        if not (np.isfinite(self.d_safe) and self.d_safe >= 0.0):
            raise SelfmotionError(f"damper d_safe must be >= 0 m, got {self.d_safe!r}")
        if not (np.isfinite(self.d_influence) and self.d_influence > self.d_safe):
            raise SelfmotionError(
                f"damper d_influence must exceed d_safe ({self.d_safe} m), got {self.d_influence!r}"
            )
        if not (np.isfinite(self.xi) and self.xi > 0.0):
            raise SelfmotionError(f"damper xi must be > 0 m/s, got {self.xi!r}")


def check_clearance_rows(resolver: object, subtasks: Sequence[Subtask]) -> None:
    """Raise if ``resolver`` was given clearance rows (``use_clearance``) that are not
    the obstacle rows of ``subtasks``: it would read the wrong betas as distances."""
    rows = getattr(resolver, "clearance", None)
    if rows is None:
        return
    actual = ClearanceRows.of(subtasks)
    if actual != rows:
        where = "no obstacle subtask" if actual is None else f"rows {actual.start}-{actual.stop}"
        raise SelfmotionError(
            f"the resolver {getattr(resolver, 'name', '?')!r} was given clearance rows "
            f"{rows.start}-{rows.stop}, but the controller's subtasks have {where}: call "
            "use_clearance(ClearanceRows.of(subtasks)) after changing the subtasks, or "
            "use_clearance(None)"
        )


def damper_rows(
    rows: ClearanceRows, values: SubtaskValues, settings: DamperSettings
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(G, h, d) with G qd <= h the damper of every pair with d_k < d_i:
    G = -grad d_k (k x n), h = xi (d_k - d_s) / (d_i - d_s) (m/s); d: all d_k (m)."""
    d = rows.distances(values.beta)
    grad = rows.gradients(values)
    near = d < settings.d_influence
    s = settings
    g: FloatArray = -grad[near]
    h: FloatArray = s.xi * (d[near] - s.d_safe) / (s.d_influence - s.d_safe)
    return g, h, d


# rad^2/(m s): the default k_c of gradient projection and WLN + null space, chosen
# on the training seed 1 (docs/obstacles.md section 9, selfmotion tables obstacle-gain).
K_CLEAR = 4.0


def clearance_params(
    rows: ClearanceRows | None, gain: float, settings: DamperSettings | None = None
) -> FloatArray:
    """The parameter tail [k_c, start, stop, d_safe, L, d_s, d_i] of
    :func:`clearance_push_into`; no rows (or k_c = 0) give start = stop = 0: no term."""
    s = settings or DamperSettings()
    if rows is None or gain == 0.0:
        return np.array([0.0, 0.0, 0.0, 0.0, 1.0, s.d_safe, s.d_influence])
    return np.array(
        [
            float(gain),
            float(rows.start),
            float(rows.stop),
            rows.d_safe,
            rows.length_scale,
            s.d_safe,
            s.d_influence,
        ]
    )


@njit(cache=True, error_model="numpy")
def clearance_push_into(p: np.ndarray, beta: np.ndarray, grad: np.ndarray, out: np.ndarray) -> None:
    """out += k_c sum_{d_k < d_i} ((d_i - d_k)/(d_i - d_s))^2 grad d_k (rad/s), the
    module docstring's repulsive term; p = clearance_params(...), d_k = d_safe +
    L beta_k (m), grad d_k = L grad beta_k (m/rad) over the rows [start, stop)."""
    gain = p[0]
    start = int(p[1])
    stop = int(p[2])
    d_safe = p[3]
    scale = p[4]
    d_s = p[5]
    d_i = p[6]
    span = d_i - d_s
    n = out.size
    if stop > beta.size:  # never read past beta; check_clearance_rows reports the mismatch
        stop = beta.size
    for k in range(start, stop):
        d = d_safe + scale * beta[k]
        if d >= d_i:
            continue
        r = (d_i - d) / span
        c = gain * r * r * scale
        for j in range(n):
            out[j] += c * grad[k, j]


# The slack weight of the last stage of solve_with_damper, relative to the
# largest diagonal entry of the QP's Hessian: a violation of 1 mm/s costs as
# much as a task-velocity error of 1 m/s at this ratio, so the slack is used
# only as far as the box forces it.
SLACK_WEIGHT = 1e6

QpSolve = Callable[..., "FloatArray | None"]


def solve_with_damper(
    solve: QpSolve,
    hess: FloatArray,
    lin: FloatArray,
    g: FloatArray,
    h: FloatArray,
    lb: FloatArray,
    ub: FloatArray,
    solver: str,
) -> tuple[FloatArray | None, str]:
    """min 1/2 x^T H x + c^T x s.t. lb <= x <= ub and the damper rows G x <= h, by
    the module docstring's sequence (as given, h clipped at 0, slack); ``solve``
    is qpsolvers.solve_qp. Returns (x or None when even the slack problem fails,
    i.e. the box is empty, and the stage used: "exact", "clipped", "slack" or
    "failed")."""

    def finite(x: FloatArray | None) -> FloatArray | None:
        return x if x is not None and bool(np.all(np.isfinite(x))) else None

    if g.size == 0:
        return finite(solve(hess, lin, lb=lb, ub=ub, solver=solver)), "exact"
    clipped = np.maximum(h, 0.0)
    for stage, rhs in (("exact", h), ("clipped", clipped)):
        sol = finite(solve(hess, lin, G=g, h=rhs, lb=lb, ub=ub, solver=solver))
        if sol is not None:
            return sol, stage
    n, k = hess.shape[0], g.shape[0]
    rho = SLACK_WEIGHT * float(np.max(np.diag(hess)))
    big_h = np.zeros((n + k, n + k))
    big_h[:n, :n] = hess
    big_h[n:, n:] = rho * np.eye(k)
    big_c = np.concatenate([lin, np.zeros(k)])
    big_g = np.hstack([g, -np.eye(k)])
    big_lb = np.concatenate([lb, np.zeros(k)])
    big_ub = np.concatenate([ub, np.full(k, np.inf)])
    sol = finite(solve(big_h, big_c, G=big_g, h=clipped, lb=big_lb, ub=big_ub, solver=solver))
    if sol is None:
        return None, "failed"
    return sol[:n], "slack"
