"""No module of spotgrasp imports itself back through others: every import is read from the
source (ast), those inside functions and TYPE_CHECKING blocks too, and the package's module
graph must have no cycle."""

from __future__ import annotations

import ast
from pathlib import Path

from imports import import_statements

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "spotgrasp"


def module_name(path: Path, root: Path) -> str:
    """The dotted name of the module at `path` in the package at `root`."""
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(tree: ast.AST, module: str, is_package: bool, known: set[str]) -> set[str]:
    """The package's modules that `tree`, module `module`, imports: `from a import b` is `a.b`
    where that is a module, else `a`."""
    found: set[str] = set()
    for base, names in import_statements(tree, module, is_package=is_package):
        if not names:
            found.add(base)
        found.update(f"{base}.{name}" if f"{base}.{name}" in known else base for name in names)
    return {name for name in found if name in known and name != module}


def import_graph(root: Path) -> dict[str, set[str]]:
    """Each module of the package at `root` -> the package's modules it imports."""
    paths = sorted(root.rglob("*.py"))
    names = {path: module_name(path, root) for path in paths}
    known = set(names.values())
    return {
        name: imports(ast.parse(path.read_text()), name, path.name == "__init__.py", known)
        for path, name in names.items()
    }


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of `graph` as the modules along it (the first again at the end), or None."""
    done: set[str] = set()
    path: list[str] = []

    def visit(module: str) -> list[str] | None:
        if module in path:
            return [*path[path.index(module) :], module]
        if module in done:
            return None
        path.append(module)
        for imported in sorted(graph[module]):
            if (cycle := visit(imported)) is not None:
                return cycle
        path.pop()
        done.add(module)
        return None

    for module in sorted(graph):
        if (cycle := visit(module)) is not None:
            return cycle
    return None


def test_the_check_finds_a_cycle_through_an_import_inside_a_function():
    graph = {"p.a": {"p.b"}, "p.b": {"p.c"}, "p.c": {"p.a"}, "p.d": {"p.a"}}
    assert find_cycle(graph) == ["p.a", "p.b", "p.c", "p.a"]
    source = "def run():\n    from p.a import run_a\n"
    assert imports(ast.parse(source), "p.c", False, set(graph)) == {"p.a"}
    assert find_cycle({"p.a": {"p.b"}, "p.b": set()}) is None


def test_no_module_imports_itself_back():
    graph = import_graph(PACKAGE)
    assert len(graph) > 20, f"no modules found under {PACKAGE}"
    assert find_cycle(graph) is None, " -> ".join(find_cycle(graph))
