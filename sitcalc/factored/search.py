"""FactoredPlan's search: each node's behaviours, from the leaves to the root.

A node's plans are enumerated by clingo, one per *signature* (the shared values before and
after each env step and at the end; clingo projection onto `sig_*` atoms), up to the
horizon by which the explicit search (`explicit.Explicit.explore`) has seen every
signature, or, without it, until the loop-free test says no longer plan is new. The
explicit search then gives, per signature, a plan of fewest ground actions, which is kept.
A signature's plan becomes a *behaviour* (`node.Behaviour`): its segments (maximal runs of
non-env actions) with their pre/post shared values and transient values, the pause guards,
and the final condition. The root is solved as an ordinary theory (shortest in root steps),
and replaced by the explicit search's cheapest plan when that is cheaper in ground actions.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import clingo

from sitcalc.check.theory import Theory
from sitcalc.compile import compile_theory
from sitcalc.compile.program import Program
from sitcalc.errors import SolveError
from sitcalc.factored.explicit import Explicit, Signature, explicit_system
from sitcalc.factored.formulas import GF, Key, g_and, g_subst
from sitcalc.factored.node import (
    Behaviour,
    Context,
    NodeModel,
    NodeResult,
    Segment,
    expand,
    node_model,
)
from sitcalc.factored.options import DEFAULT, NodeTimeout, Options
from sitcalc.factored.tree import Tree
from sitcalc.progression.evaluate import State, execute
from sitcalc.solving.decode import decode_plan
from sitcalc.solving.result import Result, Status
from sitcalc.solving.solver import LOOPFREE, Session, goal_formula, query_atom, solve_program

__all__ = ["Planner"]

SIG = ("sig_b", "sig_a", "sig_bv", "sig_av", "sig_e", "sig_ev", "sig_n")


def _signature_program(program: Program, nm: NodeModel, ctx: Context) -> Program:
    """The node's program with the signature atoms clingo projects its models onto."""
    p = ctx.prefix
    shared_rel = [ctx.fname(k) for k in nm.shared if k not in ctx.domains]
    shared_fun = [ctx.fname(k) for k in nm.shared if k in ctx.domains]
    envs = [name for name, tok in nm.tokens.items() if tok[0] == "env"]
    base = [f"{p}env({e})." for e in envs] + [f"{p}s({f})." for f in shared_rel]
    base += [f"{p}sv({f})." for f in shared_fun]
    base += [f"{p}sig_dummy.", f"#project {p}sig_dummy/0.",
             f"#defined {p}env/1.", f"#defined {p}s/1.", f"#defined {p}sv/1."]
    program = program.add("base", "\n".join(base))
    body = f"occurs(E,T), T = 1..t, {p}env(E), val({p}envc,N,T)"
    check = "\n".join([
        f"{p}sig_b(N,F,t) :- query(t), {body}, holds(F,T-1), {p}s(F).",
        f"{p}sig_a(N,F,t) :- query(t), {body}, holds(F,T), {p}s(F).",
        f"{p}sig_bv(N,F,V,t) :- query(t), {body}, val(F,V,T-1), {p}sv(F).",
        f"{p}sig_av(N,F,V,t) :- query(t), {body}, val(F,V,T), {p}sv(F).",
        f"{p}sig_n(N,t) :- query(t), {body}.",
        f"{p}sig_e(F,t) :- query(t), holds(F,t), {p}s(F).",
        f"{p}sig_ev(F,V,t) :- query(t), val(F,V,t), {p}sv(F).",
        f"#project {p}sig_b/3. #project {p}sig_a/3. #project {p}sig_bv/4. "
        f"#project {p}sig_av/4. #project {p}sig_e/2. #project {p}sig_ev/3. "
        f"#project {p}sig_n/2.",
    ])
    return program.add("check", check)


@dataclass
class _Enumeration:
    plans: list[tuple[str, ...]] = field(default_factory=list)
    truncated: bool = False
    horizon: int = 0


