"""Kinematic and dynamic model of a serial arm (paper eqs. (1)-(3)) on Pinocchio.

The paper's task is the end-effector position (m = 3, Section 5);
``kinematics`` also returns the orientation and the angular Jacobian rows for
the pose task (selfmotion.tasks.pose).
Units: rad, rad/s, m, N m, kg m^2 for revolute joints; a prismatic joint's
coordinate is in m (its rate m/s, its effort N): ``RobotModel.units`` says
which, per joint, and every message about a joint uses it.

Joint kinds (``RobotModel.joint_kinds``, docs/robots.md): ``"revolute"``,
``"prismatic"`` and ``"continuous"`` (an unbounded revolute joint). Pinocchio
represents a continuous joint by (cos, sin), so nq != nv; the loaders
(selfmotion.robot.urdf, selfmotion.robot.mjcf) hand this class a model in
which it is a revolute joint about the same axis with the working range
[-2 pi, 2 pi] (the same kinematics and dynamics at angle q as the (cos q,
sin q) of the original, tests/robot/test_robot_kinds.py), so q is one angle
per joint everywhere in the project.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, as_vector
from selfmotion.robot import friction as fr

__all__ = ["Dynamics", "Kinematics", "RobotModel"]

_NDARRAY = np.ndarray
_FLOAT64 = np.dtype(np.float64)


@dataclass(frozen=True)
class Kinematics:
    """Forward kinematics at one configuration.

    Attributes:
        x: end-effector position f(q) (1), shape (3,), m.
        jacobian: position Jacobian J = df/dq (2), shape (3, n), m/rad.
        axes: the angular rows of the world-aligned frame Jacobian, shape (3, n):
            the joint axis z_i of a revolute joint, zero for a prismatic one
            (which turns nothing), so dJ_j/dq_k = axes_k x J_j holds for both.
        rotation: the end-effector orientation R (3, 3), world from end effector
            (None where a caller built the kinematics without it).
        angular: the angular rows J_w of the LOCAL_WORLD_ALIGNED frame Jacobian,
            (3, n), rad/rad (the pose task's rows 3-5, selfmotion.tasks.pose).

    ``jacobian`` is the Jacobian of the task the resolver tracks: the position
    Jacobian (2) for the paper's task, the selected rows (m, n) of the frame
    Jacobian for a pose task (control.torque.TaskSpaceController).
    """

    x: FloatArray
    jacobian: FloatArray
    axes: FloatArray
    rotation: FloatArray | None = None
    angular: FloatArray | None = None


@dataclass(frozen=True)
class Dynamics:
    """Terms of M(q) qdd + Vm(q, qd) qd + G(q) + F(qd) = tau (3).

    Attributes:
        mass: M(q) including rotor inertia, (n, n), kg m^2.
        coriolis: Vm(q, qd) with Mdot - 2 Vm skew-symmetric, (n, n).
        gravity: G(q), (n,), N m.
    """

    mass: FloatArray
    coriolis: FloatArray
    gravity: FloatArray


class RobotModel:
    """A serial revolute arm with a position task at frame ``ee_frame``.

    Friction is F(qd) = B qd + F_c sign(qd) with B = ``model.damping`` and F_c =
    ``model.friction``. Rotor inertia is ``model.armature`` (added to M by
    Pinocchio's CRBA).

    Every method taking q, qd or tau accepts a vector of n numbers (an array or
    a list) and raises SelfmotionError for anything else (a wrong length, a
    matrix, a string) before Pinocchio sees it; NaN entries pass through to NaN
    outputs (docs/usage.md, "Bad input").
    """

    def __init__(
        self,
        model: pin.Model,
        ee_frame: str = "ee",
        joint_kinds: tuple[str, ...] | None = None,
    ) -> None:
        if not model.existFrame(ee_frame):
            raise SelfmotionError(f"the model has no frame named {ee_frame!r}")
        if model.nq != model.nv:
            raise SelfmotionError("only arms with nq == nv (revolute/prismatic joints) are handled")
        self.model = model
        self.data = model.createData()
        self.ee_frame = ee_frame
        self.ee_id = model.getFrameId(ee_frame)
        self.n = int(model.nv)
        self.lower: FloatArray = np.array(model.lowerPositionLimit, dtype=float)
        self.upper: FloatArray = np.array(model.upperPositionLimit, dtype=float)
        if not np.all(self.upper > self.lower):
            raise SelfmotionError("every joint needs an upper limit above its lower limit")
        self.viscous: FloatArray = np.array(model.damping, dtype=float)
        self.coulomb: FloatArray = np.array(model.friction, dtype=float)
        self._ee_joint = model.frames[self.ee_id].parentJoint
        self._lower_idx = np.tril_indices(self.n, -1)
        self._shape = (self.n,)
        self.name = str(model.name)
        self.joint_kinds: tuple[str, ...] = _kinds(model, joint_kinds)
        self.units: tuple[str, ...] = tuple(
            "m" if k == "prismatic" else "rad" for k in self.joint_kinds
        )

    def joint_axis(self, i: int) -> FloatArray:
        """The unit axis of joint i (0-based) in its own joint frame."""
        return _joint_axis(self.model.joints[i + 1])

    # ------------------------------------------------------------------ checks
    def _arg(self, value: ArrayLike, name: str) -> FloatArray:
        """``value`` as a float64 vector of n entries for Pinocchio, or SelfmotionError.

        The common case (a float64 array of shape (n,)) costs one type and two
        attribute comparisons, so the check can stay on the Python control
        path (benchmarks/bench_step.py). Non-finite entries are passed
        through on purpose: a NaN state propagates to NaN outputs, which the
        simulation loops turn into the status ``non_finite`` rather than an
        exception (docs/usage.md, "Bad input").
        """
        if type(value) is _NDARRAY and value.dtype is _FLOAT64 and value.shape == self._shape:
            return value  # identity tests: the builtin float64 dtype is a singleton
        return self._convert(value, name)

    def _convert(self, value: ArrayLike, name: str) -> FloatArray:
        if isinstance(value, str | bytes | dict | set) or value is None:
            raise SelfmotionError(
                f"{name} must be a vector of {self.n} numbers (one per joint), "
                f"got {type(value).__name__}"
            )
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError, OverflowError) as exc:
            raise SelfmotionError(
                f"{name} must be a vector of {self.n} numbers (one per joint): {exc}"
            ) from None
        if arr.shape != self._shape:
            raise SelfmotionError(
                f"{name} must be a vector of {self.n} numbers (one per joint), "
                f"got shape {arr.shape}"
            )
        return np.ascontiguousarray(arr)

    def check_configuration(self, q: ArrayLike, name: str = "q") -> FloatArray:
        """Return q as a vector, raising if it has NaN or lies outside the limits."""
        qv = as_vector(q, self.n, name)
        bad = np.flatnonzero((qv < self.lower) | (qv > self.upper))
        if bad.size:
            i = int(bad[0])
            raise SelfmotionError(
                f"{name}[{i + 1}] = {qv[i]:.4f} {self.units[i]} is outside the joint limits "
                f"[{self.lower[i]:.4f}, {self.upper[i]:.4f}] {self.units[i]}"
            )
        return qv

    # -------------------------------------------------------------- kinematics
    def kinematics(self, q: ArrayLike) -> Kinematics:
        """x = f(q) (1), J = df/dq (2) and the joint axes, in one pass.

        The angular rows of the world-aligned frame Jacobian are the joint
        axes z_i of the revolute joints (zero for prismatic ones), so they come
        for free.
        """
        q = self._arg(q, "q")
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacement(m, d, self.ee_id)
        jac6 = pin.getFrameJacobian(m, d, self.ee_id, pin.LOCAL_WORLD_ALIGNED)
        return Kinematics(
            x=np.array(d.oMf[self.ee_id].translation),
            jacobian=np.ascontiguousarray(jac6[:3]),
            axes=np.ascontiguousarray(jac6[3:]),
            rotation=np.array(d.oMf[self.ee_id].rotation),
            angular=np.ascontiguousarray(jac6[3:]),
        )

    def forward_kinematics(self, q: ArrayLike) -> FloatArray:
        """x = f(q) (1), m."""
        q = self._arg(q, "q")
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array(self.data.oMf[self.ee_id].translation)

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Position Jacobian J(q) (2), shape (3, n)."""
        return self.kinematics(q).jacobian

    def jacobian_hessian(self, kin: Kinematics) -> FloatArray:
        """H[:, j, k] = d J[:, j] / d q_k, shape (3, n, n).

        Column j of J is z_j x (p - o_j) for a revolute joint, z_j for a
        prismatic one. Joint k <= j turns z_j and p - o_j about z_k, so
        dJ_j/dq_k = w_k x J_j; joint k > j only moves p, so dJ_j/dq_k = w_j x
        J_k, with w the angular Jacobian columns (``axes``: z for a revolute
        joint, 0 for a prismatic one, which turns nothing and whose column z_j
        no later joint changes). Tests compare this with Pinocchio's
        kinematic Hessian and with finite differences.
        """
        if not isinstance(kin, Kinematics) or kin.jacobian.shape != (3, self.n):
            raise SelfmotionError(
                f"jacobian_hessian needs the Kinematics of this {self.n}-joint arm "
                "(RobotModel.kinematics(q))"
            )
        z, jac = kin.axes, kin.jacobian
        hess = np.empty((3, self.n, self.n))
        for j in range(self.n):
            for k in range(self.n):
                hess[:, j, k] = (
                    np.cross(z[:, k], jac[:, j]) if k <= j else np.cross(z[:, j], jac[:, k])
                )
        return hess

    def jacobian_derivative(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """dJ/dt along the motion (q, qd), shape (3, n)."""
        q, qd = self._arg(q, "q"), self._arg(qd, "qd")
        m, d = self.model, self.data
        pin.computeJointJacobiansTimeVariation(m, d, q, qd)
        pin.updateFramePlacements(m, d)
        dj = pin.getFrameJacobianTimeVariation(m, d, self.ee_id, pin.LOCAL_WORLD_ALIGNED)
        return np.array(dj[:3])

    # ---------------------------------------------------------------- dynamics
    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """M(q) including rotor inertia (3), symmetric, kg m^2."""
        mass = np.array(pin.crba(self.model, self.data, self._arg(q, "q")))
        # CRBA fills the upper triangle only.
        mass[self._lower_idx] = mass.T[self._lower_idx]
        return mass

    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """Vm(q, qd) of (3), chosen so that Mdot - 2 Vm is skew-symmetric."""
        q, qd = self._arg(q, "q"), self._arg(qd, "qd")
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, q, qd))

    def gravity(self, q: ArrayLike) -> FloatArray:
        """G(q) of (3), N m."""
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, self._arg(q, "q")))

    def friction(self, qd: ArrayLike) -> FloatArray:
        """F(qd) = B qd + F_c sign(qd) of (3), N m."""
        f: FloatArray = fr.friction(
            self.viscous, self.coulomb, np.ascontiguousarray(self._arg(qd, "qd"))
        )
        return f

    def dynamics(self, q: ArrayLike, qd: ArrayLike) -> Dynamics:
        """M, Vm and G at (q, qd) in one call."""
        q, qd = self._arg(q, "q"), self._arg(qd, "qd")
        mass = self.mass_matrix(q)
        cor = self.coriolis_matrix(q, qd)
        grav = self.gravity(q)
        return Dynamics(mass=mass, coriolis=cor, gravity=grav)

    def bias(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """Vm(q, qd) qd + G(q) (Pinocchio's non-linear effects), N m."""
        q, qd = self._arg(q, "q"), self._arg(qd, "qd")
        return np.array(pin.nonLinearEffects(self.model, self.data, q, qd))

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """qdd from (3) with friction: M^-1 (tau - Vm qd - G - F(qd))."""
        q, qd = self._arg(q, "q"), self._arg(qd, "qd")
        rhs = self._arg(tau, "tau") - self.bias(q, qd) - self.friction(qd)
        qdd: FloatArray = np.asarray(np.linalg.solve(self.mass_matrix(q), rhs), dtype=float)
        return qdd


_PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}
_UNIT_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _joint_axis(joint: pin.JointModel) -> FloatArray:
    """The unit axis of a revolute or prismatic joint in its joint frame."""
    kind = joint.shortname()
    if kind.endswith("Unaligned"):
        return np.asarray(joint.extract().axis, dtype=float)
    return np.array(_UNIT_AXES[kind[-1]]) if kind[-1] in _UNIT_AXES else np.zeros(3)


def _kinds(model: pin.Model, given: tuple[str, ...] | None) -> tuple[str, ...]:
    """Each joint's kind: ``given`` (checked) or read from the joint types."""
    found = tuple(
        "prismatic" if model.joints[j].shortname() in _PRISMATIC else "revolute"
        for j in range(1, model.njoints)
    )
    if given is None:
        return found
    if len(given) != len(found):
        raise SelfmotionError(f"joint_kinds has {len(given)} entries for {len(found)} joints")
    for i, (g, f) in enumerate(zip(given, found, strict=True)):
        if g not in ("revolute", "prismatic", "continuous") or (g == "prismatic") != (
            f == "prismatic"
        ):
            raise SelfmotionError(f"joint {i + 1} is {f}, not {g!r}")
    return tuple(given)
