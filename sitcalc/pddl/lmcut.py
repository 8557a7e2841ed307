"""LM-cut (Helmert & Domshlak 2009) on the delete relaxation of the relaxed grounding, with
unit costs: an admissible lower bound on every plan's length and the disjunctive action
landmarks it cut (docs/pddl.md, "Lower bound and landmarks")."""

from __future__ import annotations

import heapq
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from sitcalc.frozen import frozen
from sitcalc.pddl.model import FFalse
from sitcalc.pddl.read import read_task
from sitcalc.pddl.relaxed import prepare, required_atoms

if TYPE_CHECKING:
    from sitcalc.pddl.model import GAtom
    from sitcalc.pddl.relaxed import Prepared


def _lmcut_cuts(init: frozenset[GAtom], goal: frozenset[GAtom],
                actions: Sequence[tuple[frozenset[GAtom], frozenset[GAtom]]],
                deadline: float | None = None, greatest: bool = True,
                fresh: bool = False, achievers: int = 0
                ) -> tuple[int | None, list[list[int]]]:
    """LM-cut (Helmert & Domshlak 2009) with unit costs for relaxed actions (pre, adds): its
    value (None when the goal is relaxed-unreachable) and its cuts: each cut is a list of
    indices into `actions`, and every
    plan applies at least one action of every cut (a disjunctive action landmark). With unit
    costs the cuts are pairwise disjoint, so their number is the value. Past `deadline` (a
    `time.perf_counter()` value) it stops with the cuts found so far: each is a landmark
    already, so their number is still an admissible bound. Of an action's preconditions of
    maximal h_max, the cut goes behind the greatest atom (`greatest`) or the least; before
    that, with `fresh`, behind one whose h_max no earlier cut has lowered (the goal's next
    cut then goes behind a subgoal not cut yet rather than one whose achievers are free
    already: visitall's LM-cut becomes the number of unvisited cells), and with
    `achievers` -1 (+1) behind one with the fewest (most) achievers. Each is LM-cut, and
    which gives the higher value depends on the task."""
    task = _IntTask(init, goal, actions, greatest)
    n, sources, goal_id, index = task.n, task.sources, task.goal_id, task.index
    pre, add, by_pre, by_add = task.pre, task.add, task.by_pre, task.by_add
    cost = [1] * (len(pre) - 1) + [0]
    # the achiever preference as a field of the sort key, below h_max and `fresh`
    rank = [(1 << 20) + achievers * min(len(adders), (1 << 20) - 1) for adders in by_add]
    cuts: list[list[int]] = []
    total = 0
    first: list[int] = []  # h_max before the first cut
    while True:
        if deadline is not None and total and time.perf_counter() > deadline:
            return total, cuts
        h, waiting = _hmax(n, sources, pre, add, by_pre, cost)
        if h[goal_id] == _UNREACHED:
            return (None if total == 0 else total), cuts
        if h[goal_id] == 0:
            return total, cuts
        # precondition choice: a precondition of maximal h_max (only applicable actions
        # have one that matters: the others are in no cut and move no atom into a zone; an
        # applicable action's preconditions all have a value); -1 for the others
        if not cuts:
            first = h
        key = [(value << 52) + ((fresh and value == first[a]) << 51) + (rank[a] << 30) + a
               for a, value in enumerate(h)]
        choice = [max(p, key=key.__getitem__) if w == 0 else -1
                  for p, w in zip(pre, waiting, strict=True)]
        zone, zone_atoms = _goal_zone(n, goal_id, by_add, choice, cost)
        before = _before_zone(n, sources, zone, add, choice)
        # the cut: the actions into the zone from before it (read from the zone's adders,
        # which are few, rather than from every action), in the order of the actions
        cut = sorted({i for atom in zone_atoms for i in by_add[atom]
                      if (pick := choice[i]) >= 0 and before[pick]})
        if not cut:
            return total, cuts
        m = min(cost[i] for i in cut)
        if m <= 0:
            return total, cuts
        total += m
        cuts.append([index[i] for i in cut if i < len(index)])
        for i in cut:
            cost[i] -= m


