"""The 7-DOF Barrett WAM as used in Section 5 of the paper.

Sources of the numbers (transcribed here; nothing is read at run time):

* DH table: the paper's Table III, identical to Barrett's *WAM Arm User's
  Manual* D1001 AH.00, Table 5 (libbarrett ``config/wam7w.conf`` has
  d7 = 0.0609 m; we keep the paper's 0.060 m).
* Joint limits: the paper's Table IV. Its two rows are swapped (the row
  labelled q_max holds the minima); here ``LOWER`` holds the minima.
* Link masses, centres of mass and centroidal inertias (DH frame i):
  BarrettTechnology/libbarrett ``config/wam7w.conf``, block ``dynamics.moving``
  ("From inertial specifications Sept 2008"), copied digit for digit.
* Rotor inertia reflected to the joints, diag(j2mp^T J_rotor j2mp): derived
  from the drive inertias of Barrett's *WAM Inertial Specifications* AC-02 and
  libbarrett's ``j2mp`` transmission matrix (off-diagonal terms < 6e-5 kg m^2
  are dropped).
* Viscous friction at the joints: derived from the motor viscous friction on
  Barrett's wiki page "WAM/Specifications:MotorsMaterialsPower" reflected
  through j2mp (motors only; no Coulomb value is published).
* Motor torque constants and the j2mp matrix (for current from torque):
  the same wiki page and libbarrett ``config/wam7w.conf`` ``low_level.j2mp``.
* Torque limits (:func:`fault_torques`, :func:`current_map`): the safety
  system faults when a motor's current exceeds 3.91 A (the paper's Section
  5.2); through Kt and j2mp that is 75.0 N m at J1 and 32.2 N m at J4 (the
  worked examples of the parameter sheet's "current to joint torque"). Barrett
  publishes no per-joint peak torque; the sheet's other figures (continuous
  motor torque through j2mp, libbarrett's PID saturation, third-party choices)
  are kept below for comparison only.
* Joint velocity limit: none is published (the sheet's motor no-load speeds
  through the drive ratios give physical bounds of 2.39 rad/s at J1 and
  5.57 rad/s at J4, not safe operating limits); the project uses 2 rad/s on
  every joint, the value its methods already use (docs/baselines.md).
"""

from __future__ import annotations

import numpy as np

from selfmotion.robot.dh import DHLink, build_dh_model
from selfmotion.robot.model import RobotModel

__all__ = [
    "CONTINUOUS_JOINT_TORQUE",
    "DH_A",
    "DH_ALPHA",
    "DH_D",
    "FAULT_CURRENT_A",
    "FAULT_FILTER_S",
    "J2MP",
    "LINK_COM",
    "LINK_INERTIA",
    "LINK_MASS",
    "LOWER",
    "MOTOR_KT",
    "ROTOR_INERTIA",
    "UPPER",
    "VELOCITY_LIMIT",
    "VISCOUS_FRICTION",
    "current_map",
    "fault_torques",
    "joint_to_motor_current",
    "wam7",
    "wam7_links",
]

_HALF_PI = np.pi / 2.0

# Paper Table III (standard DH): a_i, alpha_i, d_i.
DH_A = (0.0, 0.0, 0.045, -0.045, 0.0, 0.0, 0.0)
DH_ALPHA = (-_HALF_PI, _HALF_PI, -_HALF_PI, _HALF_PI, -_HALF_PI, _HALF_PI, 0.0)
DH_D = (0.0, 0.0, 0.55, 0.0, 0.3, 0.0, 0.060)

# Paper Table IV with its rows put right (rad).
LOWER = (-2.6, -2.0, -2.8, -0.9, -4.8, -1.6, -2.2)
UPPER = (2.6, 2.0, 2.8, 3.1, 1.3, 1.6, 2.2)

# libbarrett config/wam7w.conf, dynamics.moving[1..7]: mass (kg), COM (m, DH frame i),
# centroidal inertia (kg m^2, axes of DH frame i).
LINK_MASS = (10.7677, 3.8749, 1.8023, 2.17266212, 0.35655692, 0.40915886, 0.0754827)
LINK_COM = (
    (-0.00443, 0.12189, -0.00066),
    (-0.00237, 0.03106, 0.01542),
    (-0.03826, 0.20751, 3e-05),
    (0.00553408, 6.822e-05, 0.11927695),
    (5.483e-05, 0.02886286, 0.00148493),
    (-5.923e-05, -0.01686123, 0.02419052),
    (0.00014836, 7.252e-05, -0.00335185),
)
LINK_INERTIA = (
    (
        (0.13488033, -0.00213041, -0.00012485),
        (-0.00213041, 0.11328369, 0.00068555),
        (-0.00012485, 0.00068555, 0.0904633),
    ),
    (
        (0.02140958, 0.00027172, 2.461e-05),
        (0.00027172, 0.01377875, -0.0018192),
        (2.461e-05, -0.0018192, 0.01558906),
    ),
    (
        (0.05911077, -0.00249612, 7.38e-06),
        (-0.00249612, 0.0032455, -1.767e-05),
        (7.38e-06, -1.767e-05, 0.05927043),
    ),
    (
        (0.01067491, 4.503e-05, -0.00135557),
        (4.503e-05, 0.01058659, -0.00011002),
        (-0.00135557, -0.00011002, 0.00282036),
    ),
    (
        (0.00037112, -8e-08, -3e-08),
        (-8e-08, 0.00019434, -1.613e-05),
        (-3e-08, -1.613e-05, 0.00038209),
    ),
    (
        (0.00054889, 1.9e-07, -1e-07),
        (1.9e-07, 0.00023846, -4.43e-05),
        (-1e-07, -4.43e-05, 0.00045133),
    ),
    ((3.911e-05, 1.9e-07, 0.0), (1.9e-07, 3.877e-05, 0.0), (0.0, 0.0, 7.614e-05)),
)

