"""The lookahead resolver's state (selfmotion.methods.lookahead): its arm and known
trajectory, bounds (the safe box of :mod:`selfmotion.methods.joint_bounds`, the
``safe_qp`` fallback law, ``torque_qp``'s under torque_limits), the window NLP, the
active and pending plans, the goal search's and the global plan's results, and the
log of its solves with the clock a solve's budget is judged on (process CPU time, or
wall time)."""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict
from typing import Any

import numpy as np

from selfmotion.core.criteria import DEFAULT_ORIENTATION_TOLERANCE, DEFAULT_TOLERANCE
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.feasibility.casadi_orientation import orientation_length
from selfmotion.feasibility.transcription import Transcription
from selfmotion.methods.common import alpha_vector, check_limits
from selfmotion.methods.joint_bounds import JointBounds
from selfmotion.methods.lookahead.events import EVENT_LOG_ENV, LOG, PlanEvent
from selfmotion.methods.lookahead.plan import Plan
from selfmotion.methods.lookahead.settings import LookaheadSettings
from selfmotion.methods.lookahead.targets import TaskTargets
from selfmotion.methods.lookahead.window_problem import WindowProblem, _cached, _window_key
from selfmotion.methods.safe_qp import SafeQpResolver, SafeQpSettings
from selfmotion.methods.safety_layer import qp_solver
from selfmotion.methods.torque_qp import TorqueQpResolver, TorqueQpSettings, torque_rows
from selfmotion.robot.limits import ArmLimits, arm_limits, velocity_limits
from selfmotion.robot.model import RobotModel
from selfmotion.scenarios.trajectory import Trajectory
from selfmotion.tasks.pose import PoseTask

__all__ = ["ResolverState"]


