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

Compiled form (:func:`torque_map_into`, the compiled step's
:func:`torque_map_stage`, only under the spec's ``r1`` flag, control.dispatch):
the same map from the recursive inverse dynamics at the step's frames,
ID(qd_r, qdd_r) = M qdd_r + Vm(q, qd) qd_r + G, which is affine in (qd_r,
qdd_r). With x = 0, b = ID(-c p, -f p / dt) + F(qd) + K (-c p - qd) + J^T e;
column j of A is the torque at x = e_j less the torque at x = 0,
ID((1 + c) e_j - c p, f (e_j - p) / dt) - ID(-c p, -f p / dt) + (1 + c) K_j e_j:
n + 1 passes of the recursion (O(n^2)), no matrix of (3) formed, and the
difference is exact up to round-off. It is written at the head of the
kernel's scratch in the layout of methods.kernel (``torque_map_size``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba.extending import overload

from selfmotion.control import pack as P
from selfmotion.control import variants as cv
from selfmotion.control.dispatch import literal_spec
from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray
from selfmotion.methods.base import TorqueMap
from selfmotion.methods.kernel import TM_A, TM_GAIN, TM_VALID
from selfmotion.robot.friction import friction_term
from selfmotion.robot.model import RobotModel

__all__ = ["torque_map", "torque_map_into", "torque_map_stage"]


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


@njit(cache=True, inline="always", error_model="numpy")
def torque_map_into(
    spec: str, chain: Any, fp: np.ndarray, ip: np.ndarray, hold: np.ndarray, qd: np.ndarray,
    jac: np.ndarray, e: np.ndarray, qd_r: np.ndarray, qdd_r: np.ndarray, y: np.ndarray,
    cws: np.ndarray, region: np.ndarray, dt: float,
) -> None:  # fmt: skip
    """The map of :func:`torque_map` into ``region`` (methods.kernel's layout), compiled
    (module docstring). hold: the controller's [previous qd_ref (n) | flag]; jac, e:
    the task rows of (41); cws: the chain workspace with the frames at q; qd_r, qdd_r,
    y: n-vectors of scratch. Friction and K are the packed controller's (fp, ip)."""
    n = qd.size
    m = e.size
    has_prev = hold[n] != 0.0
    c = 0.5 if (ip[P.I_MIDPOINT] != 0 and has_prev) else 0.0
    fd = (1.0 if (ip[P.I_FEEDFORWARD] != 0 and has_prev) else 0.0) / dt
    fo = ip[P.I_FRICTION]
    go = ip[P.I_GAIN]
    bo = TM_A + n * n
    oo = bo + n
    region[TM_VALID] = 1.0
    region[TM_GAIN] = 1.0 + c
    for i in range(n):
        qd_r[i] = -c * hold[i]
        qdd_r[i] = -fd * hold[i]
    cv.inverse_dynamics_stage(spec, chain, qd, qd_r, qdd_r, y, cws)
    for i in range(n):
        region[bo + i] = y[i]  # ID at x = 0, completed into b below
    for j in range(n):
        for i in range(n):
            qd_r[i] = -c * hold[i]
            qdd_r[i] = -fd * hold[i]
        qd_r[j] += 1.0 + c
        qdd_r[j] += fd
        cv.inverse_dynamics_stage(spec, chain, qd, qd_r, qdd_r, y, cws)
        for i in range(n):
            region[TM_A + i * n + j] = y[i] - region[bo + i]
        region[TM_A + j * n + j] += (1.0 + c) * fp[go + j]
    for i in range(n):
        s = 0.0
        for r in range(m):
            s += jac[r, i] * e[r]
        f = friction_term(fp[fo + i], fp[fo + n + i], qd[i])
        region[bo + i] += f + fp[go + i] * (-c * hold[i] - qd[i]) + s
        region[oo + i] = -c * hold[i]


def torque_map_stage(
    spec: str, fp: np.ndarray, ip: np.ndarray, mem: np.ndarray, qd: np.ndarray,
    jac: np.ndarray, e: np.ndarray, qd_r: np.ndarray, qdd_r: np.ndarray, y: np.ndarray,
    cws: np.ndarray, region: np.ndarray, dt: float, dynamic: bool,
) -> None:  # fmt: skip
    """The compiled step's torque map (:func:`torque_map_into`) at the head of ``region``
    (the kernel's scratch), compiled in only under the spec's ``r1`` flag; in
    kinematic mode (no torque) only the valid flag, 0. mem: the controller's
    memory, whose first n + 1 entries are the hold's previous reference."""
    raise NotImplementedError("compiled code only")


@overload(torque_map_stage, prefer_literal=True, jit_options={"error_model": "numpy"})
def _torque_map_stage(spec, fp, ip, mem, qd, jac, e, qd_r, qdd_r, y, cws, region, dt, dynamic):  # type: ignore[no-untyped-def]
    s = literal_spec(spec)
    if s is None:
        return None
    if not s.torque_map:

        def none(spec, fp, ip, mem, qd, jac, e, qd_r, qdd_r, y, cws, region, dt, dynamic):  # type: ignore[no-untyped-def]
            return None

        return none

    def impl(spec, fp, ip, mem, qd, jac, e, qd_r, qdd_r, y, cws, region, dt, dynamic):  # type: ignore[no-untyped-def]
        if not dynamic:
            region[TM_VALID] = 0.0
            return
        n = qd.size
        chain = P.unpack_chain(fp, ip[P.I_CHAIN], ip[P.I_EE_JOINT], n)
        torque_map_into(spec, chain, fp, ip, mem[0 : n + 1], qd, jac, e, qd_r, qdd_r, y, cws,
                        region, dt)  # fmt: skip

    return impl
