"""The PDDL task as the front end reads it: formulas, effects, actions and the `Task`, with
small formula helpers."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

from sitcalc.frozen import frozen
from sitcalc.language.ast import Pos

# Terms of formulas: ("?", name) is a variable, ("c", name) an object.
Term = tuple[str, str]


@frozen
class FTrue:
    """A condition that always holds (the empty `(and)`, a folded static atom)."""


@frozen
class FFalse:
    """A condition that cannot hold (a folded static atom, unequal constants)."""


@frozen
class FAtom:
    """`(pred arg ...)`, an argument being an object or a `?variable`."""

    pred: str
    args: tuple[Term, ...]


@frozen
class FEq:
    """`(= left right)`."""

    left: Term
    right: Term


@frozen
class FNot:
    """`(not body)`."""

    body: Formula


@frozen
class FAnd:
    """`(and part ...)`."""

    parts: tuple[Formula, ...]


@frozen
class FOr:
    """`(or part ...)`."""

    parts: tuple[Formula, ...]


@frozen
class FImply:
    """`(imply left right)`."""

    left: Formula
    right: Formula


@frozen
class FQuant:
    """`(forall ...)` or `(exists ...)`, each variable with the objects of its type."""

    kind: str  # "forall" | "exists"
    vars: tuple[tuple[str, frozenset[str]], ...]  # variable -> its objects
    body: Formula


Formula = FTrue | FFalse | FAtom | FEq | FNot | FAnd | FOr | FImply | FQuant


TRUE = FTrue()


FALSE = FFalse()


@frozen
class Literal:
    """An effect literal: `(pred args)` added, or `(not (pred args))` deleted."""

    positive: bool
    pred: str
    args: tuple[Term, ...]


@frozen
class CondEffect:
    """`forall vars: when cond: literals` (vars empty and cond TRUE for plain effects)."""

    vars: tuple[tuple[str, frozenset[str]], ...]
    cond: Formula
    literals: tuple[Literal, ...]


@frozen
class ActionDef:
    """A PDDL action: typed parameters, precondition and effects."""

    name: str
    params: tuple[tuple[str, frozenset[str]], ...]
    pre: Formula
    effects: tuple[CondEffect, ...]
    pos: Pos


@frozen
class PredicateDef:
    """A declared PDDL predicate and its arity."""

    name: str
    arity: int
    pos: Pos


@dataclass
class Task:
    """A grounded-in-objects reading of a domain + problem (what the translation works on)."""

    domain_name: str
    problem_name: str
    types: list[str]  # declared types in order (without "object")
    type_parents: dict[str, set[str]]
    objects: list[str]  # constants then objects, in order of declaration
    object_types: dict[str, set[str]]  # directly declared types ("object" if untyped)
    predicates: dict[str, PredicateDef]
    actions: list[ActionDef]
    init: set[tuple[str, tuple[str, ...]]]
    goal: Formula
    warnings: list[str] = field(default_factory=list)
    constants: frozenset[str] = frozenset()  # the domain's constants

    def type_objects(self, type_name: str) -> frozenset[str]:
        if type_name == "object":
            return frozenset(self.objects)
        return self._type_sets()[type_name]

    def _type_sets(self) -> dict[str, frozenset[str]]:
        cache = getattr(self, "_cache_type_sets", None)
        if cache is not None:
            return cache
        members: dict[str, set[str]] = {t: set() for t in self.types}
        for obj, tags in self.object_types.items():
            for tag in tags:
                for anc in self.ancestors(tag):
                    if anc in members:
                        members[anc].add(obj)
        result = {t: frozenset(s) for t, s in members.items()}
        self._cache_type_sets = result
        return result

    def ancestors(self, type_name: str) -> set[str]:
        seen = {type_name}
        todo = [type_name]
        while todo:
            for parent in self.type_parents.get(todo.pop(), ()):
                if parent not in seen:
                    seen.add(parent)
                    todo.append(parent)
        return seen


def variables(f: Formula) -> set[str]:
    """Free variables of a formula."""
    if isinstance(f, FAtom):
        return {a[1] for a in f.args if a[0] == "?"}
    if isinstance(f, FEq):
        return {a[1] for a in (f.left, f.right) if a[0] == "?"}
    if isinstance(f, FNot):
        return variables(f.body)
    if isinstance(f, FAnd | FOr):
        out: set[str] = set()
        for p in f.parts:
            out |= variables(p)
        return out
    if isinstance(f, FImply):
        return variables(f.left) | variables(f.right)
    if isinstance(f, FQuant):
        return variables(f.body) - {v for v, _ in f.vars}
    return set()


def atoms_of(f: Formula) -> Iterator[tuple[str, tuple[Term, ...]]]:
    """Every atom of the formula, at any depth, as (predicate, arguments); a variable that a
    quantifier inside the formula binds is marked `("q", name)`, so that the `?` arguments
    are the formula's free variables."""
    if isinstance(f, FAtom):
        yield (f.pred, f.args)
    elif isinstance(f, FNot):
        yield from atoms_of(f.body)
    elif isinstance(f, FAnd | FOr):
        for p in f.parts:
            yield from atoms_of(p)
    elif isinstance(f, FImply):
        yield from atoms_of(f.left)
        yield from atoms_of(f.right)
    elif isinstance(f, FQuant):
        bound = {v for v, _ in f.vars}
        for pred, args in atoms_of(f.body):
            yield (pred, tuple(("q", a[1]) if a[0] == "?" and a[1] in bound else a
                               for a in args))


def conjuncts(f: Formula) -> list[Formula]:
    if isinstance(f, FAnd):
        out: list[Formula] = []
        for p in f.parts:
            out.extend(conjuncts(p))
        return out
    if isinstance(f, FTrue):
        return []
    return [f]


def mk_and(parts: Iterable[Formula]) -> Formula:
    flat: list[Formula] = []
    for p in parts:
        if isinstance(p, FFalse):
            return FALSE
        if isinstance(p, FTrue):
            continue
        for q in (p.parts if isinstance(p, FAnd) else (p,)):
            if q not in flat:
                flat.append(q)
    if not flat:
        return TRUE
    return flat[0] if len(flat) == 1 else FAnd(tuple(flat))


def mk_or(parts: Iterable[Formula]) -> Formula:
    flat: list[Formula] = []
    for p in parts:
        if isinstance(p, FTrue):
            return TRUE
        if isinstance(p, FFalse):
            continue
        for q in (p.parts if isinstance(p, FOr) else (p,)):
            if q not in flat:
                flat.append(q)
    if not flat:
        return FALSE
    return flat[0] if len(flat) == 1 else FOr(tuple(flat))


def mk_not(f: Formula) -> Formula:
    if isinstance(f, FTrue):
        return FALSE
    if isinstance(f, FFalse):
        return TRUE
    if isinstance(f, FNot):
        return f.body
    return FNot(f)


GAtom = tuple[str, tuple[str, ...]]


def merge_effects(effects: list[CondEffect]) -> list[CondEffect]:
    """Join effects with the same variables and condition (keeps first-seen order)."""
    out: list[CondEffect] = []
    index: dict[tuple[object, object], int] = {}
    for eff in effects:
        key = (eff.vars, eff.cond)
        if key in index:
            i = index[key]
            old = out[i]
            lits = old.literals + tuple(x for x in eff.literals if x not in old.literals)
            out[i] = CondEffect(old.vars, old.cond, lits)
        else:
            index[key] = len(out)
            out.append(eff)
    return out
