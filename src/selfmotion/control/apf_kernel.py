"""The APF resolver (16), (26), (45) with the fuzzy W of Section 4.1 as one step kernel.

``resolve_apf`` follows the kernel contract of ``selfmotion.step.methods``
and computes what ``kernels.apf_resolve`` computes for ``ApfResolver``,
allocating nothing: the fuzzy engine is read from the packed parameter
vector and every temporary is a view of ``ws``. The products go through the
same BLAS calls as ``kernels.apf_resolve`` (``np.dot(a, b, out)``,
``step.linalg.weighted_pinv_blas``), so the results are bit for bit those of
the allocating kernel and the frozen golden logs still hold at 1e-12 (with
loop products (``step.linalg.weighted_pinv``, ``matvec``) the last-bit differences
grow to 1.3e-12 in tau over a 4 s closed-loop run).

Parameters ``p`` (float64; ints and flags stored as floats):

====  ==========================================================
p[0]  k_s, the APF gain of (22)
p[1]  1 = g of (45) (N^T, "eq45"), 0 = Section 5.1's g (N, "sec51")
p[2]  w_iterations, passes of the W <-> e_N fixed point (>= 1)
p[3]  input_scale of the fuzzy inputs (1 = rad/s)
p[4]  1 = adaptive (W = fuzzy(e_N)), 0 = W kept (W = I for the
      conventional controller)
p[5]  n, the number of joints the vector was built for
p[6]  offset of the packed fuzzy engine in p (= APF_HEADER), or 0
      when not adaptive
p[7]  products: 0 = BLAS, bit for bit kernels.apf_resolve (default);
      1 = loops (step.linalg.weighted_pinv, matvec): faster, equal
      to 1e-13 but not bit for bit
p[8:] the packed engine (``MamdaniEngine.packed``, layout
      ``kernels.ENG_*``: a 21-entry header of counts and offsets
      relative to the engine's start, then the 13 arrays of
      ``MamdaniEngine.arrays`` flattened row-major, ints as floats)
====  ==========================================================

Memory ``mem`` (n + 1): mem[0] = 1 once a previous W exists, mem[1:] = the
previous step's diagonal of W. A step starts from it (ones without one);
only an OK step writes it.

Outputs: on OK, qd_ref = J_w+ v + N g, w = the W used, e_N = N (g - qd) (20)
with that W. On SINGULAR (J W^-1 J^T not positive definite at any pass)
qd_ref = 0, w = the starting W, e_N = 0. On NO_RULE qd_ref = 0, w = the
starting W and e_N the one the failed inference was given.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from selfmotion import kernels
from selfmotion.step import linalg
from selfmotion.step.status import NO_RULE, OK, SINGULAR

APF_HEADER = 8
P_KS = 0
P_TRANSPOSE = 1
P_ITERATIONS = 2
P_INPUT_SCALE = 3
P_ADAPTIVE = 4
P_N = 5
P_ENGINE = 6
P_PRODUCTS = 7
PRODUCTS_BLAS = 0
PRODUCTS_LOOPS = 1


def pack_params(
    n: int,
    ks: float,
    transpose: bool,
    iterations: int,
    input_scale: float,
    engine: np.ndarray | None,
    products: int = PRODUCTS_BLAS,
) -> np.ndarray:
    """The parameter vector p of ``resolve_apf`` (engine: ``MamdaniEngine.packed`` or None)."""
    head = np.zeros(APF_HEADER)
    head[P_PRODUCTS] = products
    head[P_KS] = ks
    head[P_TRANSPOSE] = 1.0 if transpose else 0.0
    head[P_ITERATIONS] = iterations
    head[P_INPUT_SCALE] = input_scale
    head[P_N] = n
    if engine is None:
        return head
    head[P_ADAPTIVE] = 1.0
    head[P_ENGINE] = APF_HEADER
    return np.concatenate([head, engine])


@njit(cache=True)
def _mv(a: np.ndarray, x: np.ndarray, out: np.ndarray, loops: bool) -> None:
    """out = a x (BLAS dgemv as ``a @ x``, or loops)."""
    if loops:
        linalg.matvec(a, x, out)
    else:
        np.dot(a, x, out)


@njit(cache=True)
def _mv_t(a: np.ndarray, x: np.ndarray, out: np.ndarray, loops: bool) -> None:
    """out = a^T x (BLAS dgemv as ``a.T @ x``, or loops)."""
    if loops:
        linalg.matvec_t(a, x, out)
    else:
        np.dot(a.T, x, out)


@njit(cache=True)
def _pinv(
    jac: np.ndarray, w: np.ndarray, pinv: np.ndarray, proj: np.ndarray, ws: np.ndarray,
    loops: bool,
) -> bool:  # fmt: skip
    if loops:
        return linalg.weighted_pinv(jac, w, pinv, proj, ws)
    return linalg.weighted_pinv_blas(jac, w, pinv, proj, ws)


@njit(cache=True)
def _subtask_input(
    y: np.ndarray, js: np.ndarray, proj: np.ndarray, ks: float, transpose: bool,
    h: np.ndarray, g: np.ndarray, loops: bool,
) -> None:  # fmt: skip
    """g = -k_s N^T JJ^T y (45) if transpose, else -k_s N JJ^T y (Section 5.1); h scratch."""
    _mv_t(js, y, h, loops)
    if transpose:
        _mv_t(proj, h, g, loops)
    else:
        _mv(proj, h, g, loops)
    for i in range(g.size):
        g[i] = -ks * g[i]


@njit(cache=True)
def _null_error(proj: np.ndarray, g: np.ndarray, qd: np.ndarray, d: np.ndarray,
                e_n: np.ndarray, loops: bool) -> None:  # fmt: skip
    """e_N = N (g - qd) (20); d scratch."""
    for i in range(g.size):
        d[i] = g[i] - qd[i]
    _mv(proj, d, e_n, loops)


@njit(cache=True)
def resolve_apf(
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
    """APF resolution with y = exp(-k_s beta) (22), J_s (27), g (45) and fuzzy W (module doc)."""
    n = qd.size
    m = jac.shape[0]
    nb = beta.size
    ks = p[P_KS]
    transpose = p[P_TRANSPOSE] != 0.0
    iterations = int(p[P_ITERATIONS])
    scale = p[P_INPUT_SCALE]
    adaptive = p[P_ADAPTIVE] != 0.0
    loops = p[P_PRODUCTS] == PRODUCTS_LOOPS
    # scratch
    at = 0
    y = ws[at : at + nb]
    at += nb
    js = ws[at : at + nb * n].reshape((nb, n))
    at += nb * n
    pinv = ws[at : at + n * m].reshape((n, m))
    at += n * m
    proj = ws[at : at + n * n].reshape((n, n))
    at += n * n
    g = ws[at : at + n]
    at += n
    h = ws[at : at + n]
    at += n
    d = ws[at : at + n]
    at += n
    a = ws[at : at + n]
    at += n
    w0 = ws[at : at + n]
    at += n
    rest = ws[at:]

    has_prev = mem[0] != 0.0
    for i in range(n):
        w0[i] = mem[1 + i] if has_prev else 1.0
        w[i] = w0[i]
    for b in range(nb):
        y[b] = np.exp(-ks * beta[b])
        for j in range(n):
            js[b, j] = -ks * (y[b] * grad[b, j])  # (27)
    if not _pinv(jac, w, pinv, proj, rest, loops):
        return _fail(w0, qd_ref, w, e_n, True)
    _subtask_input(y, js, proj, ks, transpose, h, g, loops)
    if adaptive:
        engine = p[int(p[P_ENGINE]) :]
        for _ in range(iterations):
            _null_error(proj, g, qd, d, e_n, loops)
            total = 0.0
            for i in range(n):
                a[i] = np.abs(e_n[i]) * scale
                total += a[i]
            if not kernels.mamdani_into(a, total, engine, w, rest):
                return _fail(w0, qd_ref, w, e_n, False)
            if not _pinv(jac, w, pinv, proj, rest, loops):
                return _fail(w0, qd_ref, w, e_n, True)
            _subtask_input(y, js, proj, ks, transpose, h, g, loops)
    _mv(pinv, v, d, loops)
    _mv(proj, g, h, loops)
    for i in range(n):
        qd_ref[i] = d[i] + h[i]
    _null_error(proj, g, qd, d, e_n, loops)
    mem[0] = 1.0
    for i in range(n):
        mem[1 + i] = w[i]
    return OK


@njit(cache=True)
def _fail(
    w0: np.ndarray, qd_ref: np.ndarray, w: np.ndarray, e_n: np.ndarray, singular: bool
) -> int:
    """Outputs of a failed step (module doc); the memory is left as it was."""
    for i in range(w0.size):
        qd_ref[i] = 0.0
        w[i] = w0[i]
        if singular:
            e_n[i] = 0.0
    return SINGULAR if singular else NO_RULE
