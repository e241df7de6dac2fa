"""A module's imports read from its source (ast), those inside functions and TYPE_CHECKING
blocks too, relative ones resolved: what test_layering and test_import_cycles check."""

from __future__ import annotations

import ast
from collections.abc import Iterator


def import_statements(
    tree: ast.AST, module: str, *, is_package: bool = False
) -> Iterator[tuple[str, list[str]]]:
    """(imported module, names taken from it) for each import in `tree`, the source of module
    `module` (dotted; a package's `__init__` if `is_package`): `import a` gives (a, []),
    `from a import b, c` gives (a, [b, c])."""
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from ((alias.name, []) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            yield base, [alias.name for alias in node.names]
