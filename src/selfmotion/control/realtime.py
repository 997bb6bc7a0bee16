"""A controller step for your own control loop: compiled, allocation-free, with a status.

    from selfmotion.control.realtime import RealtimeController
    rc = RealtimeController(scenario, "proposed")
    rc.reset()
    tau = rc.step(t, q, qd, x_d, xd_d)      # joint torques of (41), N m
    if rc.status is not Status.OK: ...     # ok / singular / no_rule / invalid_state / ...

Any registered built-in method name works ("conventional", "proposed",
"wln", "qp", ...; see selfmotion.methods.registry). With
``mode="kinematic"`` ``step`` returns the joint-velocity command qd_ref
(rad/s) instead, for a robot with its own velocity loop.

The step is one call of the compiled control step (control.step), the
same code the compiled simulation loop runs, on the arm's packed model; its
output equals ``TaskSpaceController.step`` (Pinocchio path) to round-off.
It allocates nothing: the array it returns is the controller's own output
buffer, overwritten by the next step (copy it to keep it). Inputs must be
float64 arrays of shapes (n,), (n,), (3,), (3,); a non-finite input gives
status INVALID_STATE and a zero command, a command that comes out non-finite
(an input far out of range) status NON_FINITE and a zero command. See
docs/realtime.md.

With ``task="pose"`` (or "orientation", or a PoseTask with weights and a
frame: selfmotion.tasks.pose, docs/tasks.md) the step tracks the pose:
``step(t, q, qd, x_d, xd_d)`` takes x_d = (x, y, z, qw, qx, qy, qz) or a 4 x 4
homogeneous matrix and xd_d = (vx, vy, vz, wx, wy, wz) (m/s, rad/s, world
axes); a non-unit quaternion, a NaN or an orientation error within 0.57 deg
of 180 gives status INVALID_STATE and a zero command.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from selfmotion.control import prewarm as background
from selfmotion.control.build import build_controller
from selfmotion.control.kernel_pointer import kernel_addresses
from selfmotion.control.pack import pack_controller
from selfmotion.control.realtime_step import (
    BUFFER_FIELDS,
    WRONG_SHAPE,
    buffer_layout,
    realtime_step,
)
from selfmotion.control.step import frames_offset, output_size, output_views
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.status import MESSAGES, Status
from selfmotion.core.validation import DT, GAIN, FloatArray, as_vector, check_entries
from selfmotion.core.workspace import workspace
from selfmotion.methods.options import ControllerOptions
from selfmotion.robot.chain_kinematics import chain_workspace_size
from selfmotion.scenarios.paper import Scenario
from selfmotion.tasks.pose import PoseTask, pose_vector
from selfmotion.tasks.so3 import matrix_to_quaternion

__all__ = ["RealtimeController", "RealtimeMode"]

RealtimeMode = Literal["dynamic", "kinematic"]


class RealtimeController:
    """Method ``method`` of the registry on ``scenario``'s arm, gains and control period.

    ``dt`` (s) defaults to the scenario's control period; the reference hold
    and the backward difference of qd_ref assume ``step`` is called every dt.
    ``gain`` replaces the velocity gain K of (41) (N m s/rad, one per joint or
    a scalar): a K held for dt is stable only for dt K_i / M_ii < 2, so a
    torque-only 1 kHz loop needs the WAM's wrist gains capped
    (``selfmotion.mujoco.run.capped_gains``; docs/realtime.md). ``options``
    (:class:`ControllerOptions`) as for ``run_scenario``: the reference hold
    and feed-forward of (41), and the projection and fuzzy engine of the APF
    methods. ``prewarm``: on a cold numba cache, compile the method's kernel
    in a child process on another CPU while this one compiles the step
    (control.prewarm; also off with ``SELFMOTION_PREWARM=0``); the machine
    code is the same either way.
    """

    def __init__(
        self,
        scenario: Scenario,
        method: str = "proposed",
        mode: RealtimeMode = "dynamic",
        dt: float | None = None,
        gain: FloatArray | float | None = None,
        options: ControllerOptions | None = None,
        task: str | PoseTask | None = None,
        prewarm: bool = True,
    ) -> None:
        if mode not in ("dynamic", "kinematic"):
            raise SelfmotionError(f"unknown mode {mode!r}: use 'dynamic' or 'kinematic'")
        if not isinstance(scenario, Scenario):
            raise SelfmotionError(f"scenario must be a Scenario, got {type(scenario).__name__}")
        scenario.validated()
        self.dt = DT.check(scenario.dt if dt is None else dt, "dt")
        self.controller = build_controller(scenario, method, options)
        if task is not None:
            self.controller.task = task if isinstance(task, PoseTask) else _task(task)
        self.task: PoseTask = self.controller.task
        self._pose = not self.task.is_position
        if gain is not None:
            n = scenario.robot.n
            if np.ndim(gain) == 0:
                k = np.full(n, GAIN.check(gain, "gain K"))
            else:
                k = check_entries(gain, n, "gain K", GAIN)
            self.controller.gain = k
        packed = pack_controller(self.controller)
        if isinstance(packed, str):
            raise SelfmotionError(f"no compiled step for {method!r} on this arm: {packed}")
        self.method = method
        self.mode: RealtimeMode = mode
        self.n = packed.n
        self.n_beta = packed.n_beta
        self._dynamic = mode == "dynamic"
        self.spec = packed.spec()
        """The compiled step's specialisation key (control.dispatch): the method's kernel."""
        # A cold kernel is compiled by a child process on the other core while this
        # one compiles the step, which calls the kernel through its address
        # (control.prewarm, control.kernel_pointer); then it is loaded from the cache.
        if prewarm:
            background.start([packed.kernel])
        self._step_fn = realtime_step(self.spec)
        background.wait_for(packed.kernel)
        # fp, the memory, the scratch, the output vector, dt and the kernel's addresses
        # in one buffer (control.realtime_step.buffer_layout); the attributes are views of it.
        ws_size = workspace(packed.n, packed.n_beta, 6 if self._pose else 3).size
        out_size = output_size(packed.n, packed.n_beta)
        self._buf, self._ip_buf = buffer_layout(
            packed.fp, packed.ip, packed.memory_size, ws_size, out_size, self.dt, self._dynamic,
            kernel_addresses(packed.kernel),
        )  # fmt: skip
        ends = self._ip_buf[-BUFFER_FIELDS : -BUFFER_FIELDS + 4]
        self._fp = self._buf[: ends[0]]
        self._ip = packed.ip
        self._mem = self._buf[ends[0] : ends[1]]
        self._ws = self._buf[ends[1] : ends[2]]
        self._out = self._buf[ends[2] : ends[3]]
        # The last step's tau (N m), held qd_ref (rad/s), W, e_N, x, e (m) and beta:
        # views of the output buffer the compiled step writes.
        views = output_views(self._out, packed.n, packed.n_beta)
        self.tau, self.qd_ref, self.w, self.e_n, self.x, self.e, self.beta = views
        self.e_rot: np.ndarray | None = None
        """A pose task's last orientation error log3(R_d R^T) (rad, world axes)."""
        if self._pose:
            o = frames_offset(packed.n, packed.n_beta) + chain_workspace_size(packed.n)
            self.e_rot = self._ws[o + 6 * packed.n + 12 : o + 6 * packed.n + 15]
        self._result = self.tau if self._dynamic else self.qd_ref
        self._code = int(Status.OK)
        self._warm_up(scenario)

    def _warm_up(self, scenario: Scenario) -> None:
        """Run one step now, so the first real step pays no first-call cost.

        The step itself was compiled (or loaded) for its one float64 signature
        and closed to others by ``realtime_step``, so an array of another dtype
        raises at once instead of compiling a new version inside a control loop.
        """
        x_d, xd_d = scenario.trajectory(0.0)
        q = np.ascontiguousarray(scenario.q0, dtype=float)
        if self._pose and not scenario.task.has_orientation:  # the pose at q0, held
            kin = scenario.robot.kinematics(q)
            assert kin.rotation is not None
            x_d = np.concatenate([kin.x, matrix_to_quaternion(kin.rotation)])
            xd_d = np.zeros(6)
        self.step(0.0, q, np.zeros(self.n), np.asarray(x_d, float), np.asarray(xd_d, float))
        self.reset()

    def reset(self, q0: FloatArray | None = None) -> None:
        """Forget the previous step (the held reference, the previous W, ...).

        ``q0`` (rad), if given, is checked against the arm's joint count and
        for finite values, so a bad start fails here rather than in the loop.
        """
        if q0 is not None:
            as_vector(q0, self.n, "q0")
        self._mem[:] = 0.0
        self._out[:] = 0.0
        self._code = int(Status.OK)

    def step(
        self, t: float, q: np.ndarray, qd: np.ndarray, x_d: np.ndarray, xd_d: np.ndarray
    ) -> np.ndarray:
        """tau (dynamic mode, N m) or qd_ref (kinematic mode, rad/s) at the measured (q, qd).

        t (s) is the step's time (the methods here do not use it beyond the
        task); x_d, xd_d the desired position (m) and velocity (m/s).

        On a pose task (``task="pose"``): x_d the desired pose, either
        (x, y, z, qw, qx, qy, qz) -- m, then a unit quaternion in (w, x, y, z)
        order, scalar first, as MuJoCo, mink and Pinocchio's Quaternion(w, x,
        y, z) constructor take it -- or a 4 x 4 homogeneous matrix; xd_d the
        desired twist (vx, vy, vz, wx, wy, wz), m/s and rad/s in world axes.
        """
        if self._pose and np.ndim(x_d) == 2:
            x_d = pose_vector(x_d)
        try:
            code = self._step_fn(self._buf, self._ip_buf, q, qd, x_d, xd_d)
        except (TypeError, ValueError) as exc:
            # numba's dispatcher refuses other dtypes / layouts (TypeError) and
            # cannot type an empty list (ValueError); free when nothing is raised
            raise SelfmotionError(
                f"step needs C-contiguous float64 arrays for q, qd, x_d and xd_d: {exc}"
            ) from None
        if code == WRONG_SHAPE:
            sizes = "7 (or a 4 x 4 matrix) and 6" if self._pose else "3"
            raise SelfmotionError(
                f"step needs q, qd of length {self.n} and x_d, xd_d of length {sizes}; got "
                f"{np.shape(q)}, {np.shape(qd)}, {np.shape(x_d)}, {np.shape(xd_d)}"
            )
        self._code = code
        return self._result

    @property
    def status(self) -> Status:
        """The last step's status (Status.OK when a command was formed)."""
        return Status(self._code)

    @property
    def message(self) -> str:
        """What the last status means, in words ('' when OK)."""
        status = Status(self._code)
        if status is Status.OK:
            return ""
        if status is Status.INVALID_STATE:
            if self._pose:
                return (
                    "an input was not finite, the quaternion not unit, the orientation error "
                    "within 0.57 deg of 180, or the state outside what the method accepts"
                )
            return "an input was not finite, or the state is outside what the method accepts"
        if status is Status.NON_FINITE:
            return "the command came out non-finite (an input far out of range?); it was zeroed"
        return MESSAGES.get(status, status.reason)


def _task(kind: str) -> PoseTask:
    if kind not in ("position", "orientation", "pose"):
        raise SelfmotionError(f"unknown task {kind!r}: use 'position', 'orientation' or 'pose'")
    return PoseTask(kind)  # type: ignore[arg-type]
