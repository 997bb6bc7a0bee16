"""The task-space torque controller of the paper's Section 4.2, eqs. (34)-(41).

e = x_d - x                                        (34)
r = qd_ref - qd,  qd_ref = J_w+ (alpha e + xd_d) + N g   (37)
tau = Y phi + K r + J^T e                           (41)
Y phi = M qdd_ref + Vm qd_ref + G + F(qd)            (40), from the model

qdd_ref = d/dt qd_ref is the backward difference of qd_ref over one control
period (zero at the first step, when there is no previous reference); see
docs/discrete_time.md. Any resolver can supply qd_ref, so the baselines run
in the same loop.

With a pose task (selfmotion.tasks.pose, docs/tasks.md) the same law runs on
the task's rows: e, J and xd_d of (34)-(41) become e_t (m,), J_t (m, n) and
xd_t (m,), m = 3 or 6 (fewer with a mask); the orientation rows of e are
log3(R_d R^T) (rad) and of J the angular rows of the LOCAL_WORLD_ALIGNED
frame Jacobian, so J_t^T e_t adds J_w^T e_o (N m) to (41) with the same unit
gain as the position rows. The subtasks still see the position kinematics.

A resolver with ``needs_torque_map = True`` (methods/torque_qp.py) gets, in
dynamic mode (``step``), this step's law as an affine map of its qd_ref in
``ResolverInput.torque`` (control/torque_map.py); for every other resolver,
and in kinematic mode, nothing is computed and the input is as before.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from selfmotion.control import stages
from selfmotion.control.torque_map import torque_map
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.methods.base import Resolution, Resolver, ResolverInput, StepStatus
from selfmotion.robot.model import Kinematics, RobotModel
from selfmotion.subtasks.base import Subtask, SubtaskValues, evaluate_subtasks
from selfmotion.tasks.pose import PoseTask

__all__ = [
    "ControlOutput",
    "Reference",
    "TaskSpaceController",
    "TorqueGains",
]


@dataclass(frozen=True)
class TorqueGains:
    """K of (41), diagonal (N m s/rad), one entry per joint or a scalar."""

    k: tuple[float, ...] | float = 40.0
    feedforward_acceleration: bool = True
    reference_hold: str = "midpoint"

    def __post_init__(self) -> None:
        if self.reference_hold not in ("zoh", "midpoint"):
            raise SelfmotionError(
                f"unknown reference_hold {self.reference_hold!r}: use 'zoh' or 'midpoint'"
            )

    def vector(self, n: int) -> FloatArray:
        k = np.broadcast_to(np.asarray(self.k, dtype=float), (n,)).copy()
        for v in k:
            check_positive(float(v), "K")
        return k


@dataclass(frozen=True)
class ControlOutput:
    """One control step: the command and what produced it.

    tau: joint torque (41), N m; velocity_gain: K, which a plant may apply
    implicitly (tau is then tau - K (qd_next - qd)); qd_ref: rad/s; x, e: m;
    w, e_n: as in Resolution; subtasks: beta at q; status and message.
    e is the position error (3,) m whatever the task; e_rot the orientation
    error log3(R_d R^T) (3,) rad of a task with an orientation, else None.
    """

    tau: FloatArray
    velocity_gain: FloatArray
    qd_ref: FloatArray
    x: FloatArray
    e: FloatArray
    w: FloatArray
    e_n: FloatArray
    subtasks: SubtaskValues
    status: StepStatus
    message: str = ""
    e_rot: FloatArray | None = None


@dataclass(frozen=True)
class Reference:
    """The velocity-level part of one step.

    kin, inp, res: kinematics, resolver input and resolver answer at q_k;
    qd_cmd: the velocity command held over the coming period (rad/s);
    qdd_ref: backward difference of the resolver's qd_ref (rad/s^2).
    With a pose task kin.jacobian and inp.e are the task's rows, and
    e_pos, e_rot the world position (m) and orientation (rad) errors.
    """

    kin: Kinematics
    inp: ResolverInput
    res: Resolution
    qd_cmd: FloatArray
    qdd_ref: FloatArray
    e_pos: FloatArray | None = None
    e_rot: FloatArray | None = None

    def output(self, tau: FloatArray, velocity_gain: FloatArray) -> ControlOutput:
        """The step's ControlOutput with this torque (N m) and velocity gain."""
        return ControlOutput(
            tau=tau,
            velocity_gain=velocity_gain,
            qd_ref=self.qd_cmd,
            x=self.kin.x,
            e=self.inp.e if self.e_pos is None else self.e_pos,
            w=self.res.w,
            e_n=self.res.e_n,
            subtasks=self.inp.subtasks,
            status=self.res.status,
            message=self.res.message,
            e_rot=self.e_rot,
        )


