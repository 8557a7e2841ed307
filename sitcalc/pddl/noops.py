"""No-op instances, left out of the planning translation.

An instance of an action whose every add effect is a precondition it requires and whose
every delete effect it adds again (PDDL: delete before add) or requires false changes no
state: a step with it can be left out, so no shortest plan has one. Logistics'
`(drive-truck ?t ?l ?l ?c)` and gripper's `(move ?r ?r)` are such instances.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, TypeAlias

from sitcalc.pddl.model import FAtom, FEq, FNot, FTrue, conjuncts

if TYPE_CHECKING:
    from sitcalc.pddl.model import CondEffect, Formula, Term


NOOP_CASE_LIMIT = 256  # combinations of matching atoms looked at, per action


def noop_cases(params: Sequence[tuple[str, frozenset[str]]], pre: Formula,
               effects: Sequence[CondEffect]) -> list[tuple[tuple[Term, Term], ...]]:
    """The equalities of parameters (with each other or with objects) under which the action
    is a no-op in every state where it is possible: each case a tuple of pairs whose terms
    must be equal, the list without cases that another one implies; an empty case means the
    action is always a no-op. Read from the precondition's top-level literals and
    unconditional effects only (an action with a conditional or quantified effect has no
    case), so it can miss a no-op but never names an instance that changes a state."""
    if any(eff.vars or not isinstance(eff.cond, FTrue) for eff in effects):
        return []
    lits = [lit for eff in effects for lit in eff.literals]
    adds = [(lit.pred, lit.args) for lit in lits if lit.positive]
    dels = [(lit.pred, lit.args) for lit in lits if not lit.positive]
    required, excluded, unequal = _precondition_literals(pre)
    # each effect must meet an atom with the same predicate: an add a required one, a delete
    # an added or an excluded one
    options = [[m for m in required if m[0] == pred] for pred, _ in adds]
    options += [[m for m in adds + excluded if m[0] == pred] for pred, _ in dels]
    if any(not o for o in options) or math.prod(len(o) for o in options) > NOOP_CASE_LIMIT:
        return []
    cases = _cases(adds + dels, options, dict(params), unequal)
    return [tuple(sorted((x, y) for x, y in c.items() if x != y)) for c in _minimal(cases)]


def _cases(effects: list[_Atom], options: list[list[_Atom]],
           ranges: dict[str, frozenset[str]],
           unequal: list[tuple[Term, Term]]) -> list[dict[Term, Term]]:
    """For each choice of an atom met by each effect: the equality classes that make every
    effect meet its atom, without repeats and without those an inequality rules out."""
    cases: list[dict[Term, Term]] = []
    for choice in itertools.product(*options):
        pairs = [(x, y) for (_, args), (_, other) in zip(effects, choice, strict=True)
                 for x, y in zip(args, other, strict=True) if x != y]
        case = _equality_classes(pairs, ranges)
        if case is None or case in cases or any(case.get(x, x) == case.get(y, y)
                                                for x, y in unequal):
            continue
        cases.append(case)
    return cases


_Atom: TypeAlias = "tuple[str, tuple[Term, ...]]"


def _precondition_literals(pre: Formula
                           ) -> tuple[list[_Atom], list[_Atom], list[tuple[Term, Term]]]:
    """The precondition's top-level atoms, negated atoms and inequalities (a case that makes
    the two terms of an inequality equal is impossible)."""
    required: list[_Atom] = []
    excluded: list[_Atom] = []
    unequal: list[tuple[Term, Term]] = []
    for conj in conjuncts(pre):
        if isinstance(conj, FAtom):
            required.append((conj.pred, conj.args))
        elif isinstance(conj, FNot) and isinstance(conj.body, FAtom):
            excluded.append((conj.body.pred, conj.body.args))
        elif isinstance(conj, FNot) and isinstance(conj.body, FEq):
            unequal.append((conj.body.left, conj.body.right))
    return required, excluded, unequal


def _minimal(cases: list[dict[Term, Term]]) -> list[dict[Term, Term]]:
    """The cases no other one implies (of two that imply each other, the first)."""

    def implies(c: dict[Term, Term], d: dict[Term, Term]) -> bool:
        return all(c.get(x, x) == c.get(y, y) for x, y in d.items())

    return [c for i, c in enumerate(cases)
            if not any(implies(c, d) and (not implies(d, c) or j < i)
                       for j, d in enumerate(cases) if j != i)]


def _equality_classes(pairs: Sequence[tuple[Term, Term]],
                      ranges: Mapping[str, frozenset[str]]) -> dict[Term, Term] | None:
    """Each term of `pairs` with the representative of its class when every pair is equal
    (an object if the class has one), or None when no binding of the parameters in their
    `ranges` makes them equal (two objects, or a parameter and an object outside its range,
    or parameters with disjoint ranges)."""
    parent: dict[Term, Term] = {}

    def find(t: Term) -> Term:
        while parent.get(t, t) != t:
            t = parent[t]
        return t

    def rank(t: Term) -> tuple[bool, Term]:  # an object is its class's representative
        return (t[0] != "c", t)

    for x, y in pairs:
        rx, ry = sorted((find(x), find(y)), key=rank)
        if rx != ry:
            parent[ry] = rx
    classes: dict[Term, set[Term]] = {}
    for t in set(parent) | set(parent.values()):
        classes.setdefault(find(t), set()).add(t)
    out: dict[Term, Term] = {}
    for root, members in classes.items():
        objects = {t[1] for t in members if t[0] == "c"}
        if len(objects) > 1:
            return None
        common = frozenset(objects) if objects else None
        for t in members:
            if t[0] == "?":
                common = ranges.get(t[1], frozenset()) if common is None \
                    else common & ranges.get(t[1], frozenset())
        if not common:
            return None
        out.update((t, root) for t in members)
    return out
