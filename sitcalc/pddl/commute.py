"""Commuting steps: the facts of `encodings/commute.lp`, which keep one order of each run of
adjacent independent actions.

Two ground actions are independent when neither writes an atom the other reads or writes
(the atoms of its precondition and effect conditions are read, those of its effects are
written). Then `a; b` and `b; a` are executable in the same states and reach the same
state, so of two plans that differ by swapping them one is enough: the encoding forbids an
action at step t after an independent one with a larger index at step t-1. The index of a
ground action is its rank in the order of (action, arguments by the problem's object order).

Every plan keeps one of its reorderings: the lexicographically least plan (by that order)
among the shortest ones that the symmetry breaking allows satisfies the constraint, since
swapping a forbidden pair gives a smaller plan of the same length and, where the symmetry
clause rules an action out, renaming the rest of the plan (docs/pddl.md, "Symmetry
breaking") puts a smaller object at the first position it changes. So no plan length is
lost; the solver no longer has to refute every interleaving of independent actions.

Only actions whose read atoms are known in full get an index: those whose precondition and
effect conditions have no atom over a quantified variable (a `forall` or `exists` reads
atoms of objects the ground action does not name). The others are unconstrained."""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING

from sitcalc.pddl.model import FTrue, atoms_of, term_value

if TYPE_CHECKING:
    from sitcalc.pddl.model import Formula, GAtom
    from sitcalc.pddl.relaxed import GroundAction, Prepared
    from sitcalc.pddl.simplify import Action

# The most ground actions the facts are written for (their size grows with the actions'
# atoms; beyond this the solver's own search does without).
MAX_ACTIONS = 50_000


class _Quantified(Exception):
    """An atom with a variable a quantifier binds: its ground atoms are not the action's."""


def _fluent_atoms(f: Formula, env: Mapping[str, str], static: Mapping[str, object]
                  ) -> Iterable[GAtom]:
    for pred, args in atoms_of(f):
        if pred in static:
            continue
        if any(kind == "q" for kind, _name in args):
            raise _Quantified
        yield (pred, tuple(term_value(a, env) for a in args))


def reads(action: Action, args: Sequence[str], static: Mapping[str, object]
          ) -> frozenset[GAtom] | None:
    """The fluent atoms the ground action (`action` with `args`) reads: those of its
    precondition and of its effects' conditions; None when a quantifier hides some."""
    env = dict(zip((p for p, _ in action.params), args, strict=True))
    try:
        atoms = set(_fluent_atoms(action.pre, env, static))
        for eff in action.effects:
            if isinstance(eff.cond, FTrue):
                continue
            names = [v for v, _ in eff.vars]
            for values in itertools.product(*(sorted(d) for _, d in eff.vars)):
                inner = {**env, **dict(zip(names, values, strict=True))}
                atoms.update(_fluent_atoms(eff.cond, inner, static))
    except _Quantified:
        return None
    return frozenset(atoms)


def writes(ground: GroundAction) -> frozenset[GAtom]:
    """The atoms any effect of the ground action adds or deletes."""
    return frozenset(a for e in ground.effects for a in (*e.adds, *e.dels))


def commute_facts(prepared: Prepared, predicates: Mapping[str, str],
                  objects: Mapping[str, str], actions: Mapping[str, str]) -> str:
    """The base facts of `encodings/commute.lp` for the relaxed-ground actions of
    `prepared`: `co_idx(A,I)`, `co_read(A,F)` and `co_write(A,F)`, in the `.sc` names of the
    translation (`predicates`, `objects` and `actions` map PDDL names to them). Empty when
    the task was too big to ground or has more than `MAX_ACTIONS` ground actions."""
    ground = prepared.ground
    if not ground or len(ground) > MAX_ACTIONS:
        return ""
    by_name = {a.name: a for a in prepared.actions}
    action_rank = {a.name: i for i, a in enumerate(prepared.actions)}
    object_rank = {o: i for i, o in enumerate(prepared.task.objects)}

    def term(name: str, args: Sequence[str]) -> str:
        return f"{name}({','.join(objects.get(o, o) for o in args)})" if args else name

    def atom(a: GAtom) -> str:
        return term(predicates.get(a[0], a[0]), a[1])

    keyed = []
    for g in ground:
        name, args = g.name
        sc = actions.get(name)
        if sc is None or name not in by_name:
            continue
        read = reads(by_name[name], args, prepared.static)
        if read is None:
            continue
        key = (action_rank[name], tuple(object_rank[o] for o in args))
        keyed.append((key, term(sc, args), read, writes(g)))
    keyed.sort(key=lambda row: row[0])
    lines = []
    for index, (_key, act, read, write) in enumerate(keyed, start=1):
        facts = [f"co_idx({act},{index})."]
        facts += [f"co_read({act},{atom(a)})." for a in sorted(read)]
        facts += [f"co_write({act},{atom(a)})." for a in sorted(write)]
        lines.append(" ".join(facts))
    if lines:
        lines.append(f"co_max({len(keyed)}).")
    return "\n".join(lines)
