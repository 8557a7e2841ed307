"""`solve_pddl`, what `cpmp solve DOMAIN PROBLEM` runs: load, compile, add the LM-cut
landmarks (`encodings/landmarks.lp`), and solve from the LM-cut value with plans of at
most t steps."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sitcalc.errors import SolveError
from sitcalc.pddl.astar import BoundSearch, BoundStatus, SearchBound
from sitcalc.pddl.commute import commute_facts
from sitcalc.pddl.lmcut import landmarks, landmarks_of
from sitcalc.pddl.load import (
    load_pddl,
    name_map_of,
    predicate_names,
    prepared_for,
    symmetric_pairs_of,
)
from sitcalc.pddl.relaxed import required_atoms

if TYPE_CHECKING:
    from sitcalc.check.theory import Theory
    from sitcalc.compile.program import Program
    from sitcalc.pddl.lmcut import Landmarks
    from sitcalc.pddl.model import GAtom
    from sitcalc.pddl.names import NameMap
    from sitcalc.pddl.relaxed import Prepared
    from sitcalc.progression.evaluate import State
    from sitcalc.solving.result import Result


# The landmark count is required at horizons with at most this many steps more than landmarks
# (encodings/landmarks.lp says why).
LANDMARK_SLACK = 4


def named_cuts(marks: Landmarks, names: NameMap | Theory | None) -> list[list[str]]:
    """The cuts of `marks` as ground `.sc` action terms, in the names of the translation
    (`names`: its name map, or the theory `load_pddl` made). A cut with an action the map
    cannot name is left out whole: fewer landmarks are still sound, a landmark missing one
    of its actions would not be."""
    mapping = name_map_of(names)
    cuts: list[list[str]] = []
    for cut in marks.cuts:
        terms = mapping.sc_actions(cut)
        if terms is not None:
            cuts.append(list(terms))
    return cuts


def landmark_facts(marks: Landmarks, names: NameMap | Theory | None) -> str:
    """The base facts of `encodings/landmarks.lp` for the `named_cuts` of `marks`."""
    return _facts_of_cuts(named_cuts(marks, names))


def _facts_of_cuts(cuts: Sequence[Sequence[str]]) -> str:
    lines = [f"lm({i}). " + " ".join(f"lm_act({i},{t})." for t in terms)
             for i, terms in enumerate(cuts)]
    if cuts:
        lines.append(f"lm_count({len(cuts)}). lm_max_slack({LANDMARK_SLACK}).")
    return "\n".join(lines)


def landmark_program(program: Program, marks: Landmarks,
                     names: NameMap | Theory | None) -> Program:
    """`program` with the landmark constraints of `encodings/landmarks.lp` for `marks`."""
    return _with_cuts(program, named_cuts(marks, names))


def _with_cuts(program: Program, cuts: Sequence[Sequence[str]]) -> Program:
    from sitcalc.compile.resources import encoding_parts

    facts = _facts_of_cuts(cuts)
    if not facts:
        return program
    parts = encoding_parts("landmarks.lp")
    program = program.add("base", parts["base"] + facts + "\n")
    return program.add("step", parts["step"]).add("check", parts["check"])


def commute_program(program: Program, prepared: Prepared, theory: Theory) -> Program:
    """`program` with the constraints of `encodings/commute.lp` (one order of adjacent
    independent actions) for the ground actions of `prepared`, named as in `theory`."""
    from sitcalc.compile.resources import encoding_parts

    mapping = name_map_of(theory)
    facts = commute_facts(prepared, predicate_names(theory),
                          {pddl: sc for sc, pddl in mapping.objects},
                          {pddl: sc for sc, pddl in mapping.actions})
    if not facts:
        return program
    parts = encoding_parts("commute.lp")
    return program.add("base", parts["base"] + facts + "\n").add("step", parts["step"])


# The two passes of `solve_pddl` (docs/pddl.md, "Commuting steps and two passes"): the first
# stops a solve call after this many conflicts (clingo's --solve-limit, per call), the
# second runs in clingo's `trendy` configuration.
FIRST_PASS_CONFLICTS = 10_000
SECOND_PASS_CONFIGURATION = "trendy"


def _two_passes(options: dict[str, Any]) -> bool:
    """Whether `solve_pddl` may solve in two passes: plans of at most t steps from its own
    lower bound, one model, one solver thread, no clingo arguments of the caller's."""
    return (bool(options.get("idle_end")) and options.get("models", 1) == 1
            and options.get("threads", 1) == 1 and not options.get("clingo_args"))


