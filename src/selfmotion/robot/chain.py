"""A serial arm (revolute, continuous and prismatic joints) as flat arrays:
SerialChain and the ChainArrays layout.

Pinocchio is the project's rigid-body library (``RobotModel``). Each of its
calls costs a few microseconds of Python-to-C++ overhead, and a control step
needs about ten of them, so in the thousands of 10 s runs of a tuning that
overhead, not the arithmetic, dominates. The compiled simulation
(``selfmotion.sim.compiled``) therefore needs the same quantities from inside
numba: :class:`SerialChain` reads a Pinocchio model of a serial chain of
revolute and prismatic joints (a continuous joint is a revolute one to the
kernels, selfmotion.robot.model) into the tuple of arrays (``ChainArrays``, units m, rad, kg,
N m) the compiled kernels take, tested against Pinocchio
(tests/robot/test_chain.py) to round-off:

* selfmotion.robot.chain_reference: ``chain_kinematics`` and
  ``chain_dynamics``, which return new arrays (x (1), J (2), the axes; full
  M, Vm, G of (3)), the reference the step's kernels are tested against;
* selfmotion.robot.chain_kinematics: the allocation-free joint frames and
  kinematics of the control step, and the layout of their ``ws`` vector;
* selfmotion.robot.chain_dynamics: the allocation-free model terms (O(n)
  inverse dynamics and bias, the composite-rigid-body mass matrix).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.robot.model import RobotModel

__all__ = ["PRISMATIC", "ChainArrays", "SerialChain"]

_AXES = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
    "JointModelPX": (1.0, 0.0, 0.0),
    "JointModelPY": (0.0, 1.0, 0.0),
    "JointModelPZ": (0.0, 0.0, 1.0),
}
_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}
PRISMATIC = 1.0
"""The kind code (ChainArrays[11]) of a prismatic joint; 0.0 is revolute."""

ChainArrays = tuple[
    np.ndarray,  # 0 parent_rotation (n, 3, 3): joint placement in the parent joint frame
    np.ndarray,  # 1 parent_translation (n, 3), m
    np.ndarray,  # 2 axis (n, 3): unit joint axis in the joint frame
    np.ndarray,  # 3 mass (n,), kg
    np.ndarray,  # 4 com (n, 3): centre of mass in the joint frame, m
    np.ndarray,  # 5 inertia (n, 3, 3): about the centre of mass, joint axes, kg m^2
    np.ndarray,  # 6 armature (n,): rotor inertia, kg m^2
    np.ndarray,  # 7 gravity (3,): m/s^2
    int,  # 8 ee_joint: 0-based index of the joint carrying the end-effector frame
    np.ndarray,  # 9 ee_rotation (3, 3) in that joint's frame
    np.ndarray,  # 10 ee_translation (3,), m
    np.ndarray,  # 11 kind (n,): 0.0 revolute (q in rad), 1.0 prismatic (q in m along the axis)
]


@dataclass(frozen=True)
class SerialChain:
    """The arrays of a serial revolute arm taken from a Pinocchio model.

    ``arrays`` is the tuple the compiled kernels take (see ChainArrays);
    ``viscous`` and ``coulomb`` are the friction coefficients of F(qd).
    """

    arrays: ChainArrays
    viscous: np.ndarray
    coulomb: np.ndarray

    @property
    def n(self) -> int:
        return int(self.arrays[3].size)

    @classmethod
    def from_model(cls, robot: RobotModel) -> SerialChain:
        """Read ``robot``'s Pinocchio model; raise if it is not a serial chain of
        revolute and prismatic joints."""
        model = robot.model
        n = robot.n
        prot = np.zeros((n, 3, 3))
        ppos = np.zeros((n, 3))
        axis = np.zeros((n, 3))
        mass = np.zeros(n)
        com = np.zeros((n, 3))
        inertia = np.zeros((n, 3, 3))
        kinds = np.zeros(n)
        for i in range(n):
            jid = i + 1
            joint = model.joints[jid]
            kind = joint.shortname()
            if model.parents[jid] != jid - 1:
                raise SelfmotionError(
                    f"the compiled kernels need a serial chain: joint {model.names[jid]!r} "
                    f"hangs from joint {model.names[model.parents[jid]]!r}, not from the one before"
                )
            if kind in _AXES:
                axis[i] = _AXES[kind]
            elif kind in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
                axis[i] = np.asarray(joint.extract().axis, dtype=float)
            else:
                raise SelfmotionError(
                    f"the compiled kernels handle revolute and prismatic joints only: joint "
                    f"{model.names[jid]!r} is a {kind}"
                )
            if kind in _PRISMATIC:
                kinds[i] = PRISMATIC
            placement = model.jointPlacements[jid]
            prot[i] = placement.rotation
            ppos[i] = placement.translation
            body = model.inertias[jid]
            mass[i] = body.mass
            com[i] = body.lever
            inertia[i] = body.inertia
        frame = model.frames[robot.ee_id]
        ee_joint = int(frame.parentJoint) - 1
        if ee_joint < 0:
            raise SelfmotionError("the end-effector frame must be carried by a joint")
        arrays: ChainArrays = (
            prot,
            ppos,
            axis,
            mass,
            com,
            inertia,
            np.array(model.armature, dtype=float),
            np.array(model.gravity.linear, dtype=float),
            ee_joint,
            np.array(frame.placement.rotation, dtype=float),
            np.array(frame.placement.translation, dtype=float),
            kinds,
        )
        return cls(
            arrays=arrays,
            viscous=np.array(robot.viscous, dtype=float),
            coulomb=np.array(robot.coulomb, dtype=float),
        )
