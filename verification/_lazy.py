"""Lazy facades: a package's public names, imported from its modules on first use.

A facade lists its names once, as the imports under its ``if TYPE_CHECKING:`` block, which is
what a type checker reads. :func:`attach` reads that block from the package's own source and
imports a name's module the first time the name is asked for, so that importing a package costs
nothing until one of its names is used (the command line's start-up budget).
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any


def exports(package: str, init_file: str) -> dict[str, tuple[str, str]]:
    """Public name -> (module, attribute), from the ``if TYPE_CHECKING:`` imports of a facade."""
    found: dict[str, tuple[str, str]] = {}
    for node in ast.parse(Path(init_file).read_text(encoding="utf-8")).body:
        if not (isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING"):
            continue
        for statement in node.body:
            if isinstance(statement, ast.ImportFrom):
                module = importlib.util.resolve_name(
                    "." * statement.level + (statement.module or ""), package
                )
                for alias in statement.names:
                    found[alias.asname or alias.name] = (module, alias.name)
    return found


def attach(
    package: str, init_file: str
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """``__getattr__``, ``__dir__`` and ``__all__`` for the facade ``package``.

    Raises
    ------
    AttributeError
        From ``__getattr__``, for a name the facade does not list.
    """
    names = exports(package, init_file)

    def __getattr__(name: str) -> Any:
        if name not in names:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, attribute = names[name]
        value = getattr(importlib.import_module(module), attribute)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(names)

    return __getattr__, __dir__, sorted(names)
