"""Backward relevance: the ground actions that can help reach the goal, left alone by the
planning translation; every other instance is left out (docs/pddl.md, "Irrelevant
instances").

An atom is relevant when the goal mentions it or a relevant action's precondition does; an
action is relevant when it adds a relevant atom. In a task where preconditions and the goal
read fluents only positively and no effect's condition reads a fluent, dropping every
irrelevant step from a plan leaves a plan: those steps add no relevant atom, so without them
every relevant atom that held still holds (their deletes are gone too), and the relevant
steps, which read only relevant atoms and only positively, stay possible with the same
effects. So no shortest plan has an irrelevant step, and a task has a plan exactly when it
has one of relevant steps. Fast Downward's translator removes such operators too.
Logistics' packages that the goal does not mention, and trucks' deliveries to a place or
deadline the goal does not ask for, are such instances.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING

from sitcalc.pddl.model import (
    FAtom,
    FEq,
    FNot,
    Mentions,
    OutOfWork,
    atoms_of,
    conjuncts,
)

if TYPE_CHECKING:
    from sitcalc.pddl.model import Formula, GAtom
    from sitcalc.pddl.relaxed import Prepared
    from sitcalc.pddl.simplify import Action

# Instances of a quantifier `Formula.mentioned` expands; past it, every atom of the quantifier's
# fluents counts as mentioned (fewer actions found irrelevant, never a wrong one).
EXPAND_LIMIT = 10_000
# Formula nodes `relevant_actions` visits in all; past it the analysis is given up (a count,
# not a time, so that the translation stays deterministic).
WORK_LIMIT = 2_000_000


def _atomic(pre: Formula, static: Iterable[str]) -> bool:
    """Whether `pre` is a conjunction of atoms, (in)equalities and negated static atoms: then
    the fluent atoms an instance mentions are those the relaxed grounding found it to
    require (`_GroundAction.pre`), with no walk over the formula."""
    for c in conjuncts(pre):
        if isinstance(c, FNot):
            c = c.body
            if isinstance(c, FAtom) and c.pred not in static:
                return False
        if not isinstance(c, FAtom | FEq):
            return False
    return True


def relevant_actions(prepared: Prepared) -> frozenset[GAtom] | None:
    """The relevant actions of the relaxed grounding, as (PDDL action name, arguments), or
    None when the analysis does not apply: a precondition or the goal reads a fluent
    negatively, an effect's condition reads a fluent, the grounding was too big, or the
    preconditions to read have more than `WORK_LIMIT` nodes in all."""
    try:
        return _relevant(prepared, [WORK_LIMIT])
    except OutOfWork:
        return None


def _relevant(prepared: Prepared, work: list[int]) -> frozenset[GAtom] | None:
    ground = prepared.ground
    static = prepared.static
    if ground is None or not _analysable(prepared):
        return None
    actions = {a.name: a for a in prepared.actions}
    atomic = {a.name: _atomic(a.pre, static) for a in prepared.actions}
    wild: set[str] = set()
    goal = Mentions(work, EXPAND_LIMIT, wild)
    prepared.goal.mentioned({}, static, goal)
    relevant = goal.atoms
    adders: dict[GAtom, list[int]] = {}
    for i, g in enumerate(ground):
        for eff in g.effects:
            for atom in eff.adds:
                adders.setdefault(atom, []).append(i)
    chosen = [False] * len(ground)
    seen: set[GAtom] = set()
    seen_wild: set[str] = set()
    pending = list(relevant)
    while pending or wild - seen_wild:
        indices: list[int] = []
        for pred in wild - seen_wild:  # a wild predicate: every adder of one of its atoms
            seen_wild.add(pred)
            indices += [i for atom, found in adders.items() if atom[0] == pred for i in found]
        for atom in pending:
            if atom not in seen:
                seen.add(atom)
                indices += adders.get(atom, ())
        pending = []
        for i in indices:
            if chosen[i]:
                continue
            chosen[i] = True
            name, args = ground[i].name
            if atomic[name]:
                needed: Iterable[GAtom] = ground[i].pre
                work[0] -= len(ground[i].pre) + 1  # about the nodes the walk would visit
                if work[0] < 0:
                    raise OutOfWork
            else:
                needed = _needed_by(actions[name], args, static, wild, work)
            pending += [atom for atom in needed if atom not in seen]
    return frozenset(g.name for g, keep in zip(ground, chosen, strict=True) if keep)


def _analysable(prepared: Prepared) -> bool:
    """The goal and every precondition read fluents positively only, and effect conditions
    read static predicates only: what the analysis assumes."""
    static = prepared.static
    if not prepared.goal.reads_positively(static):
        return False
    for a in prepared.actions:
        if not a.pre.reads_positively(static):
            return False
        if any(pred not in static for e in a.effects for pred, _args in atoms_of(e.cond)):
            return False
    return True


def _needed_by(action: Action, args: tuple[str, ...],
               static: Mapping[str, frozenset[tuple[str, ...]]],
               wild: set[str], work: list[int]) -> set[GAtom]:
    """The atoms the precondition of `action` with `args` mentions (predicates it reads
    under a quantifier go to `wild`)."""
    env = dict(zip((p for p, _ in action.params), args, strict=True))
    found = Mentions(work, EXPAND_LIMIT, wild)
    action.pre.mentioned(env, static, found)
    return found.atoms
