"""The torque law (41) of one step as an affine map of that step's qd_ref.

Given the measured state (q, qd), the task rows (J, e) and the controller's
previous reference qd_ref,k-1 (its ``memory``, [qd_ref (n) | has-previous
flag]), the discrete torque law of control/torque.py and docs/discrete_time.md
is affine in this step's qd_ref = x (rad/s):

    qdd_ref = (x - p) / dt                     with a previous reference p, else 0
    qd_cmd  = x + c (x - p)                    c = 1/2 (midpoint hold) with p, else 0
    tau     = M qdd_ref [feed-forward on] + Vm qd_cmd + G + F(qd)
              + K (qd_cmd - qd) + J^T e        (40), (41), N m

so tau = A x + b with

    A = f M / dt + (1 + c) (Vm + K)                                   (N m s/rad)
    b = G + F(qd) - K qd + J^T e - f M p / dt - c (Vm + K) p          (N m)

f = 1 with the acceleration feed-forward and a previous reference, else 0;
the held command itself is qd_cmd = (1 + c) x - c p (``hold_gain``,
``hold_offset``);
Vm = Vm(q, qd) at the measured state, K = diag(gain). This assumes the step
is OK (a step that is not OK sends tau = 0 and keeps no reference,
control.stages.hold_stage). The map is what a resolver needs to put the
effort limits on its own decision variable (methods/torque_qp.py); the torque
the controller sends is still computed by control.stages, and
tests/control/test_torque_map.py checks A x + b against it to 1e-9.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.methods.base import TorqueMap
from selfmotion.robot.model import RobotModel

__all__ = ["torque_map"]


def torque_map(
    model: RobotModel,
    q: FloatArray,
    qd: FloatArray,
    jac: FloatArray,
    e: FloatArray,
    gain: FloatArray,
    memory: FloatArray,
    dt: float,
    midpoint: bool,
    feedforward: bool,
) -> TorqueMap:
    """The :class:`TorqueMap` tau = A qd_ref + b (module docstring) of this step.

    model: the controller's model (M, Vm, G, F of (3)); q (rad), qd (rad/s):
    the measured state; jac (m, n), e (m,): the task rows of (41); gain: K
    (N m s/rad); memory: the controller's [previous qd_ref | flag] before this
    step; dt (s); midpoint: the midpoint reference hold; feedforward: the
    M qdd_ref term of (40).
    """
    n = q.size
    has_prev = memory[n] != 0.0
    prev = memory[:n]
    mass = model.mass_matrix(q)
    damp = model.coriolis_matrix(q, qd) + np.diag(gain)  # Vm + K, multiplies qd_cmd
    c = 0.5 if (midpoint and has_prev) else 0.0
    f = 1.0 if (feedforward and has_prev) else 0.0
    a = (f / dt) * mass + (1.0 + c) * damp
    b = model.gravity(q) + model.friction(qd) - gain * qd + jac.T @ e
    if has_prev:
        b = b - (f / dt) * (mass @ prev) - c * (damp @ prev)
    return TorqueMap(a=a, b=b, hold_gain=1.0 + c, hold_offset=-c * prev)
