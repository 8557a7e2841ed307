"""The state-space bound (`sitcalc.pddl.astar`): A* with LM-cut over the relaxed grounding,
checked against the breadth-first search of benchmarks/pddl_sim.py (the PDDL semantics read
by another package) and used by `solve_pddl`'s second pass."""

from __future__ import annotations

from pathlib import Path

import pytest
from pddl_oracle import assert_shortest, files, sim

from sitcalc import pddl
from sitcalc.check.theory import Theory
from sitcalc.pddl import astar
from sitcalc.pddl import solve as pddl_solve
from sitcalc.pddl.astar import BoundStatus
from sitcalc.pddl.load import prepared_for
from sitcalc.solving.result import Status

pytest.importorskip("numba")

# tasks without conditional effects (the search skips those), STRIPS and ADL
TASKS = ["transport", "gripper2", "names", "symblocks", "ferry", "hanoi", "visitall",
         "two_classes", "drivers", "storage_types", "noprec", "emptyprec", "sweep", "house",
         "outandback", "relevance", "costs"]


def bound_of(domain: Path, problem: Path, seconds: float = 60.0) -> astar.SearchBound:
    prepared = prepared_for(pddl.load_pddl(domain, problem), domain, problem)
    assert prepared is not None
    return astar.search_bound(prepared, seconds)


@pytest.mark.parametrize("name", TASKS)
def test_the_bound_is_the_shortest_plan_length(name: str) -> None:
    """Solved, the search's value is never above the optimum the breadth-first search finds,
    and is the optimum where the searched transitions are the task's (`exact`: STRIPS);
    ADL preconditions and goals are searched by their certain atoms, which can only give
    a shorter path (house: 1 of 6 steps, its goal a disjunction)."""
    domain, problem = files(name)
    bound = bound_of(domain, problem)
    shortest = sim.shortest_plan_length(domain, problem)
    assert bound.status is BoundStatus.SOLVED, bound
    assert bound.value == shortest if bound.exact else bound.value <= shortest
    assert bound.states >= bound.expanded


def test_strips_tasks_are_exact_and_adl_ones_are_not() -> None:
    exact = {name: bound_of(*files(name)).exact for name in TASKS}
    assert exact["gripper2"] and exact["hanoi"] and exact["ferry"]
    assert not exact["house"] and not exact["sweep"]


def test_the_arrays_grow_and_the_answer_stays(monkeypatch: pytest.MonkeyPatch) -> None:
    """From the least room the arrays double (states rehashed): the same answer, after the
    same expansions."""
    domain, problem = files("gripper2")
    whole = bound_of(domain, problem)
    grown, real = [], astar._Arrays.grow

    def counted(self: astar._Arrays, count: int, memory: int) -> bool:
        grown.append(count)
        return real(self, count, memory)

    monkeypatch.setattr(astar, "FIRST_STATES", 4)
    monkeypatch.setattr(astar._Arrays, "grow", counted)
    small = bound_of(domain, problem)
    assert len(grown) >= 1
    assert (small.status, small.value, small.expanded, small.states) == (
        whole.status, whole.value, whole.expanded, whole.states)


def test_out_of_memory_or_time_gives_a_lower_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    """Stopped early, the value is the greatest least f seen: at most the optimum."""
    domain, problem = files("gripper2")
    shortest = sim.shortest_plan_length(domain, problem)
    monkeypatch.setattr(astar, "FIRST_STATES", 4)
    prepared = prepared_for(pddl.load_pddl(domain, problem), domain, problem)
    assert prepared is not None
    stopped = astar.search_bound(prepared, 60.0, memory=astar.state_bytes(1, 40))
    assert stopped.status is BoundStatus.STOPPED and stopped.reason == "out of memory"
    assert 0 < stopped.value <= shortest


def test_a_task_without_plan_is_proven_so(tmp_path: Path) -> None:
    """A goal reachable with deletes ignored but in no state: every state expanded."""
    (tmp_path / "d.pddl").write_text("""(define (domain switch) (:requirements :strips)
      (:predicates (a) (b) (c))
      (:action ab :parameters () :precondition (a) :effect (and (b) (not (a))))
      (:action bc :parameters () :precondition (b) :effect (and (c) (not (b)))))""")
    (tmp_path / "p.pddl").write_text("""(define (problem s) (:domain switch)
      (:init (a)) (:goal (and (a) (c))))""")
    bound = bound_of(tmp_path / "d.pddl", tmp_path / "p.pddl")
    assert bound.status is BoundStatus.NO_PLAN and "every reachable state" in bound.reason
    assert sim.shortest_plan_length(tmp_path / "d.pddl", tmp_path / "p.pddl") is None


def test_conditional_effects_are_not_searched() -> None:
    for name in ("miconic_adl", "briefcase", "typed_transport"):
        bound = bound_of(*files(name))
        assert bound.status is BoundStatus.SKIPPED and bound.reason == "conditional effects"


