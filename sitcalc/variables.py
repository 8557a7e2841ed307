"""The variables of checked formulas and terms: free variables (first occurrence order) and
the occurrences of a quantified variable (where the checker put its domain)."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

from .ast import (
    And,
    App,
    Arith,
    Atom,
    Compare,
    Formula,
    Iff,
    Implies,
    Member,
    Not,
    Or,
    Quant,
    SetLit,
    Term,
    Var,
)

__all__ = ["free_vars", "occurrences", "term_vars", "unique_vars"]


def _term_vars(term: Term) -> Iterator[Var]:
    if isinstance(term, Var):
        if term.kind != "situation":
            yield term
    elif isinstance(term, App):
        for arg in term.args:
            yield from _term_vars(arg)
    elif isinstance(term, Arith):
        yield from _term_vars(term.left)
        yield from _term_vars(term.right)


def _formula_vars(phi: Formula, bound: frozenset[str]) -> Iterator[Var]:
    if isinstance(phi, Atom):
        for v in _term_vars(phi.term):
            if v.name not in bound:
                yield v
    elif isinstance(phi, Compare):
        for side in (phi.left, phi.right):
            for v in _term_vars(side):
                if v.name not in bound:
                    yield v
    elif isinstance(phi, Member):
        terms: list[Term] = [phi.term]
        if isinstance(phi.collection, SetLit):
            terms += list(phi.collection.items)
        for t in terms:
            for v in _term_vars(t):
                if v.name not in bound:
                    yield v
    elif isinstance(phi, Not):
        yield from _formula_vars(phi.body, bound)
    elif isinstance(phi, And | Or):
        for part in phi.parts:
            yield from _formula_vars(part, bound)
    elif isinstance(phi, Implies | Iff):
        yield from _formula_vars(phi.left, bound)
        yield from _formula_vars(phi.right, bound)
    elif isinstance(phi, Quant):
        yield from _formula_vars(phi.body, bound | {d.name for d in phi.vars})


def unique_vars(vars_: Iterable[Var]) -> tuple[Var, ...]:
    """One variable a name, the first occurrence (or the first with a domain)."""
    seen: dict[str, Var] = {}
    for v in vars_:
        if v.name not in seen or (seen[v.name].domain is None and v.domain is not None):
            seen[v.name] = v
    return tuple(seen.values())


def free_vars(phi: Formula) -> tuple[Var, ...]:
    """The free (non-situation) variables of a formula, first occurrence order."""
    return unique_vars(_formula_vars(phi, frozenset()))


def term_vars(term: Term) -> tuple[Var, ...]:
    """The (non-situation) variables of a term, first occurrence order."""
    return unique_vars(_term_vars(term))


def occurrences(phi: Formula, name: str) -> Iterator[Var]:
    """The free occurrences of variable `name` in `phi`."""
    for v in _formula_vars(phi, frozenset()):
        if v.name == name:
            yield v
