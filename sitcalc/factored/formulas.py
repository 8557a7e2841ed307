"""Ground formulas: propositional formulas over ground fluent atoms (typed, frozen).

A ground formula is what is left of a checked formula once its variables are bound and its
rigid atoms, comparisons and known fluents are decided (`grounding.Grounder`): `TRUE`,
`FALSE`, an atom `GAtom(key)` (a relational fluent atom is true), an equation
`GEq(key, value)` (a functional fluent atom has this value), and `GNot`, `GAnd`, `GOr`.
Each class carries its own operations (the Fast Downward translator's
`pddl/conditions.py` is the model): the atoms it mentions, substitution of known values,
a compiled test over a state tuple, and its AST (`to_formula`) for the checker, the
compiler and the unparser. Build formulas with `g_not`, `g_and`, `g_or`: they simplify
(constants, double negation, flattening, duplicates) as the planner relies on.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any

from sitcalc.errors import SolveError
from sitcalc.frozen import frozen
from sitcalc.language.ast import And, App, Atom, BoolConst, Compare, Formula, Int, Not, Or, Term
from sitcalc.language.unparse import show_grouped
from sitcalc.progression.evaluate import atom_str

__all__ = [
    "FALSE",
    "GF",
    "TRUE",
    "GAnd",
    "GAtom",
    "GEq",
    "GFalse",
    "GNot",
    "GOr",
    "GTrue",
    "Key",
    "Test",
    "g_and",
    "g_atoms",
    "g_eval",
    "g_not",
    "g_or",
    "g_show",
    "g_subst",
    "val_gf",
    "value_term",
]

Key = tuple[str, tuple[Any, ...]]  # a ground fluent atom, or a planner's own ("$ph", (c,)) ...
Test = Callable[[tuple[Any, ...]], bool]  # a ground formula compiled over a state tuple
Names = Callable[[Key], Term]  # how an atom is written (a sub-theory fluent, or its text)


def value_term(value: Any) -> Term:
    """A fluent value as a term, as the parser reads it (`2`, `r1`)."""
    if isinstance(value, int) and not isinstance(value, bool):
        return Int(value)
    return App(str(value))


@frozen
class GTrue:
    def atoms(self, out: set[Key]) -> None:
        return None

    def subst(self, known: Mapping[Key, Any]) -> GF:
        return self

    def test(self, pos: Mapping[Key, int]) -> Test:
        return lambda s: True

    def to_formula(self, names: Names) -> Formula:
        return BoolConst(True)


@frozen
class GFalse:
    def atoms(self, out: set[Key]) -> None:
        return None

    def subst(self, known: Mapping[Key, Any]) -> GF:
        return self

    def test(self, pos: Mapping[Key, int]) -> Test:
        return lambda s: False

    def to_formula(self, names: Names) -> Formula:
        return BoolConst(False)


TRUE = GTrue()
FALSE = GFalse()


@frozen
class GAtom:
    """A relational fluent atom is true."""

    key: Key

    def atoms(self, out: set[Key]) -> None:
        out.add(self.key)

    def subst(self, known: Mapping[Key, Any]) -> GF:
        if self.key in known:
            return TRUE if known[self.key] else FALSE
        return self

    def test(self, pos: Mapping[Key, int]) -> Test:
        i = pos[self.key]
        return lambda s: bool(s[i])

    def to_formula(self, names: Names) -> Formula:
        term = names(self.key)
        assert isinstance(term, App)
        return Atom(term)


@frozen
class GEq:
    """A functional fluent atom has the value `value`."""

    key: Key
    value: Any

    def atoms(self, out: set[Key]) -> None:
        out.add(self.key)

    def subst(self, known: Mapping[Key, Any]) -> GF:
        if self.key in known:
            return TRUE if known[self.key] == self.value else FALSE
        return self

    def test(self, pos: Mapping[Key, int]) -> Test:
        i, value = pos[self.key], self.value
        return lambda s: bool(s[i] == value)

    def to_formula(self, names: Names) -> Formula:
        return Compare("=", names(self.key), value_term(self.value))


@frozen
class GNot:
    body: GF

    def atoms(self, out: set[Key]) -> None:
        self.body.atoms(out)

    def subst(self, known: Mapping[Key, Any]) -> GF:
        return g_not(self.body.subst(known))

    def test(self, pos: Mapping[Key, int]) -> Test:
        body = self.body.test(pos)
        return lambda s: not body(s)

    def to_formula(self, names: Names) -> Formula:
        return Not(self.body.to_formula(names))


@frozen
class GAnd:
    """A conjunction of two or more parts, none of them a conjunction or a constant."""

    parts: tuple[GF, ...]

    def atoms(self, out: set[Key]) -> None:
        for p in self.parts:
            p.atoms(out)

    def subst(self, known: Mapping[Key, Any]) -> GF:
        return g_and(p.subst(known) for p in self.parts)

    def test(self, pos: Mapping[Key, int]) -> Test:
        parts = tuple(p.test(pos) for p in self.parts)
        return lambda s: all(p(s) for p in parts)

    def to_formula(self, names: Names) -> Formula:
        return And(tuple(p.to_formula(names) for p in self.parts))


@frozen
class GOr:
    """A disjunction of two or more parts, none of them a disjunction or a constant."""

    parts: tuple[GF, ...]

    def atoms(self, out: set[Key]) -> None:
        for p in self.parts:
            p.atoms(out)

    def subst(self, known: Mapping[Key, Any]) -> GF:
        return g_or(p.subst(known) for p in self.parts)

    def test(self, pos: Mapping[Key, int]) -> Test:
        parts = tuple(p.test(pos) for p in self.parts)
        return lambda s: any(p(s) for p in parts)

    def to_formula(self, names: Names) -> Formula:
        return Or(tuple(p.to_formula(names) for p in self.parts))


GF = GTrue | GFalse | GAtom | GEq | GNot | GAnd | GOr


def g_not(g: GF) -> GF:
    if isinstance(g, GTrue):
        return FALSE
    if isinstance(g, GFalse):
        return TRUE
    if isinstance(g, GNot):
        return g.body
    return GNot(g)


def _junction(cls: type[GAnd] | type[GOr], parts: Iterable[GF]) -> GF:
    unit, zero = (GTrue, GFalse) if cls is GAnd else (GFalse, GTrue)
    out: list[GF] = []
    seen: set[GF] = set()
    for p in parts:
        if isinstance(p, zero):
            return p
        if isinstance(p, unit):
            continue
        for q in p.parts if isinstance(p, cls) else (p,):
            if q not in seen:
                seen.add(q)
                out.append(q)
    if not out:
        return TRUE if cls is GAnd else FALSE
    if len(out) == 1:
        return out[0]
    return cls(tuple(out))


def g_and(parts: Iterable[GF]) -> GF:
    return _junction(GAnd, parts)


def g_or(parts: Iterable[GF]) -> GF:
    return _junction(GOr, parts)


def g_atoms(g: GF) -> set[Key]:
    out: set[Key] = set()
    g.atoms(out)
    return out


def g_subst(g: GF, known: Mapping[Key, Any]) -> GF:
    """`g` with the atoms in `known` replaced by their values (bool or functional value)."""
    return g.subst(known)


def g_eval(g: GF, known: Mapping[Key, Any]) -> bool:
    r = g.subst(known)
    if isinstance(r, GTrue):
        return True
    if isinstance(r, GFalse):
        return False
    raise SolveError(f"internal error: formula not closed by the state: {r!r}")


def val_gf(val: Mapping[Key, Any], domains: Mapping[Key, tuple[Any, ...]]) -> GF:
    """A valuation as a conjunction of literals."""
    parts: list[GF] = []
    for k, v in val.items():
        if k in domains:
            parts.append(GEq(k, v))
        else:
            parts.append(GAtom(k) if v else g_not(GAtom(k)))
    return g_and(parts)


def _atom_text(key: Key) -> Term:
    return App(atom_str(key))


def g_show(g: GF) -> str:
    """A ground formula in `.sc` syntax over the original atoms (for messages and docs):
    every conjunction and disjunction in parentheses, every negation as `~(...)`."""
    return show_grouped(g.to_formula(_atom_text))
