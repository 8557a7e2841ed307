"""The independent oracle: breadth-first search over ground states, for small theories.

`shortest_plan` explores the states reachable from `s0` by `evaluate.progress`, one layer
per plan step, and stops at the first layer with a goal state. It knows no ASP: the
differential tests compare its optimum with clingo's.

    result = shortest_plan(theory)
    result.length      # optimum plan length, or None
    result.plan        # one optimal plan as `.sc` action strings
    result.exhausted   # every reachable state was visited (so `length is None` means no
                       # plan exists at any length)
"""

from __future__ import annotations

from sitcalc.check.theory import Theory
from sitcalc.frozen import frozen
from sitcalc.language.ast import Formula
from sitcalc.progression.evaluate import (
    GroundAction,
    State,
    action_str,
    goal_holds,
    ground_actions,
    initial_state,
    progress,
    violated_constraint,
)


@frozen
class OracleResult:
    """What breadth-first search found.

    * `length`/`plan`: the optimum and one optimal plan (`None` when none was found);
    * `count`: the number of distinct optimal plans (action sequences), when found;
    * `exhausted`: every reachable state was expanded (then `length is None` proves that no
      plan exists); False when the search stopped at `max_depth` or `max_states`;
    * `states`: how many distinct states were reached; `depth`: the deepest layer reached
      (the longest shortest path from `s0` when `exhausted`).
    """

    length: int | None
    plan: tuple[str, ...] | None
    exhausted: bool
    states: int
    depth: int
    count: int = 0

    @property
    def found(self) -> bool:
        return self.length is not None

    @property
    def unsolvable(self) -> bool:
        """No plan exists at any length (proven by exhausting the state space)."""
        return self.length is None and self.exhausted


def shortest_plan(
    theory: Theory,
    goal: Formula | None = None,
    max_depth: int = 50,
    max_states: int = 200_000,
) -> OracleResult:
    """A shortest plan for `goal` (default: the conjunction of the theory's goals; no goal
    at all means `true`), by breadth-first search over ground states."""
    start = initial_state(theory)
    if violated_constraint(theory, start) is not None:
        return OracleResult(None, None, True, 1, 0)
    if goal_holds(theory, start, goal):
        return OracleResult(0, (), False, 1, 0, count=1)
    actions = ground_actions(theory)
    parent: dict[State, tuple[State, GroundAction] | None] = {start: None}
    dist: dict[State, int] = {start: 0}
    paths: dict[State, int] = {start: 1}  # number of shortest action sequences to each state
    layer = [start]
    depth = 0
    while layer:
        if depth >= max_depth:
            return OracleResult(None, None, False, len(dist), depth)
        depth += 1
        next_layer: list[State] = []
        goals: list[State] = []
        for state in layer:
            for action in actions:
                successor = progress(theory, state, action)
                if not isinstance(successor, State):
                    continue
                seen = dist.get(successor)
                if seen is None:
                    if len(dist) >= max_states:
                        return OracleResult(None, None, False, len(dist), depth)
                    dist[successor] = depth
                    parent[successor] = (state, action)
                    paths[successor] = paths[state]
                    next_layer.append(successor)
                    if goal_holds(theory, successor, goal):
                        goals.append(successor)
                elif seen == depth:
                    paths[successor] += paths[state]
        if goals:
            plan = _path(parent, goals[0])
            count = sum(paths[g] for g in goals)
            return OracleResult(depth, plan, False, len(dist), depth, count=count)
        layer = next_layer
    return OracleResult(None, None, True, len(dist), depth - 1)


def _path(parent: dict[State, tuple[State, GroundAction] | None], end: State
          ) -> tuple[str, ...]:
    actions: list[str] = []
    state = end
    edge = parent[state]
    while edge is not None:
        state, action = edge
        actions.append(action_str(action))
        edge = parent[state]
    return tuple(reversed(actions))
