"""control.kernel_pointer: a kernel called through its two addresses is the kernel itself."""

from __future__ import annotations

import numpy as np
import pytest

from selfmotion.control.kernel_pointer import kernel_addresses, kernel_at
from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from tests.prewarm_kernel import scaled_kernel


@njit(cache=True, error_model="numpy")
def _through(c_addr, jit_addr, p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n):  # type: ignore[no-untyped-def]
    kernel = kernel_at(c_addr, jit_addr)
    return kernel(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n)


def _args(seed: int) -> tuple[np.ndarray | float, ...]:
    rng = np.random.default_rng(seed)
    n = 7
    v = lambda *s: np.ascontiguousarray(rng.normal(size=s))  # noqa: E731
    return (v(4), v(3), v(20), v(n), v(n), v(3, n), v(3, n), v(2), v(2, n), v(3), 1e-3,
            np.zeros(n), np.zeros(n), np.zeros(n))  # fmt: skip


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_call_through_the_addresses_matches_the_direct_call_bit_for_bit(seed: int) -> None:
    direct = _args(seed)
    through = _args(seed)
    code = scaled_kernel(*direct)
    assert _through(*kernel_addresses(scaled_kernel), *through) == code
    for a, b in zip(direct, through, strict=True):
        np.testing.assert_array_equal(a, b)  # every output and the memory, exactly
    assert np.any(direct[11] != 0.0)  # the kernel wrote qd_ref: the comparison is not 0 == 0


def test_the_status_comes_back_through_the_pointer() -> None:
    args = _args(3)
    p = args[0]
    assert isinstance(p, np.ndarray)
    p[0] = -1.0  # scaled_kernel's refused input
    assert _through(*kernel_addresses(scaled_kernel), *args) == 3


def test_a_python_function_is_refused_with_a_clear_error() -> None:
    with pytest.raises(SelfmotionError, match="not a numba njit function"):
        kernel_addresses(lambda *a: 0)


_DIRECT = (
    "import numpy as np\n"
    "from tests.prewarm_kernel import scaled_kernel as k\n"
    "from tests.control.test_kernel_pointer import _args\n"
    "k(*_args(0))\n"
)
_POINTER = (
    "from tests.prewarm_kernel import scaled_kernel as k\n"
    "from selfmotion.control.kernel_pointer import kernel_addresses\n"
    "kernel_addresses(k)\n"
)
# a kernel handed to compiled code as a first-class function (a user's compiled code, or
# the compiled loop until it took the real-time step), which numba compiles by
# get_compile_result's full signature
_FIRST_CLASS = (
    "from numba import njit, types\n"
    "from selfmotion.control.dispatch import KERNEL, KERNEL_SIGNATURE\n"
    "from selfmotion.control.kernel_pointer import compile_kernel\n"
    "from tests.prewarm_kernel import scaled_kernel as k\n"
    "from tests.control.test_kernel_pointer import _args\n"
    "def call(f, p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n):\n"
    "    return f(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n)\n"
    "compile_kernel(k)\n"
    "njit(types.int64(KERNEL, *KERNEL_SIGNATURE.args))(call)(k, *_args(0))\n"
)
_COUNTS = "print(sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values()))\n"


@pytest.mark.slow
@pytest.mark.parametrize(
    "first,second",
    [(_DIRECT, _POINTER), (_POINTER, _DIRECT), (_DIRECT, _FIRST_CLASS), (_FIRST_CLASS, _DIRECT)],
    ids=["direct-then-pointer", "pointer-then-direct", "direct-then-first-class",
         "first-class-then-direct"],
)
def test_a_direct_call_and_the_step_share_one_cache_entry(
    first: str, second: str, tmp_path: object
) -> None:
    """A kernel compiled in one process by a call from Python is loaded, not compiled
    again, by kernel_addresses or as a first-class function argument in the next, and
    the other way round (numba keys its cache by the signature as given, so the forms
    once compiled the kernel twice)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    counts = []
    for probe in (first, second):
        out = subprocess.run([sys.executable, "-c", probe + _COUNTS], capture_output=True,
                             text=True, check=True, timeout=120, cwd=root, env=env)  # fmt: skip
        counts.append(out.stdout.split())
    assert counts == [["0", "1"], ["1", "0"]]  # a miss (compiled), then a hit (loaded)
