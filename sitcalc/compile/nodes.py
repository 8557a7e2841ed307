"""Reading the checked AST for the compiler: the variables of statements, formulas and terms,
subformulas, the comment above a statement's rules, the fixed encoding's parts.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import fields, is_dataclass

from sitcalc.compile.resources import encoding_parts
from sitcalc.language.ast import (
    LEAF_TYPES,
    Formula,
    Iff,
    Pos,
    Var,
    VarDecl,
)
from sitcalc.language.variables import free_var_nodes, subformulas

# =========================================================================== AST helpers


_SKIPPED = frozenset({"pos", "domain", "sort", "kind"})  # hold no variables


@functools.cache
def _child_fields(cls: type) -> tuple[str, ...]:
    """The fields of an AST class that can hold variables (computed once a class, as
    `parse._child_fields` does for the nesting check)."""
    return tuple(f.name for f in fields(cls) if f.name not in _SKIPPED)


def all_var_names(node: object) -> set[str]:
    """Every variable name written anywhere in `node` (a statement, formula or term)."""
    names: set[str] = set()
    stack = [node]
    while stack:
        item = stack.pop()
        if isinstance(item, LEAF_TYPES):
            continue
        if isinstance(item, tuple):
            stack.extend(item)
            continue
        if isinstance(item, Var | VarDecl):
            names.add(item.name)
        if is_dataclass(item) and not isinstance(item, type):
            stack.extend(getattr(item, name) for name in _child_fields(type(item)))
    return names


def find_var(phi: Formula, name: str) -> Var | None:
    """The first occurrence of variable `name` free in `phi`."""
    for var in free_var_nodes(phi):
        if var.name == name:
            return var
    return None


def contains_iff(phi: Formula) -> bool:
    """Whether `phi` has a `<->` anywhere inside (iteratively: formulas may nest deeply)."""
    stack = [phi]
    while stack:
        item = stack.pop()
        if isinstance(item, Iff):
            return True
        stack.extend(subformulas(item))
    return False


def unique(items: Iterable[str]) -> list[str]:
    seen: dict[str, None] = {}
    for item in items:
        seen.setdefault(item, None)
    return list(seen)


def rule_comment(pos: Pos | None, text: str) -> str:
    text = " ".join(text.split())
    if len(text) > 160:
        text = text[:157] + "..."
    where = f"{pos.file}:{pos.line}: " if pos is not None and pos.line > 0 else ""
    return f"% {where}{text}"


# =========================================================================== the fixed encoding


def fixed_parts() -> dict[str, str]:
    """The rules of `encodings/sitcalc.lp`, split by `#program` into base, step, check and
    loop."""
    return encoding_parts("sitcalc.lp")
