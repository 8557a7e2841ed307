"""The checker's tables: declared sorts and symbols, and the values of written sorts
(`SortEval`, with its errors: undeclared, cyclic, empty or too large sorts).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from sitcalc.check.messages import (
    ASP_RESERVED,
    KIND_WORD,
    RESERVED,
    Domain,
    Errors,
    an,
    asp_reserved,
    plural,
    suggest,
)
from sitcalc.check.theory import Theory
from sitcalc.frozen import frozen
from sitcalc.language.ast import (
    App,
    Int,
    Pos,
    RangeLit,
    SetLit,
    SortDecl,
    SortName,
    SortRef,
    SymbolKind,
    UnionSort,
    Value,
    Var,
)
from sitcalc.language.parse import MAX_RANGE
from sitcalc.language.unparse import show_term as show

# --------------------------------------------------------------------------- tables


@dataclass
class SortInfo:
    """A sort while the checker resolves it: its declaration and, once known, its values."""

    name: str
    decl: SortDecl | None
    index: int
    pos: Pos
    values: Domain | None = None  # None: not (yet) known or broken (already reported)


@dataclass
class SymInfo:
    """A declared fluent, rigid or action: its argument and value domains."""

    name: str
    kind: SymbolKind
    args: tuple[Domain | None, ...]
    arg_sorts: tuple[str, ...]
    value: Domain | None
    value_sort: str | None
    shared: bool
    pos: Pos
    index: int

    @property
    def arity(self) -> int:
        return len(self.args)

    @property
    def word(self) -> str:
        return KIND_WORD[self.kind]

    def takes(self) -> str:
        if not self.args:
            return "takes no arguments"
        return f"takes {plural(self.arity, 'argument')} ({', '.join(self.arg_sorts)})"


@frozen
class Position:
    """A sorted place a term fills: an argument of a symbol or a functional fluent's value."""

    domain: Domain | None  # None: the symbol is broken (already reported)
    sort: str
    what: str


@dataclass
class Tables:
    """The sorts, symbols and constants a theory declares (also rebuilt from a checked one)."""

    sorts: dict[str, SortInfo]
    symbols: dict[str, SymInfo]
    constants: dict[str, tuple[int, Pos]]  # first statement that introduces it

    @staticmethod
    def of_theory(theory: Theory) -> Tables:
        sorts = {name: SortInfo(name, None, -1, Pos("<theory>", 0, 0), frozenset(values))
                 for name, values in theory.sorts}
        symbols = {}
        for sig in theory.symbols:
            symbols[sig.name] = SymInfo(
                sig.name, sig.kind, tuple(frozenset(a) for a in sig.args), sig.arg_sorts,
                frozenset(sig.value) if sig.value is not None else None, sig.value_sort,
                sig.shared, sig.pos or Pos("<theory>", 0, 0), -1)
        constants = {c: (-1, Pos("<theory>", 0, 0)) for c in theory.constants}
        return Tables(sorts, symbols, constants)


# --------------------------------------------------------------------------- sorts


class SortEval:
    """Evaluates written sorts against the tables, reporting problems."""

    def __init__(self, tables: Tables, errors: Errors):
        self.t = tables
        self.errors = errors

    def values(self, ref: SortRef, index: int, *, introduce: bool,
               defining: str | None = None) -> Domain | None:
        """The values of `ref` as seen from statement `index`; None if broken (reported).

        `introduce`: inline sets of a declaration introduce their constants; elsewhere
        (quantifiers, membership) they must name known constants.
        """
        if isinstance(ref, SortName):
            return self._named(ref, index, defining)
        if isinstance(ref, RangeLit):
            if ref.hi - ref.lo + 1 > MAX_RANGE:
                self.errors.add(f"the range {ref.lo}..{ref.hi} has {ref.hi - ref.lo + 1:,} "
                                f"values; at most {MAX_RANGE:,} are supported (every value "
                                "is grounded)", ref.pos)
                return None
            return frozenset(range(ref.lo, ref.hi + 1))
        if isinstance(ref, SetLit):
            return self.set_values(ref, index, introduce=introduce)
        if isinstance(ref, UnionSort):
            result: set[Value] = set()
            broken = False
            for part in ref.parts:
                vals = self.values(part, index, introduce=introduce, defining=defining)
                if vals is None:
                    broken = True
                else:
                    result |= vals
            return None if broken else frozenset(result)
        self.errors.add("this is not a sort", getattr(ref, "pos", None))  # pragma: no cover
        return None

    def _named(self, ref: SortName, index: int, defining: str | None) -> Domain | None:
        info = self.t.sorts.get(ref.name)
        if info is None:
            self.errors.add(f"unknown sort {ref.name}{suggest(ref.name, self.t.sorts)}",
                            ref.pos)
            return None
        if info.index < index:
            return info.values
        if ref.name == defining:
            self.errors.add(f"sort {ref.name} is defined in terms of itself", ref.pos)
        elif defining is not None and info.decl is not None and self._reaches(
                info.decl, defining, set()):
            self.errors.add(f"sorts {defining} and {ref.name} are defined in terms of each "
                            f"other (a cycle of unions)", ref.pos)
        else:
            self.errors.add(f"sort {ref.name} is used before it is declared (at {info.pos})",
                            ref.pos)
        return None

    def _reaches(self, decl: SortDecl, target: str, seen: set[str]) -> bool:
        for name in _sort_names(decl.expr):
            if name == target:
                return True
            info = self.t.sorts.get(name)
            if name not in seen and info is not None and info.decl is not None:
                seen.add(name)
                if self._reaches(info.decl, target, seen):
                    return True
        return False

    def set_values(self, ref: SetLit, index: int, *, introduce: bool) -> Domain | None:
        result: set[Value] = set()
        broken = False
        for item in ref.items:
            if isinstance(item, Int):
                result.add(item.value)
            elif isinstance(item, App) and not item.args:
                if introduce:
                    if item.name in RESERVED:
                        self.errors.add(f"{item.name} is reserved and cannot be a constant",
                                        item.pos)
                        broken = True
                        continue
                    if item.name in ASP_RESERVED:  # reported, then used as written
                        self.errors.add(asp_reserved(item.name), item.pos)
                    self.t.constants.setdefault(item.name, (index, item.pos))
                    result.add(item.name)
                elif self._known_constant(item, index):
                    result.add(item.name)
                else:
                    broken = True
            elif isinstance(item, Var):
                self.errors.add(f"a set lists constants and integers; {item.name} is a "
                                f"variable", item.pos)
                broken = True
            else:
                self.errors.add(f"a set lists constants and integers; {show(item)} is "
                                f"neither", getattr(item, "pos", ref.pos))
                broken = True
        return None if broken else frozenset(result)

    def _known_constant(self, item: App, index: int) -> bool:
        known = self.t.constants.get(item.name)
        if known is not None:
            if known[0] < index:
                return True
            self.errors.add(f"constant {item.name} is used before the sort that introduces "
                            f"it (at {known[1]})", item.pos)
            return False
        sym = self.t.symbols.get(item.name)
        if sym is not None:
            self.errors.add(f"{item.name} is {an(sym.word)}, not a constant", item.pos)
            return False
        self.errors.add(f"unknown constant {item.name}{suggest(item.name, self.t.constants)}",
                        item.pos)
        return False


def _sort_names(ref: SortRef) -> Iterator[str]:
    if isinstance(ref, SortName):
        yield ref.name
    elif isinstance(ref, UnionSort):
        for part in ref.parts:
            yield from _sort_names(part)
