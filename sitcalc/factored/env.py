"""The parent's interference: when the rest of the theory can move a node's shared fluents.

For each valuation `vals[k]` of node n's shared fluents, `env_conditions` gives the
condition (over n's bag) under which the rest of the theory can move the shared fluents to
it in one interaction. The rest of the theory is the ground actions outside n's subtree
(they never touch n's private fluents); each is projected onto the shared fluents, the
atoms it reads outside n's bag left free. An interaction is a nonempty sequence of such
steps; every valuation on the way keeps the at-most-one invariants with n's private atoms
(the hand cannot enter r1 from the outside while it is in r4, a private room of n). Sound:
every real interleaving of outside actions is one of these moves.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from sitcalc.factored.formulas import FALSE, GF, GAtom, Key, g_and, g_eval, g_not, g_or, val_gf
from sitcalc.factored.model import GroundAction
from sitcalc.factored.options import GiveUp
from sitcalc.factored.tree import Tree

__all__ = ["env_conditions", "valuations"]

FREE_LIMIT = 4096  # valuations of an outside action's free atoms enumerated; beyond: any
Valuation = dict[Key, Any]


def valuations(atoms: Sequence[Key], domains: Mapping[Key, tuple[Any, ...]],
               mutex: Sequence[frozenset[Key]], limit: int) -> list[dict[Key, Any]]:
    """Every valuation of `atoms` that keeps the at-most-one groups; `GiveUp` beyond
    `limit` valuations."""
    choices = [domains.get(a, (False, True)) for a in atoms]
    total = 1
    for c in choices:
        total *= len(c)
    if total > limit:
        raise GiveUp(f"{len(atoms)} shared fluents have {total} valuations (limit {limit})")
    out = []
    for combo in itertools.product(*choices):
        val = dict(zip(atoms, combo, strict=True))
        if all(sum(1 for a in group if val.get(a) is True) <= 1 for group in mutex):
            out.append(val)
    return out


class _Moves:
    """The one-step moves (i, j) between valuations of the shared fluents."""

    def __init__(self, tree: Tree, shared: Sequence[Key], vals: Sequence[Valuation],
                 order: Mapping[Key, int]) -> None:
        self.tree, self.shared, self.vals, self.order = tree, shared, vals, order
        self.shared_set = set(shared)
        self.index = {self.key_of(v): i for i, v in enumerate(vals)}

    def key_of(self, v: Mapping[Key, Any]) -> tuple[tuple[Key, Any], ...]:
        return tuple(sorted(v.items(), key=lambda kv: self.order[kv[0]]))

    def all(self, n: int) -> set[tuple[int, int]]:
        inside = self.tree.subtree(n)
        moves: set[tuple[int, int]] = set()
        for m in range(len(self.tree.bags)):
            if m in inside:
                continue
            for a in self.tree.actions[m]:
                if a.writes & self.shared_set:
                    self.of_action(a, moves)
        return moves

    def of_action(self, a: GroundAction, moves: set[tuple[int, int]]) -> None:
        free = sorted((a.fluents - self.shared_set), key=lambda k: self.order[k])
        choices = [self.tree.model.domains.get(k, (False, True)) for k in free]
        total = 1
        for c in choices:
            total *= len(c)
        for i, v in enumerate(self.vals):
            if total > FREE_LIMIT:  # too many free atoms: it may set what it writes
                targets = {j for j, w in enumerate(self.vals)
                           if all(w[k] == v[k] for k in self.shared if k not in a.writes)}
            else:
                targets = set(self.targets(a, v, free, choices))
            moves.update((i, j) for j in targets if j != i)

    def targets(self, a: GroundAction, v: Valuation, free: list[Key],
                choices: list[tuple[Any, ...]]) -> Iterator[int]:
        for combo in itertools.product(*choices):
            state = dict(v)
            state.update(zip(free, combo, strict=True))
            if not g_eval(a.poss, state):
                continue
            after = dict(v)
            for cond, key, kind, value in a.effects:
                if key in self.shared_set and g_eval(cond, state):
                    after[key] = True if kind == "pos" else False if kind == "neg" else value
            j = self.index.get(self.key_of(after))
            if j is not None:
                yield j


def _reachable(succ: Mapping[int, set[int]], i: int) -> set[int]:
    seen: set[int] = set()
    stack = list(succ.get(i, ()))
    while stack:
        j = stack.pop()
        if j in seen:
            continue
        seen.add(j)
        stack.extend(succ.get(j, ()))
    return seen


Groups = list[tuple[frozenset[Key], frozenset[Key]]]  # (private, shared) atoms of a group


def _allowed(vals: Sequence[Valuation], groups: Groups, busy: Sequence[bool]) -> list[bool]:
    """Which valuations keep the groups whose private atom is true (`busy`) at most one."""
    return [all(not (b and any(v[k] is True for k in sh))
                for (_, sh), b in zip(groups, busy, strict=True))
            for v in vals]


def _context_gf(groups: Groups, busy: Sequence[bool]) -> GF:
    """The condition that exactly the `busy` groups have a private atom true."""
    return g_and(g_or(GAtom(k) for k in priv) if b else g_and(g_not(GAtom(k)) for k in priv)
                 for (priv, _), b in zip(groups, busy, strict=True))


def env_conditions(tree: Tree, n: int, shared: Sequence[Key], vals: Sequence[Valuation],
                   order: Mapping[Key, int], domains: Mapping[Key, tuple[Any, ...]],
                   pauses: bool = False) -> list[GF]:
    """For each valuation of node n's shared fluents, the condition under which the rest of
    the theory moves them to it (module text). `pauses`: a valuation may also stay."""
    moves = _Moves(tree, shared, vals, order).all(n)
    shared_set = set(shared)
    # contexts: which at-most-one groups have a private atom of n's bag true
    private = tree.bags[n] - shared_set
    groups: Groups = [(g & private, g & shared_set) for g in tree.model.mutex
                      if g & private and g & shared_set]
    out: list[GF] = [FALSE] * len(vals)
    for busy in itertools.product((False, True), repeat=len(groups)):
        allowed = _allowed(vals, groups, busy)
        succ: dict[int, set[int]] = {}
        for i, j in moves:
            if allowed[i] and allowed[j]:
                succ.setdefault(i, set()).add(j)
        ctx_gf = _context_gf(groups, busy)
        for i in (i for i in range(len(vals)) if allowed[i]):
            reached = _reachable(succ, i)
            if pauses:
                reached.add(i)
            src = g_and([ctx_gf, val_gf(vals[i], domains)])
            for j in reached:
                if j != i or pauses:
                    out[j] = g_or([out[j], src])
    return out
