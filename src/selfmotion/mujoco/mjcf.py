"""An MJCF model of a DH arm (the WAM 7-DOF by default), generated from the
project's own data in :mod:`selfmotion.robot.wam`.

Frames (the same as :func:`selfmotion.robot.dh.build_dh_model`): body i is the
frame of joint i, i.e. DH frame i-1 turned by q_i about its z axis. Its pose in
body i-1 is A_{i-1} = Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) (A_0 = I), its
hinge turns about the body's z axis, and link i's data, given in DH frame i
(= A_i in body i), is moved into the body frame:

    com_body = R_i com + p_i,      I_body = R_i I_c R_i^T   (about the COM),

written as ``<inertial pos fullinertia>``. Rotor inertia is the joint's
``armature`` (MuJoCo adds it to the diagonal of M, as Pinocchio does), viscous
friction B is the joint's ``damping`` (MuJoCo applies it as a passive force,
not in ``qfrc_bias``) and Coulomb friction F_c is the joint's ``frictionloss``
(a dry-friction constraint). The end-effector site "ee" is DH frame n.

Actuators, two per joint (both with unit gear, torque in N m at the joint):

* ``tau{i}``, a motor: ctrl = the torque held over one control period;
* ``vel{i}``, a velocity servo, force = kv (ctrl - qd); kv is set at run time by
  :class:`selfmotion.mujoco.plant.MujocoPlant` (0 when the loop is digital).

Visuals are primitives only (capsules along the DH offsets, cylinders on the
joint axes); no geom collides (``contype = conaffinity = 0``): the model has
no contacts, only the joint-range stops of Table IV.

With a ``scene`` (selfmotion.geometry.Scene) every obstacle becomes a geom
of the world body named ``obstacle:<name>``, same kind, pose and size
(MuJoCo sizes are half-lengths: a box's half-edges, a capsule's or cylinder's
radius and half-length along local z, the Obstacle convention; the quaternion
is (w, x, y, z) in both). They are visual too (the plant stays contact-free:
contact is the collision monitor's business, docs/obstacles.md), drawn in
translucent orange.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.geometry.scene import Scene
from selfmotion.robot.dh import DHLink
from selfmotion.robot.wam import J2MP, LOWER, UPPER, wam7_links

__all__ = [
    "COULOMB_FRACTION",
    "MOTOR_CONTINUOUS_TORQUE",
    "OBSTACLE_RGBA",
    "PlantDifferences",
    "build_wam7_model",
    "default_coulomb",
    "scene_geoms",
    "wam7_mjcf",
]

# Motor maximum continuous torques (N m), Barrett wiki
# "WAM/Specifications:MotorsMaterialsPower" (as transcribed in the project's
# reference sheet, wam7_parameters.json transmission.motors).
MOTOR_CONTINUOUS_TORQUE = (1.49, 1.49, 1.49, 1.49, 0.356, 0.356, 0.091)
# Our choice (no Coulomb friction is published for the WAM): the Coulomb
# friction at each motor is this fraction of its maximum continuous torque,
# reflected to the joints through |J2MP^T|. See docs/experiment.md.
COULOMB_FRACTION = 0.03


def default_coulomb(fraction: float = COULOMB_FRACTION) -> tuple[float, ...]:
    """F_c,joint = fraction * |J2MP^T| tau_cont,motor (N m): 1.88, 2.53, 1.50, 0.80,
    0.21, 0.21, 0.04 N m at the default 3 %."""
    if not np.isfinite(fraction) or fraction < 0.0:
        raise SelfmotionError(f"Coulomb fraction must be >= 0, got {fraction!r}")
    values = fraction * np.abs(np.asarray(J2MP)).T @ np.asarray(MOTOR_CONTINUOUS_TORQUE)
    return tuple(float(v) for v in values)


@dataclass(frozen=True)
class PlantDifferences:
    """How the simulated arm differs from the controller's nominal model.

    coulomb: Coulomb friction per joint (N m), as MuJoCo ``frictionloss``; the
    nominal model has none. payload_mass (kg) at payload_com (m, DH frame n,
    i.e. the flange frame): a point mass rigidly fixed to the last link, as a
    tool the controller does not know about. link_mass_scale: multiplies each
    link's mass and inertia (1 = nominal CAD data).

    The defaults are the experiment's mismatch (docs/experiment.md):
    3 % Coulomb friction and a 0.3 kg tool 5 cm beyond the flange.
    """

    coulomb: tuple[float, ...] = field(default_factory=default_coulomb)
    payload_mass: float = 0.3
    payload_com: tuple[float, float, float] = (0.0, 0.0, 0.05)
    link_mass_scale: tuple[float, ...] = (1.0,) * 7

    @classmethod
    def none(cls, n: int = 7) -> PlantDifferences:
        """No mismatch: the MuJoCo arm is the nominal model (used by the tests)."""
        return cls(coulomb=(0.0,) * n, payload_mass=0.0, link_mass_scale=(1.0,) * n)

    def validated(self, n: int) -> PlantDifferences:
        if len(self.coulomb) != n or len(self.link_mass_scale) != n:
            raise SelfmotionError(f"coulomb and link_mass_scale need {n} entries each")
        if any(not np.isfinite(c) or c < 0.0 for c in self.coulomb):
            raise SelfmotionError(f"Coulomb friction must be finite and >= 0: {self.coulomb}")
        if any(not np.isfinite(s) or s <= 0.0 for s in self.link_mass_scale):
            raise SelfmotionError(f"link_mass_scale must be > 0: {self.link_mass_scale}")
        if not np.isfinite(self.payload_mass) or self.payload_mass < 0.0:
            raise SelfmotionError(f"payload mass must be >= 0 kg, got {self.payload_mass!r}")
        if len(self.payload_com) != 3 or not np.all(np.isfinite(self.payload_com)):
            raise SelfmotionError("payload_com must be 3 finite numbers (m)")
        return self


def _rx(alpha: float) -> FloatArray:
    ca, sa = np.cos(alpha), np.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])


def _vec(v: Sequence[float] | FloatArray) -> str:
    return " ".join(f"{float(x):.12g}" for x in v)


def _quat_x(alpha: float) -> str:
    return _vec((np.cos(alpha / 2.0), np.sin(alpha / 2.0), 0.0, 0.0))


def _link_visuals(link: DHLink, i: int) -> list[str]:
    """A cylinder on the joint axis and capsules along d (z) and a (x)."""
    rgba = "0.78 0.79 0.82 1"
    radius = 0.05 if i < 4 else 0.035
    out = [
        f'<geom name="motor{i + 1}" type="cylinder" size="{radius:.3f} {radius:.3f}" '
        f'rgba="0.2 0.23 0.3 1" class="visual"/>'
    ]
    if abs(link.d) > 1e-9:
        out.append(
            f'<geom name="link{i + 1}_d" type="capsule" fromto="0 0 0 0 0 {link.d:.12g}" '
            f'size="{0.8 * radius:.3f}" rgba="{rgba}" class="visual"/>'
        )
    if abs(link.a) > 1e-9:
        out.append(
            f'<geom name="link{i + 1}_a" type="capsule" '
            f'fromto="0 0 {link.d:.12g} {link.a:.12g} 0 {link.d:.12g}" '
            f'size="{0.8 * radius:.3f}" rgba="{rgba}" class="visual"/>'
        )
    return out


OBSTACLE_RGBA = "0.95 0.45 0.1 0.55"


def scene_geoms(scene: Scene | None) -> list[str]:
    """The ``<geom>`` elements of the scene's obstacles (module docstring)."""
    out: list[str] = []
    for obs in scene.obstacles if scene is not None else ():
        if obs.kind == "sphere":
            kind, size = "sphere", [obs.radius]
        elif obs.kind == "box":
            kind, size = "box", [0.5 * v for v in obs.size]
        elif obs.kind == "capsule":
            kind, size = "capsule", [obs.radius, 0.5 * obs.length]
        elif obs.kind == "cylinder":
            kind, size = "cylinder", [obs.radius, 0.5 * obs.length]
        else:  # pragma: no cover - Obstacle validates its kind
            raise SelfmotionError(f"obstacle {obs.name!r}: unknown kind {obs.kind!r}")
        out.append(
            f'<geom name="obstacle:{obs.name}" type="{kind}" size="{_vec(size)}" '
            f'pos="{_vec(obs.position)}" quat="{_vec(obs.quaternion)}" '
            f'rgba="{OBSTACLE_RGBA}" class="visual"/>'
        )
    return out