def _refuted(result: Result) -> int:
    """The longest horizon the (plans of at most t steps) search refuted: no plan has that
    many steps or fewer."""
    return max((s.horizon for s in result.stats.steps if s.result == "UNSAT"), default=0)


def _stopped_by_limit(result: Result, started: float, timeout: float | None) -> bool:
    """Whether the first pass ended at its conflict limit (not at the time limit)."""
    from sitcalc.solving.result import Status

    if result.status is not Status.TIMEOUT or not result.stats.steps:
        return False
    if timeout is not None and time.perf_counter() - started >= timeout:
        return False
    return result.stats.steps[-1].result == "UNKNOWN"


def _merged(first: Result, second: Result, seconds: float) -> Result:
    """`second` with the work of `first` counted in its statistics."""
    stats = dataclasses.replace(
        second.stats, steps=first.stats.steps + second.stats.steps,
        ground_seconds=first.stats.ground_seconds + second.stats.ground_seconds,
        solve_seconds=first.stats.solve_seconds + second.stats.solve_seconds,
        total_seconds=seconds,
        extra=second.stats.extra + (("first_pass_conflicts", first.stats.conflicts),))
    return dataclasses.replace(second, stats=stats)


def _second_pass(first: Result, program: Program, prepared: Prepared, theory: Theory,
                 started: float, options: dict[str, Any], commute: bool, bound: int = 0,
                 solved: bool = False) -> Result:
    """The search again, from the horizon after the longest one `first` refuted (or from
    `bound`, a lower bound on the plan length, if greater), in `SECOND_PASS_CONFIGURATION`
    (with `commute`, with the commuting-step constraints) unless `solved` (the bound is the
    optimum of the state-space search: a SAT call, which clingo's default configuration
    answers best); below the plan `first` found (not proven shortest), if it found one: no
    plan in between proves that one shortest."""
    from sitcalc.solving.result import Status
    from sitcalc.solving.solver import goal_formula, solve_program

    options = dict(options)
    found = first.plan
    if found is not None and bound >= len(found):  # no plan is shorter: it is shortest
        stats = dataclasses.replace(first.stats, total_seconds=time.perf_counter() - started,
                                    extra=first.stats.extra + (
                                        ("first_pass_conflicts", first.stats.conflicts),))
        return dataclasses.replace(first, status=Status.PLAN_FOUND, reason="", stats=stats)
    options["min_horizon"] = min(max(options["min_horizon"], _refuted(first) + 1, bound),
                                 options["max_horizon"])
    if found is not None:
        options["max_horizon"] = len(found) - 1
    if not solved:  # a plan of `bound` steps exists: the first pass's configuration finds
        options["clingo_args"] = [f"--configuration={SECOND_PASS_CONFIGURATION}"]  # plans
    if commute:
        program = commute_program(program, prepared, theory)
    second = solve_program(program, theory, goal=goal_formula(theory), started=started,
                           **options)
    if found is not None and second.status is Status.NO_PLAN_WITHIN_HORIZON:
        second = dataclasses.replace(first, status=Status.PLAN_FOUND, reason="",
                                     stats=second.stats)
    return _merged(first, second, time.perf_counter() - started)


LANDMARK_SECONDS = 30.0

# The state-space bound (`astar.BoundSearch`, beside the clingo passes): it begins once the
# solve has run `SEARCH_DELAY` seconds (the small tasks are solved by then, and never load
# numba), and searches for at most the time limit (`SEARCH_SECONDS` without one).
SEARCH_DELAY = 1.0
SEARCH_SECONDS = 60.0


