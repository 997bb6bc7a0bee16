"""A method's kernel passed to compiled code as two integers, and made a first-class function there.

The real-time step is called from Python at every control period. Passing a
kernel to it as a numba first-class function (:data:`control.dispatch.KERNEL`)
costs about 40 us a call: numba's dispatcher converts the Python object on
every call, through Python. Naming the kernel in the step's spec instead (as
the step did until the tenth session) compiles a step per method, with the
kernel's machine code linked into it and optimised again: a cold
``RealtimeController`` spent about a third of its time on that second pass.

Here the kernel's compiled code is looked up once, in Python
(:func:`kernel_addresses`: the addresses of its C wrapper and of its numba
entry point, which numba's own first-class function values hold), and carried
in the step's int64 array; :func:`kernel_at`, a numba intrinsic, rebuilds the
first-class function value from them inside the step, where calling it is one
indirect call through numba's calling convention (its status and errors
propagate as for a direct call). So one real-time step is compiled per set of
spec flags for every method, and each kernel once, on its own.

The addresses are valid while the kernel's dispatcher lives (a module-level
function: the process's lifetime) and only in this process; they are never
cached or written anywhere.
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from selfmotion.control.dispatch import KERNEL, KERNEL_SIGNATURE
from selfmotion.core.errors import SelfmotionError

__all__ = ["compile_kernel", "kernel_addresses", "kernel_at"]


def compile_kernel(kernel: Any) -> None:
    """Compile ``kernel`` (an ``njit`` function of the methods.kernel contract) for
    :data:`KERNEL_SIGNATURE`, or load it from numba's disk cache, keyed by the argument
    types alone.

    numba keys its disk cache by the signature as given: a call from Python gives the
    argument types alone, ``get_compile_result`` (the real-time step's addresses, and
    numba itself when the compiled loop takes the kernel as a first-class function) the
    full signature with its return type. So one kernel would be compiled once per form,
    in every fresh process that needs the other form. Every path that hands a kernel to
    compiled code calls this first, so the step, the compiled loop, prewarm and a
    direct call share one cache entry; once the overload is in memory numba finds it
    under either form."""
    try:
        args = tuple(KERNEL_SIGNATURE.args)
        if args not in kernel.overloads:
            kernel.compile(args)
    except AttributeError:
        raise SelfmotionError(
            f"{kernel!r} is not a numba njit function: it cannot be called from the step"
        ) from None


def kernel_addresses(kernel: Any) -> tuple[int, int]:
    """(C wrapper, numba entry point) addresses of ``kernel`` (an ``njit`` function of the
    methods.kernel contract), compiling or loading it for :data:`KERNEL_SIGNATURE`
    (:func:`compile_kernel`)."""
    compile_kernel(kernel)
    cres = kernel.get_compile_result(KERNEL_SIGNATURE)
    library = cres.library
    c_addr = int(library.get_pointer_to_function(cres.fndesc.llvm_cfunc_wrapper_name))
    jit_addr = int(library.get_pointer_to_function(cres.fndesc.llvm_func_name))
    if c_addr <= 0 or jit_addr <= 0:
        raise SelfmotionError(f"numba gave no address for the compiled kernel {kernel!r}")
    return c_addr, jit_addr


def _kernel_at(typingctx: Any, c_addr: Any, jit_addr: Any) -> Any:
    """The :data:`KERNEL` first-class function whose code is at (``c_addr``, ``jit_addr``),
    both int64 (:func:`kernel_addresses`)."""
    if not (isinstance(c_addr, types.Integer) and isinstance(jit_addr, types.Integer)):
        return None
    sig = KERNEL(c_addr, jit_addr)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fn = cgutils.create_struct_proxy(KERNEL)(context, builder)
        voidptr = context.get_value_type(types.voidptr)
        fn.c_addr = builder.inttoptr(args[0], voidptr)
        fn.py_addr = ir.Constant(voidptr, None)  # no Python object: never boxed back
        fn.jit_addr = builder.inttoptr(args[1], voidptr)
        return fn._getvalue()

    return sig, codegen


kernel_at: Any = intrinsic(_kernel_at)
"""``kernel_at(c_addr, jit_addr)`` in compiled code: the kernel as a first-class function."""
