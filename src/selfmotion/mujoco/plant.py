"""The WAM on MuJoCo behind the loop's Plant protocol (like ``RigidBodyPlant``).

What the controller sees and what the arm does over one control period dt
(2 ms, the WAM's 500 Hz):

* Zero-order hold: the command is held for dt while MuJoCo takes ``substeps``
  steps of h = dt / substeps (implicit-in-velocity integrator "implicitfast").
* Measurement (:class:`EncoderModel`): the motor angles theta = J2MP q are
  quantised to the encoder resolution 2 pi / counts (rad at the motor), mapped
  back, q_m = J2MP^-1 theta_quantised; the velocity is the backward difference
  of q_m filtered by a first-order low pass,
  v_k = v_{k-1} + a ((q_m,k - q_m,k-1)/dt - v_{k-1}),  a = 1 - exp(-omega_c dt).
  ``plant.q`` and ``plant.qd`` are these measured values; ``true_q`` and
  ``true_qd`` are MuJoCo's state.
* The velocity feedback K r of (41), tau = Y phi + J^T e + K (qd_ref - qd):
  - ``velocity_loop="analog"`` (default): the controller's K (its
    ``velocity_gain``) becomes a MuJoCo velocity servo, kv = K, ctrl = qd_ref,
    integrated implicitly at every physics step on the *true* velocity, and the
    motor actuator holds the rest, tau - K (qd_ref - qd_measured). This stands
    for a velocity loop closed much faster than 500 Hz (an analogue or
    current-amplifier-level loop). The real WAM has no such loop; see
    docs/experiment.md for what this choice means.
  - ``velocity_loop="digital"``: the whole tau is held for dt, K acting on the
    measured, filtered velocity as the WAM's 500 Hz loop would. With K = 40 the
    wrist (M_77 ~ 4e-4 kg m^2) has dt K / M_77 ~ 200 >> 2: unstable, and the
    safety system is expected to trip; nothing is done to hide that.

``last_applied`` holds the joint torque (N m) the actuators produced in each
physics step of the last period (for the current monitor), with the servo force
evaluated at the step's end velocity as the implicit integrator applies it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from selfmotion.control.torque import ControlOutput
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray, as_vector
from selfmotion.robot.wam import J2MP

__all__ = [
    "ENCODER_COUNTS",
    "VELOCITY_CUTOFF",
    "EncoderModel",
    "MujocoPlant",
    "VelocityLoop",
]

VelocityLoop = Literal["analog", "digital"]
_HUGE = 1e10  # MuJoCo's mjMAXVAL: larger controls are rejected as unstable
_INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADCTRL,
)

# Our choices for the sensing (docs/experiment.md): 4096 counts per motor
# revolution (to our knowledge the WAM pucks' encoders; not in the reference
# sheet) and a first-order velocity filter at 180 rad/s, a corner that appears,
# commented out, next to the joint-velocity filter in libbarrett-based WAM code.
ENCODER_COUNTS = 4096
VELOCITY_CUTOFF = 180.0


@dataclass(frozen=True)
class EncoderModel:
    """Joint sensing: motor-encoder quantisation and filtered differencing.

    counts: encoder counts per motor revolution (None: no quantisation);
    cutoff: low-pass corner omega_c (rad/s) of the velocity filter (None: no
    filter; with counts also None the plant reports MuJoCo's true q and qd).
    transmission: motor angle = transmission @ q (J2MP of the WAM).
    """

    counts: int | None = ENCODER_COUNTS
    cutoff: float | None = VELOCITY_CUTOFF
    transmission: tuple[tuple[float, ...], ...] = J2MP

    @classmethod
    def ideal(cls) -> EncoderModel:
        """Perfect sensing: the controller sees MuJoCo's q and qd."""
        return cls(counts=None, cutoff=None)

    def quantise(self, q: FloatArray) -> FloatArray:
        """q_m = T^-1 round(T q / step) step, step = 2 pi / counts (rad at the motor)."""
        if self.counts is None:
            return np.array(q, dtype=float)
        t = np.asarray(self.transmission, dtype=float)
        step = 2.0 * np.pi / self.counts
        theta = np.round(t @ q / step) * step
        return np.asarray(np.linalg.solve(t, theta), dtype=float)

    def velocity(
        self, previous: FloatArray, q_new: FloatArray, q_old: FloatArray, dt: float
    ) -> FloatArray:
        """v_k = v_{k-1} + a ((q_m,k - q_m,k-1)/dt - v_{k-1}), a = 1 - exp(-omega_c dt)
        (rad/s); without a cutoff, the plain backward difference."""
        raw = (q_new - q_old) / dt
        if self.cutoff is None:
            return np.asarray(raw, dtype=float)
        a = 1.0 - np.exp(-self.cutoff * dt)
        return np.asarray(previous + a * (raw - previous), dtype=float)


class MujocoPlant:
    """A MuJoCo arm driven by the loop's torque commands (Plant protocol).

    The plant owns ``model``: it sets the physics timestep (dt / substeps) and
    the velocity servo gains (kv = the command's K, or 0) at every ``apply``,
    so do not share one ``MjModel`` between plants. The model needs actuators
    ``tau1..n`` and ``vel1..n`` as written by :func:`wam7_mjcf`.
    """

    needs_torque = True

    def __init__(
        self,
        model: mujoco.MjModel,
        substeps: int = 4,
        encoder: EncoderModel | None = None,
        velocity_loop: VelocityLoop = "analog",
    ) -> None:
        if substeps < 1:
            raise SelfmotionError(f"substeps must be >= 1, got {substeps}")
        if velocity_loop not in ("analog", "digital"):
            raise SelfmotionError(
                f"unknown velocity loop {velocity_loop!r}: use 'analog' or 'digital'"
            )
        self.model = model
        self.data = mujoco.MjData(model)
        self.n = int(model.nv)
        self.substeps = substeps
        self.encoder = encoder if encoder is not None else EncoderModel()
        self.velocity_loop: VelocityLoop = velocity_loop
        self._tau_ids = np.array([model.actuator(f"tau{i + 1}").id for i in range(self.n)])
        self._vel_ids = np.array([model.actuator(f"vel{i + 1}").id for i in range(self.n)])
        self.q = np.zeros(self.n)
        self.qd = np.zeros(self.n)
        self.last_applied = np.zeros((substeps, self.n))
        self.last_times = np.zeros(substeps)
        self.diverged = False
        self._q_prev = np.zeros(self.n)

    # ----------------------------------------------------------------- state
    @property
    def true_q(self) -> FloatArray:
        return np.array(self.data.qpos, dtype=float)

    @property
    def true_qd(self) -> FloatArray:
        return np.array(self.data.qvel, dtype=float)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def reset(self, q0: FloatArray, qd0: FloatArray) -> None:
        """Put the arm at (q0, qd0), t = 0; the velocity filter starts at qd0."""
        q0v = as_vector(q0, self.n, "q0")
        qd0v = as_vector(qd0, self.n, "qd0")
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = q0v
        self.data.qvel[:] = qd0v
        mujoco.mj_forward(self.model, self.data)
        self.q = self.encoder.quantise(q0v)
        self.qd = qd0v.copy()
        self._q_prev = self.q.copy()
        self.diverged = False
        self.last_applied = np.zeros((self.substeps, self.n))
        self.last_times = np.zeros(self.substeps)

    # --------------------------------------------------------------- command
    def apply(self, command: ControlOutput, dt: float) -> None:
        """Hold ``command`` for dt (ZOH), step MuJoCo, then measure."""
        if not np.isfinite(dt) or dt <= 0.0:
            raise SelfmotionError(f"dt must be > 0 s, got {dt!r}")
        m, d = self.model, self.data
        m.opt.timestep = dt / self.substeps
        tau = np.asarray(command.tau, dtype=float)
        if self.velocity_loop == "analog":
            gain = np.asarray(command.velocity_gain, dtype=float)
            qd_ref = np.asarray(command.qd_ref, dtype=float)
            held = tau - gain * (qd_ref - self.qd)  # the rest of (41), held for dt
        else:
            gain = np.zeros(self.n)
            qd_ref = np.zeros(self.n)
            held = tau
        m.actuator_gainprm[self._vel_ids, 0] = gain
        m.actuator_biasprm[self._vel_ids, 2] = -gain
        if not (np.all(np.abs(held) < _HUGE) and np.all(np.abs(qd_ref) < _HUGE)):
            self._diverge()
            return
        d.ctrl[self._tau_ids] = held
        d.ctrl[self._vel_ids] = qd_ref
        bad_before = self._bad_count()
        for s in range(self.substeps):
            mujoco.mj_step(m, d)
            self.last_applied[s] = held + gain * (qd_ref - d.qvel)
            self.last_times[s] = d.time
        if self._bad_count() > bad_before or not (
            np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
        ):
            self._diverge()
            return
        self._measure(dt)

    def _bad_count(self) -> int:
        """MuJoCo's count of numerical-instability warnings so far."""
        w = self.data.warning
        return sum(int(w[k].number) for k in _INSTABILITY_WARNINGS)

    def _diverge(self) -> None:
        """MuJoCo zeroes a bad control and resets the state after a blow-up;
        report NaN instead, so the monitor stops the run rather than the arm
        jumping back to its home pose."""
        self.diverged = True
        self.q = np.full(self.n, np.nan)
        self.qd = np.full(self.n, np.nan)

    def _measure(self, dt: float) -> None:
        enc = self.encoder
        q_m = enc.quantise(self.true_q)
        if enc.cutoff is None and enc.counts is None:
            self.qd = self.true_qd  # ideal sensing
        else:
            self.qd = enc.velocity(self.qd, q_m, self._q_prev, dt)
        self.q = q_m
        self._q_prev = q_m.copy()
