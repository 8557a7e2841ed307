"""`solve_factored`: FactoredPlan on a theory, with the same `Result` as `sitcalc.solve`."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from sitcalc.check.theory import Theory
from sitcalc.errors import FactoredRefusal, SolveError
from sitcalc.factored.formulas import FALSE
from sitcalc.factored.model import ground_model
from sitcalc.factored.options import DEFAULT, GiveUp, NodeTimeout, Options
from sitcalc.factored.partitioning import resolve_goal
from sitcalc.factored.search import Planner
from sitcalc.factored.tree import Tree, decompose
from sitcalc.language.ast import Formula
from sitcalc.progression.evaluate import execute, goal_holds
from sitcalc.solving.result import Result, Stats, Status
from sitcalc.solving.solver import goal_formula, with_threads
from sitcalc.solving.solver import solve as solve_mono

__all__ = ["solve_factored"]


def _check_args(depth: Any, max_horizon: Any, timeout: Any) -> None:
    if not isinstance(depth, int) or depth < 0:
        raise SolveError(f"depth must be a non-negative integer, not {depth!r}")
    if not isinstance(max_horizon, int) or max_horizon < 0:
        raise SolveError(f"max_horizon must be a non-negative integer, not {max_horizon!r}")
    if timeout is not None and not timeout > 0:
        raise SolveError(f"timeout must be a positive number of seconds, not {timeout!r}")


class _Run:
    """One call of `solve_factored`: its statistics and how it ends without a plan."""

    def __init__(self, theory: Theory, formula: Formula | None, depth: int, heuristic: str,
                 max_horizon: int, timeout: float | None, fallback: bool,
                 clingo_args: Sequence[str]) -> None:
        self.theory, self.formula, self.depth = theory, formula, depth
        self.max_horizon, self.timeout, self.fallback = max_horizon, timeout, fallback
        self.clingo_args = clingo_args
        self.start = time.perf_counter()
        self.deadline = self.start + timeout if timeout is not None else None
        self.extra: dict[str, Any] = {"factored": True, "depth": depth,
                                      "heuristic": heuristic, "optimal": False}
        self.node_seconds: dict[int, float] = {}
        self.behaviours: dict[int, int] = {}
        self.rules = self.atoms = 0
        self.truncated: list[int] = []

    def stats(self, horizon: int | None) -> Stats:
        return Stats(horizon=horizon, ground_rules=self.rules, atoms=self.atoms,
                     total_seconds=time.perf_counter() - self.start,
                     extra=tuple(self.extra.items()))

    def remaining(self) -> float | None:
        if self.deadline is None:
            return None
        return max(self.deadline - time.perf_counter(), 0.001)

    def refuse(self, give_up: GiveUp) -> Result:
        """A theory the search cannot take on: with `fallback` the monolithic solve, else a
        `FactoredRefusal` (no horizon or depth would change it)."""
        if self.fallback:
            return self.no_plan(f"not factored: {give_up}")
        raise FactoredRefusal(f"the factored search cannot take this theory on: {give_up}. "
                              "No horizon or depth changes that: solve it without --factored "
                              "(the monolithic planner)")

    def no_plan(self, reason: str, status: Status = Status.NO_PLAN_WITHIN_HORIZON) -> Result:
        if self.fallback and status is not Status.TIMEOUT:
            return self.monolithic(reason)
        return Result(status, None, (), self.stats(None), reason)

    def monolithic(self, reason: str) -> Result:
        """The monolithic solve's result, saying why the factored search failed."""
        mono = solve_mono(self.theory, self.formula, max_horizon=self.max_horizon,
                          timeout=self.remaining(), clingo_args=self.clingo_args)
        data = dict(mono.stats.extra)
        data.update(self.extra)
        data["factored_fallback"] = reason
        data["optimal"] = True
        st = Stats(mono.stats.horizon, mono.stats.ground_rules, mono.stats.atoms,
                   mono.stats.ground_seconds, mono.stats.solve_seconds,
                   time.perf_counter() - self.start, mono.stats.steps, tuple(data.items()))
        why = f"factored search failed ({reason}); monolithic solve"
        return Result(mono.status, mono.horizon, mono.plans, st,
                      f"{why}: {mono.reason}" if mono.reason else why)

    def nodes(self, planner: Planner, tree: Tree) -> Result | None:
        """Solve every node below the root (leaves first); a result when one has no
        behaviour."""
        for n in tree.order:
            if n == tree.root:
                continue
            res = planner.solve_node(n)
            planner.results[n] = res
            self.node_seconds[n] = round(res.seconds, 6)
            self.behaviours[n] = len(res.behaviours)
            self.rules += res.rules
            self.atoms += res.atoms
            if res.truncated:
                self.truncated.append(n)
            if not res.behaviours:
                self.extra.update(node_seconds=self.node_seconds, behaviours=self.behaviours)
                return self.no_plan(f"node {n} has no behaviour that reaches its part of the "
                                    f"goal with at most {self.depth} interactions within "
                                    f"horizon {self.max_horizon}")
        return None

    def search(self, tree: Tree, options: Options) -> Result:
        planner = Planner(self.theory, tree, self.depth, self.max_horizon, self.deadline,
                          self.clingo_args, options)
        try:
            stop = self.nodes(planner, tree)
            if stop is not None:
                return stop
            root_start = time.perf_counter()
            result, tokens, _sub = planner.solve_root(tree.root)
            self.node_seconds[tree.root] = round(time.perf_counter() - root_start, 6)
        except NodeTimeout as where:
            self.extra.update(node_seconds=self.node_seconds, behaviours=self.behaviours)
            return self.no_plan(f"time-out after {self.timeout:g} s in {where}", Status.TIMEOUT)
        except GiveUp as give_up:
            self.extra.update(node_seconds=self.node_seconds, behaviours=self.behaviours)
            return self.refuse(give_up)
        self.rules += result.stats.ground_rules
        self.atoms += result.stats.atoms
        self.extra.update(node_seconds=self.node_seconds, behaviours=self.behaviours,
                          truncated_nodes=self.truncated, root_horizon=result.horizon,
                          root_plan=planner.root_choice)
        if result.status is Status.TIMEOUT:
            return self.no_plan(f"time-out at the root: {result.reason}", Status.TIMEOUT)
        if result.status is not Status.PLAN_FOUND or result.plan is None:
            return self.no_plan(f"the root finds no plan over its actions and its children's "
                                f"abstract actions ({result.status.value}: {result.reason}); "
                                f"the factored search is incomplete (depth {self.depth}, one "
                                f"plan per signature)")
        return self.validated(planner.expand(tree.root, result.plan, tokens))

    def validated(self, plan: list[str]) -> Result:
        run = execute(self.theory, plan)
        if not run.ok or not goal_holds(self.theory, run.final,
                                        goal_formula(self.theory, self.formula)):
            why = str(run.failure) if not run.ok else "the goal does not hold at its end"
            raise SolveError(f"internal error: the factored plan failed validation ({why}): "
                             f"{' '.join(plan)}")
        self.extra["validated"] = True
        return Result(Status.PLAN_FOUND, len(plan), (tuple(plan),), self.stats(len(plan)),
                      "factored plan (validated; not necessarily shortest)")


