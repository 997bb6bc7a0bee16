"""The first-use compile note: printed on a cold numba cache, silent on a warm one."""

from __future__ import annotations

import importlib.util
import io
from pathlib import Path
from types import ModuleType

import pytest

from selfmotion.sim import compile_note

KERNEL = "from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return x + 1.0\n"


def _load(path: Path, name: str) -> ModuleType:
    """A fresh import of ``path`` (a new dispatcher, as a new process would have)."""
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_cold_then_warm_then_stale(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    src = tmp_path / "note_kernel.py"
    src.write_text(KERNEL)
    first = _load(src, "note_kernel_a")
    monkeypatch.setattr(compile_note, "_kernels", lambda path, methods: [first.f])
    out = io.StringIO()
    assert compile_note.announce_compile("compiled", out)  # nothing cached yet
    assert out.getvalue() == (
        "selfmotion: compiling the control step (first use, about a minute on a free core; "
        "cached afterwards)\n"
    )
    assert first.f(1.0) == 2.0  # compiles and writes the cache
    assert not compile_note.announce_compile("compiled", io.StringIO())  # loaded in memory

    second = _load(src, "note_kernel_b")  # no overloads in memory: the index decides
    monkeypatch.setattr(compile_note, "_kernels", lambda path, methods: [second.f])
    assert compile_note.is_cached(second.f)
    assert not compile_note.announce_compile("compiled", io.StringIO())

    src.write_text(KERNEL + "# edited\n")  # the source changed: numba recompiles, note due
    third = _load(src, "note_kernel_c")
    assert not compile_note.is_cached(third.f)


def test_unknown_internals_never_claim_a_cold_cache() -> None:
    assert compile_note.is_cached(object())


def test_a_paper_run_leaves_the_loop_it_takes_cached() -> None:
    """The note checks the loop variant the paper's run compiles (its spec flags), so
    it is silent once that run has been made."""
    from dataclasses import replace

    from selfmotion.scenarios.paper import paper_scenario
    from selfmotion.sim.run import run_scenario

    run_scenario(replace(paper_scenario(), t_final=0.01), "conventional")
    assert not compile_note.cold("compiled", ("conventional",))


def test_the_prewarm_child_is_given_the_method_kernels_only(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """On a cold start the child compiles the methods' kernels for the kernel contract's
    signature; the loop and the real-time step (which this process compiles) are not
    in its list (they once were, and the child then compiled nothing)."""
    from selfmotion.control import prewarm
    from selfmotion.methods.apf_kernel import resolve_apf

    given: list[object] = []
    monkeypatch.setattr(compile_note, "cold", lambda path, methods: True)
    monkeypatch.setattr(prewarm, "start", lambda kernels: given.extend(kernels))
    assert compile_note.announce_compile("compiled", io.StringIO(), ("conventional",), True)
    assert given == [resolve_apf]
