"""Every compiled kernel divides without Python's zero check (docs/simulation.md, kernel flags)."""

from __future__ import annotations

import ast
from pathlib import Path

import selfmotion

SRC = Path(selfmotion.__file__).parent


def _njit_decorators() -> list[tuple[str, ast.Call]]:
    found = []
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if not isinstance(node, ast.FunctionDef):
                continue
            for dec in node.decorator_list:
                if isinstance(dec, ast.Name) and dec.id == "njit":
                    raise AssertionError(f"{path.name}:{node.name}: bare @njit, no flags")
                if isinstance(dec, ast.Call) and getattr(dec.func, "id", None) == "njit":
                    found.append((f"{path.relative_to(SRC)}:{node.name}", dec))
    return found


def test_every_kernel_uses_the_numpy_error_model() -> None:
    decorators = _njit_decorators()
    assert len(decorators) > 100  # the scan sees the kernels
    wrong = []
    for where, dec in decorators:
        flags = {k.arg: k.value for k in dec.keywords}
        model = flags.get("error_model")
        if not (isinstance(model, ast.Constant) and model.value == "numpy"):
            wrong.append(where)
    # a kernel with Python's model raises ZeroDivisionError where the others
    # return inf, and an exception from inside a step is not a status
    assert wrong == [], f"kernels without error_model='numpy': {wrong}"
