"""The ``fuzzy_limits`` resolver as one step kernel: fuzzy W from the joint limits, then APF.

A step is two APF resolutions (16), (26), (45), both ``apf_kernel.resolve_apf``
itself (W "kept", not adaptive, so no APF equation is written twice):

1. with W = I: the conventional controller's reference qd0 at this state;
2. with W = diag(w_i), each w_i one Mamdani inference (``fuzzy.compiled.mamdani_at``:
   min / product / max / centroid (32), the engine of the paper's Section 4.1)
   on two inputs of joint i:

       d_i = min(q_i - q_i^min, q_i^max - q_i) / h_i            (dimensionless)
       r_i = -(d d_i / dt) under qd0 = -+ qd0_i / h_i            (1/s)

   with h_i = (q_i^max - q_i^min) / 2: d_i is the distance to the nearer limit
   as a fraction of the half range (1 at mid-range, 0 at a limit, < 0 beyond),
   r_i how fast the unweighted command would shrink it (> 0: drives the joint
   toward its nearer limit). The rule base and the sets are in
   ``selfmotion.methods.fuzzy_limits`` and docs/fuzzy.md.

Why the rate of qd0 and not of the measured qd: a heavy w_i slows joint i, so
a rate taken from qd says "not approaching" one step later and the weight
drops again; with the stiff velocity loop of (41) that loop of W -> qd -> W
chatters at the control rate (measured: w jumping 1 -> 6000 -> 1 in 5 ms and
5e4 N m torques on a large-error start). qd0 depends on the state and the
task only, not on W, so the weight says what the task asks of the joint.

``resolve_fuzzy_limits`` follows the kernel contract of
``selfmotion.methods.kernel``. Parameters ``p`` (float64):

=====================  ================================================
p[0:8]                 the APF header of ``apf_kernel`` (``pack_params``
                       with no engine: adaptive = 0)
p[8 : 8 + n]           q_min (rad)
p[8 + n : 8 + 2 n]     q_max (rad)
p[8 + 2 n :]           the packed engine (``MamdaniEngine.packed``)
=====================  ================================================

Memory ``mem`` (n + 1): that of ``resolve_apf``, [1, the W of the last
step]; W is recomputed at every step, so nothing is carried between steps.

Outputs: as ``resolve_apf`` for step 2 (qd_ref = J_w+ v + N g, w = the fuzzy
W, e_N (20) with it). A SINGULAR first step is returned as it is (qd_ref = 0,
w = ones). NO_RULE (qd_ref = 0, w = ones, e_N = 0) when an inference has no
rule firing, which the rule base only allows for a non-finite q or qd0.
"""

from __future__ import annotations

import numpy as np

from selfmotion.core.jit import njit
from selfmotion.core.status import NO_RULE, OK
from selfmotion.fuzzy import compiled as fz
from selfmotion.methods.apf_kernel import APF_HEADER, P_N, resolve_apf

__all__ = [
    "fuzzy_limit_weights_into",
    "limit_input",
    "limit_inputs_into",
    "pack_params",
    "resolve_fuzzy_limits",
]


def pack_params(
    apf_header: np.ndarray, lower: np.ndarray, upper: np.ndarray, engine: np.ndarray
) -> np.ndarray:
    """p of ``resolve_fuzzy_limits`` (layout in the module doc).

    ``apf_header``: ``apf_kernel.pack_params(n, ks, transpose, 1, 1.0, None,
    products)`` (W not adaptive); ``engine``: ``MamdaniEngine.packed``.
    """
    head = np.asarray(apf_header, dtype=float)
    return np.concatenate(
        [head[:APF_HEADER], np.asarray(lower, float), np.asarray(upper, float), engine]
    )


@njit(cache=True, inline="always", error_model="numpy")
def limit_input(qi: float, qdi: float, lower: float, upper: float) -> tuple[float, float]:
    """(d_i, r_i) of one joint at q_i moving at qd_i: distance to the nearer limit / half
    range, and its rate of decrease (1/s; > 0 approaching the nearer limit)."""
    half = 0.5 * (upper - lower)
    below = qi - lower
    above = upper - qi
    if below <= above:  # the lower limit is the nearer one
        return below / half, -qdi / half
    return above / half, qdi / half


@njit(cache=True, error_model="numpy")
def limit_inputs_into(
    q: np.ndarray, qd: np.ndarray, lower: np.ndarray, upper: np.ndarray,
    d: np.ndarray, r: np.ndarray,
) -> None:  # fmt: skip
    """d (n,) and r (n,) of :func:`limit_input` for every joint."""
    for i in range(q.size):
        d[i], r[i] = limit_input(q[i], qd[i], lower[i], upper[i])


@njit(cache=True, inline="always", error_model="numpy")
def _weights_at(
    q: np.ndarray, qd0: np.ndarray, p: np.ndarray, n: int, engine: np.ndarray,
    mem: np.ndarray, ws: np.ndarray,
) -> bool:  # fmt: skip
    """The fuzzy W at (q, qd0) into mem[1 : 1 + n] (mem[0] = 1); ws[0] and ws[2:] scratch."""
    lo = APF_HEADER
    hi = APF_HEADER + n
    for i in range(n):
        ws[0], rate = limit_input(q[i], qd0[i], p[lo + i], p[hi + i])
        # one joint: input 1 = d_i at ws[0], input 2 = r_i, crisp w_i into ws[1]
        # int(): bare constants are literal types to numba, one more compile of the
        # inference than the APF kernel's
        w0, w1, w2 = int(0), int(1), int(2)  # noqa: UP018, RUF046
        if not fz.mamdani_at(ws, w0, w1, rate, engine, ws[1:2], ws, w2):
            return False
        mem[1 + i] = ws[1]
    mem[0] = 1.0
    return True


@njit(cache=True, error_model="numpy")
def fuzzy_limit_weights_into(
    q: np.ndarray, qd0: np.ndarray, p: np.ndarray, w: np.ndarray, ws: np.ndarray
) -> bool:
    """The diagonal of W of ``resolve_fuzzy_limits`` at q for the unweighted reference qd0
    into w; ws scratch (2 + ``fuzzy.compiled.mamdani_scratch`` of the engine's set counts)."""
    n = q.size
    mem = np.empty(n + 1)  # a helper for tests and the Python API, not the loop path
    ok = _weights_at(q, qd0, p, n, p[APF_HEADER + 2 * n :], mem, ws)
    for i in range(n):
        w[i] = mem[1 + i]
    return ok


@njit(cache=True, error_model="numpy")
def resolve_fuzzy_limits(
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
    """APF resolution (16), (26), (45) with W = fuzzy(d, r) of the limits (module doc)."""
    n = int(p[P_N])
    mem[0] = 0.0  # no previous W: resolve_apf starts from, and keeps, W = I
    code = resolve_apf(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n)
    if code != OK:
        return code
    if not _weights_at(q, qd_ref, p, n, p[APF_HEADER + 2 * n :], mem, ws):
        for i in range(n):
            qd_ref[i] = 0.0
            w[i] = 1.0
            e_n[i] = 0.0
        mem[0] = 0.0
        return NO_RULE
    return resolve_apf(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n)