_UNREACHED = 1 << 60
# the tie-breakings (greatest, fresh, achievers) `landmarks` runs after the default one
# (greatest atom first): the least atom, so that no bound is below the two runs used before,
# and the three that with the default one are the best four of twelve by the sum of LM-cut
# values over the 187 tasks of the two IPC suites with a relaxed plan (2,162 against 2,063
# for greatest and least alone; 2,163 with all five)
LMCUT_TIES = ((False, False, 0), (True, True, 0), (False, False, 1), (False, False, -1))


class _IntTask:
    """The relaxed task with atoms as ints, plus an action from a start atom to a goal atom:
    an atom's number is its rank, ties between preconditions of equal h_max going to the
    greatest (or least) atom. `index[i]`: action i's index among the given ones (the goal
    action is the last, beyond `index`)."""

    def __init__(self, init: frozenset[GAtom], goal: frozenset[GAtom],
                 actions: Sequence[tuple[frozenset[GAtom], frozenset[GAtom]]],
                 greatest: bool) -> None:
        start: GAtom = ("@init", ())
        end: GAtom = ("@goal", ())
        self.index = [i for i, (_pre, adds) in enumerate(actions) if adds]
        acts = [(actions[i][0] | {start}, actions[i][1]) for i in self.index]
        acts.append((frozenset(goal) | {start}, frozenset({end})))
        pool: set[GAtom] = set(init) | {start}
        for pre_atoms, adds in acts:
            pool.update(pre_atoms)
            pool.update(adds)
        ids = {atom: r for r, atom in enumerate(sorted(pool, reverse=not greatest))}
        self.n = n = len(ids)
        self.pre = [[ids[a] for a in pre_atoms] for pre_atoms, _ in acts]
        self.add = [[ids[a] for a in adds] for _, adds in acts]
        self.by_pre: list[list[int]] = [[] for _ in range(n)]
        self.by_add: list[list[int]] = [[] for _ in range(n)]
        for i in range(len(acts)):
            for a in self.pre[i]:
                self.by_pre[a].append(i)
            for a in self.add[i]:
                self.by_add[a].append(i)
        self.sources = sorted({ids[start]} | {ids[a] for a in init})
        self.goal_id = ids[end]


def _hmax(n: int, sources: list[int], pre: list[list[int]], add: list[list[int]],
          by_pre: list[list[int]], cost: list[int]) -> tuple[list[int], list[int]]:
    """h_max of the `n` atoms (`_UNREACHED` for the unreachable) by a Dijkstra-like sweep,
    and each action's count of preconditions never reached (0: applicable). Atoms leave the
    heap in order of their value, so an action's h_max is the value of the last of its
    preconditions to leave it."""
    h = [_UNREACHED] * n
    for a in sources:
        h[a] = 0
    waiting = [len(p) for p in pre]
    heap = [(0, a) for a in sources]
    done = bytearray(n)
    while heap:
        value, atom = heapq.heappop(heap)
        if done[atom]:
            continue
        done[atom] = 1
        for i in by_pre[atom]:
            waiting[i] -= 1
            if waiting[i] == 0:
                reach = value + cost[i]
                for b in add[i]:
                    if reach < h[b]:
                        h[b] = reach
                        heapq.heappush(heap, (reach, b))
    return h, waiting


def _goal_zone(n: int, goal_id: int, by_add: list[list[int]], choice: list[int],
               cost: list[int]) -> tuple[bytearray, list[int]]:
    """The goal zone: the atoms from which the goal is reached by zero-cost edges (as flags
    and as a list)."""
    zone = bytearray(n)
    zone[goal_id] = 1
    zone_atoms = [goal_id]
    todo = [goal_id]
    while todo:
        atom = todo.pop()
        for i in by_add[atom]:
            pick = choice[i]
            if pick >= 0 and cost[i] == 0 and not zone[pick]:
                zone[pick] = 1
                zone_atoms.append(pick)
                todo.append(pick)
    return zone, zone_atoms


