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
from sitcalc.pddl.lmcut import landmarks, landmarks_of
from sitcalc.pddl.load import load_pddl, name_map_of, prepared_for
from sitcalc.pddl.relaxed import required_atoms

if TYPE_CHECKING:
    from sitcalc.check.theory import Theory
    from sitcalc.compile.program import Program
    from sitcalc.pddl.lmcut import Landmarks
    from sitcalc.pddl.model import GAtom
    from sitcalc.pddl.names import NameMap
    from sitcalc.pddl.relaxed import Prepared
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
    action_of = {pddl_name: sc for sc, pddl_name in mapping.actions}
    object_of = {pddl_name: sc for sc, pddl_name in mapping.objects}
    cuts: list[list[str]] = []
    for cut in marks.cuts:
        terms = []
        for name, args in cut:
            sc = action_of.get(name)
            if sc is None:
                break
            objs = [object_of.get(a, a) for a in args]
            terms.append(f"{sc}({','.join(objs)})" if objs else sc)
        else:
            cuts.append(terms)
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


LANDMARK_SECONDS = 30.0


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
               **options: Any) -> Result:
    """A shortest plan of a PDDL task, as `cpmp solve DOMAIN PROBLEM` finds it.

    The theory (`load_pddl`, or `theory` when already loaded) is compiled, and LM-cut of the
    initial state (`landmarks`) gives two things: the first horizon (`min_horizon`, unless
    given) and, with `use_landmarks`, the landmark constraints of `encodings/landmarks.lp`,
    which let clingo refute horizons shorter than the optimum by counting. Both hold for
    every plan, so the plan is as short as without them. The other options are those of
    `sitcalc.solve_program` (timeout counts from this call); `max_horizon` defaults to
    `MAX_HORIZON` (200) for the at-most-t search (no `min_horizon`, one model), else 50."""
    from sitcalc.compile import compile_theory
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
    result = solve_program(program, theory, goal=goal_formula(theory), started=started,
                           **options)
    extra = result.stats.extra + (("lower_bound", marks.value), ("landmarks", len(cuts)))
    return dataclasses.replace(result, stats=dataclasses.replace(result.stats, extra=extra))
