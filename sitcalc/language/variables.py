"""The variables of checked formulas and terms, for the evaluator, the factored planner and
the compiler: every occurrence (`term_var_nodes`, `free_var_nodes`), free variables once
each in first occurrence order (`free_vars`, `term_vars`), the occurrences of a quantified
variable (where the checker put its domain). A formula's parts are read through
`formula_terms` and `subformulas` only."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

from sitcalc.language.ast import (
    And,
    App,
    Arith,
    Atom,
    Compare,
    EffectAxiom,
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

__all__ = ["effect_vars", "formula_terms", "free_var_nodes", "free_vars", "occurrences",
           "subformulas", "term_var_nodes", "term_vars", "unique_vars"]


def term_var_nodes(term: Term | None) -> Iterator[Var]:
    """Object and action variables of a term, every occurrence (situation arguments are not
    looked into)."""
    if isinstance(term, Var):
        if term.kind != "situation":
            yield term
    elif isinstance(term, App):
        for arg in term.args:
            yield from term_var_nodes(arg)
    elif isinstance(term, Arith):
        yield from term_var_nodes(term.left)
        yield from term_var_nodes(term.right)


def formula_terms(phi: Formula) -> Iterator[Term]:
    """The terms of an atomic formula (none for a connective or quantifier)."""
    if isinstance(phi, Atom):
        yield phi.term
    elif isinstance(phi, Compare):
        yield phi.left
        yield phi.right
    elif isinstance(phi, Member):
        yield phi.term
        if isinstance(phi.collection, SetLit):
            yield from phi.collection.items


def subformulas(phi: Formula) -> tuple[Formula, ...]:
    """The formulas directly under a connective or quantifier (none for an atomic one)."""
    if isinstance(phi, Not):
        return (phi.body,)
    if isinstance(phi, And | Or):
        return phi.parts
    if isinstance(phi, Implies | Iff):
        return (phi.left, phi.right)
    if isinstance(phi, Quant):
        return (phi.body,)
    return ()


def free_var_nodes(phi: Formula | None, bound: frozenset[str] = frozenset()) -> Iterator[Var]:
    """The free (object and action) variables of `phi`, every occurrence in order."""
    if phi is None:
        return
    for term in formula_terms(phi):
        for var in term_var_nodes(term):
            if var.name not in bound:
                yield var
    if isinstance(phi, Quant):
        bound = bound | {d.name for d in phi.vars}
    for sub in subformulas(phi):
        yield from free_var_nodes(sub, bound)


def unique_vars(vars_: Iterable[Var]) -> tuple[Var, ...]:
    """One variable a name, the first occurrence (or the first with a domain)."""
    seen: dict[str, Var] = {}
    for v in vars_:
        if v.name not in seen or (seen[v.name].domain is None and v.domain is not None):
            seen[v.name] = v
    return tuple(seen.values())


def effect_vars(axiom: EffectAxiom) -> tuple[Var, ...]:
    """Every variable of an effect axiom (its condition, then its effects' fluents and
    values), one a name as `unique_vars` keeps them."""
    parts: list[Var] = []
    if axiom.condition is not None:
        parts += free_vars(axiom.condition)
    for eff in axiom.effects:
        parts += term_vars(eff.fluent)
        if eff.value is not None:
            parts += term_vars(eff.value)
    return unique_vars(parts)


def free_vars(phi: Formula) -> tuple[Var, ...]:
    """The free (non-situation) variables of a formula, first occurrence order."""
    return unique_vars(free_var_nodes(phi))


def term_vars(term: Term) -> tuple[Var, ...]:
    """The (non-situation) variables of a term, first occurrence order."""
    return unique_vars(term_var_nodes(term))


def occurrences(phi: Formula, name: str) -> Iterator[Var]:
    """The free occurrences of variable `name` in `phi`."""
    for v in free_var_nodes(phi):
        if v.name == name:
            yield v
