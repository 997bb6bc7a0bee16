"""The package's shape (docs/architecture.md): no import cycle, small modules, one error base.

The layers themselves are checked by import-linter's contract in pyproject.toml
(``lint-imports``, run by .ci/run); these tests check what a contract on
packages cannot: cycles between files inside one package, module sizes and
the public surface.
"""

from __future__ import annotations

import ast
import importlib
import inspect
from pathlib import Path

import networkx as nx
import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "selfmotion"
MAX_LINES = 400


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def _module_level_imports(path: Path) -> set[str]:
    """selfmotion modules imported when ``path`` is imported (not inside functions, not
    under TYPE_CHECKING)."""
    out: set[str] = set()

    def visit(body: list[ast.stmt]) -> None:
        for node in body:
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                continue
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            if isinstance(node, ast.ClassDef):
                visit(node.body)
            elif isinstance(node, (ast.If, ast.Try, ast.With)):
                for part in ("body", "orelse", "finalbody"):
                    visit(getattr(node, part, []) or [])
                for handler in getattr(node, "handlers", []):
                    visit(handler.body)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                if node.module.startswith("selfmotion"):
                    for a in node.names:
                        sub = f"{node.module}.{a.name}"
                        out.add(sub if sub in MODULES else node.module)
            elif isinstance(node, ast.Import):
                out.update(a.name for a in node.names if a.name.startswith("selfmotion"))

    visit(ast.parse(path.read_text()).body)
    return {m for m in out if m in MODULES}


def test_no_module_level_import_cycle() -> None:
    graph = nx.DiGraph()
    for name, path in MODULES.items():
        graph.add_node(name)
        for target in _module_level_imports(path):
            # a package's __init__ importing its own modules is how a package shows its face
            if target != name and not target.startswith(name + "."):
                graph.add_edge(name, target)
    cycles = [sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1]
    assert cycles == []


def test_no_import_inside_a_function_closes_a_cycle_between_packages() -> None:
    """Imports inside functions (kept for optional dependencies and start-up time) must
    still point down the layers: no cycle between top-level packages at all."""
    grimp = pytest.importorskip("grimp")
    g = grimp.build_graph("selfmotion", exclude_type_checking_imports=True)
    tops = {m.split(".")[1] for m in g.modules if m.count(".") >= 1}
    graph = nx.DiGraph()
    for a in tops:
        for b in tops:
            if a != b and g.direct_import_exists(
                importer=f"selfmotion.{a}", imported=f"selfmotion.{b}", as_packages=True
            ):
                graph.add_edge(a, b)
    cycles = [sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1]
    assert cycles == []


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_is_small(name: str) -> None:
    lines = MODULES[name].read_text().count("\n")
    assert lines <= MAX_LINES, f"{MODULES[name]} has {lines} lines (at most {MAX_LINES})"


def test_every_public_error_derives_from_the_one_base() -> None:
    from selfmotion.core.errors import SelfmotionError

    for name in MODULES:
        if ".viewer" in name:
            continue
        module = importlib.import_module(name)
        for attr, obj in vars(module).items():
            if (
                inspect.isclass(obj)
                and issubclass(obj, Exception)
                and obj.__module__ == name
                and not attr.startswith("_")
            ):
                assert issubclass(obj, SelfmotionError), f"{name}.{attr}"


@pytest.mark.parametrize("name", sorted(n for n in MODULES if not n.split(".")[-1].startswith("_")))
def test_public_module_declares_all(name: str) -> None:
    tree = ast.parse(MODULES[name].read_text())
    names = {
        t.id
        for node in tree.body
        if isinstance(node, (ast.Assign, ast.AnnAssign))
        for t in (node.targets if isinstance(node, ast.Assign) else [node.target])
        if isinstance(t, ast.Name)
    }
    assert "__all__" in names, f"{MODULES[name]} has no __all__"
