"""core.jit: a kernel's cache entry is invalidated by an edit to any file it takes code from."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import selfmotion
from selfmotion.control import dispatch
from selfmotion.core import jit

SRC = Path(selfmotion.__file__).resolve().parent


def test_the_closure_follows_imports_transitively_and_stays_in_the_package() -> None:
    closure = {
        p.relative_to(SRC).as_posix() for p in jit.import_closure(SRC / "methods/safe_qp_kernel.py")
    }
    # imported directly, and through qp_dense (active_set_qr) and joint_bounds (status)
    assert {"methods/safe_qp_kernel.py", "core/qp_dense.py", "methods/joint_bounds.py"} <= closure
    assert "core/status.py" in closure
    # nothing above the method's layer, and no other method
    assert not any(
        p.startswith(("cli", "commands/", "report/", "viewer/", "bench/")) for p in closure
    )
    assert "methods/dls.py" not in closure


def _package(root: Path, const: float) -> None:
    pkg = root / "pkgx"
    pkg.mkdir(exist_ok=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "b.py").write_text(
        textwrap.dedent(f"""
        from numba import njit
        CONST = {const!r}
        @njit(cache=True)
        def g(x):
            return x + CONST
        """)
    )
    (pkg / "a.py").write_text(
        textwrap.dedent("""
        import os
        if os.environ.get("GUARD"):
            from selfmotion.core.jit import njit, register_root
            register_root(os.path.dirname(__file__), "pkgx")
        else:
            from numba import njit
        from pkgx.b import g
        @njit(cache=True)
        def f(x):
            return g(x) * 2.0
        """)
    )
    (pkg / "other.py").write_text("X = 1\n")


def _run(root: Path, guard: bool) -> float:
    env = dict(os.environ)
    env.update(
        NUMBA_CACHE_DIR=str(root / ("nbc_guard" if guard else "nbc_plain")),
        GUARD="1" if guard else "",
        PYTHONPATH=os.pathsep.join([str(root), str(SRC.parent)]),
    )
    out = subprocess.run(
        [sys.executable, "-c", "from pkgx.a import f; print(f(1.0))"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    return float(out.stdout.strip())


@pytest.mark.slow
def test_an_edit_to_a_callee_in_another_file_recompiles_the_caller(tmp_path: Path) -> None:
    _package(tmp_path, 1.0)
    assert _run(tmp_path, guard=False) == 4.0
    assert _run(tmp_path, guard=True) == 4.0  # both caches warm now
    _package(tmp_path, 2.0)  # only b.py changes
    stale = _run(tmp_path, guard=False)
    assert _run(tmp_path, guard=True) == 6.0
    if stale == 6.0:
        pytest.skip("numba now tracks cross-file changes itself: core.jit may no longer be needed")
    assert stale == 4.0  # the failure the guard exists for, so the check above can fail


def test_the_digest_moves_with_the_closure_and_not_with_files_outside(tmp_path: Path) -> None:
    _package(tmp_path, 1.0)
    jit.register_root(tmp_path / "pkgx", "pkgx")
    a = tmp_path / "pkgx" / "a.py"
    before = jit.closure_digest(a)
    (tmp_path / "pkgx" / "other.py").write_text("X = 2\n")
    assert jit.closure_digest(a) == before
    (tmp_path / "pkgx" / "b.py").write_text("CONST = 3.0\n")
    assert jit.closure_digest(a) != before


def test_a_kernel_key_holds_the_digest_of_its_module_closure(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from selfmotion.methods.safe_qp_kernel import resolve_safe_qp

    dispatch.kernel_key.cache_clear()
    first = dispatch.kernel_key(resolve_safe_qp)
    dispatch.kernel_key.cache_clear()
    monkeypatch.setattr(dispatch, "closure_digest", lambda path: "an edited callee")
    try:
        assert dispatch.kernel_key(resolve_safe_qp) != first
    finally:
        dispatch.kernel_key.cache_clear()


def test_every_kernel_of_the_package_uses_the_guarded_njit() -> None:
    offenders = []
    for path in sorted(SRC.rglob("*.py")):
        if path.name == "jit.py" and path.parent.name == "core":
            continue
        text = path.read_text()
        if re.search(r"from numba import[^\n]*\bnjit\b|numba\.njit|numba\.jit\b", text):
            offenders.append(path.relative_to(SRC).as_posix())
    assert not offenders, f"use selfmotion.core.jit.njit in {offenders}"
