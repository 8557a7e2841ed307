"""The solver's entry points: `solve_program` (a compiled program: one
`IncrementalPlanner.search` on a fresh planner) and `solve` (a theory: compiled with its goal,
then solved). clingo stays behind the solving modules: callers get a `Result` of plain values.

The stages, one module each (this one re-exports their public names):

* planner.py   `IncrementalPlanner`: the shortest-plan searches and the UNSOLVABLE tests
* horizons.py  `HorizonControl`: grounding and solving horizon by horizon, the statistics
* session.py   `Session`: one clingo control, with deadlines and Ctrl-C (grounding workers)
* goals.py     the goal: `goal_formula`, `parse_goal`, the static-goal analysis
* options.py   the arguments checked (horizons, models, time-outs, threads)
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from sitcalc.check.theory import Theory
from sitcalc.compile.program import Program
from sitcalc.errors import SolveError
from sitcalc.language.ast import Formula
from sitcalc.solving.goals import (
    changeable_fluents,
    goal_formula,
    parse_goal,
    static_goal_fluents,
)
from sitcalc.solving.options import MAX_HORIZON, MAX_THREADS, validate_options, with_threads
from sitcalc.solving.planner import IncrementalPlanner
from sitcalc.solving.result import Result, Stats, Status, StepStats
from sitcalc.solving.session import (
    LOOPFREE,
    GroundingTimeout,
    Session,
    SolveOutcome,
    grounding_in_progress,
    query_atom,
)

__all__ = [
    "LOOPFREE",
    "MAX_HORIZON",
    "MAX_THREADS",
    "GroundingTimeout",
    "IncrementalPlanner",
    "SolveOutcome",
    "Session",
    "changeable_fluents",
    "goal_formula",
    "grounding_in_progress",
    "parse_goal",
    "query_atom",
    "solve",
    "solve_program",
    "static_goal_fluents",
    "with_threads",
]


def solve_program(
    program: Program,
    theory: Theory | None = None,
    *,
    goal: Formula | None = None,
    max_horizon: int = 50,
    min_horizon: int = 0,
    timeout: float | None = None,
    models: int = 1,
    on_step: Callable[[StepStats], None] | None = None,
    clingo_args: Sequence[str] = (),
    loop_check: bool = True,
    keep_atoms: Sequence[str] = (),
    started: float | None = None,
    idle_end: bool = False,
    threads: int = 1,
    lower_bound: Callable[[], int] | None = None,
    abandon: Callable[[], bool] | None = None,
) -> Result:
    """A shortest plan of `program` of length in `min_horizon..max_horizon`: one
    `IncrementalPlanner.search`.

    `theory` (the theory the program was compiled from) and `goal` (the checked formula the
    program was compiled with: `goal_formula(theory, ...)`) enable the static-goal test; it
    is skipped unless both are given, since the wrong goal would make it unsound. `models=N`
    asks for up to N different plans of the shortest length. `on_step` is called with each
    solved horizon's statistics. `clingo_args` go to `clingo.Control` (for example
    `["--heuristic=Domain"]`, `["--configuration=trendy"]`). `loop_check=False` turns the
    loop-free test off (then UNSOLVABLE comes only from the static-goal test).
    `keep_atoms` names predicates whose atoms in each plan's model are returned in
    `Result.atoms` (as text), e.g. the regions a motion layer added. `started` (a
    `time.perf_counter()` value, default now) is when the `timeout` began: a caller that
    spent part of it already (compiling) passes its own start. `idle_end=True` (programs
    compiled from theories where an idle step changes nothing, such as PDDL translations; one
    model) lets plans end before the horizon and skips horizons ahead (`IncrementalPlanner`);
    the plan is still a shortest one. `threads=N` (N > 1) runs clingo's portfolio of N
    differently configured solvers in parallel (`--parallel-mode=N`), the first to answer
    wins; the plan is still a shortest one, but which of them is found may vary from run to
    run. `lower_bound` (with `idle_end`) is read before each solve call and while clingo
    solves: a bound on the
    plan length the caller vouches for that may rise meanwhile (another thread's proof,
    `pddl.solve_pddl`'s A*); the search skips to it, and ends once the best plan found is
    that short; a solve call it refutes meanwhile is given up. `abandon`, asked while
    clingo solves and before each horizon, ends the search once it answers True (TIMEOUT,
    "stopped at horizon t": the caller has its answer from elsewhere, `pddl.solve_pddl`'s
    A* a shortest plan).

    With a `timeout`, the call returns within about `session._POLL` seconds of it, even while clingo
    grounds a big step (the grounding then finishes in a background thread).
    """
    validate_options(max_horizon, min_horizon, timeout, models)
    planner = IncrementalPlanner(program, theory, goal=goal, min_horizon=min_horizon,
                                 timeout=timeout, on_step=on_step, clingo_args=clingo_args,
                                 loop_check=loop_check, keep_atoms=keep_atoms,
                                 started=started, idle_end=idle_end, threads=threads,
                                 lower_bound=lower_bound, abandon=abandon)
    return planner.search(max_horizon, models=models)


# --------------------------------------------------------------------------- theories


def solve(theory: Theory, goal: Formula | str | None = None, **options: Any) -> Result:
    """A shortest plan for `goal` (a formula, `.sc` text, or None for the theory's goals).

    Options are those of `solve_program` (max_horizon, min_horizon, timeout, models, on_step,
    clingo_args, loop_check). The timeout counts from this call: compiling is part of it.
    """
    from sitcalc.compile import compile_theory

    started = time.perf_counter()
    validate_options(options.get("max_horizon", 50), options.get("min_horizon", 0),
              options.get("timeout"), options.get("models", 1))
    if goal is not None and not isinstance(goal, str | Formula):
        raise SolveError(f"the goal must be a formula or its text, not {goal!r}")
    formula = parse_goal(theory, goal) if isinstance(goal, str) else goal
    program = compile_theory(theory, formula)
    timeout = options.get("timeout")
    if timeout is not None and time.perf_counter() - started >= timeout:
        return Result(Status.TIMEOUT, stats=Stats(total_seconds=time.perf_counter() - started),
                      reason=f"time-out after {timeout:g} s while compiling the theory")
    options.setdefault("started", started)
    return solve_program(program, theory, goal=goal_formula(theory, formula), **options)
