"""The resolver stage: one call that runs the kernel of any built-in method.

Each method's kernel lives with its method (control/apf_kernel.py,
baselines/*.py) and follows the contract in step/methods.py; this function
only chooses by id, so the compiled step, the real-time API and the compiled
loop reach every built-in method through one call.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from selfmotion.baselines.dls import resolve_dls
from selfmotion.baselines.gradient_projection import resolve_gradient_projection
from selfmotion.baselines.qp import resolve_qp
from selfmotion.baselines.task_priority import resolve_task_priority
from selfmotion.baselines.wln import resolve_wln
from selfmotion.baselines.wln_nullspace import resolve_wln_nullspace
from selfmotion.control.apf_kernel import resolve_apf
from selfmotion.control.fuzzy_limits_kernel import resolve_fuzzy_limits
from selfmotion.step import methods as M
from selfmotion.step import status as S


@njit(cache=True, error_model="numpy")
def resolve_stage(
    method: int,
    p: np.ndarray,
    mem: np.ndarray,
    ws: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    jac: np.ndarray,
    axes: np.ndarray,
    beta: np.ndarray,
    grad: np.ndarray,
    v: np.ndarray,
    dt: float,
    qd_ref: np.ndarray,
    w: np.ndarray,
    e_n: np.ndarray,
) -> int:
    """qd_ref, w, e_n of built-in method ``method`` (step.methods ids); a step.status code."""
    if method == M.APF:
        return resolve_apf(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n)
    if method == M.GRADIENT_PROJECTION:
        return resolve_gradient_projection(
            p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n
        )
    if method == M.WLN:
        return resolve_wln(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n)
    if method == M.WLN_NULLSPACE:
        return resolve_wln_nullspace(
            p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n
        )
    if method == M.DLS:
        return resolve_dls(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n)
    if method == M.TASK_PRIORITY:
        return resolve_task_priority(
            p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n
        )
    if method == M.QP:
        return resolve_qp(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n)
    if method == M.FUZZY_LIMITS:
        return resolve_fuzzy_limits(
            p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n
        )
    return S.INVALID_STATE
