"""The lookahead planner's settings (selfmotion.methods.lookahead).

:class:`LookaheadSettings`: the window (replan period, horizon H over N knots,
h = H / N = :attr:`LookaheadSettings.step`; the plan's margin m, acceleration a and
velocity bounds; the cost's w_T and rho), IPOPT's caps and tolerances, the
real-time budget and the clock it is judged on, the tracking law's k_p and alpha,
the reconfiguration's stuck_error and goal search, and the global plan's stages
(centring, terminal_weight w_g, follow_weight, arrival_velocity); ``_EPS_T``, the
slack on time comparisons."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import check_positive
from selfmotion.feasibility.oracle_settings import DEFAULT_ACCELERATION_LIMIT
from selfmotion.methods.common import alpha_vector
from selfmotion.methods.dls import DlsSettings
from selfmotion.methods.joint_bounds import BoundSettings
from selfmotion.robot.limits import DEFAULT_VELOCITY_LIMIT

__all__ = ["TIMINGS", "LookaheadSettings"]

# How a replan's solve time enters the simulation (LookaheadSettings.timing): "measured",
# applied when it would have returned on the arm (issue 21); "stepped", the model before
# it (the simulation clock waits for the solve, a late plan is dropped).
TIMINGS = ("measured", "stepped")


_EPS_T = 1e-9  # s, slack on time comparisons (t = k dt in floating point)


@dataclass(frozen=True)
class LookaheadSettings:
    """See the package docstring and docs/baselines.md ("lookahead") for the reasons.

    replan_period (s); horizon H (s) over ``knots`` N intervals; margin (rad) of the
    plan's box; acceleration a (rad/s^2) and velocity_default (rad/s, where the model
    has none) bounds of the plan; final_weight w_T and regulariser rho of the cost;
    position_gain k_p (1/s) and alpha (1/s) of the tracking law, and the damping of
    its inverse J^# (the sigma_min schedule of ``dls``: lambda = tracking_damping
    sqrt(1 - (sigma_min / tracking_threshold)^2) below the threshold, else 0; both
    m/rad; tracking_damping 0: the undamped inverse of before the sixteenth session);
    max_iter, tol and
    acceptable_tol of IPOPT; budget (s, the deadline of a replan; None: the replan
    period under ``timing="stepped"``, none under ``"measured"``) and initial_budget
    (s) per solve; latency: plan from the state predicted one replan period ahead
    (True) or from the measured one (False); timing (``TIMINGS``): ``"measured"`` (the
    default): a plan is installed when its solve, timed on ``clock``, would have
    returned, at max(its start, t_k + X), the previous plan (or the fallback) running
    meanwhile, and the next replan waits for the planner; ``"stepped"`` (before issue
    21): installed at its start, a solve over its budget discarded, one replan per
    period; clock: ``"wall"`` or ``"cpu"`` (None: wall for measured, cpu for stepped);
    warm_start; bounds: the safe box of the
    final clamp and of the fallback; damping mu (m^2) of the clamp's projection;
    follow_weight (m^2/rad^2, 0: off) and arrival_velocity (rad/s) of a global plan
    that leaves the path (package docstring); torque_limits: plan and track inside the
    arm's torque (and motor-current) limits (``torque_lookahead``, docs/torque_qp.md),
    the plans' rows at ``plan_effort_fraction`` of each limit less its Coulomb share,
    their speeds at ``plan_velocity_fraction`` of each velocity limit, and the
    tracking law and the fallback torque_qp's (the command box and the rows of this
    step's torque map); both fractions in (0, 1], used only with torque_limits;
    orientation_length L (m/rad) the plans weigh a pose task's orientation error at
    (None: the pose oracle's tol / theta_tol of the default success tolerances).
    """

    replan_period: float = 0.1
    horizon: float = 1.2
    knots: int = 12
    margin: float = 8e-3
    acceleration: float = DEFAULT_ACCELERATION_LIMIT
    velocity_default: float = DEFAULT_VELOCITY_LIMIT
    final_weight: float = 10.0
    regulariser: float = 1e-6
    position_gain: float = 5.0
    tracking_damping: float = 0.05
    tracking_threshold: float = 0.05
    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)
    max_iter: int = 40
    tol: float = 1e-4
    acceptable_tol: float = 1e-3
    warm_mu: float = 1e-6
    budget: float | None = None
    initial_budget: float = 2.0
    latency: bool = True
    warm_start: bool = True
    accept_unconverged: bool = True
    ipopt_options: tuple[tuple[str, Any], ...] = ()
    correction: str = "auto"
    reconfigure: bool = True
    stuck_error: float = 0.01
    goal_starts: int = 16
    goal_batch: int = 3
    global_plan: bool = True
    global_tol: float = 1e-6
    global_max_iter: int = 300
    global_budget: float = 60.0
    centring: float = 0.5
    terminal_weight: float = 1.0
    follow_weight: float = 100.0
    arrival_velocity: float = 0.0
    clock: str | None = None
    timing: str = "measured"
    bounds: BoundSettings = field(default_factory=BoundSettings)
    damping: float = 1e-3
    torque_limits: bool = False
    plan_effort_fraction: float = 0.85
    plan_velocity_fraction: float = 0.95
    orientation_length: float | None = None

    def tracking_schedule(self) -> DlsSettings | None:
        """The damping of the tracking law's inverse as ``dls``'s sigma_min schedule
        (lambda0 = tracking_damping, eps = tracking_threshold); None when it is off."""
        if self.tracking_damping == 0.0:
            return None
        return DlsSettings(
            schedule="sigma_min", lambda0=self.tracking_damping, threshold=self.tracking_threshold
        )

    def __post_init__(self) -> None:
        for name in (
            "replan_period",
            "horizon",
            "acceleration",
            "velocity_default",
            "final_weight",
            "tol",
            "acceptable_tol",
            "initial_budget",
            "damping",
            "warm_mu",
            "stuck_error",
            "global_tol",
            "global_budget",
            "tracking_threshold",
        ):
            check_positive(getattr(self, name), name)
        alpha_vector(self.alpha)
        if self.knots < 2:
            raise SelfmotionError(f"knots must be >= 2, got {self.knots}")
        if self.correction not in ("auto", "task", "plan", "blend"):
            raise SelfmotionError(
                f"correction must be auto, task, plan or blend, got {self.correction!r}"
            )
        if self.timing not in TIMINGS:
            raise SelfmotionError(
                f"timing must be {' or '.join(repr(t) for t in TIMINGS)}, got {self.timing!r}"
            )
        if self.clock is None:
            object.__setattr__(self, "clock", "wall" if self.timing == "measured" else "cpu")
        if self.clock not in ("cpu", "wall"):
            raise SelfmotionError(f"clock must be 'cpu' or 'wall', got {self.clock!r}")
        if self.max_iter < 1 or self.global_max_iter < 1:
            raise SelfmotionError(
                f"max_iter and global_max_iter must be >= 1, got {self.max_iter},"
                f" {self.global_max_iter}"
            )
        if not np.isfinite(self.centring) or self.centring < 0.0:
            raise SelfmotionError(f"centring must be >= 0, got {self.centring}")
        for name in ("terminal_weight", "follow_weight", "arrival_velocity", "tracking_damping"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise SelfmotionError(f"{name} must be >= 0, got {value}")
        if self.margin < 0.0 or self.regulariser < 0.0 or self.position_gain < 0.0:
            raise SelfmotionError("margin, regulariser and position_gain must be >= 0")
        if self.budget is not None:
            check_positive(self.budget, "budget")
        for name in ("plan_effort_fraction", "plan_velocity_fraction"):
            value = getattr(self, name)
            if not (np.isfinite(value) and 0.0 < value <= 1.0):
                raise SelfmotionError(f"{name} must be in (0, 1], got {value!r}")
        if self.orientation_length is not None:
            check_positive(self.orientation_length, "orientation_length")
        if self.replan_period > self.horizon:
            raise SelfmotionError("replan_period must not exceed the horizon")

    @property
    def step(self) -> float:
        """h = H / N (s)."""
        return self.horizon / self.knots
