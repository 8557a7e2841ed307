"""The PDDL task as the front end reads it: formulas, effects, actions and the `Task`, with
small formula helpers."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import ClassVar, Protocol, Self

from sitcalc.frozen import frozen
from sitcalc.language.ast import Pos
from sitcalc.pddl.names import var_name

# Terms of formulas: ("?", name) is a variable, ("c", name) an object.
Term = tuple[str, str]


class Printer(Protocol):
    """What `Formula.sc` writes through: the translation's names for atoms, terms and
    sorts (`write.Writer`)."""

    context: str

    def term(self, t: Term, vmap: Mapping[str, str]) -> str: ...

    def atom(self, pred: str, args: tuple[Term, ...], vmap: Mapping[str, str]) -> str: ...

    def sort_of(self, objs: frozenset[str], hint: str) -> str: ...


class Guard(Protocol):
    """An action's reachable-instance guard as `Formula.sc` reads it (`guards.Guard`)."""

    def needed(self, variables: Iterable[str]) -> bool: ...


class Simplifier(Protocol):
    """What `Formula.simplified` asks about static atoms, equalities and quantifiers
    (`simplify._Simplifier`)."""

    def atom(self, f: FAtom, env: Env) -> Formula: ...

    def equality(self, f: FEq, env: Env) -> Formula: ...

    def quantifier(self, f: FQuant, env: Env) -> Formula: ...


# A guard and its atom in the names of the variable map (`Formula.sc`).
GuardAtom = tuple[Guard, str]

Env = Mapping[str, frozenset[str]]  # a variable -> the objects it ranges over


# Every formula node carries its own operations (one definition a node):
#   free_vars()                the free variables
#   atoms()                    every atom, a quantified variable marked ("q", name)
#   scoped_atoms(env)          every atom with the ranges of the variables in its scope
#   rename(mapping)            objects renamed (a swap of two objects, say)
#   aux_quantifiers(params, positive)
#                              the action parameters of each quantifier the compiler turns
#                              into an auxiliary predicate (`forall`, or `exists` in a
#                              negative position)
#   sc(printer, vmap, taken, ctx, guard, positive)
#                              its `.sc` text; ctx is the precedence of the context
#                              (0 <->, 1 ->, 2 |, 3 &, 4 ~ and atoms)
#   static_value(env, static)  True/False when static facts and equality alone decide it
#                              under a binding of its variables to objects, else None
#   reads_positively(static, positive)
#                              every fluent atom under an even number of negations
#   simplified(simp, env)      static atoms evaluated, ranges narrowed, constants folded
#   mentioned(env, static, found)
#                              the ground fluent atoms it mentions under a binding, into
#                              `found` (a `Mentions`: relevance analysis)


class OutOfWork(Exception):
    """A walk of `Formula.mentioned` has used up its budget of nodes."""


class Mentions:
    """What `Formula.mentioned` collects: the ground fluent atoms a formula mentions, the
    fluents it reads under a quantifier of more than `expand_limit` instances (`wild`: all
    their atoms count), and the walk's budget of nodes (`budget[0]`, shared between walks;
    `OutOfWork` when it runs out)."""

    def __init__(self, budget: list[int], expand_limit: int, wild: set[str]) -> None:
        self.atoms: set[GAtom] = set()
        self.wild = wild
        self.budget = budget
        self.expand_limit = expand_limit

    def visit(self) -> None:
        self.budget[0] -= 1
        if self.budget[0] < 0:
            raise OutOfWork


def term_value(term: Term, env: Mapping[str, str]) -> str:
    """The object a term stands for under a binding of the variables."""
    return env[term[1]] if term[0] == "?" else term[1]


def _term_vars(terms: Iterable[Term]) -> set[str]:
    return {name for kind, name in terms if kind == "?"}


def _rename_term(t: Term, mapping: Mapping[str, str]) -> Term:
    return ("c", mapping[t[1]]) if t[0] == "c" and t[1] in mapping else t


class _Constant:
    """What `FTrue` and `FFalse` share: no variables, atoms or quantifiers, nothing to
    rename or simplify, and a positive reading."""

    def free_vars(self) -> set[str]:
        return set()

    def atoms(self) -> Iterator[tuple[str, tuple[Term, ...]]]:
        return iter(())

    def scoped_atoms(self, env: Env) -> Iterator[tuple[FAtom, Env]]:
        return iter(())

    def rename(self, mapping: Mapping[str, str]) -> Self:
        return self

    def aux_quantifiers(self, params: set[str], positive: bool) -> Iterator[set[str]]:
        return iter(())

    def reads_positively(self, static: Iterable[str], positive: bool = True) -> bool:
        return True

    def simplified(self, simp: Simplifier, env: Env) -> Self:
        return self

    def mentioned(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]],
                  found: Mentions) -> None:
        found.visit()


