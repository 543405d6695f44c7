"""The fields of a configuration dataclass as its source states them: name, annotation,
default and docstring, read without importing its module, since importing the learner (torch,
gymnasium) takes seconds that every command, even `guidewalk robots`, would pay to build its
parser."""

from __future__ import annotations

import ast
import inspect
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

__all__ = ["SourceField", "source_fields"]

_NO_DEFAULT = object()


@dataclass(frozen=True)
class SourceField:
    """One field of a dataclass, as written in its class body."""

    name: str
    annotation: str
    """The annotation's text, e.g. "tuple[float, float] | None"."""
    default: Any
    """The default (a literal; {} for `field(default_factory=dict)`)."""
    doc: str
    """The docstring under the field, its lines joined by single spaces ("" if none)."""

    @property
    def optional(self) -> bool:
        return self.annotation.endswith(" | None")

    @property
    def base_type(self) -> str:
        """The annotation without its "| None", e.g. "tuple[float, float]"."""
        return self.annotation.removesuffix(" | None")


@cache
def source_fields(path: Path, class_name: str) -> dict[str, SourceField]:
    """The annotated fields of class `class_name` in the Python file `path`, by name."""
    tree = ast.parse(path.read_text())
    body = next(
        node.body
        for node in tree.body
        if isinstance(node, ast.ClassDef) and node.name == class_name
    )
    found = {}
    for statement, after in zip(body, [*body[1:], None], strict=True):
        if not isinstance(statement, ast.AnnAssign) or not isinstance(statement.target, ast.Name):
            continue
        name = statement.target.id
        found[name] = SourceField(
            name=name,
            annotation=ast.unparse(statement.annotation),
            default=_default(statement.value),
            doc=_docstring(after),
        )
    return found


def _default(node: ast.expr | None) -> Any:
    if node is None:
        return _NO_DEFAULT
    if isinstance(node, ast.Call):  # field(default_factory=dict), the only factory used
        return {}
    return ast.literal_eval(node)


def _docstring(node: ast.stmt | None) -> str:
    """The string statement `node` (a field's docstring), on one line; else ""."""
    if not isinstance(node, ast.Expr) or not isinstance(node.value, ast.Constant):
        return ""
    text = node.value.value
    return " ".join(inspect.cleandoc(text).split()) if isinstance(text, str) else ""
