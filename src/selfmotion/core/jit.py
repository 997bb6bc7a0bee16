"""numba's ``njit`` with a cache that knows what a kernel is made of.

numba's on-disk cache (``njit(cache=True)``) keeps a kernel's machine code with
a stamp of the one source file that defines it, and reuses the code while that
stamp holds. A kernel's machine code also holds what it took from other files
at compile time: the jitted functions it calls (compiled into it) and the
module-level constants it reads (frozen into it). Edit only one of those
files and numba loads the old code: a developer who changed
``core/qp_dense.py`` ran the old solver inside ``safe_qp``'s kernel, and one
who changed the pose rows got the old torque (found in the ninth session).
numba documents this limit (its "Cache Notes": changes in other files are not
detected).

:func:`njit` is numba's, with the stamp of every selfmotion file it caches
widened to the *import closure* of that file: the file itself and every
selfmotion module it imports, transitively (module-level and in-function
imports alike, read from the source text, so a superset of what the compiled
code can depend on). Editing any of them invalidates the kernel's cache
entry; editing a file outside the closure (the CLI, a report, another method)
does not, so a maintainer's edit recompiles only the kernels it can change.
The cache path, file names and the disambiguator stay numba's own (the first
of numba's locators that accepts the file), so ``NUMBA_CACHE_DIR`` and the
in-tree ``__pycache__`` work as before.

Functions outside the registered roots (a user's own kernel file) keep
numba's behaviour unchanged; :func:`register_root` adds a package (tests use
it on a throw-away package).
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
from pathlib import Path
from typing import Any

__all__ = ["closure_digest", "import_closure", "njit", "register_root"]

_HERE = Path(__file__).resolve().parent.parent  # the selfmotion package folder
_ROOTS: dict[Path, str] = {_HERE: "selfmotion"}
"""Package folder -> its import name, for the files whose stamp is widened."""

_IMPORT = re.compile(
    r"^\s*(?:from\s+([A-Za-z_][\w.]*)\s+import\s+([^#\n]+)|import\s+([^#\n]+))",
    re.MULTILINE,
)


def register_root(folder: str | Path, name: str) -> None:
    """Widen the cache stamp of the files of package ``name`` at ``folder`` too."""
    _ROOTS[Path(folder).resolve()] = name
    _closure.cache_clear()


def _root_of(path: Path) -> tuple[Path, str] | None:
    for folder, name in _ROOTS.items():
        if path == folder or folder in path.parents:
            return folder, name
    return None


def _module_file(name: str) -> Path | None:
    """The source file of dotted module ``name`` inside a registered root, or None."""
    head, _, rest = name.partition(".")
    for folder, pkg in _ROOTS.items():
        if head != pkg:
            continue
        base = folder.joinpath(*rest.split(".")) if rest else folder
        for candidate in (base.with_suffix(".py"), base / "__init__.py"):
            if candidate.is_file():
                return candidate
    return None


def _imports(path: Path) -> set[Path]:
    """The registered-root files ``path``'s source text imports (one level)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError:
        return set()
    found: set[Path] = set()
    for match in _IMPORT.finditer(text):
        module, names, plain = match.groups()
        if module is not None:
            target = _module_file(module)
            if target is not None:
                found.add(target)
            # ``from pkg import sub``: sub may be a module of pkg
            for item in names.replace("(", " ").replace(")", " ").split(","):
                word = item.strip().split(" ")[0]
                if word.isidentifier():
                    sub = _module_file(f"{module}.{word}")
                    if sub is not None:
                        found.add(sub)
        else:
            for item in plain.split(","):
                word = item.strip().split(" ")[0]
                target = _module_file(word) if word else None
                if target is not None:
                    found.add(target)
    found.discard(path)
    return found


@functools.cache
def _closure(path: Path) -> tuple[Path, ...]:
    seen = {path}
    todo = [path]
    while todo:
        for target in _imports(todo.pop()):
            if target not in seen:
                seen.add(target)
                todo.append(target)
    return tuple(sorted(seen))


def import_closure(path: str | Path) -> tuple[Path, ...]:
    """``path`` and every registered-root file it imports, transitively, sorted."""
    return _closure(Path(path).resolve())


@functools.cache
def _file_digest(path: Path, mtime_ns: int, size: int) -> bytes:
    # (mtime, size) in the key: a file edited while the process runs is hashed again
    return hashlib.sha256(path.read_bytes()).digest()


def closure_digest(path: str | Path) -> str:
    """SHA-256 (hex) over the names (relative to their package, so a clone elsewhere
    gets the same digest) and contents of :func:`import_closure` of ``path``."""
    h = hashlib.sha256()
    for member in import_closure(path):
        st = os.stat(member)
        root = _root_of(member)
        name = member.relative_to(root[0]).as_posix() if root else member.name
        h.update(f"{root[1] if root else ''}/{name}".encode())
        h.update(_file_digest(member, st.st_mtime_ns, st.st_size))
    return h.hexdigest()


def _impl_class() -> Any:
    from numba.core import caching

    return getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)


@functools.cache
def _locator_class() -> Any:
    from numba.core import caching

    class ClosureStampLocator(caching._CacheLocator):
        """numba's locator for the file, with the stamp of :func:`closure_digest`."""

        def __init__(self, base: Any, py_file: str) -> None:
            self._base = base
            self._py_file = py_file

        def ensure_cache_path(self) -> None:
            self._base.ensure_cache_path()

        def get_cache_path(self) -> str:
            return str(self._base.get_cache_path())

        def get_source_stamp(self) -> Any:
            return (self._base.get_source_stamp(), closure_digest(self._py_file))

        def get_disambiguator(self) -> str:
            return str(self._base.get_disambiguator())

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            if _root_of(Path(py_file).resolve()) is None:
                return None
            for other in _impl_class()._locator_classes:
                if other is cls:
                    continue
                base = other.from_function(py_func, py_file)
                if base is not None:
                    return cls(base, py_file)
            return None

    return ClosureStampLocator


@functools.cache
def _install() -> None:
    classes = getattr(_impl_class(), "_locator_classes", None)
    if not isinstance(classes, list):  # a numba without this hook: its own behaviour
        return
    cls = _locator_class()
    if cls not in classes:
        classes.insert(0, cls)


def njit(*args: Any, **kwargs: Any) -> Any:
    """``numba.njit`` (same arguments), with the closure-wide cache stamp installed."""
    _install()
    import numba

    return numba.njit(*args, **kwargs)
