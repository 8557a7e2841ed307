"""The relaxed-reachability grounding of a simplified task (positive atoms of top-level
conjunctions only) and the `Prepared` task that the invariants, the no-op analysis, the
relevance analysis and LM-cut all start from."""

from __future__ import annotations

import bisect
import functools
import itertools
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from sitcalc.frozen import frozen
from sitcalc.pddl.model import FAtom, FNot, FQuant, FTrue, atoms_of, conjuncts, term_value
from sitcalc.pddl.mutexes import h2_mutexes
from sitcalc.pddl.simplify import simplify_task

if TYPE_CHECKING:
    from sitcalc.pddl.model import Formula, GAtom, Task
    from sitcalc.pddl.simplify import Action


@frozen
class GroundEffect:
    """One effect of a relaxed-ground action: its certain condition, adds and deletes."""

    cond: frozenset[GAtom]  # fluent atoms certainly true when the effect fires
    adds: tuple[GAtom, ...]
    dels: tuple[GAtom, ...]
    conditional: bool


@frozen
class GroundAction:
    """A relaxed-ground action: the atoms its precondition certainly needs, and its effects."""

    pre: frozenset[GAtom]  # fluent atoms the precondition certainly requires
    effects: tuple[GroundEffect, ...]
    name: GAtom = ("", ())  # the PDDL action name and its arguments
    neg: frozenset[GAtom] = frozenset()  # fluent atoms it certainly requires false


class _TooBig(Exception):
    pass


def static_truth(f: Formula, env: Mapping[str, str],
                  static: Mapping[str, frozenset[tuple[str, ...]]]) -> bool | None:
    """True/False when `f` is decided by static facts and equality alone, else None."""
    return f.static_value(env, static)


def required_atoms(f: Formula, env: Mapping[str, str],
              static: Mapping[str, frozenset[tuple[str, ...]]]
              ) -> tuple[bool, frozenset[GAtom]]:
    """(can be true, fluent atoms it certainly requires) of a ground formula. A universal
    quantifier in the top conjunction counts as the conjunction of its instances (up to
    `_FORALL_LIMIT` of them; a larger one requires nothing)."""
    possible, atoms, _ = required_literals(f, env, static)
    return possible, atoms


def required_literals(f: Formula, env: Mapping[str, str],
                      static: Mapping[str, frozenset[tuple[str, ...]]]
                      ) -> tuple[bool, frozenset[GAtom], frozenset[GAtom]]:
    """`required_atoms`, and the fluent atoms the formula certainly requires false (its
    top conjunction's negated atoms)."""
    atoms: set[GAtom] = set()
    negated: set[GAtom] = set()
    for c in conjuncts(f):
        if isinstance(c, FQuant) and c.kind == "forall":
            names = [v for v, _ in c.vars]
            domains = [sorted(d) for _, d in c.vars]
            if math.prod(len(d) for d in domains) > _FORALL_LIMIT:
                continue
            for values in itertools.product(*domains):
                inner = {**env, **dict(zip(names, values, strict=True))}
                possible, needed, barred = required_literals(c.body, inner, static)
                if not possible:
                    return False, frozenset(), frozenset()
                atoms |= needed
                negated |= barred
            continue
        truth = static_truth(c, env, static)
        if truth is False:
            return False, frozenset(), frozenset()
        if truth is None and isinstance(c, FAtom):
            atoms.add((c.pred, tuple(term_value(a, env) for a in c.args)))
        elif truth is None and isinstance(c, FNot) and isinstance(c.body, FAtom):
            negated.add((c.body.pred, tuple(term_value(a, env) for a in c.body.args)))
    return True, frozenset(atoms), frozenset(negated)


_FORALL_LIMIT = 10_000  # instances of a universal quantifier `required_atoms` expands


