"""mink (K. Zakka, differential IK on MuJoCo) as a selfmotion method.

The same problem as pink's (selfmotion.methods.pink_ik, peer_common), solved
on MuJoCo's kinematics: the arm is written as MJCF from the RobotModel
(selfmotion.robot.mjcf_export.model_mjcf, whose MuJoCo kinematics equal
Pinocchio's to round-off) with the end-effector frame as the site "ee".
Tasks: mink's FrameTask on that site (position only, orientation cost 0) and
PostureTask toward q0; limits: ConfigurationLimit (mink's default gain 0.95)
and VelocityLimit; solver daqp. qd_ref = v (rad/s; m/s for a prismatic
joint); a failed solve is SOLVER_FAILED with qd_ref = 0.

Reference: K. Zakka, "Mink: Python inverse kinematics based on MuJoCo",
https://github.com/kevinzakka/mink (mink >= 1.0).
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
from selfmotion.robot.mjcf_export import model_mjcf
from selfmotion.robot.model import RobotModel
from selfmotion.tasks.pose import PoseTask

__all__ = ["MinkResolver"]


class MinkResolver:
    """mink's solve_ik as a resolver (module docstring)."""

    def __init__(
        self,
        robot: RobotModel,
        q0: FloatArray,
        velocity_limit: FloatArray,
        settings: PeerSettings | None = None,
        name: str = "mink",
        task: PoseTask | None = None,
    ) -> None:
        require_peer("mink", name)
        import mink
        import mujoco

        self.name = name
        self.settings = s = settings or PeerSettings()
        self.memory = np.zeros(0)
        self._mink = mink
        self._model = mujoco.MjModel.from_xml_string(model_mjcf(robot, balance_inertia=True))
        self._q0 = np.array(q0, dtype=float)
        self._task = task
        position_cost, orientation_cost = frame_costs(task, s)
        self._conf = mink.Configuration(self._model, self._q0.copy())
        self._frame = mink.FrameTask(
            "ee",
            "site",
            position_cost=position_cost,
            orientation_cost=orientation_cost,
            lm_damping=s.lm_damping,
            gain=s.gain,
        )
        self._posture = mink.PostureTask(self._model, cost=s.posture_cost)
        names = [robot.model.names[j] for j in range(1, robot.model.njoints)]
        vmax = np.array(velocity_limit, dtype=float)
        per_joint = {nm: float(v) for nm, v in zip(names, vmax, strict=True)}
        self._limits = [
            mink.ConfigurationLimit(self._model),
            mink.VelocityLimit(self._model, per_joint),
        ]
        self._rotation: Any = None
        self.reset()

    def reset(self) -> None:
        self._conf.update(self._q0.copy())
        self._posture.set_target(self._q0.copy())
        self._rotation = self._conf.get_transform_frame_to_world("ee", "site").rotation()

    def resolve(self, inp: ResolverInput) -> Resolution:
        mink = self._mink

        def solve() -> object:
            self._conf.update(np.array(inp.q, dtype=float))
            wanted = target_rotation(self._task, inp.x_d)
            rotation = self._rotation if wanted is None else mink.SO3.from_matrix(wanted)
            target = mink.SE3.from_rotation_and_translation(
                rotation, np.array(inp.x_d[:3], dtype=float)
            )
            self._frame.set_target(target)
            return mink.solve_ik(
                self._conf,
                [self._frame, self._posture],
                inp.dt,
                solver=self.settings.solver,
                limits=self._limits,
            )

        return peer_resolution(inp, "mink", solve)
