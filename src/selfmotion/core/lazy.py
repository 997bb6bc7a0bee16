"""Package namespaces that import their names on first use (PEP 562).

A package's ``__init__`` re-exports the names its users reach for
(``from selfmotion.fuzzy import FuzzyWeights``). Importing them eagerly made
``import selfmotion.fuzzy.membership`` load numba, scipy and Pinocchio through
the package, and the command line paid about 2 s for that before it could
refuse a bad flag. With :func:`lazy_exports` the package's ``__init__`` costs
nothing and each name is imported from its module the first time it is read.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, names: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``.

    ``names`` maps each exported name to the module that defines it. A name is
    imported on first access and cached in the package's namespace, so the
    second access is an ordinary attribute lookup.
    """
    table = dict(names)

    def __getattr__(name: str) -> Any:
        module_name = table.get(name)
        if module_name is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module_name), name)
        setattr(importlib.import_module(package), name, value)
        return value

    def __dir__() -> list[str]:
        return sorted({*table, *vars(importlib.import_module(package))})

    return __getattr__, __dir__