# Derived (see module docstring): joint-space rotor inertia (kg m^2) and viscous
# friction (N m s/rad).
ROTOR_INERTIA = (0.20517, 0.18884, 0.06691, 0.03462, 0.00323, 0.00323, 0.00032)
VISCOUS_FRICTION = (1.2716, 1.1506, 0.4077, 0.2336, 0.016, 0.016, 0.0027)

# libbarrett config/wam7w.conf low_level.j2mp: motor_angle = J2MP @ q, so
# joint torque = J2MP^T @ motor torque.
J2MP = (
    (-42.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (0.0, 28.25, -16.8155, 0.0, 0.0, 0.0, 0.0),
    (0.0, -28.25, -16.8155, 0.0, 0.0, 0.0, 0.0),
    (0.0, 0.0, 0.0, -18.0, 0.0, 0.0, 0.0),
    (0.0, 0.0, 0.0, 0.0, 9.7, -9.7, 0.0),
    (0.0, 0.0, 0.0, 0.0, 9.7, 9.7, 0.0),
    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -14.93),
)
# Barrett wiki "WAM/Specifications:MotorsMaterialsPower": motor torque constants (N m/A).
MOTOR_KT = (0.457, 0.457, 0.457, 0.457, 0.236, 0.236, 0.067)
# Paper Section 5.2: the WAM's safety system faults at this motor current (A).
FAULT_CURRENT_A = 3.91
# The fault rule's filter (docs/experiment.md, "The 3.91 A fault at start-up"): the paper
# does not say how the level is evaluated; the literal instantaneous rule trips at the
# start-up transient of the paper's own scenario, which the real arm did not, so the
# level is applied to |I| through a first-order lag of this time constant (s).
FAULT_FILTER_S = 0.05
# Parameter sheet "torque_limits.derived_continuous_from_motor_specs_Nm" (DERIVED there:
# |j2mp^T| @ the wiki's max continuous motor torque 1.490/0.356/0.091 N m), N m;
# for comparison with fault_torques() only (a thermal rating, not a fault level).
CONTINUOUS_JOINT_TORQUE = (62.58, 84.185, 50.11, 26.82, 6.906, 6.906, 1.359)
# No published joint velocity limit (module docstring): the project's choice, rad/s,
# equal to selfmotion.robot.limits.DEFAULT_VELOCITY_LIMIT.
VELOCITY_LIMIT = 2.0


def wam7_links(rotor_inertia: bool = True, friction: bool = True) -> list[DHLink]:
    """The WAM's DH rows with link, rotor and friction data."""
    return [
        DHLink(
            a=DH_A[i],
            alpha=DH_ALPHA[i],
            d=DH_D[i],
            mass=LINK_MASS[i],
            com=LINK_COM[i],
            inertia=LINK_INERTIA[i],
            armature=ROTOR_INERTIA[i] if rotor_inertia else 0.0,
            viscous=VISCOUS_FRICTION[i] if friction else 0.0,
        )
        for i in range(7)
    ]


def wam7(rotor_inertia: bool = True, friction: bool = True) -> RobotModel:
    """The 7-DOF WAM of the paper's Section 5 as a :class:`RobotModel`."""
    model = build_dh_model(wam7_links(rotor_inertia, friction), LOWER, UPPER, name="wam7")
    return RobotModel(model, ee_frame="ee")


def joint_to_motor_current(tau: np.ndarray) -> np.ndarray:
    """Motor currents (A) for joint torques ``tau`` (N m).

    tau_joint = J2MP^T tau_motor and tau_motor = Kt I, so I = (J2MP^T)^-1 tau / Kt.
    """
    tau_motor = np.linalg.solve(np.asarray(J2MP).T, np.asarray(tau, dtype=float))
    return tau_motor / np.asarray(MOTOR_KT)


def current_map() -> np.ndarray:
    """The (7, 7) matrix A with motor currents I = A tau (A per N m of joint torque).

    tau_joint = J2MP^T tau_motor and tau_motor = Kt I, so A = diag(1/Kt) (J2MP^T)^-1;
    the same map as :func:`joint_to_motor_current`, as a matrix for checking many steps.
    """
    return np.linalg.inv(np.asarray(J2MP).T) / np.asarray(MOTOR_KT)[:, None]


def fault_torques() -> np.ndarray:
    """Per joint, the largest |tau_j| (N m) that keeps every motor under the 3.91 A fault
    when the other joints carry no torque: FAULT_CURRENT_A / max_m |A_mj|.

    J1, J4 and J7 have a motor each, so this is their limit exactly (Kt N I: 75.0,
    32.2, 3.91 N m); the differential pairs J2/J3 and J5/J6 share two motors, so
    their torques together must keep both currents under the fault, which the
    motor-current check (:func:`current_map`) decides exactly.
    """
    return FAULT_CURRENT_A / np.abs(current_map()).max(axis=0)