def _after_first_pass(first: Result, program: Program, prepared: Prepared, theory: Theory,
                      started: float, options: dict[str, Any], commute: bool,
                      search: BoundSearch | None) -> Result:
    """The second pass, racing the state-space search when there is one: clingo skips to the
    search's bound as it rises, and stops once the search has answered (a shortest plan, or
    none: UNSOLVABLE); the search's statistics in the result's."""
    from sitcalc.solving.result import Status

    if search is None:
        return _second_pass(first, program, prepared, theory, started, options, commute)
    search.begin()  # the task is hard for clingo: the search need not wait any longer
    if not search.decided():
        racing = dict(options, lower_bound=search.current, abandon=search.decided)
        second = _second_pass(first, program, prepared, theory, started, racing, commute,
                              search.current())
        if second.status is not Status.TIMEOUT or not search.decided():
            return _with_extra(second, _bound_stats(search.result(0.0)))
        first = _with_steps_of(first, second)
    bound = search.result(0.0)
    if bound.status is BoundStatus.NO_PLAN:
        result = _no_plan(first, bound, time.perf_counter() - started)
    else:
        solved = bound.status is BoundStatus.SOLVED and bound.exact and not commute
        checked = _checked_plan(first, bound, theory, started) if solved else None
        result = checked or _second_pass(first, program, prepared, theory, started, options,
                                         commute, bound.value, solved)
    return _with_extra(result, _bound_stats(bound))


def _with_steps_of(first: Result, other: Result) -> Result:
    """`first` with the solve calls of `other` (a pass the search's answer cut short) in
    its statistics."""
    stats = dataclasses.replace(
        first.stats, steps=first.stats.steps + other.stats.steps[len(first.stats.steps):],
        ground_seconds=other.stats.ground_seconds, solve_seconds=other.stats.solve_seconds)
    return dataclasses.replace(first, stats=stats)


def sc_plan(plan: Sequence[GAtom], theory: Theory) -> tuple[str, ...] | None:
    """Ground PDDL actions as the `.sc` action terms of `theory` (`load_pddl`'s names);
    None if one has no `.sc` name."""
    return name_map_of(theory).sc_actions(plan)


def _checked_plan(first: Result, bound: SearchBound, theory: Theory, started: float
                  ) -> Result | None:
    """The search's shortest plan (`bound.exact`: a plan of the task, of the optimal
    length) as the result, put in the order the symmetry breaking asks for
    (`symmetric_order`), if the theory's own progression (`sitcalc.progression`) then runs
    it to the goal; None where that fails (clingo finds a plan of that length)."""
    from sitcalc.progression.evaluate import goal_holds
    from sitcalc.solving.result import Status

    plan, last = symmetric_order(list(bound.plan), theory)
    terms = sc_plan(plan, theory)
    if terms is None or last is None or not goal_holds(theory, last):
        return None
    stats = dataclasses.replace(first.stats, total_seconds=time.perf_counter() - started,
                                extra=first.stats.extra + (
                                    ("first_pass_conflicts", first.stats.conflicts),
                                    ("plan_from", "search")))
    return dataclasses.replace(first, status=Status.PLAN_FOUND, horizon=len(terms),
                               plans=(terms,), atoms=(), reason="", stats=stats)


def symmetric_order(plan: list[GAtom], theory: Theory) -> tuple[list[GAtom], State | None]:
    """`plan` rewritten as the symmetry breaking's proof does (docs/pddl.md, "Symmetry
    breaking"): at the first step the theory does not allow, the rest of the plan with two
    interchangeable objects swapped, if that allows the step (the state there is one the
    swap leaves unchanged, so the rest stays a plan). Each swap puts a smaller object
    first. The plan and the state the theory's progression reaches with it, or the plan as
    far as it got and None where no swap helps."""
    from sitcalc.progression.evaluate import Failure, initial_state, parse_ground_action, progress

    pairs = symmetric_pairs_of(theory)
    mapping = name_map_of(theory)

    def step(state: State, action: GAtom) -> State | None:
        term = mapping.sc_action(*action)
        nxt = None if term is None else progress(theory, state,
                                                 parse_ground_action(term, theory))
        return None if isinstance(nxt, Failure) else nxt

    state = initial_state(theory)
    for i in range(len(plan)):
        nxt = step(state, plan[i])
        if nxt is None:
            for a, b in pairs:
                if a in plan[i][1] or b in plan[i][1]:
                    nxt = step(state, _swap(plan[i], a, b))
                    if nxt is not None:
                        plan = plan[:i] + [_swap(x, a, b) for x in plan[i:]]
                        break
            if nxt is None:
                return plan, None
        state = nxt
    return plan, state


