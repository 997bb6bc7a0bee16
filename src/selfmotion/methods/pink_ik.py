"""pink (S. Caron et al., differential IK on Pinocchio) as a selfmotion method.

Per step (selfmotion.methods.peer_common, docs/baselines.md "pink and mink"):

    minimise   sum_tasks || J_e v dt + gain e ||^2_W + lm_damping ||e||^2 ||v dt||^2
    subject to the configuration limit (pink's ConfigurationLimit, gain 0.5)
               |v| <= qd_max (pink's VelocityLimit)

with the frame task on the end-effector frame (e = x - x_d, position only,
orientation cost 0; a pose task sets the target rotation and its costs,
peer_common.frame_costs) and the posture task toward q0, solved by daqp through
qpsolvers; qd_ref = v (rad/s; m/s for a prismatic joint). pink works on the
RobotModel's own Pinocchio model, so it sees the same arm as every other
method. A QP without solution or a state outside the limits is the status
SOLVER_FAILED (qd_ref = 0), never an exception out of the loop.

Reference: S. Caron, Y. De Mont-Marin, R. Budhiraja, S. H. Bang, I. Domrachev,
S. Nedelchev et al., "Pink: Python inverse kinematics based on Pinocchio",
https://github.com/stephane-caron/pink (pin-pink >= 3.0).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.methods.base import Resolution, ResolverInput
from selfmotion.methods.peer_common import (
    PeerSettings,
    frame_costs,
    peer_resolution,
    require_peer,
    target_rotation,
)
from selfmotion.robot.model import RobotModel
from selfmotion.tasks.pose import PoseTask

__all__ = ["PinkResolver"]


class PinkResolver:
    """pink's solve_ik as a resolver (module docstring)."""

    def __init__(
        self,
        robot: RobotModel,
        q0: FloatArray,
        velocity_limit: FloatArray,
        settings: PeerSettings | None = None,
        name: str = "pink",
        task: PoseTask | None = None,
    ) -> None:
        require_peer("pink", name)
        import pink
        from pink.limits import ConfigurationLimit, VelocityLimit
        from pink.tasks import FrameTask, PostureTask

        self.name = name
        self.settings = s = settings or PeerSettings()
        self.memory = np.zeros(0)
        self._pink = pink
        self._robot = robot
        self._q0 = np.array(q0, dtype=float)
        self._task = task
        position_cost, orientation_cost = frame_costs(task, s)
        self._conf = pink.Configuration(robot.model, robot.model.createData(), self._q0.copy())
        self._frame = FrameTask(
            robot.ee_frame,
            position_cost=position_cost,
            orientation_cost=orientation_cost,
            lm_damping=s.lm_damping,
            gain=s.gain,
        )
        self._posture = PostureTask(cost=s.posture_cost)
        self._limits = [
            ConfigurationLimit(robot.model),
            VelocityLimit(robot.model, np.array(velocity_limit, dtype=float)),
        ]
        self._target: Any = None
        self.reset()

    def reset(self) -> None:
        self._conf.update(self._q0.copy())
        self._posture.set_target(self._q0.copy())
        self._target = self._conf.get_transform_frame_to_world(self._robot.ee_frame).copy()

    def resolve(self, inp: ResolverInput) -> Resolution:
        def solve() -> object:
            self._conf.update(np.array(inp.q, dtype=float))
            self._target.translation = np.array(inp.x_d[:3], dtype=float)
            rotation = target_rotation(self._task, inp.x_d)
            if rotation is not None:
                self._target.rotation = rotation
            self._frame.set_target(self._target)
            return self._pink.solve_ik(
                self._conf,
                [self._frame, self._posture],
                inp.dt,
                solver=self.settings.solver,
                limits=self._limits,
            )

        return peer_resolution(inp, "pink", solve)