def solve_factored(theory: Theory, goal: Formula | str | None = None, depth: int = 2, *,
                   heuristic: str = "min-fill", max_horizon: int = 50,
                   timeout: float | None = None, fallback: bool = False,
                   clingo_args: Sequence[str] = (), threads: int = 1,
                   options: Options = DEFAULT, **ignored: Any) -> Result:
    """FactoredPlan (docs/factored.md). Returns the same `Result` as `sitcalc.solve`; the
    plan is validated by `evaluate.execute` and the goal, and is not necessarily shortest.

    `depth`: how many times the parent may change a node's shared fluents between the node's
    own actions. `max_horizon`: the longest plan tried at one node (sub-theory steps).
    `fallback=True`: when the factored search finds no plan (or cannot factor the theory),
    return the monolithic solve's result instead, with `stats.extra["factored_fallback"]`.
    `threads`: clingo's parallel portfolio for every sub-solve (`solver.with_threads`).
    `options`: the planner's limits and switches (`options.Options`). Other options of
    `sitcalc.solve` (`min_horizon`, `models`, ...) are accepted and ignored (one plan is
    returned).
    """
    clingo_args = with_threads(clingo_args, threads)
    _check_args(depth, max_horizon, timeout)
    formula = resolve_goal(theory, goal)
    run = _Run(theory, formula, depth, heuristic, max_horizon, timeout, fallback, clingo_args)
    try:
        model = ground_model(theory, formula, options)
    except GiveUp as give_up:
        return run.refuse(give_up)
    if any(g == FALSE for g in model.goal):
        run.extra["static_goal"] = True
        return Result(Status.UNSOLVABLE, None, (), run.stats(None),
                      "the goal is false given the rigid facts and the fluents no action "
                      "changes")
    tree = decompose(model, heuristic, options=options)
    run.extra.update(treewidth=tree.width, nodes=len(tree.bags), root=tree.root)
    return run.search(tree, options)