def _ground_relaxed(actions: Sequence[Action], static: Mapping[str, frozenset[tuple[str, ...]]],
                    init: Iterable[GAtom], limit: int = 20_000,
                    work: int = 1_000_000) -> list[GroundAction]:
    """The ground actions relaxed reachability allows (positive fluent atoms of the
    precondition's top conjunction must be reachable; everything else is ignored, which
    over-approximates). Raises _TooBig past `limit` ground actions or `work` bindings
    enumerated (a count, not a time, so that the translation stays deterministic)."""
    budget = work
    reached: set[GAtom] = set(init)
    facts = _Facts(static, reached)
    done: dict[tuple[str, tuple[str, ...]], GroundAction] = {}
    # semi-naive at the level of predicates: an action is enumerated again only when a
    # predicate it reads (in its precondition or an effect condition) got new atoms since
    version: dict[str, int] = {}
    reads = [sorted({pred for f in (a.pre, *(e.cond for e in a.effects))
                     for pred, _args in atoms_of(f)})
             for a in actions]
    last: list[tuple[int, ...] | None] = [None] * len(actions)
    changed = True
    while changed:
        changed = False
        for number, action in enumerate(actions):
            now = tuple(version.get(pred, 0) for pred in reads[number])
            if now == last[number]:
                continue
            last[number] = now
            for env in _bindings(action, facts, static):
                budget -= 1
                if budget < 0:
                    raise _TooBig
                key = (action.name, tuple(env[p] for p, _ in action.params))
                ground = done.get(key)
                if ground is None:
                    ground = _ground_action(action, env, key, static)
                    if ground is None:
                        continue
                    done[key] = ground
                    if len(done) > limit:
                        raise _TooBig
                for effect in ground.effects:
                    if not effect.cond <= reached:
                        continue
                    for atom in effect.adds:
                        if atom not in reached:
                            reached.add(atom)
                            facts.add(*atom)
                            version[atom[0]] = version.get(atom[0], 0) + 1
                            changed = True
    return [done[key] for key in sorted(done)]


class _Facts:
    """The atoms reached so far (and the static ones) by predicate, with indexes: the atoms
    of a predicate by the values at some of their argument positions, each list sorted. A
    join step reads one, once the atoms before it have bound those positions (the same atoms
    in the same order as filtering all of them, sorted, at every step)."""

    def __init__(self, static: Mapping[str, frozenset[tuple[str, ...]]],
                 reached: Iterable[GAtom]) -> None:
        self.static = static
        self.by_pred: dict[str, set[tuple[str, ...]]] = {}
        for pred, args in reached:
            self.by_pred.setdefault(pred, set()).add(args)
        self.indexes: dict[str, dict[tuple[int, ...],
                                     dict[tuple[str, ...], list[tuple[str, ...]]]]] = {}

    def matching(self, pred: str, positions: tuple[int, ...], key: tuple[str, ...]
                 ) -> list[tuple[str, ...]]:
        by_positions = self.indexes.setdefault(pred, {})
        index = by_positions.get(positions)
        if index is None:
            index = {}
            static = self.static
            pool = static[pred] if pred in static else self.by_pred.get(pred, set())
            for args in sorted(pool):
                index.setdefault(tuple(args[k] for k in positions), []).append(args)
            by_positions[positions] = index
        return index.get(key, [])

    def add(self, pred: str, args: tuple[str, ...]) -> None:
        self.by_pred.setdefault(pred, set()).add(args)
        for positions, index in self.indexes.get(pred, {}).items():
            bisect.insort(index.setdefault(tuple(args[k] for k in positions), []), args)


def _bindings(action: Action, facts: _Facts,
              static: Mapping[str, frozenset[tuple[str, ...]]]) -> Iterator[dict[str, str]]:
    """The bindings of the action's parameters under which every atom of its precondition's
    top conjunction is in `facts` (a join, static atoms and the longest first)."""
    domains = dict(action.params)
    atoms = [c for c in conjuncts(action.pre) if isinstance(c, FAtom)]
    atoms.sort(key=lambda a: (a.pred not in static, -len(a.args)))
    # the argument positions of each atom that are known when it is joined: constants,
    # and variables an earlier atom binds
    known: list[tuple[int, ...]] = []
    bound: set[str] = set()
    for atom in atoms:
        known.append(tuple(k for k, (kind, name) in enumerate(atom.args)
                           if kind == "c" or name in bound))
        bound.update(name for kind, name in atom.args if kind != "c")
    matching = facts.matching

    def extend(i: int, env: dict[str, str]) -> Iterator[dict[str, str]]:
        if i == len(atoms):
            rest = [p for p, _ in action.params if p not in env]
            for values in itertools.product(*(sorted(domains[p]) for p in rest)):
                yield {**env, **dict(zip(rest, values, strict=True))}
            return
        atom = atoms[i]
        positions = known[i]
        key = tuple(term_value(atom.args[k], env) for k in positions)
        for fact in tuple(matching(atom.pred, positions, key)):
            new = dict(env)
            for (kind, name), value in zip(atom.args, fact, strict=True):
                if kind == "c":
                    if name != value:
                        break
                elif name in new:
                    if new[name] != value:
                        break
                elif value in domains[name]:
                    new[name] = value
                else:
                    break
            else:
                yield from extend(i + 1, new)

    yield from extend(0, {})