def _swap(step: GAtom, a: str, b: str) -> GAtom:
    name, args = step
    return name, tuple(b if x == a else a if x == b else x for x in args)


def _bound_stats(bound: SearchBound) -> tuple[tuple[str, object], ...]:
    return (("search_bound", bound.value), ("search_status", bound.status.value),
            ("search_expanded", bound.expanded), ("search_seconds", round(bound.seconds, 3)))


def _with_extra(result: Result, extra: tuple[tuple[str, object], ...]) -> Result:
    stats = dataclasses.replace(result.stats, extra=result.stats.extra + extra)
    return dataclasses.replace(result, stats=stats)


def _no_plan(first: Result, bound: SearchBound, seconds: float) -> Result:
    """UNSOLVABLE: the state-space search expanded every reachable state."""
    from sitcalc.solving.result import Status

    stats = dataclasses.replace(first.stats, total_seconds=seconds)
    return dataclasses.replace(first, status=Status.UNSOLVABLE, horizon=None, plans=(),
                               atoms=(), stats=stats,
                               reason=f"no plan: {bound.reason} (A* over the task's "
                                      "reachable states, docs/pddl.md)")


# The longest plan `solve_pddl` looks for by default with plans of at most t steps (the
# exact-horizon search keeps the solver's 50: it grounds the loop-freedom rules, which grow
# with the square of the horizon, at every step).
MAX_HORIZON = 200


def _goal_mutex(prepared: Prepared) -> tuple[GAtom, GAtom] | None:
    """Two atoms the goal certainly requires that h^2 proves never true together
    (`Prepared.mutexes`), if there are such."""
    possible, needed = required_atoms(prepared.goal, {}, prepared.static)
    return prepared.mutex_among(needed) if possible else None


def _unsolvable_goal(clash: tuple[GAtom, GAtom], seconds: float) -> Result:
    from sitcalc.solving.result import Result, Stats, Status

    p, q = (f"({' '.join((a[0], *a[1]))})" for a in clash)
    reason = (f"the goal needs {p} and {q} together, and no reachable state has both "
              "(h^2 reachability, docs/pddl.md)")
    return Result(Status.UNSOLVABLE, None, (), Stats(total_seconds=seconds,
                                                     extra=(("goal_mutex", True),)), reason)


