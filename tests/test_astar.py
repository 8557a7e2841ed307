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


class Answered(astar.BoundSearch):
    """A `BoundSearch` that has its answer before the solve begins (the race decided)."""

    def __init__(self, *args: object, **options: object) -> None:
        super().__init__(*args, **{**options, "delay": 0.0})  # type: ignore[arg-type]
        self.result(60.0)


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


def test_negative_preconditions_and_goals_are_searched_exactly(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An atom a precondition or the goal needs false gets a complement atom (true exactly
    when it is false): the search is exact, LM-cut counts the steps that make an atom
    false, and the plan is valid and shortest."""
    (tmp_path / "d.pddl").write_text("""(define (domain lamps) (:requirements :strips
        :negative-preconditions)
      (:predicates (on ?l) (broken ?l) (fuse))
      (:action switch-on :parameters (?l) :precondition (and (not (on ?l)) (not (broken ?l)))
        :effect (on ?l))
      (:action switch-off :parameters (?l) :precondition (on ?l) :effect (not (on ?l)))
      (:action blow :parameters (?l) :precondition (and (on ?l) (fuse))
        :effect (and (broken ?l) (not (fuse)))))""")
    (tmp_path / "p.pddl").write_text("""(define (problem p) (:domain lamps)
      (:objects a b c) (:init (on b) (on c) (fuse))
      (:goal (and (on a) (not (on b)) (not (on c)) (broken c) (not (fuse)))))""")
    domain, problem = tmp_path / "d.pddl", tmp_path / "p.pddl"
    bound = bound_of(domain, problem)
    shortest = sim.shortest_plan_length(domain, problem)
    assert bound.status is BoundStatus.SOLVED and bound.exact
    assert bound.value == shortest == 4
    monkeypatch.setattr(pddl_solve, "BoundSearch", Answered)
    result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30)
    assert_shortest(result, domain, problem)
    assert dict(result.stats.extra)["plan_from"] == "search"


def test_conditional_effects_are_not_searched() -> None:
    for name in ("miconic_adl", "briefcase", "typed_transport"):
        bound = bound_of(*files(name))
        assert bound.status is BoundStatus.SKIPPED and bound.reason == "conditional effects"


@pytest.mark.parametrize("name", ["gripper2", "transport", "drivers", "hanoi"])
def test_the_second_pass_races_the_search(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """A first pass stopped at its first conflict is followed by a second pass that races
    the search, which begins at once: whichever answers first, the plan is valid and
    shortest, and the search's statistics are in the result's; where the search won, its
    bound is the optimum."""
    monkeypatch.setattr(pddl_solve, "FIRST_PASS_CONFLICTS", 1)
    domain, problem = files(name)
    result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30)
    assert_shortest(result, domain, problem)
    extra = dict(result.stats.extra)
    if "first_pass_conflicts" in extra:
        assert "search_status" in extra
        if extra.get("plan_from") == "search":
            assert extra["search_status"] == "solved"
            assert extra["search_bound"] == result.horizon


@pytest.mark.parametrize("name", ["gripper2", "hanoi", "drivers"])
def test_a_shortest_plan_from_the_search_ends_the_first_pass(
        name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """A search that has answered stops clingo's first pass (`solve_program`'s `abandon`)
    before it solves a horizon: the plan is the search's, valid and shortest."""
    monkeypatch.setattr(pddl_solve, "BoundSearch", Answered)
    domain, problem = files(name)
    result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30)
    assert_shortest(result, domain, problem)
    extra = dict(result.stats.extra)
    assert extra["plan_from"] == "search" and extra["search_status"] == "solved"
    assert not result.stats.steps  # no solve call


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


def _pigeons(folder: Path, pigeons: int = 11) -> tuple[Path, Path]:
    """More pigeons than holes: no plan, and clingo needs far longer than the tests wait
    to refute `pigeons` steps (without the symmetry breaking)."""
    (folder / "d.pddl").write_text("""(define (domain pigeons) (:requirements :strips)
      (:predicates (free ?h) (out ?p) (in ?p ?h))
      (:action put :parameters (?p ?h) :precondition (and (out ?p) (free ?h))
        :effect (and (in ?p ?h) (not (out ?p)) (not (free ?h)))))""")
    birds = [f"p{i}" for i in range(pigeons)]
    holes = [f"h{i}" for i in range(pigeons - 1)]
    init = " ".join([f"(out {b})" for b in birds] + [f"(free {h})" for h in holes])
    goal = " ".join(f"(not (out {b}))" for b in birds)
    (folder / "p.pddl").write_text(f"(define (problem ph) (:domain pigeons) (:objects "
                                   f"{' '.join(birds + holes)}) (:init {init}) "
                                   f"(:goal (and {goal})))")
    return folder / "d.pddl", folder / "p.pddl"