def _before_zone(n: int, sources: list[int], zone: bytearray, add: list[list[int]],
                 choice: list[int]) -> bytearray:
    """The atoms reachable from the start without entering the zone (as flags)."""
    by_choice: list[list[int]] = [[] for _ in range(n)]
    for i, pick in enumerate(choice):
        if pick >= 0:
            by_choice[pick].append(i)
    before = bytearray(n)
    todo = [a for a in sources if not zone[a]]
    for a in todo:
        before[a] = 1
    while todo:
        atom = todo.pop()
        for i in by_choice[atom]:
            for b in add[i]:
                if not zone[b] and not before[b]:
                    before[b] = 1
                    todo.append(b)
    return before


@frozen
class Landmarks:
    """LM-cut of the initial state: `value`, an admissible lower bound on every plan's
    length, and `cuts`, disjunctive action landmarks (every plan does at least one ground
    action of every cut), as PDDL (name, arguments) pairs. Empty when the task was too big to
    ground quickly."""

    value: int = 0
    cuts: tuple[tuple[GAtom, ...], ...] = ()


def landmarks(domain_path: str | Path, problem_path: str | Path, *,
              time_limit: float | None = None) -> Landmarks:
    """LM-cut on the delete relaxation of the task (see `Landmarks`). With `time_limit`
    (seconds), LM-cut stops after it with the cuts found so far (fewer, all valid)."""
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    prepared = prepare(read_task(domain_path, problem_path), True)
    return landmarks_of(prepared, deadline)


def landmarks_of(prepared: Prepared, deadline: float | None) -> Landmarks:
    """`landmarks` of a prepared task (sort inference on: the actions `load_pddl` uses)."""
    goal, static, init = prepared.goal, prepared.static, prepared.init
    if isinstance(goal, FFalse):
        return Landmarks()
    ground = prepared.ground
    if ground is None:
        return Landmarks()
    relaxed: list[tuple[frozenset[GAtom], frozenset[GAtom]]] = []
    owner: list[GAtom] = []
    for g in ground:
        parts = [eff for eff in g.effects if eff.adds]
        if len(parts) == 1:
            relaxed.append((g.pre | parts[0].cond, frozenset(parts[0].adds)))
        elif parts:
            # one relaxed action for all effects, their conditions dropped: one application
            # pays for all of them (separate unit-cost parts would overcount, inadmissibly)
            relaxed.append((g.pre, frozenset(a for eff in parts for a in eff.adds)))
        else:
            continue
        owner.append(g.name)
    reachable, goal_atoms = required_atoms(goal, {}, static)
    if not reachable:
        return Landmarks()
    # five tie-breakings, and the highest value: none dominates on the benchmark suites
    # (openstacks p01: 14 by the greatest atom, 21 by the fewest achievers, optimum 23;
    # visitall problem05-full: 18, 24 with fresh subgoals first, optimum 24), and the runs
    # are cheap next to solving
    value, cuts = _lmcut_cuts(init, goal_atoms, relaxed, deadline)
    for greatest, fresh, achievers in LMCUT_TIES:
        if not value or (deadline is not None and time.perf_counter() >= deadline):
            break
        other, other_cuts = _lmcut_cuts(init, goal_atoms, relaxed, deadline, greatest=greatest,
                                        fresh=fresh, achievers=achievers)
        if other is not None and other > value:
            value, cuts = other, other_cuts
    if not value:
        return Landmarks()
    # the counting constraint needs disjoint cuts; LM-cut's are (see `Landmarks`), and a
    # cut that shared an action with an earlier one would be left out rather than trusted
    kept: list[tuple[GAtom, ...]] = []
    seen: set[GAtom] = set()
    for cut in cuts:
        names = tuple(sorted({owner[i] for i in cut}))
        if not seen.intersection(names):
            kept.append(names)
            seen.update(names)
    return Landmarks(value, tuple(kept))


def lower_bound(domain_path: str | Path, problem_path: str | Path) -> int:
    """An admissible lower bound on the length of every plan (LM-cut of the initial state on
    the delete relaxation; 0 when the task is too large to ground quickly). Solving from
    `min_horizon=lower_bound(...)` skips horizons that cannot have a plan."""
    return landmarks(domain_path, problem_path).value