@frozen
class FTrue(_Constant):
    """A condition that always holds (the empty `(and)`, a folded static atom)."""

    def sc(self, printer: Printer, vmap: dict[str, str], taken: set[str], ctx: int = 0,
           guard: GuardAtom | None = None, positive: bool = True) -> str:
        return "true"

    def static_value(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]]
                     ) -> bool | None:
        return True


@frozen
class FFalse(_Constant):
    """A condition that cannot hold (a folded static atom, unequal constants)."""

    def sc(self, printer: Printer, vmap: dict[str, str], taken: set[str], ctx: int = 0,
           guard: GuardAtom | None = None, positive: bool = True) -> str:
        return "false"

    def static_value(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]]
                     ) -> bool | None:
        return False


@frozen
class FAtom:
    """`(pred arg ...)`, an argument being an object or a `?variable`."""

    pred: str
    args: tuple[Term, ...]

    def free_vars(self) -> set[str]:
        return _term_vars(self.args)

    def atoms(self) -> Iterator[tuple[str, tuple[Term, ...]]]:
        yield (self.pred, self.args)

    def scoped_atoms(self, env: Env) -> Iterator[tuple[FAtom, Env]]:
        yield (self, env)

    def rename(self, mapping: Mapping[str, str]) -> Formula:
        return FAtom(self.pred, tuple(_rename_term(t, mapping) for t in self.args))

    def aux_quantifiers(self, params: set[str], positive: bool) -> Iterator[set[str]]:
        return iter(())

    def sc(self, printer: Printer, vmap: dict[str, str], taken: set[str], ctx: int = 0,
           guard: GuardAtom | None = None, positive: bool = True) -> str:
        return printer.atom(self.pred, self.args, vmap)

    def static_value(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]]
                     ) -> bool | None:
        if self.pred not in static:
            return None
        return tuple(term_value(a, env) for a in self.args) in static[self.pred]

    def reads_positively(self, static: Iterable[str], positive: bool = True) -> bool:
        return positive or self.pred in static

    def simplified(self, simp: Simplifier, env: Env) -> Formula:
        return simp.atom(self, env)

    def mentioned(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]],
                  found: Mentions) -> None:
        found.visit()
        if self.pred not in static:
            found.atoms.add((self.pred, tuple(term_value(a, env) for a in self.args)))


@frozen
class FEq:
    """`(= left right)`."""

    left: Term
    right: Term

    def free_vars(self) -> set[str]:
        return _term_vars((self.left, self.right))

    def atoms(self) -> Iterator[tuple[str, tuple[Term, ...]]]:
        return iter(())

    def scoped_atoms(self, env: Env) -> Iterator[tuple[FAtom, Env]]:
        return iter(())

    def rename(self, mapping: Mapping[str, str]) -> Formula:
        return FEq(_rename_term(self.left, mapping), _rename_term(self.right, mapping))

    def aux_quantifiers(self, params: set[str], positive: bool) -> Iterator[set[str]]:
        return iter(())

    def sc(self, printer: Printer, vmap: dict[str, str], taken: set[str], ctx: int = 0,
           guard: GuardAtom | None = None, positive: bool = True, op: str = "=") -> str:
        return f"{printer.term(self.left, vmap)} {op} {printer.term(self.right, vmap)}"

    def static_value(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]]
                     ) -> bool | None:
        return term_value(self.left, env) == term_value(self.right, env)

    def reads_positively(self, static: Iterable[str], positive: bool = True) -> bool:
        return True

    def simplified(self, simp: Simplifier, env: Env) -> Formula:
        return simp.equality(self, env)

    def mentioned(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]],
                  found: Mentions) -> None:
        found.visit()


@frozen
class FNot:
    """`(not body)`."""

    body: Formula

    def free_vars(self) -> set[str]:
        return self.body.free_vars()

    def atoms(self) -> Iterator[tuple[str, tuple[Term, ...]]]:
        return self.body.atoms()

    def scoped_atoms(self, env: Env) -> Iterator[tuple[FAtom, Env]]:
        return self.body.scoped_atoms(env)

    def rename(self, mapping: Mapping[str, str]) -> Formula:
        return FNot(self.body.rename(mapping))

    def aux_quantifiers(self, params: set[str], positive: bool) -> Iterator[set[str]]:
        return self.body.aux_quantifiers(params, not positive)

    def sc(self, printer: Printer, vmap: dict[str, str], taken: set[str], ctx: int = 0,
           guard: GuardAtom | None = None, positive: bool = True) -> str:
        if isinstance(self.body, FEq):
            return self.body.sc(printer, vmap, taken, op="!=")
        return "~" + self.body.sc(printer, vmap, taken, 4, guard, not positive)

    def static_value(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]]
                     ) -> bool | None:
        inner = self.body.static_value(env, static)
        return None if inner is None else not inner

    def reads_positively(self, static: Iterable[str], positive: bool = True) -> bool:
        return self.body.reads_positively(static, not positive)

    def simplified(self, simp: Simplifier, env: Env) -> Formula:
        return mk_not(self.body.simplified(simp, env))

    def mentioned(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]],
                  found: Mentions) -> None:
        found.visit()
        self.body.mentioned(env, static, found)