def _ground_action(action: Action, env: dict[str, str], key: tuple[str, tuple[str, ...]],
                   static: Mapping[str, frozenset[tuple[str, ...]]]) -> GroundAction | None:
    """The action under `env` with its static parts evaluated; None when they make its
    precondition false."""
    possible, pre, neg = required_literals(action.pre, env, static)
    if not possible:
        return None
    effects = []
    for eff in action.effects:
        names = [v for v, _ in eff.vars]
        for values in itertools.product(*(sorted(d) for _, d in eff.vars)):
            inner = {**env, **dict(zip(names, values, strict=True))}
            fires, cond = required_atoms(eff.cond, inner, static)
            if not fires:
                continue
            adds = tuple((x.pred, tuple(term_value(a, inner) for a in x.args))
                         for x in eff.literals if x.positive)
            dels = tuple((x.pred, tuple(term_value(a, inner) for a in x.args))
                         for x in eff.literals if not x.positive)
            conditional = bool(eff.vars) or not isinstance(eff.cond, FTrue)
            effects.append(GroundEffect(cond, adds, dels, conditional))
    return GroundAction(pre, tuple(effects), key, neg)


@dataclass
class Prepared:
    """A task read and simplified, with its relaxed grounding (computed once): what the
    translation's invariants and LM-cut both start from."""

    task: Task
    actions: list[Action]
    goal: Formula
    static_names: set[str]
    notes: list[str]
    static: dict[str, frozenset[tuple[str, ...]]]
    init: frozenset[GAtom]  # the atoms of the initial state that are not static

    @functools.cached_property
    def relaxed(self) -> list[GroundAction] | None:
        """The relaxed grounding (`_ground_relaxed`), or None when it is too big."""
        try:
            return _ground_relaxed(self.actions, self.static, self.init)
        except _TooBig:
            return None

    @functools.cached_property
    def mutexes(self) -> list[tuple[GAtom, GAtom]]:
        """The h^2 mutex pairs of the relaxed grounding (`mutexes.h2_mutexes`; none when it
        is too big or the fixpoint ran out of work)."""
        if self.relaxed is None:
            return []
        return h2_mutexes(self.relaxed, self.init) or []

    @functools.cached_property
    def _mutex_set(self) -> frozenset[tuple[GAtom, GAtom]]:
        return frozenset(self.mutexes)

    def mutex_among(self, atoms: Iterable[GAtom]) -> tuple[GAtom, GAtom] | None:
        """A mutex pair (`mutexes`) of `atoms`, the first in their order, if they hold one."""
        if not self._mutex_set:
            return None
        ordered = sorted(set(atoms))
        for i, p in enumerate(ordered):
            for q in ordered[i + 1:]:
                if (p, q) in self._mutex_set:
                    return p, q
        return None

    @functools.cached_property
    def ground(self) -> list[GroundAction] | None:
        """The relaxed grounding without the actions that no reachable state allows: those
        whose certain precondition holds an h^2 mutex pair. What the analyses start from
        (each holds for the reachable states, which only these actions lead through)."""
        if self.relaxed is None or not self.mutexes:
            return self.relaxed
        return [g for g in self.relaxed if self.mutex_among(g.pre) is None]


def prepare(task: Task, infer_sorts: bool) -> Prepared:
    actions, goal, static_names, notes = simplify_task(task, infer_sorts)
    static = {p: frozenset(args for name, args in task.init if name == p) for p in static_names}
    init = frozenset(a for a in task.init if a[0] not in static)
    return Prepared(task, actions, goal, static_names, notes, static, init)
