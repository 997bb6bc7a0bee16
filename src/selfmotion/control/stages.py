"""The stages of one control step and one plant step, each written once.

Both simulation loops, the real-time API and the Python controller objects
call these kernels; they allocate nothing (outputs into arguments).

* :func:`hold_stage`: the reference hold of docs/discrete_time.md: qdd_ref is
  the backward difference of qd_ref (zero without a previous reference),
  qd_cmd = qd_ref + (dt/2) qdd_ref with the midpoint hold, else qd_ref;
* :func:`torque_stage`: the torque law (41), tau = Y phi + K r + J^T e with
  Y phi = M qdd_ref + Vm(q, qd) qd_cmd + G (40) given as one vector (from
  matrices or from a recursive inverse dynamics) plus F(qd), r = qd_cmd - qd;
* :func:`plant_substep`: one linearly implicit Euler step of (3) with the
  stiff K r and the viscous friction implicit (sim/plant.py):
  (M + h D) dqd = h (tau - K (qd - qd_meas) - b(q, qd) - F(qd)), D = K + B,
  qd+ = qd + dqd, q+ = q + h qd+.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.cholesky import cholesky_factor_at, cholesky_solve_factored_at
from selfmotion.core.jit import njit
from selfmotion.robot.friction import friction_term

__all__ = [
    "hold_stage",
    "matrix_y_phi",
    "plant_substep",
    "torque_stage",
]


@njit(cache=True, inline="always", error_model="numpy")
def hold_stage(
    qd_ref: np.ndarray,
    ok: bool,
    mem: np.ndarray,
    dt: float,
    midpoint: bool,
    qd_cmd: np.ndarray,
    qdd_ref: np.ndarray,
) -> None:
    """(qd_cmd, qdd_ref) from this step's qd_ref and the previous one kept in ``mem``.

    mem = [qd_ref of the previous OK step (n) | has-previous flag]. A step
    that is not OK uses no previous reference and leaves mem unchanged.
    """
    n = qd_ref.size
    has_prev = ok and mem[n] != 0.0
    for i in range(n):
        qdd_ref[i] = (qd_ref[i] - mem[i]) / dt if has_prev else 0.0
        qd_cmd[i] = qd_ref[i] + 0.5 * dt * qdd_ref[i] if midpoint else qd_ref[i]
    if ok:
        for i in range(n):
            mem[i] = qd_ref[i]
        mem[n] = 1.0



@njit(cache=True, inline="always", error_model="numpy")
def torque_stage(
    y_phi: np.ndarray,
    viscous: np.ndarray,
    coulomb: np.ndarray,
    gain: np.ndarray,
    qd_cmd: np.ndarray,
    qd: np.ndarray,
    jac: np.ndarray,
    e: np.ndarray,
    tau: np.ndarray,
) -> None:
    """tau = [M qdd_ref + Vm qd_cmd + G] + F(qd) + K (qd_cmd - qd) + J^T e (41), N m.

    ``y_phi`` is the bracket (40) without friction.
    """
    n = qd.size
    m = e.size
    for i in range(n):
        s = 0.0
        for r in range(m):
            s += jac[r, i] * e[r]
        f = friction_term(viscous[i], coulomb[i], qd[i])
        tau[i] = y_phi[i] + f + gain[i] * (qd_cmd[i] - qd[i]) + s


@njit(cache=True, error_model="numpy")
def matrix_y_phi(
    mass: np.ndarray,
    coriolis: np.ndarray,
    gravity: np.ndarray,
    qdd_ref: np.ndarray,
    qd_cmd: np.ndarray,
    out: np.ndarray,
) -> None:
    """M qdd_ref + Vm qd_cmd + G from the matrices (the Pinocchio path)."""
    n = gravity.size
    for i in range(n):
        s = gravity[i]
        for j in range(n):
            s += mass[i, j] * qdd_ref[j] + coriolis[i, j] * qd_cmd[j]
        out[i] = s


@njit(cache=True, inline="always", error_model="numpy")
def plant_substep(
    mass: np.ndarray,
    bias: np.ndarray,
    viscous: np.ndarray,
    coulomb: np.ndarray,
    tau: np.ndarray,
    gain: np.ndarray,
    qd_meas: np.ndarray,
    h: float,
    q: np.ndarray,
    qd: np.ndarray,
    ws: np.ndarray,
) -> bool:
    """One implicit substep of length h (s), q and qd updated in place; False if M + h D is not PD.

    bias = Vm(q, qd) qd + G(q) at the substep's start; the torque applied is
    tau - K (qd+ - qd_meas) (the velocity loop closed at the end of the step).
    Uses 2 n^2 + n entries of ws.
    """
    n = qd.size
    low = n * n  # ws: lhs (n, n) at 0, its factor at low, rhs at 2 n^2, row-major
    rhs = 2 * n * n
    for i in range(n):
        for j in range(n):
            ws[i * n + j] = mass[i, j]
        ws[i * n + i] += h * (gain[i] + viscous[i])
        f = friction_term(viscous[i], coulomb[i], qd[i])
        ws[rhs + i] = h * (tau[i] - gain[i] * (qd[i] - qd_meas[i]) - bias[i] - f)
    if not cholesky_factor_at(ws, 0, ws, low, n):
        return False
    cholesky_solve_factored_at(ws, low, n, ws, rhs, 1)
    for i in range(n):
        qd[i] += ws[rhs + i]
        q[i] += h * qd[i]
    return True
