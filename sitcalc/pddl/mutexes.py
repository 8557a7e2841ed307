"""Mutex pairs by h^2 reachability (Haslum & Geffner 2000; Graphplan's fact mutexes without
the layers): the pairs of atoms that are never both true in a reachable state.

Forward h^2 over-approximates the reachable pairs of atoms: the pairs of the initial state,
then, for every action whose certain precondition is pairwise reachable, each atom it adds
with every other atom it adds and with every reachable atom it does not certainly delete that
is reachable together with each of its preconditions. Whatever is reachable is derived, so a
pair never derived is a mutex. The actions are those of the relaxed grounding (`relaxed.py`),
with only the atoms their precondition certainly requires: a superset of the task's actions
with weaker preconditions, which only derives more pairs. An action with conditional effects
counts the adds of every one of its effects as its adds (each effect's condition joining its
precondition for the atoms that effect adds) and only the deletes of its unconditional effects
as certain.

Atoms are numbered and sets of atoms are Python integers used as bit sets, so the
intersections the rule needs are single `&` operations.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from typing import TYPE_CHECKING

from sitcalc.frozen import frozen

if TYPE_CHECKING:
    from sitcalc.pddl.model import GAtom
    from sitcalc.pddl.relaxed import GroundAction

# Action evaluations (an action looked at in a pass, each of its effects counted) the fixpoint
# may take; past it no mutex is reported (fewer mutexes are still sound, none is simplest).
WORK_LIMIT = 400_000


@frozen
class _Rule:
    """One ground action for h^2: its precondition, and per effect the effect's condition
    and adds (bit sets over the atom numbers, with the atoms of each set listed)."""

    pre: int
    pre_atoms: tuple[int, ...]
    effects: tuple[tuple[int, tuple[int, ...], tuple[int, ...]], ...]  # (cond, its atoms, adds)
    adds: int  # every atom any of its effects adds
    dels: int  # the atoms it certainly deletes and does not add
    trigger: int  # the atoms whose partners decide what it derives


def _bits(mask: int) -> Iterator[int]:
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


def _rules(ground: Sequence[GroundAction], number: dict[GAtom, int]) -> list[_Rule]:
    def index(atom: GAtom) -> int:
        return number.setdefault(atom, len(number))

    def mask(atoms: Iterable[int]) -> int:
        out = 0
        for i in atoms:
            out |= 1 << i
        return out

    rules = []
    for action in ground:
        pre_atoms = tuple(sorted({index(a) for a in action.pre}))
        pre = mask(pre_atoms)
        effects = []
        adds = dels = trigger = 0
        for eff in action.effects:
            add_atoms = tuple(index(a) for a in eff.adds)
            if eff.conditional:
                cond_atoms = tuple(sorted({index(a) for a in eff.cond} - set(pre_atoms)))
            else:
                cond_atoms = ()
                dels |= mask(index(a) for a in eff.dels)
            cond = mask(cond_atoms)
            trigger |= cond
            adds |= mask(add_atoms)
            if add_atoms:
                effects.append((cond, cond_atoms, add_atoms))
        if effects:
            rules.append(_Rule(pre, pre_atoms, tuple(effects), adds, dels & ~adds,
                               trigger | pre))
    return rules


def h2_mutexes(ground: Sequence[GroundAction], init: Iterable[GAtom],
               work: int = WORK_LIMIT) -> list[tuple[GAtom, GAtom]] | None:
    """The mutex pairs (p, q) of reachable atoms, each once, in a deterministic order; None
    when the fixpoint would take more than `work` action evaluations. `ground` is a relaxed
    grounding (`_ground_relaxed`) and `init` the fluent atoms of the initial state."""
    number: dict[GAtom, int] = {}
    start = 0
    for atom in sorted(set(init)):
        start |= 1 << number.setdefault(atom, len(number))
    rules = _rules(ground, number)
    reached = start  # the reachable atoms
    partner = [start if start >> i & 1 else 0 for i in range(len(number))]
    dirty = -1  # the atoms whose partners changed in the last pass (all, at first)
    spent = 0
    while dirty:
        changed = 0
        for rule in rules:
            if rule.trigger and not rule.trigger & dirty:
                continue  # nothing it reads changed since it was last looked at
            spent += len(rule.effects)
            if spent > work:
                return None
            if rule.pre & ~reached:
                continue
            common = reached
            for x in rule.pre_atoms:
                if rule.pre & ~partner[x]:
                    break
                common &= partner[x]
            else:
                common &= ~rule.dels
                for cond, cond_atoms, add_atoms in rule.effects:
                    if cond & ~reached:
                        continue
                    derived = common
                    both = rule.pre | cond
                    for c in cond_atoms:
                        if both & ~partner[c]:
                            break
                        derived &= partner[c]
                    else:
                        derived |= rule.adds
                        for p in add_atoms:
                            old = partner[p]
                            new = old | derived
                            if new == old:
                                continue
                            bit = 1 << p
                            partner[p] = new
                            reached |= bit
                            changed |= bit
                            for q in _bits(new & ~old & ~bit):  # keep the pairs symmetric
                                if not partner[q] & bit:
                                    partner[q] |= bit
                                    changed |= 1 << q
        dirty = changed
    atoms = sorted(number, key=number.__getitem__)  # by number
    pairs = [(atoms[i], atoms[j]) for i in _bits(reached)
             for j in _bits(reached & ~partner[i]) if atoms[i] < atoms[j]]
    pairs.sort()
    return pairs
