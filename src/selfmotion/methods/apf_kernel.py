"""The APF resolver (16), (26), (45) with the fuzzy W of Section 4.1 as one step kernel.

``resolve_apf`` follows the kernel contract of ``selfmotion.methods.kernel``
and computes what ``tests.reference_kernels.apf_resolve`` computes for ``ApfResolver``,
allocating nothing: the fuzzy engine is read from the packed parameter
vector and every temporary lives in ``ws`` at a fixed offset (no array
views on the loop path). The products go through the same BLAS calls as
``tests.reference_kernels.apf_resolve`` (``np.dot(a, b, out)``,
``core.pinv.weighted_pinv_blas``), so the results are bit for bit
those of the allocating kernel and the frozen golden logs still hold at
1e-12 (with loop products (``core.pinv.weighted_pinv_at``,
``core.matvec.matvec_at``) the last-bit differences grow to 1.3e-12 in tau
over a 4 s closed-loop run).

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
p[7]  products: 0 = BLAS, bit for bit tests.reference_kernels.apf_resolve (default);
      1 = loops (core.pinv.weighted_pinv_only_at, core.matvec.matvec_at, and N
      applied as x - J_w+ (J x) without forming it, null_apply_at):
      faster, equal to about 1e-13 but not bit for bit
p[8:] the packed engine (``MamdaniEngine.packed``, layout
      ``fuzzy.packed.ENG_*``: a 21-entry header of counts and offsets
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

from selfmotion.core import matvec
from selfmotion.core import pinv as wp
from selfmotion.core.jit import njit
from selfmotion.core.status import NO_RULE, OK, SINGULAR
from selfmotion.fuzzy import compiled as fz

__all__ = [
    "APF_HEADER",
    "PRODUCTS_BLAS",
    "PRODUCTS_LOOPS",
    "P_ADAPTIVE",
    "P_ENGINE",
    "P_INPUT_SCALE",
    "P_ITERATIONS",
    "P_KS",
    "P_N",
    "P_PRODUCTS",
    "P_TRANSPOSE",
    "pack_params",
    "resolve_apf",
]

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


# The temporaries live in ws at fixed offsets (resolve_apf); the helpers take
# (array, offset) pairs so that the loop products create no array views
# (the ``*_at`` kernels of core.pinv and core.matvec). The BLAS path
# makes its views here, for the np.dot calls of tests.reference_kernels.apf_resolve.


@njit(cache=True, inline="always", error_model="numpy")
def _mv(
    a: np.ndarray, ao: int, rows: int, cols: int, x: np.ndarray, xo: int,
    out: np.ndarray, oo: int, loops: bool,
) -> None:  # fmt: skip
    """out = A x, A the (rows, cols) block of a at ao (BLAS dgemv as ``a @ x``, or loops)."""
    if loops:
        matvec.matvec_at(a, ao, rows, cols, x, xo, out, oo)
    else:
        np.dot(a[ao : ao + rows * cols].reshape((rows, cols)), x[xo : xo + cols],
               out[oo : oo + rows])  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def _mv_t(
    a: np.ndarray, ao: int, rows: int, cols: int, x: np.ndarray, xo: int,
    out: np.ndarray, oo: int, loops: bool,
) -> None:  # fmt: skip
    """out = A^T x, A the (rows, cols) block of a at ao (BLAS dgemv as ``a.T @ x``, or loops)."""
    if loops:
        matvec.matvec_t_at(a, ao, rows, cols, x, xo, out, oo)
    else:
        np.dot(a[ao : ao + rows * cols].reshape((rows, cols)).T, x[xo : xo + rows],
               out[oo : oo + cols])  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def _pinv(jac: np.ndarray, w: np.ndarray, ws: np.ndarray, po: int, no: int, so: int,
          loops: bool) -> bool:  # fmt: skip
    """J_w+ into ws[po:] (n, m) and, on the BLAS path, N into ws[no:] (n, n); scratch ws[so:]."""
    if loops:  # N is applied as I - J_w+ J (_apply_n), never formed
        return wp.weighted_pinv_only_at(jac, w, ws, po, ws, so)
    m, n = jac.shape
    return wp.weighted_pinv_blas(
        jac, w, ws[po : po + n * m].reshape((n, m)), ws[no : no + n * n].reshape((n, n)), ws[so:]
    )


@njit(cache=True, inline="always", error_model="numpy")
def _apply_n(
    jac: np.ndarray, ws: np.ndarray, po: int, no: int, x: np.ndarray, xo: int, out: np.ndarray,
    oo: int, transpose: bool, loops: bool,
) -> None:  # fmt: skip
    """out = N x (N^T x if transpose): on the loop path as x - J_w+ (J x) from J_w+ at ws[po:]
    (core.pinv.null_apply_at), on the BLAS path with the N formed at ws[no:]."""
    n = jac.shape[1]
    if loops:
        wp.null_apply_at(jac, ws, po, x, xo, out, oo, transpose)
    elif transpose:
        _mv_t(ws, no, n, n, x, xo, out, oo, False)
    else:
        _mv(ws, no, n, n, x, xo, out, oo, False)


@njit(cache=True, inline="always", error_model="numpy")
def _subtask_input(
    jac: np.ndarray, ws: np.ndarray, yo: int, jo: int, po: int, no: int, nb: int, n: int,
    ks: float, transpose: bool, ho: int, go: int, loops: bool,
) -> None:  # fmt: skip
    """g = -k_s N^T JJ^T y (45) if transpose, else -k_s N JJ^T y (Section 5.1), into ws[go:];
    y, JJ (nb, n), J_w+ and N at yo, jo, po, no in ws; h = JJ^T y left at ws[ho:]."""
    _mv_t(ws, jo, nb, n, ws, yo, ws, ho, loops)
    _project_input(jac, ws, po, no, n, ks, transpose, ho, go, loops)


@njit(cache=True, inline="always", error_model="numpy")
def _project_input(
    jac: np.ndarray, ws: np.ndarray, po: int, no: int, n: int, ks: float, transpose: bool,
    ho: int, go: int, loops: bool,
) -> None:  # fmt: skip
    """The second half of :func:`_subtask_input`: g = -k_s N^T h (or N h) from h = JJ^T y
    at ws[ho:], which does not depend on W (a new W needs only this half)."""
    _apply_n(jac, ws, po, no, ws, ho, ws, go, transpose, loops)
    for i in range(n):
        ws[go + i] = -ks * ws[go + i]


@njit(cache=True, inline="always", error_model="numpy")
def _null_error(jac: np.ndarray, ws: np.ndarray, po: int, no: int, go: int, qd: np.ndarray,
                do: int, e_n: np.ndarray, loops: bool) -> None:  # fmt: skip
    """e_N = N (g - qd) (20), J_w+, N and g at po, no, go in ws; ws[do:] scratch."""
    n = qd.size
    for i in range(n):
        ws[do + i] = ws[go + i] - qd[i]
    _apply_n(jac, ws, po, no, ws, do, e_n, 0, False, loops)


# Not inlined: one compiled function shared by the compiled loop (which calls it
# through a function pointer), the real-time step and the Python resolver, so a
# cold start compiles it once; inlining it saved ~0.1 us a step but copied it
# into every caller's compile.
@njit(cache=True, error_model="numpy")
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
    # scratch offsets in ws
    yo = 0  # y (nb)
    jo = yo + nb  # JJ (nb, n)
    po = jo + nb * n  # J_w+ (n, m)
    no = po + n * m  # N (n, n)
    go = no + n * n  # g (n)
    ho = go + n  # h (n)
    do = ho + n  # d (n)
    ao = do + n  # a (n): fuzzy inputs
    wo = ao + n  # w0 (n): the starting W
    uo = wo + n  # the W of the current J_w+ and N (n)
    rest = uo + n

    has_prev = mem[0] != 0.0
    for i in range(n):
        w0 = mem[1 + i] if has_prev else 1.0
        ws[wo + i] = w0
        w[i] = w0
    for b in range(nb):
        yb = np.exp(-ks * beta[b])
        ws[yo + b] = yb
        for j in range(n):
            ws[jo + b * n + j] = -ks * (yb * grad[b, j])  # (27)
    if not _pinv(jac, w, ws, po, no, rest, loops):
        return _fail(ws, wo, qd_ref, w, e_n, True)
    _subtask_input(jac, ws, yo, jo, po, no, nb, n, ks, transpose, ho, go, loops)
    if adaptive:
        engine = p[int(p[P_ENGINE]) :]
        for _ in range(iterations):
            _null_error(jac, ws, po, no, go, qd, do, e_n, loops)
            total = 0.0
            for i in range(n):
                ai = np.abs(e_n[i]) * scale
                ws[ao + i] = ai
                total += ai
                ws[uo + i] = w[i]
            if not fz.mamdani_at(ws, ao, n, total, engine, w, ws, rest):
                return _fail(ws, wo, qd_ref, w, e_n, False)
            same = True
            for i in range(n):
                if w[i] != ws[uo + i]:
                    same = False
            if same:  # the same W: J_w+, N and g are the ones computed with it
                continue
            if not _pinv(jac, w, ws, po, no, rest, loops):
                return _fail(ws, wo, qd_ref, w, e_n, True)
            # h = JJ^T y at ws[ho:] is still the first pass's: nothing has written there since
            _project_input(jac, ws, po, no, n, ks, transpose, ho, go, loops)
    _mv(ws, po, n, m, v, 0, ws, do, loops)
    _apply_n(jac, ws, po, no, ws, go, ws, ho, False, loops)
    for i in range(n):
        qd_ref[i] = ws[do + i] + ws[ho + i]
    _null_error(jac, ws, po, no, go, qd, do, e_n, loops)
    mem[0] = 1.0
    for i in range(n):
        mem[1 + i] = w[i]
    return OK


@njit(cache=True, inline="always", error_model="numpy")
def _fail(
    ws: np.ndarray, wo: int, qd_ref: np.ndarray, w: np.ndarray, e_n: np.ndarray, singular: bool
) -> int:
    """Outputs of a failed step (module doc), the starting W at ws[wo:]; the memory is kept."""
    for i in range(w.size):
        qd_ref[i] = 0.0
        w[i] = ws[wo + i]
        if singular:
            e_n[i] = 0.0
    return SINGULAR if singular else NO_RULE
