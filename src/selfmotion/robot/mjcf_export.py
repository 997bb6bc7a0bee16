"""The MJCF text of any serial :class:`RobotModel`, so MuJoCo (and mink) see the same arm.

One nested ``<body>`` per joint of the Pinocchio model, placed by its joint
placement in the parent joint's frame (``pos``, ``quat`` in MuJoCo's w, x,
y, z order), carrying one joint of the same kind:

* revolute: ``hinge`` with ``range`` (rad);
* continuous: ``hinge`` on the working range the RobotModel gives it
  ([-2 pi, 2 pi], docs/robots.md), the range every other method and the
  safety monitor use too;
* prismatic: ``slide`` with ``range`` (m),

about / along the joint's axis in the body frame; the body's ``<inertial>``
is Pinocchio's (mass kg, centre of mass m, ``fullinertia`` about the centre
of mass kg m^2, joint frame axes); rotor inertia is the joint's ``armature``,
viscous friction its ``damping``. The end-effector frame is the site ``ee``
in the body of the joint that carries it. No geoms collide
(``contype = conaffinity = 0``; the site is the only visual). MuJoCo's
kinematics of the result equal Pinocchio's to round-off
(tests/robot/test_robot_kinds.py). Used by the ``mink`` method
(selfmotion.methods.mink_ik), which needs an MjModel of the arm it drives.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from selfmotion.robot.model import RobotModel

__all__ = ["model_mjcf"]


def _v(a: np.ndarray) -> str:
    return " ".join(f"{float(x):.17g}" for x in np.ravel(a))


def model_mjcf(robot: RobotModel, gravity: bool = True, balance_inertia: bool = False) -> str:
    """MJCF text of ``robot`` (module docstring); ``gravity`` False sets it to 0.

    ``balance_inertia``: let MuJoCo repair inertias that break its triangle
    inequality (``balanceinertia``), which it otherwise refuses; the mass
    matrix then differs from Pinocchio's, the kinematics do not (mink, which
    uses only the kinematics, sets it).
    """
    model = robot.model
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(int(model.parents[j]), []).append(j)
    kinds = robot.joint_kinds
    ee = model.frames[robot.ee_id]
    lines: list[str] = []

    def body(j: int, depth: int) -> None:
        pad = "  " * depth
        placement = model.jointPlacements[j]
        quat = pin.Quaternion(placement.rotation).coeffs()  # x, y, z, w
        wxyz = np.array([quat[3], quat[0], quat[1], quat[2]])
        name = model.names[j]
        lines.append(
            f'{pad}<body name="{name}_body" pos="{_v(placement.translation)}" quat="{_v(wxyz)}">'
        )
        inertia = model.inertias[j]
        if inertia.mass > 0.0:
            full = np.asarray(inertia.inertia)
            fi = [full[0, 0], full[1, 1], full[2, 2], full[0, 1], full[0, 2], full[1, 2]]
            lines.append(
                f'{pad}  <inertial pos="{_v(inertia.lever)}" mass="{inertia.mass:.17g}" '
                f'fullinertia="{_v(np.array(fi))}"/>'
            )
        i = j - 1
        kind = kinds[i]
        mtype = "slide" if kind == "prismatic" else "hinge"
        limit = f'limited="true" range="{robot.lower[i]:.17g} {robot.upper[i]:.17g}"'
        lines.append(
            f'{pad}  <joint name="{name}" type="{mtype}" axis="{_v(robot.joint_axis(i))}" '
            f'{limit} armature="{float(model.armature[i]):.17g}" '
            f'damping="{float(model.damping[i]):.17g}"/>'
        )
        if int(ee.parentJoint) == j:
            q = pin.Quaternion(ee.placement.rotation).coeffs()
            lines.append(
                f'{pad}  <site name="ee" pos="{_v(ee.placement.translation)}" '
                f'quat="{_v(np.array([q[3], q[0], q[1], q[2]]))}" size="0.01"/>'
            )
        for c in children.get(j, []):
            body(c, depth + 1)
        lines.append(f"{pad}</body>")

    for c in children.get(0, []):
        body(c, 2)
    g = _v(np.asarray(model.gravity.linear)) if gravity else "0 0 0"
    return "\n".join(
        [
            f'<mujoco model="{robot.name or "arm"}">',
            '  <compiler angle="radian"'
            + (' balanceinertia="true"' if balance_inertia else "")
            + "/>",
            f'  <option gravity="{g}"/>',
            '  <default><geom contype="0" conaffinity="0"/></default>',
            "  <worldbody>",
            *lines,
            "  </worldbody>",
            "</mujoco>",
            "",
        ]
    )
