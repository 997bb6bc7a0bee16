"""Build a Pinocchio model of a serial revolute arm from standard DH parameters.

Convention (standard, distal DH): T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
Joint i turns about z_{i-1}; DH frame i sits at the distal end of link i. Link
i's mass, centre of mass and centroidal inertia are given in DH frame i, as in
libbarrett's ``config/wam7w.conf``.

In Pinocchio the frame of joint i is DH frame i-1 turned by q_i about its z
axis, so the constant part A_i = Tz(d_i) Tx(a_i) Rx(alpha_i) becomes the
placement of joint i+1 in joint i, and link i's inertia is moved into joint
i's frame by A_i. The end-effector frame is DH frame n.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from selfmotion.core.errors import SelfmotionError

__all__ = ["DHLink", "build_dh_model"]


@dataclass(frozen=True)
class DHLink:
    """One row of a standard DH table plus the link's inertial data.

    Lengths in m, angles in rad, mass in kg, inertia in kg m^2 (about the centre
    of mass, axes of DH frame i), armature (rotor inertia reflected to the joint)
    in kg m^2, viscous friction in N m s/rad, Coulomb friction in N m.
    """

    a: float
    alpha: float
    d: float
    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[tuple[float, float, float], ...] = field(
        default=((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    )
    armature: float = 0.0
    viscous: float = 0.0
    coulomb: float = 0.0

    def constant_transform(self) -> pin.SE3:
        """A_i = Tz(d) Tx(a) Rx(alpha): DH frame i expressed in joint i's frame."""
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        rot = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
        return pin.SE3(rot, np.array([self.a, 0.0, self.d]))


def build_dh_model(
    links: Sequence[DHLink],
    lower: Sequence[float],
    upper: Sequence[float],
    name: str = "dh_arm",
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81),
) -> pin.Model:
    """Return a Pinocchio model with one revolute joint per DH row.

    The end-effector frame is called ``"ee"`` and coincides with DH frame n.
    """
    n = len(links)
    if n == 0:
        raise SelfmotionError("a DH table needs at least one row")
    if len(lower) != n or len(upper) != n:
        raise SelfmotionError(f"need {n} lower and upper joint limits")
    model = pin.Model()
    model.name = name
    parent = 0
    placement = pin.SE3.Identity()
    for i, link in enumerate(links):
        inertia = np.asarray(link.inertia, dtype=float)
        if inertia.shape != (3, 3):
            raise SelfmotionError(f"link {i + 1}: inertia must be 3x3")
        if link.mass < 0.0:
            raise SelfmotionError(f"link {i + 1}: mass must be >= 0")
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        a_i = link.constant_transform()
        body = pin.Inertia(link.mass, np.asarray(link.com, dtype=float), inertia)
        model.appendBodyToJoint(jid, a_i.act(body), pin.SE3.Identity())
        model.addFrame(pin.Frame(f"link{i + 1}", jid, a_i, pin.FrameType.BODY))
        parent = jid
        placement = a_i
    model.addFrame(pin.Frame("ee", parent, placement, pin.FrameType.OP_FRAME))
    model.lowerPositionLimit = np.asarray(lower, dtype=float)
    model.upperPositionLimit = np.asarray(upper, dtype=float)
    model.armature = np.array([link.armature for link in links], dtype=float)
    model.damping = np.array([link.viscous for link in links], dtype=float)
    model.friction = np.array([link.coulomb for link in links], dtype=float)
    model.gravity.linear = np.asarray(gravity, dtype=float)
    return model