class ResolverState:
    """The state every part of LookaheadResolver reads and writes, built and reset
    here, and the log of its solves (:attr:`events`)."""

    def __init__(
        self,
        robot: RobotModel,
        trajectory: Trajectory,
        t_final: float | None = None,
        velocity_limit: FloatArray | None = None,
        settings: LookaheadSettings | None = None,
        name: str = "lookahead",
        label: str = "",
        limits: ArmLimits | None = None,
        task: PoseTask | None = None,
    ) -> None:
        self.settings = s = settings or LookaheadSettings()
        self.robot, self.trajectory, self.t_final = robot, trajectory, t_final
        self.task = task or PoseTask()
        if self.task.kind == "orientation":
            raise SelfmotionError(
                "lookahead plans a position or a full-pose task; the orientation task"
                " is not supported yet"
            )
        # L (m/rad) on a pose task: the plans weigh the orientation as the pose oracle does
        length = None
        if self.task.has_orientation:
            length = s.orientation_length or orientation_length(
                DEFAULT_TOLERANCE, DEFAULT_ORIENTATION_TOLERANCE
            )
        self.length = length
        self.aims = TaskTargets(robot, trajectory, length)
        self.name = name
        self.label = label  # names the run in the event log (the scenario's name)
        self.event_log = os.environ.get(EVENT_LOG_ENV) or None
        self.lower, self.upper = check_limits(robot.lower, robot.upper)
        n = robot.n
        vlim = (
            velocity_limits(robot.model.velocityLimit, s.velocity_default)
            if velocity_limit is None
            else np.asarray(velocity_limit, dtype=float)
        )
        # the plans' speed bound (the box's stays the limit itself)
        self.v_max = vlim * s.plan_velocity_fraction if s.torque_limits else vlim
        self.a_max = np.full(n, s.acceleration)
        self.bounds = JointBounds(self.lower, self.upper, vlim, s.bounds)
        self.torque_law: TorqueQpResolver | None = None
        self.fallback_law: SafeQpResolver | TorqueQpResolver
        qp = SafeQpSettings(alpha=s.alpha, bounds=s.bounds)
        if s.torque_limits:
            # torque_qp's step: the fallback, and the tracking law's projection
            self.torque_law = TorqueQpResolver(
                self.lower, self.upper, vlim, limits or arm_limits(robot), TorqueQpSettings(qp=qp)
            )
            self.fallback_law = self.torque_law
        else:
            self.fallback_law = SafeQpResolver(self.lower, self.upper, vlim, qp)
        # the torque controller hands a TorqueMap to the tracking law (methods.base)
        self.needs_torque_map = s.torque_limits
        self._alpha = alpha_vector(s.alpha)
        self._tracking = s.tracking_schedule()  # once: the law runs every control step
        self._solve_qp = qp_solver("daqp")
        self.events: list[PlanEvent] = []
        self._goal_solver: Any = None
        self._set_problems()
        self.reset()

    def _set_problems(self) -> None:
        """The window NLP for this arm and settings (with the plan's torque rows R and
        their bound |R tau| <= plan_effort_fraction - |R| F_c under torque_limits)."""
        s, robot = self.settings, self.robot
        self.plan_rows: FloatArray | None = None
        self.row_max: FloatArray | None = None
        if self.torque_law is not None:
            rows = torque_rows(self.torque_law.limits, 1.0)
            if rows.shape[0]:
                cap = s.plan_effort_fraction - np.abs(rows) @ robot.coulomb
                if np.any(cap <= 0.0):
                    i = int(np.argmin(cap))
                    share = s.plan_effort_fraction - cap[i]
                    raise SelfmotionError(
                        f"torque row {i + 1}: the Coulomb friction alone takes {share:.3g} of"
                        f" its limit, no less than the plan may use"
                        f" (plan_effort_fraction {s.plan_effort_fraction:g})"
                    )
                self.plan_rows, self.row_max = rows, cap
        rows_now, length = self.plan_rows, self.length
        self.problem = _cached(
            ("window", s.horizon, s.knots, _window_key(s, rows_now, length)),
            robot,
            lambda: WindowProblem(
                robot, s, s.horizon, s.knots, torque_rows=rows_now, orientation_length=length
            ),
        )
        self.plan_box = self.problem.box
        self._follow_problem: WindowProblem | None = None
        self._global_tr: Transcription | None = None

    def use_limits(self, limits: ArmLimits) -> None:
        """Keep these limits (a run's ``--effort-limit`` override, bench/single_run.py):
        under torque_limits the plan's rows and the tracking law's; otherwise unused."""
        if self.torque_law is not None:
            self.torque_law.use_limits(limits)
            self._set_problems()

    def reset(self) -> None:
        self.events = []
        self.active: Plan | None = None
        self.pending: Plan | None = None
        self.pending_at = float("nan")  # s, when the pending plan arrives (timing "measured")
        self.last_solution: Plan | None = None  # the newest successful solve (warm start)
        self.next_replan = 0.0
        self.fallback_steps = 0
        self.steps = 0
        self._fallback_from: float | None = None  # a failed solve's plan would start here
        self._goal: FloatArray | None = None
        self._goal_queue: list[FloatArray] = []
        self._goal_seed = 0
        self._prev: FloatArray | None = None
        self.global_: Plan | None = None  # the plan over the whole horizon, before the motion
        self.global_reaches = False  # it ends within stuck_error / 2 of x_d(T)
        self.global_centred = False  # the centred-rollout stage ran (solve_global)
        self.global_time = float("nan")  # s, wall time of its solve
        self.global_final_error = float("nan")  # m, |x(q_g(T)) - x_d(T)| of that plan
        self.global_departure = float("nan")  # m, how far that plan leaves the path
        self.following = False  # the windows follow the global plan's joint path
        self.fallback_law.reset()

    def _clock(self) -> tuple[float, float]:
        """(process CPU time, wall time) now (s)."""
        return time.process_time(), time.perf_counter()

    def _elapsed(self, begin: tuple[float, float]) -> tuple[float, float]:
        """(the time a solve is judged by, its wall time) since ``begin`` (s): the
        process's CPU time with ``clock="cpu"`` (what the solve costs on a core of its
        own), the wall time with ``clock="wall"`` (the default, with ``timing="measured"``)."""
        cpu, wall = time.process_time() - begin[0], time.perf_counter() - begin[1]
        return (cpu if self.settings.clock == "cpu" else wall), wall

    def _log(self, event: PlanEvent) -> None:
        """Record a solve: in :attr:`events`, as a warning on the ``selfmotion.lookahead``
        logger when it leaves the resolver on the safety layer, and as a JSON line in
        the file named by ``$SELFMOTION_LOOKAHEAD_LOG`` when that is set."""
        self.events.append(event)
        if event.fallback:
            LOG.warning(
                "%s: plan solved at t = %.3f s discarded (%s, %.1f ms of %.1f ms): "
                "%s's law from t = %.3f s until the next plan",
                self.label or self.name,
                event.t,
                event.status,
                1e3 * event.solve_time,
                1e3 * event.budget,
                self.fallback_law.name,
                event.start,
            )
        if self.event_log:
            # a variant (torque_lookahead) names itself: a benchmark's runs of both
            # methods share the scenario's label and the log file
            head = {"run": self.label} if self.name == "lookahead" else {
                "run": self.label, "method": self.name}  # fmt: skip
            line = json.dumps({**head, **asdict(event)})
            with open(self.event_log, "a") as fh:
                fh.write(line + "\n")

    @property
    def fallback_count(self) -> int:
        """Solves that left the resolver on the safety layer."""
        return sum(1 for e in self.events if e.fallback)

    def solve_times(self) -> FloatArray:
        return np.array([e.solve_time for e in self.events], dtype=float)
