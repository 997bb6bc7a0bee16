"""The paper's Section 5 scenario on the 7-DOF WAM."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import (
    GAIN,
    JOINT_SPEED,
    SUBSTEPS,
    FloatArray,
    as_vector,
    check_entries,
    check_horizon,
    check_number,
    check_task_speed,
)
from selfmotion.fuzzy.membership import PAPER_Z, check_z
from selfmotion.geometry.scene import Scene
from selfmotion.robot.model import RobotModel
from selfmotion.robot.wam import wam7
from selfmotion.scenarios.trajectory import Lissajous, Trajectory
from selfmotion.tasks.pose import PoseTask

__all__ = [
    "PAPER_Q0",
    "Scenario",
    "paper_scenario",
    "paper_trajectory",
]

# (64): initial configuration, rad.
PAPER_Q0 = (-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5)


@dataclass
class Scenario:
    """Everything a run needs besides the controller's own options.

    alpha (1/s), ks, K (N m s/rad) and z as in Section 5.1; dt is the control
    period (s); plant_substeps splits it for the rigid-body plant. scene: the
    fixed obstacles around the arm (docs/obstacles.md), none by default; the
    paper's controllers do not look at it (an ObstacleSubtask and a
    CollisionMonitor do). task: what the end effector tracks
    (selfmotion.tasks.pose); the paper's position task by default; a task
    with an orientation needs a trajectory giving the pose (7,) and the twist
    (6,) (selfmotion.scenarios.orientation.PoseTrajectory).
    """

    name: str
    robot: RobotModel
    trajectory: Trajectory
    q0: FloatArray
    qd0: FloatArray
    t_final: float = 10.0
    dt: float = 1e-3
    alpha: tuple[float, float, float] = (2.0, 2.0, 2.0)
    ks: float = 5.0
    k_gain: float = 40.0
    z: FloatArray = field(default_factory=lambda: PAPER_Z.copy())
    plant_substeps: int = 1
    scene: Scene | None = None
    task: PoseTask = field(default_factory=PoseTask)

    def validated(self) -> Scenario:
        """Check every field; return self or raise SelfmotionError with the reason.

        Checked: the robot type; q0 inside the joint limits; qd0 finite and
        within :data:`~selfmotion.core.validation.JOINT_SPEED`; dt and t_final in
        their ranges, dt <= t_final and the run's log fitting in memory
        (:func:`~selfmotion.core.validation.check_horizon`); alpha (3 entries), k_s
        and K positive and alpha_i dt < 1 (the discrete task loop
        e_{k+1} = (1 - alpha dt) e_k must not overshoot); z as in
        :func:`~selfmotion.fuzzy.membership.check_z`; plant_substeps a whole
        number >= 1; the trajectory finite at t = 0 and slower than
        :data:`~selfmotion.core.validation.TASK_SPEED_MAX` (at t = 0, and throughout
        for a Lissajous or a StraightLine, whose peak speed is known).
        """
        if not isinstance(self.robot, RobotModel):
            raise SelfmotionError(f"robot must be a RobotModel, got {type(self.robot).__name__}")
        n = self.robot.n
        self.q0 = self.robot.check_configuration(self.q0, "q0")
        self.qd0 = check_entries(self.qd0, n, "qd0", JOINT_SPEED)
        check_horizon(self.t_final, self.dt, n)
        self.t_final, self.dt = float(self.t_final), float(self.dt)
        check_number(self.ks, "k_s", GAIN)
        check_number(self.k_gain, "K", GAIN)
        alpha = check_entries(self.alpha, 3, "alpha", GAIN)
        if float(alpha.max()) * self.dt >= 1.0:
            raise SelfmotionError(
                f"alpha = {alpha.tolist()} 1/s with dt = {self.dt:g} s gives alpha dt >= 1: "
                "the discrete task loop e_(k+1) = (1 - alpha dt) e_k would overshoot"
            )
        self.z = check_z(self.z)
        if isinstance(self.plant_substeps, bool):
            raise SelfmotionError(
                f"plant_substeps must be a whole number, got {self.plant_substeps!r}"
            )
        self.plant_substeps = SUBSTEPS.check_int(self.plant_substeps, "plant_substeps")
        if self.scene is not None and not isinstance(self.scene, Scene):
            raise SelfmotionError(f"scene must be a selfmotion.geometry.Scene, got {self.scene!r}")
        if not callable(self.trajectory):
            raise SelfmotionError(f"trajectory must be callable, got {self.trajectory!r}")
        # The trajectory at t = 0 (any callable), and the peak speed of the built-in
        # kinds in closed form; a user's trajectory that breaks later in the run
        # is a run outcome (the stop non_finite), not bad input.
        if not isinstance(self.task, PoseTask):
            raise SelfmotionError(f"task must be a PoseTask, got {type(self.task).__name__}")
        x_d, xd_d = self.trajectory(0.0)
        if self.task.has_orientation:
            _check_pose_start(self.trajectory)
            x_d, xd_d = np.asarray(x_d)[:3], np.asarray(xd_d)[:3]
        x = as_vector(x_d, 3, "x_d(0)")
        if float(np.abs(x).max()) > 10.0:
            raise SelfmotionError(
                f"x_d(0) = {x.tolist()} lies over 10 m from the base: lengths are in m"
            )
        check_task_speed(
            float(np.linalg.norm(as_vector(xd_d, 3, "xd_d(0)"))), "the trajectory at t = 0"
        )
        check_task_speed(_peak_speed(self.trajectory), "the trajectory")
        return self

    def with_(self, **changes: object) -> Scenario:
        """A copy with some fields changed (validated)."""
        return replace(self, **changes).validated()  # type: ignore[arg-type]


def _check_pose_start(trajectory: Trajectory) -> None:
    """x_d(0) a pose (7,) with a unit quaternion and xd_d(0) a twist (6,) whose angular
    part is at most ANGULAR_SPEED_MAX (at t = 0 and, for the built-in kinds, throughout)."""
    from selfmotion.scenarios.orientation import ANGULAR_SPEED_MAX, PoseTrajectory
    from selfmotion.tasks.so3 import quaternion_to_matrix

    x_d, xd_d = trajectory(0.0)
    x = as_vector(x_d, 7, "x_d(0) of a pose task (x, y, z, qw, qx, qy, qz)")
    xd = as_vector(xd_d, 6, "xd_d(0) of a pose task (vx, vy, vz, wx, wy, wz)")
    quaternion_to_matrix(x[3:], "the quaternion of x_d(0)")
    rate = float(np.linalg.norm(xd[3:]))
    if isinstance(trajectory, PoseTrajectory):
        rate = max(rate, trajectory.orientation.peak_rate())
    if rate > ANGULAR_SPEED_MAX:
        raise SelfmotionError(
            f"the trajectory asks for {rate:.3g} rad/s; at most {ANGULAR_SPEED_MAX:.3g} rad/s "
            "is allowed (angular rates are in rad/s, not deg/s)"
        )


def _peak_speed(trajectory: Trajectory) -> float:
    """An upper bound of |xd_d(t)| (m/s) for the built-in trajectories, else 0."""
    from selfmotion.scenarios.line import StraightLine
    from selfmotion.scenarios.orientation import PoseTrajectory

    if isinstance(trajectory, PoseTrajectory):
        return _peak_speed(trajectory.position)

    if isinstance(trajectory, Lissajous):
        return float(np.linalg.norm(np.multiply(trajectory.amplitude, trajectory.omega)))
    if isinstance(trajectory, StraightLine):
        d = np.subtract(trajectory.end, trajectory.start)
        return float(np.pi * np.linalg.norm(d) / trajectory.period)
    return 0.0


def paper_trajectory() -> Lissajous:
    """x_d = (-0.1 + 0.1 sin(0.2 t), 0.3, 0.3 + 0.2 cos(0.1 t)) m (Section 5)."""
    return Lissajous(
        centre=(-0.1, 0.3, 0.3),
        amplitude=(0.1, 0.0, 0.2),
        omega=(0.2, 0.0, 0.1),
        phase=(0.0, 0.0, np.pi / 2.0),
    )


def paper_scenario(dt: float = 1e-3) -> Scenario:
    """Section 5: WAM, figure-eight, q(t0) of (64) at rest, alpha = 2 I, k_s = 5,
    K = 40 I, t in [0, 10] s, z = the published optimum."""
    return Scenario(
        name="paper",
        robot=wam7(),
        trajectory=paper_trajectory(),
        q0=np.array(PAPER_Q0),
        qd0=np.zeros(7),
        dt=dt,
    ).validated()
