"""A node's sub-theory as an explicit transition system (states: tuples over its keys).

The explicit search finds every signature of a node's plans with the length of its shortest
plan (`explore`: the horizon at which clingo's enumeration can stop) and, for each, a plan of
fewest ground actions (`cheapest`). Its formulas are the ground formulas' compiled tests
(`formulas.GF.test`), its semantics that of `evaluate.progress`.
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

from sitcalc.errors import SolveError
from sitcalc.factored.formulas import g_and
from sitcalc.factored.node import NodeModel
from sitcalc.factored.options import NodeTimeout

__all__ = ["Explicit", "Signature", "explicit_system"]

_State = tuple[Any, ...]
_Steps = tuple[tuple[tuple[Any, ...], tuple[Any, ...]], ...]  # shared values around env steps
Signature = tuple[_Steps, tuple[Any, ...]]
_Node = tuple[_State, _Steps]  # a state of the search: a state and its signature so far


class Explicit:
    """A node's sub-theory as an explicit transition system (states: tuples over its
    `state_keys`), with the semantics of `evaluate.progress`: causing and cancelling at once
    leaves the atom true, two values for a functional fluent make the action impossible,
    the constraints hold in every state. Width-bounded nodes have a few thousand states,
    so a breadth-first search over (state, signature so far) finds every signature and the
    length of its shortest plan: the horizon at which clingo's enumeration can stop."""

    def __init__(self, nm: NodeModel) -> None:
        pos = {k: i for i, k in enumerate(nm.state_keys)}
        self.shared = [pos[k] for k in nm.shared]
        self.init: _State = tuple(nm.init[k] for k in nm.state_keys)
        self.ok = g_and(nm.constraints).test(pos)
        self.goal = nm.goal.test(pos)
        self.by_name: dict[str, int] = {}
        self.names = [act.name for act in nm.acts]
        self.costs = [act.cost for act in nm.acts]
        self.acts: list[tuple[Callable[[_State], bool],
                              list[tuple[Callable[[_State], bool], int, str, Any]], bool]] = []
        for act in nm.acts:
            self.by_name[act.name] = len(self.acts)
            effects = [(c.test(pos), pos[k], kind, v) for c, k, kind, v in act.effects]
            self.acts.append((act.poss.test(pos), effects,
                              nm.tokens[act.name][0] == "env"))

    def view(self, s: _State) -> tuple[Any, ...]:
        return tuple(s[i] for i in self.shared)

    def step(self, s: _State, index: int) -> _State | None:
        poss, effects, _ = self.acts[index]
        if not poss(s):
            return None
        new = list(s)
        values: dict[int, Any] = {}
        adds: list[int] = []
        for cond, i, kind, v in effects:
            if not cond(s):
                continue
            if kind == "neg":
                new[i] = False
            elif kind == "pos":
                adds.append(i)
            else:
                v = s[i] + 1 if kind == "inc" else v
                if values.setdefault(i, v) != v:
                    return None
        for i in adds:
            new[i] = True
        for i, v in values.items():
            new[i] = v
        t = tuple(new)
        return t if self.ok(t) else None

    def signature(self, plan: Sequence[str]) -> Signature:
        s = self.init
        steps: _Steps = ()
        for name in plan:
            index = self.by_name[name]
            t = self.step(s, index)
            if t is None:
                raise SolveError(f"internal error: {name} is not executable in the explicit "
                                 "sub-theory")
            if self.acts[index][2]:
                steps += ((self.view(s), self.view(t)),)
            s = t
        return (steps, self.view(s))

    def successors(self, node: _Node) -> Iterator[tuple[int, _Node]]:
        """The actions possible in a search node, each with the node it leads to."""
        s, steps = node
        for index, (_, _, is_env) in enumerate(self.acts):
            t = self.step(s, index)
            if t is not None:
                yield index, (t, steps + ((self.view(s), self.view(t)),) if is_env else steps)

    def plan_to(self, back: Mapping[_Node, tuple[_Node, int] | None], node: _Node
                ) -> tuple[str, ...]:
        plan: list[str] = []
        step = back[node]
        while step is not None:
            prev, index = step
            plan.append(self.names[index])
            step = back[prev]
        return tuple(reversed(plan))

    def cheapest(self, deadline: float | None, limit: int
                 ) -> dict[Signature, tuple[int, tuple[str, ...]]] | None:
        """Every signature with a plan of fewest ground actions (an abstract action costs
        its segment's ground actions, an env step nothing; ties: fewer steps), by Dijkstra
        over (state, signature so far); None beyond `limit` product states."""
        found: dict[Signature, tuple[int, tuple[str, ...]]] = {}
        if not self.ok(self.init):
            return found
        first: _Node = (self.init, ())
        best: dict[_Node, tuple[int, int]] = {first: (0, 0)}
        back: dict[_Node, tuple[_Node, int] | None] = {first: None}
        heap: list[tuple[int, int, int, _Node]] = [(0, 0, 0, first)]
        tick = 0
        done: set[_Node] = set()
        while heap:
            cost, steps, _, node = heapq.heappop(heap)
            if node in done:
                continue
            done.add(node)
            if deadline is not None and not len(done) % 1024 and \
                    time.perf_counter() >= deadline:
                raise NodeTimeout("the explicit search")
            if self.goal(node[0]):
                key = (node[1], self.view(node[0]))
                if key not in found:
                    found[key] = (cost, self.plan_to(back, node))
            for index, nxt in self.successors(node):
                score = (cost + self.costs[index], steps + 1)
                if nxt not in best or score < best[nxt]:
                    best[nxt] = score
                    back[nxt] = (node, index)
                    tick += 1
                    heapq.heappush(heap, (score[0], score[1], tick, nxt))
            if len(best) > limit:
                return None
        return found

    def explore(self, deadline: float | None, limit: int) -> dict[Signature, int] | None:
        """Every signature with the length of its shortest plan; None beyond `limit`
        product states."""
        found: dict[Signature, int] = {}
        if not self.ok(self.init):
            return found
        first: _Node = (self.init, ())
        seen = {first}
        frontier = [first]
        depth = 0
        while frontier:
            if deadline is not None and time.perf_counter() >= deadline:
                raise NodeTimeout(f"the explicit search at depth {depth}")
            nxt: list[_Node] = []
            for node in frontier:
                if self.goal(node[0]):
                    found.setdefault((node[1], self.view(node[0])), depth)
                for _, succ in self.successors(node):
                    if succ not in seen:
                        seen.add(succ)
                        nxt.append(succ)
            if len(seen) > limit:
                return None
            frontier = nxt
            depth += 1
        return found


def explicit_system(nm: NodeModel) -> Explicit | None:
    """The explicit system of a node, or None when its formulas are too deep to compile
    (then clingo alone enumerates, with the loop-free test)."""
    try:
        return Explicit(nm)
    except (RecursionError, MemoryError):
        return None