@pytest.mark.parametrize("name", ["gripper2", "transport", "drivers", "hanoi"])
def test_the_second_pass_starts_at_the_bound(name: str, monkeypatch: pytest.MonkeyPatch
                                             ) -> None:
    """A first pass stopped at its first conflict calls the search; its bound (here the
    optimum) is where the second pass starts, and the plan is still valid and shortest."""
    monkeypatch.setattr(pddl_solve, "FIRST_PASS_CONFLICTS", 1)
    domain, problem = files(name)
    result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30)
    assert result.status is Status.PLAN_FOUND, result.reason
    extra = dict(result.stats.extra)
    shortest = sim.shortest_plan_length(domain, problem)
    assert result.horizon == shortest
    ipc = pddl.plan_to_ipc(result.plan or (), pddl.load_pddl(domain, problem))
    assert sim.validate(domain, problem, ipc).valid
    if "first_pass_conflicts" in extra or "search_status" in extra:
        assert extra["search_status"] == "solved" and extra["search_bound"] == shortest
        steps = [(s.horizon, s.result) for s in result.stats.steps]
        stopped = steps.index(next(s for s in steps if s[1] == "UNKNOWN"))
        assert all(h >= shortest for h, _ in steps[stopped + 1:])  # the second pass's


def test_a_shortest_plan_of_the_search_is_checked_by_the_theory(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Where the theory's own progression executes the search's plan to the goal, it is
    the answer (no further solve call); where the symmetry breaking rules it out, clingo
    finds one of the same length. Both are valid and shortest."""
    monkeypatch.setattr(pddl_solve, "FIRST_PASS_CONFLICTS", 1)
    sources = set()
    for name in ("gripper2", "transport", "drivers", "hanoi", "ferry", "visitall"):
        domain, problem = files(name)
        result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30)
        assert_shortest(result, domain, problem)
        sources.add(dict(result.stats.extra).get("plan_from", "clingo"))
    assert "search" in sources


def sc_terms(plan: list[tuple[str, tuple[str, ...]]], theory: Theory) -> tuple[str, ...]:
    terms = pddl_solve.sc_plan(plan, theory)
    assert terms is not None
    return terms


@pytest.mark.parametrize("name", ["gripper2", "two_classes", "noprec", "emptyprec"])
def test_a_plan_is_put_in_the_order_the_symmetry_breaking_allows(name: str) -> None:
    """A plan with two interchangeable objects swapped from the start is still a plan of
    the task (their initial states alike here: hanoi's pegs, for one, differ), but the
    theory's lex-leader clauses refuse it; `symmetric_order` swaps them
    back where a step is refused, and the theory then runs it to the goal."""
    from sitcalc.pddl.load import symmetric_pairs_of
    from sitcalc.progression.evaluate import execute, goal_holds

    domain, problem = files(name)
    theory = pddl.load_pddl(domain, problem)
    pairs = symmetric_pairs_of(theory)
    assert pairs, name
    prepared = prepared_for(theory, domain, problem)
    assert prepared is not None
    bound = astar.search_bound(prepared, 60.0)
    refused = 0
    for a, b in pairs:
        swapped = [pddl_solve._swap(step, a, b) for step in bound.plan]
        ipc = [f"({' '.join((n, *args))})" for n, args in swapped]
        assert sim.validate(domain, problem, ipc).valid  # a plan of the task ...
        if execute(theory, sc_terms(swapped, theory)).failure is None:
            continue  # (the swap changes no step the clauses read)
        refused += 1  # ... that the theory refuses, and allows reordered
        ordered, _ = pddl_solve.symmetric_order(swapped, theory)
        run = execute(theory, sc_terms(ordered, theory))
        assert run.failure is None and goal_holds(theory, run.states[-1])
        assert len(ordered) == len(swapped)
    assert refused > 0


def test_the_at_most_t_search_skips_to_a_rising_lower_bound() -> None:
    """`solve_program(..., lower_bound=)` is read between solve calls: a bound that rises
    to the optimum after the first call makes the search skip there (no horizon between is
    solved), and the plan is the shortest one."""
    from sitcalc.compile import compile_theory
    from sitcalc.solving.solver import goal_formula, solve_program

    domain, problem = files("gripper2")
    theory = pddl.load_pddl(domain, problem)
    shortest = sim.shortest_plan_length(domain, problem)
    program = compile_theory(theory)
    calls: list[int] = []

    def bound() -> int:
        calls.append(1)
        return 1 if len(calls) == 1 else shortest

    result = solve_program(program, theory, goal=goal_formula(theory), idle_end=True,
                           max_horizon=30, min_horizon=1, lower_bound=bound)
    assert result.status is Status.PLAN_FOUND and result.horizon == shortest
    assert [s.horizon for s in result.stats.steps] == [1, shortest]
    assert len(calls) >= 2


def test_no_plan_from_the_search_ends_the_solve(monkeypatch: pytest.MonkeyPatch) -> None:
    """The search's NO_PLAN is the solve's UNSOLVABLE, with the search's reason."""
    monkeypatch.setattr(pddl_solve, "FIRST_PASS_CONFLICTS", 1)
    monkeypatch.setattr(astar, "search_bound", lambda *args: astar.SearchBound(
        BoundStatus.NO_PLAN, 0, 5, 9, 0.1, "every reachable state was expanded"))
    domain, problem = files("gripper2")
    result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30)
    assert result.status is Status.UNSOLVABLE and result.plan is None
    assert "every reachable state was expanded" in result.reason
    assert dict(result.stats.extra)["search_status"] == "no plan"