class _Enumerator:
    """clingo's enumeration of one plan per signature, horizon by horizon."""

    def __init__(self, planner: Planner, n: int, session: Session) -> None:
        self.planner, self.n, self.session = planner, n, session
        p = planner.ctx.prefix
        self.keep = {"occurs", *(f"{p}{s}" for s in SIG)}
        self.seen: set[frozenset[str]] = set()

    def run(self, bound: int | None) -> _Enumeration:
        planner, out = self.planner, _Enumeration()
        last = planner.max_horizon if bound is None else min(bound, planner.max_horizon)
        for t in range(0, last + 1):
            out.horizon = t
            self.models(t, out.plans)
            if len(out.plans) >= planner.options.behaviour_limit:
                out.truncated = True
                return out
            if bound is None and self.no_longer_plan(t):
                return out
        out.truncated = bound is None or bound > planner.max_horizon
        return out

    def models(self, t: int, plans: list[tuple[str, ...]]) -> None:
        session, planner = self.session, self.planner
        if planner.expired():
            raise NodeTimeout(f"node {self.n} at horizon {t}")
        if t > 0:
            session.ground([("step", [t]), ("check", [t])])
            session.release(query_atom(t - 1))
        session.assign(query_atom(t), True)
        out = session.solve(models=0, keep=self.keep, deadline=planner.deadline, project=True)
        session.assign(query_atom(t), False)
        if out.timed_out:
            raise NodeTimeout(f"node {self.n} at horizon {t}")
        for model in out.models:
            if self.new(model):
                plans.append(decode_plan(model, t))

    def new(self, model: Sequence[clingo.Symbol]) -> bool:
        # the signature without the horizon (the last argument)
        sig = frozenset(f"{s.name}{[str(a) for a in s.arguments[:-1]]}"
                        for s in model if s.name != "occurs")
        if sig in self.seen:
            return False
        self.seen.add(sig)
        return True

    def no_longer_plan(self, t: int) -> bool:
        """The loop-free test: no loop-free plan is longer than t."""
        session = self.session
        if session.is_external(LOOPFREE):
            session.assign(LOOPFREE, True)
        probe = session.solve(models=1, keep=(), deadline=self.planner.deadline)
        if session.is_external(LOOPFREE):
            session.assign(LOOPFREE, False)
        if probe.timed_out:
            raise NodeTimeout(f"node {self.n} at horizon {t} (loop-free test)")
        return probe.result == "UNSAT"


class Planner:
    """The nodes' results so far and how to solve the next node."""

    def __init__(self, theory: Theory, tree: Tree, depth: int, max_horizon: int,
                 deadline: float | None, clingo_args: Sequence[str],
                 options: Options = DEFAULT) -> None:
        self.theory, self.tree, self.depth = theory, tree, depth
        self.max_horizon, self.deadline = max_horizon, deadline
        self.clingo_args = clingo_args
        self.options = options
        self.ctx = Context(theory, tree, depth, options)
        self.root_choice = ""  # "shortest" (clingo's root plan) or "cheapest" (explicit)

    @property
    def results(self) -> dict[int, NodeResult]:
        return self.ctx.results

    @property
    def domains(self) -> dict[Key, tuple[Any, ...]]:
        return self.ctx.domains

    def expired(self) -> bool:
        return self.deadline is not None and time.perf_counter() >= self.deadline

    def node_theory(self, n: int) -> NodeModel:
        return node_model(self.ctx, n)

    def expand(self, n: int, plan: Sequence[str], tokens: Mapping[str, tuple[Any, ...]]
               ) -> list[str]:
        return expand(self.ctx, plan, tokens)

    # ----------------------------------------------------------------- a node below the root
    def solve_node(self, n: int) -> NodeResult:
        start = time.perf_counter()
        nm = self.node_theory(n)
        explicit = explicit_system(nm)
        found = None if explicit is None else explicit.explore(self.deadline,
                                                               self.options.state_limit)
        if found is not None and not found:
            return NodeResult([], nm.tokens, time.perf_counter() - start, 0, 0, False, 0)
        # the horizon by which every signature has appeared (None: unknown, the loop-free
        # test decides when to stop)
        bound = max(found.values()) if found is not None else None
        sub = nm.theory()
        program = _signature_program(compile_theory(sub), nm, self.ctx)
        session = Session(program, self.clingo_args, extra_step="")
        session.ground([("base", []), ("check", [0])])
        run = _Enumerator(self, n, session).run(bound)
        plans = run.plans
        if explicit is not None and found is not None and not run.truncated:
            last = self.max_horizon if bound is None else min(bound, self.max_horizon)
            self.check_signatures(n, explicit, found, plans, last)
            plans = self.cheapest_plans(explicit, found) or plans
        rules, atoms = session.size()
        behaviours = [self.behaviour(n, sub, plan, nm) for plan in plans]
        behaviours.sort(key=lambda b: len(b.segments))
        return NodeResult(behaviours, nm.tokens, time.perf_counter() - start, rules, atoms,
                          run.truncated, run.horizon)

    def check_signatures(self, n: int, explicit: Explicit, found: Mapping[Signature, int],
                         plans: Sequence[tuple[str, ...]], last: int) -> None:
        """clingo's signatures and the explicit search's must be the same set."""
        got = {explicit.signature(plan) for plan in plans}
        want = {sig for sig, length in found.items() if length <= last}
        if got != want:
            raise SolveError(f"internal error: node {n}: clingo found {len(got)} "
                             f"signatures, the explicit search {len(want)}")

    def cheapest_plans(self, explicit: Explicit, found: Mapping[Signature, int]
                       ) -> list[tuple[str, ...]]:
        """The plan kept for each signature: the one of fewest ground actions (clingo's is
        shortest in this node's steps, where a child's segment is one step); none when the
        explicit search does not find them all."""
        cheap = explicit.cheapest(self.deadline, self.options.state_limit)
        if cheap is None or set(cheap) != set(found):
            return []
        return [cheap[sig][1] for sig in sorted(cheap, key=lambda s: cheap[s][0])]

    def behaviour(self, n: int, sub: Theory, plan: tuple[str, ...], nm: NodeModel
                  ) -> Behaviour:
        run = execute(sub, plan)
        if not run.ok:
            raise SolveError(f"internal error: node {n}'s plan {plan} does not execute in its "
                             f"sub-theory: {run.failure}")
        return _Cutter(self, nm, plan, [self.known(nm, s) for s in run.states]).behaviour()

    def known(self, nm: NodeModel, state: State) -> dict[Key, Any]:
        """A sub-theory state over keys."""
        out: dict[Key, Any] = {}
        for name, key in nm.keys.items():
            if key in self.domains:
                out[key] = state.value((name, ()))
            else:
                out[key] = (name, ()) in state.true
        return out

    # ----------------------------------------------------------------- the root
    def solve_root(self, n: int) -> tuple[Result, dict[str, tuple[Any, ...]], Theory]:
        nm = self.node_theory(n)
        sub = nm.theory()
        timeout = None
        if self.deadline is not None:
            timeout = max(self.deadline - time.perf_counter(), 0.001)
        result = solve_program(compile_theory(sub), sub, goal=goal_formula(sub),
                               max_horizon=self.max_horizon, timeout=timeout,
                               clingo_args=self.clingo_args)
        self.root_choice = "shortest"
        if result.status is Status.PLAN_FOUND and result.plan is not None:
            result = self.cheaper_root(nm, result)
        return result, nm.tokens, sub

    def cheaper_root(self, nm: NodeModel, result: Result) -> Result:
        """clingo's root plan is shortest in root steps; the explicit search finds one of
        fewest ground actions, which is kept when it is cheaper."""
        assert result.plan is not None
        explicit = explicit_system(nm)
        cheap = None if explicit is None else explicit.cheapest(self.deadline,
                                                                self.options.state_limit)
        if cheap:
            cost, plan = min(cheap.values())
            if cost < len(self.expand(nm.n, result.plan, nm.tokens)):
                self.root_choice = "cheapest"
                return Result(result.status, len(plan), (plan,), result.stats, result.reason)
        return result