class _Junction:
    """What `and` and `or` share: their parts, and every walk over them in order. The two
    differ in the connective and its precedence (`sc`), the constructor (`rename`) and how a
    simplified list of parts is joined (`simplified`)."""

    parts: tuple[Formula, ...]
    _OP: ClassVar[str]
    _PREC: ClassVar[int]  # the `sc` context from which on the junction is bracketed, minus 1

    def free_vars(self) -> set[str]:
        return set().union(*(p.free_vars() for p in self.parts))

    def atoms(self) -> Iterator[tuple[str, tuple[Term, ...]]]:
        for p in self.parts:
            yield from p.atoms()

    def scoped_atoms(self, env: Env) -> Iterator[tuple[FAtom, Env]]:
        for p in self.parts:
            yield from p.scoped_atoms(env)

    def aux_quantifiers(self, params: set[str], positive: bool) -> Iterator[set[str]]:
        for p in self.parts:
            yield from p.aux_quantifiers(params, positive)

    def sc(self, printer: Printer, vmap: dict[str, str], taken: set[str], ctx: int = 0,
           guard: GuardAtom | None = None, positive: bool = True) -> str:
        text = f" {self._OP} ".join(p.sc(printer, vmap, taken, self._PREC + 1, guard, positive)
                                    for p in self.parts)
        return f"({text})" if ctx > self._PREC else text

    def static_value(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]]
                     ) -> bool | None:
        return None

    def reads_positively(self, static: Iterable[str], positive: bool = True) -> bool:
        return all(p.reads_positively(static, positive) for p in self.parts)

    def mentioned(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]],
                  found: Mentions) -> None:
        found.visit()
        for p in self.parts:
            p.mentioned(env, static, found)


@frozen
class FAnd(_Junction):
    """`(and part ...)`."""

    parts: tuple[Formula, ...]
    _OP: ClassVar[str] = "&"
    _PREC: ClassVar[int] = 3

    def rename(self, mapping: Mapping[str, str]) -> Formula:
        return FAnd(tuple(p.rename(mapping) for p in self.parts))

    def simplified(self, simp: Simplifier, env: Env) -> Formula:
        return mk_and(p.simplified(simp, env) for p in self.parts)


@frozen
class FOr(_Junction):
    """`(or part ...)`."""

    parts: tuple[Formula, ...]
    _OP: ClassVar[str] = "|"
    _PREC: ClassVar[int] = 2

    def rename(self, mapping: Mapping[str, str]) -> Formula:
        return FOr(tuple(p.rename(mapping) for p in self.parts))

    def simplified(self, simp: Simplifier, env: Env) -> Formula:
        return mk_or(p.simplified(simp, env) for p in self.parts)


@frozen
class FImply:
    """`(imply left right)`."""

    left: Formula
    right: Formula

    def free_vars(self) -> set[str]:
        return self.left.free_vars() | self.right.free_vars()

    def atoms(self) -> Iterator[tuple[str, tuple[Term, ...]]]:
        yield from self.left.atoms()
        yield from self.right.atoms()

    def scoped_atoms(self, env: Env) -> Iterator[tuple[FAtom, Env]]:
        yield from self.left.scoped_atoms(env)
        yield from self.right.scoped_atoms(env)

    def rename(self, mapping: Mapping[str, str]) -> Formula:
        return FImply(self.left.rename(mapping), self.right.rename(mapping))

    def aux_quantifiers(self, params: set[str], positive: bool) -> Iterator[set[str]]:
        yield from self.left.aux_quantifiers(params, not positive)
        yield from self.right.aux_quantifiers(params, positive)

    def sc(self, printer: Printer, vmap: dict[str, str], taken: set[str], ctx: int = 0,
           guard: GuardAtom | None = None, positive: bool = True) -> str:
        text = (self.left.sc(printer, vmap, taken, 2, guard, not positive) + " -> "
                + self.right.sc(printer, vmap, taken, 2, guard, positive))
        return f"({text})" if ctx > 1 else text

    def static_value(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]]
                     ) -> bool | None:
        return None

    def reads_positively(self, static: Iterable[str], positive: bool = True) -> bool:
        return (self.left.reads_positively(static, not positive)
                and self.right.reads_positively(static, positive))

    def simplified(self, simp: Simplifier, env: Env) -> Formula:
        left = self.left.simplified(simp, env)
        right = self.right.simplified(simp, env)
        if isinstance(left, FTrue):
            return right
        if isinstance(left, FFalse) or isinstance(right, FTrue):
            return TRUE
        if isinstance(right, FFalse):
            return mk_not(left)
        return FImply(left, right)

    def mentioned(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]],
                  found: Mentions) -> None:
        found.visit()
        if self.left.static_value(env, static) is not False:  # else the right side is idle
            self.left.mentioned(env, static, found)
            self.right.mentioned(env, static, found)


