"""rolljax's modules import each other without cycles (function-level imports included; imports for type
checkers only, under ``if TYPE_CHECKING:``, never run and are not counted).

The layers of the package (checks, vectors, SO(3); one surface; frames and contacts; drives and the
integrator; derivatives, design, examples; plot, CLI) only import downwards: a cycle means a
concept is split between two modules.
"""

from __future__ import annotations

import ast
import pathlib

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "rolljax"


def _name(path: pathlib.Path) -> str:
    """A module's dotted name inside rolljax (``_checks``, ``_taylor_engine.rules``; a subpackage's ``__init__``
    is the subpackage, ``_taylor_engine``)."""
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(test: ast.expr) -> bool:
    """``TYPE_CHECKING`` or ``typing.TYPE_CHECKING`` (under any module alias)."""
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(path: pathlib.Path, modules: set[str]) -> set[str]:
    """The rolljax modules that ``path`` imports, anywhere in the file (``from . import x``, ``from ._y import z``,
    ``from ..w import v`` in a subpackage), each the deepest one of ``modules`` that the import names."""
    name = _name(path)
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = set()

    def add(dotted: list[str]) -> None:
        while dotted and ".".join(dotted) not in modules:
            dotted = dotted[:-1]
        if dotted:
            found.add(".".join(dotted))

    tree = ast.parse(path.read_text())
    type_only = {id(n) for block in ast.walk(tree) if isinstance(block, ast.If) and _is_type_checking(block.test)
                 for statement in block.body for n in ast.walk(statement)}
    for node in ast.walk(tree):
        if id(node) in type_only:
            continue
        if isinstance(node, ast.ImportFrom) and node.level >= 1:
            base = package[: len(package) - (node.level - 1)] + (node.module.split(".") if node.module else [])
            for alias in node.names:  # ``from .pkg import module`` names a module, ``from .module import f`` not
                add(base + [alias.name] if ".".join(base + [alias.name]) in modules else base)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("rolljax."):
            add(node.module.split(".")[1:])
    return found


def _graph() -> dict[str, set[str]]:
    paths = {_name(p): p for p in PACKAGE.rglob("*.py") if p != PACKAGE / "__init__.py"}
    return {name: _imports(path, set(paths)) - {name} for name, path in paths.items()}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_import_graph_has_no_cycle():
    cycle = _cycle(_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_cycle_finder_finds_cycles():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None
    graph = _graph()
    assert "_checks" in graph["_geometry.surface"]  # the parser sees real imports
    assert "_geometry.surface" in graph["_drives.ambient"]
    # and those of a subpackage's modules: relative to the subpackage, and from the package above
    assert "_taylor_engine" in graph["_derivatives.along_curves"] and "_taylor_engine.plan" in graph["_taylor_engine.series"]
    assert {"_taylor_engine.ops", "_taylor_engine.rules"} <= graph["_taylor_engine.plan"]
    # an import for type checkers only is no edge (methods names the trajectory types in annotations)
    assert "_trajectories.methods" in graph["_trajectories.types"]
    assert "_trajectories.types" not in graph["_trajectories.methods"]