def wam7_mjcf(
    links: Sequence[DHLink] | None = None,
    lower: Sequence[float] = LOWER,
    upper: Sequence[float] = UPPER,
    differences: PlantDifferences | None = None,
    timestep: float = 5e-4,
    name: str = "wam7",
    scene: Scene | None = None,
) -> str:
    """The MJCF text of the arm (see the module docstring for the frames), with
    the obstacles of ``scene`` as visual geoms."""
    rows = list(links) if links is not None else wam7_links()
    n = len(rows)
    if n == 0 or len(lower) != n or len(upper) != n:
        raise SelfmotionError(f"need a DH table and {n} lower and upper limits")
    diff = (differences or PlantDifferences()).validated(n)
    if not np.isfinite(timestep) or timestep <= 0.0:
        raise SelfmotionError(f"timestep must be > 0 s, got {timestep!r}")
    body_xml: list[str] = []
    parent_pos, parent_alpha = np.zeros(3), 0.0
    for i, link in enumerate(rows):
        rot = _rx(link.alpha)
        p_i = np.array([link.a, 0.0, link.d])
        scale = diff.link_mass_scale[i]
        mass = link.mass * scale
        com = rot @ np.asarray(link.com, dtype=float) + p_i
        inertia = rot @ (scale * np.asarray(link.inertia, dtype=float)) @ rot.T
        full = (
            inertia[0, 0], inertia[1, 1], inertia[2, 2],
            inertia[0, 1], inertia[0, 2], inertia[1, 2],
        )  # fmt: skip
        lines = [
            f'<body name="link{i + 1}" pos="{_vec(parent_pos)}" quat="{_quat_x(parent_alpha)}">',
            f'<joint name="joint{i + 1}" type="hinge" axis="0 0 1" limited="true" '
            f'range="{lower[i]:.12g} {upper[i]:.12g}" armature="{link.armature:.12g}" '
            f'damping="{link.viscous:.12g}" frictionloss="{diff.coulomb[i]:.12g}"/>',
        ]
        if mass > 0.0:
            lines.append(
                f'<inertial pos="{_vec(com)}" mass="{mass:.12g}" fullinertia="{_vec(full)}"/>'
            )
        lines += _link_visuals(link, i)
        if i == n - 1:
            flange = _quat_x(link.alpha)
            lines.append(f'<site name="ee" pos="{_vec(p_i)}" quat="{flange}" size="0.012"/>')
            if diff.payload_mass > 0.0:
                pc = rot @ np.asarray(diff.payload_com, dtype=float) + p_i
                lines += [
                    f'<body name="payload" pos="{_vec(pc)}">',
                    f'<inertial pos="0 0 0" mass="{diff.payload_mass:.12g}" '
                    'diaginertia="1e-7 1e-7 1e-7"/>',
                    '<geom type="sphere" size="0.025" rgba="0.85 0.55 0.1 1" class="visual"/>',
                    "</body>",
                ]
        body_xml.append("\n".join(lines))
        parent_pos, parent_alpha = p_i, link.alpha
    tree = "\n".join(body_xml) + "\n" + "</body>\n" * n
    obstacles = scene_geoms(scene)
    if obstacles:
        tree += "\n".join(obstacles) + "\n"
    actuators = "\n".join(
        f'<motor name="tau{i + 1}" joint="joint{i + 1}" gear="1"/>' for i in range(n)
    ) + "\n" + "\n".join(
        f'<velocity name="vel{i + 1}" joint="joint{i + 1}" kv="0"/>' for i in range(n)
    )  # fmt: skip
    return f"""<mujoco model="{name}">
<compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
<option timestep="{timestep:.12g}" integrator="implicitfast" gravity="0 0 -9.81"/>
<visual><global offwidth="1280" offheight="960"/><quality shadowsize="1024"/>
<headlight ambient="0.35 0.35 0.35" diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1"/></visual>
<default><default class="visual"><geom contype="0" conaffinity="0" group="1"/></default></default>
<asset>
<texture name="sky" type="skybox" builtin="gradient" rgb1="1 1 1" rgb2="0.78 0.84 0.9"
 width="64" height="64"/>
<texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.72 0.74 0.77"
 width="256" height="256"/>
<material name="floor" texture="grid" texrepeat="6 6" reflectance="0.05"/>
</asset>
<worldbody>
<light name="key" pos="0.6 -1.2 2.2" dir="-0.3 0.5 -1" diffuse="0.8 0.8 0.8"/>
<light name="fill" pos="-1 1 1.5" dir="0.5 -0.5 -0.6" diffuse="0.35 0.35 0.35"/>
<geom name="floor" type="plane" pos="0 0 -0.35" size="1.5 1.5 0.05" material="floor"
 class="visual"/>
<geom name="base" type="cylinder" pos="0 0 -0.18" size="0.09 0.17" rgba="0.2 0.22 0.26 1"
 class="visual"/>
{tree}</worldbody>
<actuator>
{actuators}
</actuator>
</mujoco>
"""


def build_wam7_model(
    differences: PlantDifferences | None = None,
    timestep: float = 5e-4,
    links: Sequence[DHLink] | None = None,
    scene: Scene | None = None,
) -> mujoco.MjModel:
    """Compile :func:`wam7_mjcf` (with the obstacles of ``scene``) into an ``MjModel``."""
    xml = wam7_mjcf(links=links, differences=differences, timestep=timestep, scene=scene)
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:  # MuJoCo reports XML/compile errors as ValueError
        raise SelfmotionError(f"MuJoCo could not compile the WAM model: {exc}") from None