def solve_pddl(domain_path: str | Path, problem_path: str | Path, *,
               theory: Theory | None = None, use_landmarks: bool = True,
               two_passes: bool = True, commute: bool = False, search_bound_on: bool = True,
               **options: Any) -> Result:
    """A shortest plan of a PDDL task, as `cpmp solve DOMAIN PROBLEM` finds it.

    The theory (`load_pddl`, or `theory` when already loaded) is compiled, and LM-cut of the
    initial state (`landmarks`) gives two things: the first horizon (`min_horizon`, unless
    given) and, with `use_landmarks`, the landmark constraints of `encodings/landmarks.lp`,
    which let clingo refute horizons shorter than the optimum by counting. Both hold for
    every plan, so the plan is as short as without them. The other options are those of
    `sitcalc.solve_program` (timeout counts from this call); `max_horizon` defaults to
    `MAX_HORIZON` (200) for the at-most-t search (no `min_horizon`, one model), else 50.

    With `two_passes` (and plans of at most t steps from LM-cut's value, one model, one
    thread, no `clingo_args`), a solve call that takes more than `FIRST_PASS_CONFLICTS`
    conflicts ends the first pass; the second searches on from the horizons the first
    refuted, in clingo's `SECOND_PASS_CONFIGURATION`, and with `commute` with the
    commuting-step constraints (`encodings/commute.lp`). Both keep every plan length, so the
    plan is shortest. With `search_bound_on` (and numba installed), A* with LM-cut runs
    beside the first pass once it has taken `SEARCH_DELAY` seconds (`astar.BoundSearch`):
    the first pass skips to its bound, and the second starts from it, or answers with its
    plan where that is shortest and the theory executes it (docs/pddl.md, "The state-space
    bound")."""
    from sitcalc.compile import compile_theory
    from sitcalc.solving.result import Status
    from sitcalc.solving.solver import goal_formula, solve_program

    if "goal" in options:
        raise SolveError("solve_pddl plans for the problem's goal; for another goal, load the "
                         "task with load_pddl(domain, problem, symmetry=False, "
                         "relevance=False) and call sitcalc.solve(theory, goal)")
    started = options.pop("started", None) or time.perf_counter()
    if theory is None:
        shortest = "min_horizon" not in options  # else a plan may need a step no shortest has
        theory = load_pddl(domain_path, problem_path, noops=shortest, relevance=shortest)
    timeout = options.get("timeout")
    # LM-cut gets a fifth of the time limit (at most LANDMARK_SECONDS): stopped early it
    # gives fewer landmarks and a lower bound that is still admissible
    budget = LANDMARK_SECONDS if timeout is None else min(LANDMARK_SECONDS, timeout / 5)
    prepared = prepared_for(theory, domain_path, problem_path)
    clash = _goal_mutex(prepared) if prepared is not None else None
    if clash is not None:
        return _unsolvable_goal(clash, time.perf_counter() - started)
    if prepared is None:
        marks = landmarks(domain_path, problem_path, time_limit=budget)
    else:  # the task as the translation read and ground it (not read a second time)
        marks = landmarks_of(prepared, time.perf_counter() + budget)
    if "min_horizon" not in options:
        # an idle step changes nothing in a translated task: plans may end before the
        # horizon and the search skips ahead (solver.IncrementalPlanner, idle_end); a given
        # min_horizon asks for plans at least that long, which only exact horizons can say
        options.setdefault("idle_end", options.get("models", 1) == 1)
        if options["idle_end"]:  # it grounds no loop-freedom rules unless it tests
            options.setdefault("max_horizon", MAX_HORIZON)
        options["min_horizon"] = min(marks.value, options.get("max_horizon", 50))
    program = compile_theory(theory)
    cuts = named_cuts(marks, theory) if use_landmarks else []
    program = _with_cuts(program, cuts)
    passes = two_passes and prepared is not None and _two_passes(options)
    first_options = dict(options)
    search: BoundSearch | None = None
    if passes and prepared is not None:
        first_options["clingo_args"] = [f"--solve-limit={FIRST_PASS_CONFLICTS}"]
        if search_bound_on:  # (without numba the search answers SKIPPED at once)
            search = BoundSearch(prepared, SEARCH_SECONDS if timeout is None else timeout,
                                 delay=SEARCH_DELAY)
            first_options["lower_bound"] = search.current
            # a shortest plan from the search (or its proof of none) ends the first pass
            first_options["abandon"] = search.decided
    try:
        result = solve_program(program, theory, goal=goal_formula(theory), started=started,
                               **first_options)
        decided = search is not None and result.status is Status.TIMEOUT and search.decided()
        if passes and prepared is not None and (decided or
                                                _stopped_by_limit(result, started, timeout)):
            result = _after_first_pass(result, program, prepared, theory, started, options,
                                       commute, search)
    finally:
        if search is not None:
            search.stop()
    extra = result.stats.extra + (("lower_bound", marks.value), ("landmarks", len(cuts)))
    return dataclasses.replace(result, stats=dataclasses.replace(result.stats, extra=extra))