class TaskSpaceController:
    """Wraps a velocity-level resolver into the torque law (41).

    ``model`` is the controller's own model of the arm (it may differ from the
    plant's). ``subtasks`` are evaluated at every step and handed to the
    resolver and to the log. This object runs the step's stages
    (selfmotion.control.stages) around Pinocchio's kinematics and dynamics and a
    Python resolver; the compiled step (selfmotion.control.step) runs the
    same stages on the packed form of this controller.

    ``memory`` is the controller's own state between steps: the previous
    step's qd_ref and a has-previous flag, [qd_ref (n) | flag]. The resolver
    keeps its own (e.g. the previous W) in ``resolver.memory``.
    """

    def __init__(
        self,
        model: RobotModel,
        resolver: Resolver,
        subtasks: list[Subtask],
        gains: TorqueGains,
        name: str | None = None,
        task: PoseTask | None = None,
    ) -> None:
        self.task = PoseTask() if task is None else task
        if not isinstance(self.task, PoseTask):
            raise SelfmotionError(f"task must be a PoseTask, got {type(self.task).__name__}")
        self.model = model
        self.resolver = resolver
        self.subtasks = subtasks
        self.gains = gains
        self.name = name or resolver.name
        self.gain = gains.vector(model.n)
        self.memory = np.zeros(model.n + 1)
        self._with_torque = False  # this step hands the resolver a TorqueMap

    def reset(self) -> None:
        self.resolver.reset()
        self.memory[:] = 0.0

    def reference(
        self,
        t: float,
        q: FloatArray,
        qd: FloatArray,
        x_d: FloatArray,
        xd_d: FloatArray,
        dt: float,
        with_torque: bool = False,
    ) -> Reference:
        """The velocity-level part: resolver output, the held command and qdd_ref.

        qdd_ref is the backward difference of the resolver's qd_ref (zero at the
        first step). With ``reference_hold="midpoint"`` the command held over
        the coming period is qd_cmd = qd_ref + (dt/2) qdd_ref, the reference
        extrapolated to the middle of the hold interval, which removes the
        half-period delay of a zero-order hold (the loop then converges as dt^2
        instead of dt); with "zoh" qd_cmd = qd_ref (control.stages.hold_stage).
        ``with_torque`` (dynamic mode): hand a resolver that asks for it
        (``needs_torque_map``) the TorqueMap of this step (module docstring).
        """
        self._with_torque = with_torque and bool(getattr(self.resolver, "needs_torque_map", False))
        kin = self.model.kinematics(q)
        e_pos = e_rot = None
        if self.task.is_position:  # the paper's task: the original code, bit for bit
            e = x_d - kin.x
            sub = evaluate_subtasks(self.subtasks, q, kin)
            inp = ResolverInput(
                t=t, q=q, qd=qd, kin=kin, x_d=x_d, xd_d=xd_d, e=e, subtasks=sub, dt=dt
            )
            res = self.resolver.resolve(self._torque_input(inp))
        else:
            inp, res, e_pos, e_rot = self._task_resolve(t, q, qd, kin, x_d, xd_d, dt)
            kin = inp.kin
        ok = res.status is StepStatus.OK
        n = q.size
        qd_ref = np.ascontiguousarray(res.qd_ref, dtype=float)
        qd_cmd = np.empty(n)
        qdd_ref = np.empty(n)
        stages.hold_stage(
            qd_ref, ok, self.memory, dt, self.gains.reference_hold == "midpoint", qd_cmd, qdd_ref
        )
        return Reference(
            kin=kin, inp=inp, res=res, qd_cmd=qd_cmd, qdd_ref=qdd_ref, e_pos=e_pos, e_rot=e_rot
        )

    def _task_resolve(
        self,
        t: float,
        q: FloatArray,
        qd: FloatArray,
        kin: Kinematics,
        x_d: FloatArray,
        xd_d: FloatArray,
        dt: float,
    ) -> tuple[ResolverInput, Resolution, FloatArray, FloatArray | None]:
        """The resolver on the task's rows (module docstring); a task that cannot be
        formed (NaN, non-unit quaternion, error near pi) is INVALID_STATE, zero qd_ref."""
        assert kin.rotation is not None and kin.angular is not None
        terms = self.task.terms(kin.x, kin.rotation, kin.jacobian, kin.angular, x_d, xd_d)
        tkin = Kinematics(
            x=kin.x, jacobian=terms.jacobian, axes=kin.axes, rotation=kin.rotation,
            angular=kin.angular,
        )  # fmt: skip
        sub = evaluate_subtasks(self.subtasks, q, kin)
        inp = ResolverInput(
            t=t, q=q, qd=qd, kin=tkin, x_d=x_d, xd_d=terms.velocity, e=terms.error,
            subtasks=sub, dt=dt,
        )  # fmt: skip
        e_rot = terms.orientation_error if self.task.has_orientation else None
        if terms.status is not StepStatus.OK:
            n = q.size
            res = Resolution(np.zeros(n), np.ones(n), np.zeros(n), terms.status, terms.message)
            return inp, res, terms.position_error, e_rot
        return inp, self.resolver.resolve(self._torque_input(inp)), terms.position_error, e_rot

    def _torque_input(self, inp: ResolverInput) -> ResolverInput:
        """``inp`` with this step's TorqueMap when the resolver asks for it in dynamic mode."""
        if not self._with_torque:
            return inp
        g = self.gains
        tmap = torque_map(
            self.model, np.ascontiguousarray(inp.q, dtype=float),
            np.ascontiguousarray(inp.qd, dtype=float), inp.kin.jacobian, inp.e, self.gain,
            self.memory, inp.dt, g.reference_hold == "midpoint", g.feedforward_acceleration,
        )  # fmt: skip
        return replace(inp, torque=tmap)

    def step(
        self, t: float, q: FloatArray, qd: FloatArray, x_d: FloatArray, xd_d: FloatArray, dt: float
    ) -> ControlOutput:
        """tau of (41) at the measured state (q, qd)."""
        ref = self.reference(t, q, qd, x_d, xd_d, dt, with_torque=True)
        n = q.size
        if ref.res.status is not StepStatus.OK:
            return ref.output(np.zeros(n), self.gain)
        qdd_ref = ref.qdd_ref if self.gains.feedforward_acceleration else np.zeros(n)
        m = self.model
        qd = np.ascontiguousarray(qd, dtype=float)
        y_phi = np.empty(n)
        stages.matrix_y_phi(
            m.mass_matrix(q), m.coriolis_matrix(q, qd), m.gravity(q), qdd_ref, ref.qd_cmd, y_phi
        )
        tau = np.empty(n)
        stages.torque_stage(
            y_phi, m.viscous, m.coulomb, self.gain, ref.qd_cmd, qd, ref.kin.jacobian, ref.inp.e, tau
        )
        return ref.output(tau, self.gain)
