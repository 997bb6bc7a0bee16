"""Tiny kernels of the methods.kernel shape, cheap to compile (tests/control/test_prewarm.py,
tests/control/test_kernel_pointer.py)."""

from __future__ import annotations

from selfmotion.core.jit import njit

__all__ = ["scaled_kernel", "zero_kernel"]


@njit(cache=True, error_model="numpy")
def zero_kernel(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n):  # type: ignore[no-untyped-def]
    qd_ref[:] = 0.0
    return 0


@njit(cache=True, error_model="numpy")
def scaled_kernel(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n):  # type: ignore[no-untyped-def]
    """qd_ref = J^T v * p[0] + dt q, w = qd, mem[0] += 1; status 3 (a non-OK code) for p[0] < 0."""
    if p[0] < 0.0:
        return 3
    for i in range(q.size):
        s = 0.0
        for r in range(v.size):
            s += jac[r, i] * v[r]
        qd_ref[i] = s * p[0] + dt * q[i]
        w[i] = qd[i]
    mem[0] += 1.0
    return 0