@frozen
class FQuant:
    """`(forall ...)` or `(exists ...)`, each variable with the objects of its type."""

    kind: str  # "forall" | "exists"
    vars: tuple[tuple[str, frozenset[str]], ...]  # variable -> its objects
    body: Formula

    def free_vars(self) -> set[str]:
        return self.body.free_vars() - {v for v, _ in self.vars}

    def atoms(self) -> Iterator[tuple[str, tuple[Term, ...]]]:
        bound = {v for v, _ in self.vars}
        for pred, args in self.body.atoms():
            yield (pred, tuple(("q", a[1]) if a[0] == "?" and a[1] in bound else a
                               for a in args))

    def scoped_atoms(self, env: Env) -> Iterator[tuple[FAtom, Env]]:
        inner = dict(env)
        inner.update(self.vars)
        return self.body.scoped_atoms(inner)

    def rename(self, mapping: Mapping[str, str]) -> Formula:
        return FQuant(self.kind, self.vars, self.body.rename(mapping))

    def aux_quantifiers(self, params: set[str], positive: bool) -> Iterator[set[str]]:
        if (self.kind == "forall") == positive:
            yield self.free_vars() & params
        yield from self.body.aux_quantifiers(params, positive)

    def sc(self, printer: Printer, vmap: dict[str, str], taken: set[str], ctx: int = 0,
           guard: GuardAtom | None = None, positive: bool = True) -> str:
        """With `guard` (an action's reachable-instance guard and its atom in `vmap`'s
        names), a quantifier the compiler makes an auxiliary predicate of gets the guard
        inside where its parameters range over more than the listed instances: `forall V.
        G -> f`, `exists V. G & f` (the same formula where G holds, as it does wherever the
        action is possible)."""
        inner = dict(vmap)
        decls = []
        for v, objs in self.vars:
            name = var_name(v, taken)
            inner[v] = name
            decls.append(f"{name}: {printer.sort_of(objs, f'{printer.context}_{v}')}")
        universal = (self.kind == "forall") == positive  # an auxiliary predicate
        if guard is not None and universal and guard[0].needed(self.free_vars()):
            glue = " -> " if self.kind == "forall" else " & "
            body = guard[1] + glue + self.body.sc(printer, inner, taken,
                                                  2 if self.kind == "forall" else 4,
                                                  guard, positive)
        else:
            body = self.body.sc(printer, inner, taken, 0, guard, positive)
        text = f"{self.kind} {', '.join(decls)}. " + body
        return f"({text})" if ctx > 0 else text

    def static_value(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]]
                     ) -> bool | None:
        return None

    def reads_positively(self, static: Iterable[str], positive: bool = True) -> bool:
        return self.body.reads_positively(static, positive)

    def simplified(self, simp: Simplifier, env: Env) -> Formula:
        return simp.quantifier(self, env)

    def mentioned(self, env: Mapping[str, str], static: Mapping[str, frozenset[tuple[str, ...]]],
                  found: Mentions) -> None:
        found.visit()
        names = [v for v, _ in self.vars]
        domains = [sorted(d) for _, d in self.vars]
        if math.prod(len(d) for d in domains) > found.expand_limit:
            found.wild.update(pred for pred, _args in atoms_of(self.body) if pred not in static)
            return
        for values in itertools.product(*domains):
            inner = {**env, **dict(zip(names, values, strict=True))}
            self.body.mentioned(inner, static, found)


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
    return f.free_vars()


def atoms_of(f: Formula) -> Iterator[tuple[str, tuple[Term, ...]]]:
    """Every atom of the formula, at any depth, as (predicate, arguments); a variable that a
    quantifier inside the formula binds is marked `("q", name)`, so that the `?` arguments
    are the formula's free variables."""
    return f.atoms()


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
