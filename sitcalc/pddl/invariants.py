"""State invariants, found by generate-and-verify.

"At most one atom of a group is true in every reachable state" (the mutex groups of Fast
Downward's translator, Helmert 2009): lifted candidates (a predicate with one "counted"
argument, extended by the predicates an unbalanced action deletes), each verified by
induction over a relaxed-reachability grounding of the task. A verified invariant holds in
every reachable state, so adding it as an `always` constraint changes no plan; it only lets
the solver refute short horizons much faster.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING

from sitcalc.frozen import frozen

if TYPE_CHECKING:
    from sitcalc.pddl.model import GAtom
    from sitcalc.pddl.relaxed import GroundAction, GroundEffect


@frozen
class Part:
    """One predicate of an invariant group, with the argument positions of the group's
    parameters and the one it counts over."""

    pred: str
    params: tuple[int, ...]  # argument position of each invariant parameter
    counted: int | None  # the one argument position the group ranges over, if any


Invariant = tuple[Part, ...]

# A candidate that fails is refined from its first few unbalanced adds (of different
# predicates or actions): one of them may only be balanced by a part the others cannot give.
REFINE_FROM = 3


def group_positions(inv: Invariant) -> dict[str, list[tuple[int, ...]]]:
    """The invariant's parameter positions in the atoms of each of its predicates (a part
    each, in the order of the parts)."""
    positions: dict[str, list[tuple[int, ...]]] = {}
    for part in inv:
        positions.setdefault(part.pred, []).append(part.params)
    return positions


def invariant_group_keys(positions: Mapping[str, Sequence[tuple[int, ...]]], atom: GAtom
                ) -> list[tuple[str, ...]]:
    """The values `atom` gives the invariant's parameters, one per part it instantiates
    (`positions` from `group_positions`)."""
    args = atom[1]
    return [tuple(args[i] for i in params) for params in positions.get(atom[0], ())]


def _check_invariant(inv: Invariant, ground: Sequence[GroundAction], init: Iterable[GAtom],
                     adders: Mapping[str, Sequence[int]]
                     ) -> tuple[bool, list[tuple[GroundAction, GroundEffect, GAtom]]]:
    """(holds in init and is preserved by every action, the first `REFINE_FROM` unbalanced
    adds: all that a refinement looks at). `adders`, the positions in `ground` of the
    actions that add an atom of each predicate, limits the check to the actions that can add
    an atom of the group (the others preserve it)."""
    groups = _Groups(inv)
    keys = groups.keys
    count: dict[tuple[str, ...], int] = {}
    for atom in init:
        for key in keys(atom):
            count[key] = count.get(key, 0) + 1
            if count[key] > 1:
                return False, []
    unbalanced: list[tuple[GroundAction, GroundEffect, GAtom]] = []
    positions = groups.positions
    actions = [ground[i] for i in sorted({i for p in positions for i in adders.get(p, ())})]
    for action in actions:
        if not _check_action(action, groups, unbalanced):
            return False, []
        if len(unbalanced) >= REFINE_FROM:
            return False, unbalanced
    return not unbalanced, unbalanced


class _Groups:
    """The groups of an invariant: each atom's group keys (cached: an atom recurs in many
    actions)."""

    def __init__(self, inv: Invariant) -> None:
        self.positions = group_positions(inv)
        self._cached: dict[GAtom, list[tuple[str, ...]]] = {}

    def keys(self, atom: GAtom) -> list[tuple[str, ...]]:
        found = self._cached.get(atom)
        if found is None:
            found = self._cached[atom] = invariant_group_keys(self.positions, atom)
        return found

    def heavy(self, atoms: Iterable[GAtom]) -> bool:
        """Two atoms of one group required at once: by the induction hypothesis (at most
        one is true) this never happens, so the action or effect never applies."""
        seen: set[tuple[str, ...]] = set()
        for atom in atoms:
            if atom[0] in self.positions:
                for key in self.keys(atom):
                    if key in seen:
                        return True
                    seen.add(key)
        return False


def _check_action(action: GroundAction, groups: _Groups,
                  unbalanced: list[tuple[GroundAction, GroundEffect, GAtom]]) -> bool:
    """Append the adds of `action` that no required atom of their group balances to
    `unbalanced` (stopping at `REFINE_FROM` of them); False when the action adds two atoms
    of one group at once (the invariant fails)."""
    keys = groups.keys
    if groups.heavy(action.pre):
        return True
    effects = [e for e in action.effects if not groups.heavy(action.pre | e.cond)]
    added: dict[tuple[str, ...], set[GAtom]] = {}
    for eff in effects:
        for atom in eff.adds:
            for key in keys(atom):
                added.setdefault(key, set()).add(atom)
    if not added:
        return True
    if any(len(atoms) > 1 for atoms in added.values()):
        return False
    _unbalanced_adds(action, effects, groups, unbalanced)
    return True


def _unbalanced_adds(action: GroundAction, effects: list[GroundEffect], groups: _Groups,
                     unbalanced: list[tuple[GroundAction, GroundEffect, GAtom]]) -> None:
    keys, positions = groups.keys, groups.positions
    all_adds = {a for eff in effects for a in eff.adds}
    certain_dels = {a for eff in effects if not eff.conditional for a in eff.dels}
    for eff in effects:
        known = [r for r in action.pre | eff.cond if r[0] in positions]
        dels = certain_dels | set(eff.dels)
        for atom in eff.adds:
            if atom[0] not in positions:
                continue
            for key in keys(atom):
                if not any(key in keys(r) and (r == atom or (r in dels and r not in all_adds))
                           for r in known):
                    unbalanced.append((action, eff, atom))
                    if len(unbalanced) >= REFINE_FROM:
                        return


def _refinements(inv: Invariant, action: GroundAction, eff: GroundEffect, atom: GAtom,
                 fluents: Mapping[str, int]) -> list[Invariant]:
    """Candidates with one more part: a predicate the action requires and deletes, mapped so
    that it would balance the unbalanced add of `atom`."""
    key = invariant_group_keys(group_positions(inv), atom)[0]
    dels = {a for e in action.effects if not e.conditional for a in e.dels} | set(eff.dels)
    out = []
    have = {p.pred for p in inv}
    for r in sorted((action.pre | eff.cond) & dels):
        pred, args = r
        if pred in have or pred not in fluents:
            continue
        choices = [[j for j, a in enumerate(args) if a == value] for value in key]
        for params in itertools.product(*choices):
            if len(set(params)) != len(params):
                continue
            rest = [j for j in range(len(args)) if j not in params]
            if len(rest) > 1:
                continue
            part = Part(pred, tuple(params), rest[0] if rest else None)
            out.append(tuple(sorted(inv + (part,), key=lambda p: (p.pred, p.params))))
    return out


def find_invariants(ground: Sequence[GroundAction], init: Iterable[GAtom],
                    fluents: Mapping[str, int], max_candidates: int = 300,
                    work: int = 3_000_000) -> list[Invariant]:
    """Verified at-most-one invariants (each a tuple of parts), in a deterministic order, of
    the relaxed grounding `ground` (`_ground_relaxed`) from `init`. Candidates are checked
    while `work` (ground actions visited) lasts."""
    init = [a for a in init if a[0] in fluents]
    max_candidates = min(max_candidates, max(1, work // max(len(ground), 1)))
    queue: list[Invariant] = []
    for pred, arity in fluents.items():
        for counted in range(arity):
            params = tuple(j for j in range(arity) if j != counted)
            queue.append((Part(pred, params, counted),))
    seen = set(queue)
    adders: dict[str, list[int]] = {}
    for i, action in enumerate(ground):
        for pred in sorted({atom[0] for eff in action.effects for atom in eff.adds}):
            adders.setdefault(pred, []).append(i)
    found: list[Invariant] = []
    explored = 0
    while queue and explored < max_candidates:
        inv = queue.pop(0)
        explored += 1
        ok, unbalanced = _check_invariant(inv, ground, init, adders)
        if ok:
            if not any(set(inv) <= set(other) for other in found):
                found = [f for f in found if not set(f) <= set(inv)]
                found.append(inv)
            continue
        if unbalanced and len(inv) < 4:
            for action, eff, atom in unbalanced[:REFINE_FROM]:
                for new in _refinements(inv, action, eff, atom, fluents):
                    if new not in seen:
                        seen.add(new)
                        queue.append(new)
    return found
