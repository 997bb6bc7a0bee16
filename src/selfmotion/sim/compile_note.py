"""A one-line note on stderr when numba is about to compile the control step.

numba compiles the control kernels on first use (about a minute for the
paper's run on the compiled loop, see :data:`ETA`) and caches the
machine code on disk next to the sources; every later run loads it in well
under a second. Without a word a first run looks like a hang, so the CLI
calls :func:`announce_compile` once the input is checked and before the work
starts.

A cold cache is detected cheaply and without compiling: numba keeps one index
file per cached kernel, and the index is valid only if it was written for the
kernel's current source file (numba compares a stamp of the file stored in the
index); :func:`is_cached` (control.prewarm) reads that index through numba's own cache object. Any
failure to tell (a numba version without these internals) counts as "cached",
so the note can be missing but never printed on a warm run.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any, Literal, TextIO

from selfmotion.control.prewarm import is_cached

__all__ = [
    "ETA",
    "NOTE",
    "PAPER_METHODS",
    "Path_",
    "announce_compile",
    "cold",
    "is_cached",
    "method_kernels",
]

Path_ = Literal["compiled", "python"]
PAPER_METHODS = ("conventional", "proposed")

NOTE = "selfmotion: compiling the control step (first use, {eta}; cached afterwards)"
ETA: dict[str, str] = {
    "compiled": "about a minute on a free core",
    "python": "up to about a minute",
}
"""How long the first use takes (measured 2026-12-23 on this 2-core machine with the
other core busy): the paper's reproduction from a fresh clone, which compiles
the compiled loop once and the APF kernel, 78 s for the whole command (it was
about 5 minutes when every built-in method's kernel was compiled into the loop),
127 s after the pose task and the prismatic joints were merged, 94 s once the spec
flags kept their code out of runs without them (docs/simulation.md, "What a cold
compile costs"), 42 s wall (66 s of CPU, the kernel on the second core) once the
loop took the real-time step as its control step (2026-12-24, alone on the machine);
each further method adds its own kernel (a few to 25 s). The Python loop's
kernels: under a minute."""


def _kernels(path: Path_, methods: Sequence[str]) -> list[Any]:
    """The compiled functions a run of ``methods`` on ``path`` calls (their callees are
    compiled into them): on the compiled loop, the loop variant the paper's arm takes
    (no scene, its plant's prismatic flag), the real-time step of each packed
    controller's spec flags (control.variants), which the loop takes as its control
    step, and each method's kernel; on the Python loop, the APF kernel and (41)."""
    if path == "compiled":
        from selfmotion.control.realtime_step import generic_spec, step_function
        from selfmotion.sim.compiled_loop import specialised_loop

        packs = _run_packs(methods)
        if not packs:  # cannot happen for the paper's arm; the general loop then
            return [specialised_loop(False), *method_kernels(methods)]
        # the plant of a paper run is the controller's own arm, so its flag is the pack's;
        # the control step is the real-time step of each pack's flags
        gspecs = sorted({generic_spec(p.spec()) for p in packs})
        steps = [step_function(g) for g in gspecs]
        return [specialised_loop(False, packs[0].prismatic), *steps, *_unique_kernels(packs)]
    from selfmotion.control.stages import matrix_y_phi
    from selfmotion.methods.apf_kernel import resolve_apf

    return [resolve_apf, matrix_y_phi]  # the APF resolver and the torque law (41)


def _paper_packs(methods: Sequence[str]) -> list[Any]:
    """The packed controllers of ``methods`` on the paper's arm; methods without a
    compiled form are left out."""
    from selfmotion.control.build import build_controller
    from selfmotion.control.pack import pack_controller
    from selfmotion.scenarios.paper import paper_scenario

    scenario = paper_scenario()
    packs: list[Any] = []
    for name in methods:
        try:
            packed = pack_controller(build_controller(scenario, name))
        except Exception:  # a method that needs an extra, or a user's: no note for it
            continue
        if not isinstance(packed, str):
            packs.append(packed)
    return packs


def _run_packs(methods: Sequence[str]) -> list[Any]:
    """The packs a run of ``methods`` compiles for: theirs, or the paper's first method's
    when none of them has a compiled form."""
    return _paper_packs(methods) or _paper_packs(PAPER_METHODS[:1])


def _unique_kernels(packs: Sequence[Any]) -> list[Any]:
    kernels: list[Any] = []
    for packed in packs:
        if packed.kernel not in kernels:
            kernels.append(packed.kernel)
    return kernels


def method_kernels(methods: Sequence[str]) -> list[Any]:
    """The kernels (methods.kernel) of ``methods`` on the paper's arm; methods without a
    compiled form are left out."""
    return _unique_kernels(_paper_packs(methods))


def cold(path: Path_ = "compiled", methods: Sequence[str] = PAPER_METHODS) -> bool:
    """True if a run of ``methods`` on ``path`` ("compiled": the compiled simulation loop;
    "python": the Python loop's compiled stages) will have to compile first."""
    return not all(is_cached(k) for k in _kernels(path, methods))


def announce_compile(
    path: Path_ = "compiled",
    stream: TextIO | None = None,
    methods: Sequence[str] = PAPER_METHODS,
    prewarm: bool = False,
) -> bool:
    """Print the note on ``stream`` (stderr) if a run of ``methods`` will compile first;
    return whether it printed. With ``prewarm`` (a run of this process on the compiled
    loop), the methods' cold kernels are compiled meanwhile by a child process on the
    second core (control.prewarm)."""
    if not cold(path, methods):
        return False
    out = sys.stderr if stream is None else stream
    print(NOTE.format(eta=ETA[path]), file=out, flush=True)
    if prewarm and path == "compiled":  # packs again, but only before a cold compile
        from selfmotion.control import prewarm as background

        # the method kernels only: the child compiles each for the kernel contract's
        # signature; the loop and the step are this process's to compile
        background.start(_unique_kernels(_run_packs(methods)))
    return True