def test_a_bound_that_rises_during_a_solve_call_gives_it_up(tmp_path: Path) -> None:
    """`lower_bound` is read while clingo solves too: once it refutes the horizon being
    solved, that call is given up and the search goes on from the bound; `abandon` then
    stops it (TIMEOUT, "stopped"). Counted in calls, not seconds: clingo refutes neither
    horizon in the time the test takes."""
    from sitcalc.compile import compile_theory
    from sitcalc.solving.solver import goal_formula, solve_program

    theory = pddl.load_pddl(*_pigeons(tmp_path), symmetry=False)
    calls: list[int] = []

    def bound() -> int:
        calls.append(1)
        return 0 if len(calls) <= 3 else 12  # rises while horizon 11 is solved

    result = solve_program(compile_theory(theory), theory, goal=goal_formula(theory),
                           idle_end=True, min_horizon=11, max_horizon=20, timeout=120,
                           lower_bound=bound, abandon=lambda: len(calls) > 8)
    assert result.status is Status.TIMEOUT
    assert result.reason == "stopped at horizon 12: the caller had its answer"
    assert [(s.horizon, s.result) for s in result.stats.steps] == [(11, "UNKNOWN"),
                                                                   (12, "UNKNOWN")]


def test_the_search_runs_in_a_child_process_or_a_thread(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Beside the solve the search runs in a forked process where it can (none before the
    delay is over), else in a thread: the same answer either way."""
    domain, problem = files("gripper2")
    prepared = prepared_for(pddl.load_pddl(domain, problem), domain, problem)
    assert prepared is not None
    waiting = astar.BoundSearch(prepared, 60.0, delay=3600.0)
    assert waiting.current() == 0 and not waiting.decided()
    assert waiting._runner is None  # not forked within the delay
    waiting.stop()
    forked = astar.BoundSearch(prepared, 60.0).result(60.0)
    monkeypatch.setattr(astar._Child, "possible", staticmethod(lambda: False))
    search = astar.BoundSearch(prepared, 60.0)
    threaded = search.result(60.0)
    assert isinstance(search._runner, astar._Thread)
    assert forked.status is threaded.status is BoundStatus.SOLVED
    assert (forked.value, forked.plan) == (threaded.value, threaded.plan)


def test_a_stopped_search_leaves_no_process(tmp_path: Path) -> None:
    """The forked search is killed and reaped when the solve stops it, and a Ctrl-C is
    not its to handle (it ignores SIGINT)."""
    import os
    import signal
    import time

    domain, problem = _pigeons(tmp_path)  # no plan, and far too many states to see all
    prepared = prepared_for(pddl.load_pddl(domain, problem), domain, problem)
    assert prepared is not None
    search = astar.BoundSearch(prepared, 600.0)
    search.begin()
    runner = search._runner
    assert isinstance(runner, astar._Child)
    pid = runner._pid
    os.kill(pid, signal.SIGINT)
    time.sleep(0.2)
    os.kill(pid, 0)  # still there
    assert not search.decided()
    search.stop()
    assert pid not in astar._CHILDREN
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_no_plan_from_the_search_ends_the_solve(monkeypatch: pytest.MonkeyPatch) -> None:
    """The search's NO_PLAN is the solve's UNSOLVABLE, with the search's reason."""
    monkeypatch.setattr(pddl_solve, "BoundSearch", Answered)
    monkeypatch.setattr(astar, "search_bound", lambda *args: astar.SearchBound(
        BoundStatus.NO_PLAN, 0, 5, 9, 0.1, "every reachable state was expanded"))
    domain, problem = files("gripper2")
    result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30)
    assert result.status is Status.UNSOLVABLE and result.plan is None
    assert "every reachable state was expanded" in result.reason
    assert dict(result.stats.extra)["search_status"] == "no plan"