class _Cutter:
    """A node's plan cut into a behaviour: segments between its env steps."""

    def __init__(self, planner: Planner, nm: NodeModel, plan: tuple[str, ...],
                 states: list[dict[Key, Any]]) -> None:
        self.planner, self.nm, self.plan, self.states = planner, nm, plan, states
        self.shared_set = set(nm.shared)
        self.everything = g_and(nm.constraints)
        self.segments: list[Segment] = []
        self.guards = [self.guard(states[0])]

    def proj(self, full: Mapping[Key, Any]) -> dict[Key, Any]:
        return {k: full[k] for k in self.nm.shared}

    def private(self, full: Mapping[Key, Any]) -> dict[Key, Any]:
        return {k: v for k, v in full.items() if k not in self.shared_set}

    def guard(self, state: Mapping[Key, Any]) -> GF:
        return g_subst(self.everything, self.private(state))

    def behaviour(self) -> Behaviour:
        current: list[int] = []
        for i, action in enumerate(self.plan):
            if self.nm.tokens[action][0] == "env":
                self.close(current)
                current = []
            else:
                current.append(i)
        self.close(current)
        final = g_subst(g_and([self.everything, self.nm.phi]), self.private(self.states[-1]))
        return Behaviour(self.segments, self.guards, final)

    def trace(self, current: list[int]) -> list[dict[Key, Any]]:
        """The shared valuations a segment passes through (its children's too)."""
        states, results = self.states, self.planner.results
        trace = [self.proj(states[current[0]])]
        for i in current:
            tok = self.nm.tokens[self.plan[i]]
            if tok[0] == "abs":
                _, c, b, j = tok
                for v in results[c].behaviours[b].segments[j].trace[1:-1]:
                    mid = dict(states[i])
                    mid.update(v)
                    trace.append(self.proj(mid))
            trace.append(self.proj(states[i + 1]))
        dedup = [trace[0]]
        for v in trace[1:]:
            if v != dedup[-1]:
                dedup.append(v)
        return dedup

    def close(self, current: list[int]) -> None:
        if not current:
            return
        first, last = current[0], current[-1]
        self.segments.append(Segment(self.proj(self.states[first]),
                                     self.proj(self.states[last + 1]),
                                     tuple(self.plan[i] for i in current), self.trace(current)))
        self.guards.append(self.guard(self.states[last + 1]))
