"""One program on one clingo session, ground and solved horizon by horizon: the state that
the searches of `IncrementalPlanner` (planner.py) move.

`HorizonControl` grounds `base` once (at construction) and `step(t)`/`check(t)` once each, as
horizons are reached (`_move_to`, at most `_CHUNK` steps a ground call); solves with
`query(t)` true (`_solve_query`: one step of the statistics); runs the loop-freedom probe of
the termination test (`_probe`, with `loopfree` true; the rules of the `loop(t)` part ground
lazily with `idle_end`) within its effort budget (`LOOP_BUDGET`, `LOOP_SLACK`,
`LOOP_RULES_LIMIT`); blocks plans found (`block_plans`); and turns outcomes into `Result`s
with their statistics (`_finish`). Relaxed reachability is decided at construction: the
compiler's base part derives `goal_reachable` when the goal holds in the delete relaxation,
so if it has rules for it and grounding base derives nothing, the goal holds in no reachable
state.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import clingo
from clingo import Function

from sitcalc.check.theory import Theory
from sitcalc.compile.program import Program
from sitcalc.errors import SolveError
from sitcalc.language.ast import Formula
from sitcalc.solving.decode import PLAN_ATOMS, decode_plan
from sitcalc.solving.goals import static_goal_fluents
from sitcalc.solving.options import (
    MAX_HORIZON,
    validate_min_horizon,
    validate_timeout,
    with_threads,
)
from sitcalc.solving.result import Result, Stats, Status, StepStats
from sitcalc.solving.session import LOOPFREE, GroundingTimeout, Session, SolveOutcome, query_atom

_CHUNK = 1000  # steps ground in one ground call at most (between deadline checks)
LOOP_BUDGET = 0.5  # the loop-free tests may cost at most half the queries' effort ...
LOOP_SLACK = 20_000  # ... plus this many conflicts and choices (small programs test always)
# The loop(t) rules ground lazily (idle_end) stop, and so do the termination tests, where they
# would pass about this many: they compare state t with each earlier state, fluent by fluent,
# so they grow with the square of the horizon (a few GB of clingo memory at this size).
LOOP_RULES_LIMIT = 4_000_000


_GOAL_REACHABLE_RULE = re.compile(r"^\s*goal_reachable\s*(?::-|\.)", re.MULTILINE)
GOAL_REACHABLE = Function("goal_reachable")
_RELAXED_REASON = ("the goal is unreachable even in the delete relaxation (fluents, once made "
                   "true, false or given a value, keep it): goal_reachable is false")


def _relaxed_unreachable(program: Program, session: Session) -> bool:
    """Whether the program's relaxed-reachability rules (docs/asp.md: `goal_reachable` in
    base) exist and cannot derive `goal_reachable`. They over-approximate every reachable
    state, so the goal then holds in none."""
    if not _GOAL_REACHABLE_RULE.search(program.part_text("base")):
        return False
    return session.ctl.symbolic_atoms[GOAL_REACHABLE] is None


class HorizonControl:
    """One program on one clingo session, horizon by horizon (the module docstring); the
    searches are `IncrementalPlanner`'s (planner.py); `solve_program` documents the arguments."""

    def __init__(self, program: Program, theory: Theory | None = None, *,
                 goal: Formula | None = None, min_horizon: int = 0,
                 timeout: float | None = None,
                 on_step: Callable[[StepStats], None] | None = None,
                 clingo_args: Sequence[str] = (), loop_check: bool = True,
                 keep_atoms: Sequence[str] = (), started: float | None = None,
                 idle_end: bool = False, threads: int = 1,
                 lower_bound: Callable[[], int] | None = None,
                 abandon: Callable[[], bool] | None = None) -> None:
        validate_min_horizon(min_horizon)
        clingo_args = with_threads(clingo_args, threads)
        if idle_end and "idle_end" not in program.part_text("step"):
            raise SolveError("idle_end needs a program whose step part reads `idle_end` "
                             "(one compiled with encodings/sitcalc.lp)")
        # idle_end: plans may end before the horizon (encodings/sitcalc.lp), so query(t) asks
        # for a plan of at most t steps; `search` then skips ahead (`_search_idle`)
        self.idle_end = idle_end
        if idle_end:
            program = program.add("base", "idle_end.")
        validate_timeout(timeout)
        # the clock of `timeout` (a time.perf_counter() value; default now)
        self.start = time.perf_counter() if started is None else started
        self.timeout = timeout
        self.deadline = self.start + timeout if timeout is not None else None
        self.program = program
        self.min_horizon = min_horizon
        # a lower bound on the plan length that may rise while the search runs (proven
        # elsewhere: pddl.solve_pddl's A*), read with idle_end before each solve call and
        # while clingo solves
        self.lower_bound = lower_bound
        # the caller's word to stop (asked while clingo solves and before each horizon):
        # it has its answer from elsewhere (pddl.solve_pddl's A* found a shortest plan)
        self.abandon = abandon
        self.on_step = on_step
        self.loop_check = loop_check
        self.keep_atoms = frozenset(keep_atoms)  # predicates copied into Result.atoms
        self.static: tuple[str, ...] | None = None  # the static goal's fluents, if it is one
        if theory is not None and goal is not None:
            self.static = static_goal_fluents(theory, goal)
        self.ground_log: list[str] = []
        self.ground_calls = 0
        self.solve_calls = 0
        self.ground_seconds = 0.0
        self.solve_seconds = 0.0
        self.loop_checks = 0
        self.loop_seconds = 0.0
        self.loop_skipped = 0  # loop-free tests skipped to stay within their budget
        self.loop_effort = 0  # conflicts and choices of the loop-free tests
        self.loop_ground_seconds = 0.0  # grounding the loop(t) part for the tests
        self._loops_on = False  # loop(t) is ground with every step (a test has run)
        self._state_atoms: int | None = None  # holds/val atoms of one state (estimated)
        self.steps: list[StepStats] = []
        self.horizon: int | None = None  # the horizon solved last
        self.active: int | None = None  # the horizon ground up to, whose query(t) is live
        self.plans: list[tuple[str, ...]] = []  # the plans found at `active` so far
        self.interrupted: int | None = None  # the horizon of a solve Ctrl-C cancelled
        self.last: Result | None = None
        self._pending_ground = 0.0
        self._refuted: set[int] = set()  # horizons proven to have no plan
        self._found: set[int] = set()  # horizons with a plan
        self._live: set[int] = set()  # horizons whose query(t) is ground and not released
        self._unblocked: list[list[clingo.Symbol]] = []  # plans found, not yet blocked
        self._loop_test = loop_check
        self._tested_at = 0  # the horizon of the last termination test
        self._loop_note = ""
        self._proof: tuple[str, dict[str, Any]] | None = None  # why UNSOLVABLE, once proven
        # the at-most-t search tests for termination rarely (its first test is due at twice
        # min_horizon), so it grounds the loop-freedom rules only when a test runs; the
        # exact search tests after every refuted horizon and grounds them with each step
        self.session = Session(program, clingo_args, lazy_loops=idle_end)
        self.has_loopfree = False
        self.relaxed_unreachable = False
        self._stuck: str | None = None  # what was being ground when the deadline passed
        self._stuck_told = False
        try:
            self._ground([("base", [])], self.deadline)
        except GroundingTimeout:
            self._stuck = "grounding the base part"
            return
        self.has_loopfree = self.session.is_external(LOOPFREE)
        self.relaxed_unreachable = _relaxed_unreachable(program, self.session)
        if self.relaxed_unreachable:
            self._proof = (_RELAXED_REASON, {"relaxed_unreachable": True})

    # ---- grounding

    @property
    def grounded_steps(self) -> int:
        return int(self.session.grounded_steps)

    @property
    def grounded_checks(self) -> tuple[int, ...]:
        return tuple(sorted(self.session.grounded_checks))

    def _ground(self, parts: Sequence[tuple[str, Sequence[int]]],
                deadline: float | None = None, *, for_step: bool = True) -> float:
        """Ground `parts`; the seconds it took, charged to the next step's statistics unless
        `for_step` is false."""
        try:
            seconds = self.session.ground(parts, deadline=deadline)
        except GroundingTimeout:
            self.ground_seconds += self.session.abandoned_after
            raise
        self.ground_calls += 1
        self.ground_seconds += seconds
        if for_step:
            self._pending_ground += seconds
        for name, args in parts:
            self.ground_log.append(f"{name}({', '.join(map(str, args))})" if args else name)
        return seconds

    def _move_to(self, t: int, deadline: float | None = None) -> None:
        """Ground what horizon `t` needs that is not ground yet (the missing steps, at most
        `_CHUNK` a ground call, and check(t)); release the queries of the decided horizons
        behind it. GroundingTimeout when the deadline passes meanwhile."""
        if t > MAX_HORIZON:
            raise SolveError(f"horizon {t} is beyond clingo's integers (at most {MAX_HORIZON})")
        if self.active is not None and t < self.active:
            raise SolveError(f"horizon {t} is behind the planner's horizon {self.active} "
                             "(its query has moved on): start a new planner")
        new_check = t not in self.session.grounded_checks
        missing = range(self.grounded_steps + 1, t + 1)
        try:
            for begin in range(missing.start, missing.stop, _CHUNK):
                end = min(begin + _CHUNK, missing.stop)
                parts: list[tuple[str, Sequence[int]]] = [("step", [k]) for k in range(begin, end)]
                if self._loops_on and self._loops_too_big(end - 1):
                    self._loops_on = False  # and no test from here on (`_termination_test`)
                if self._loops_on:  # the termination test has run: its rules grow too
                    parts += [("loop", [k]) for k in range(begin, end)]
                if new_check and end == missing.stop:
                    parts.append(("check", [t]))
                self._ground(parts, deadline)
            if new_check and not missing:
                self._ground([("check", [t])], deadline)
        except GroundingTimeout:
            self._stuck = f"grounding horizon {t}"
            raise
        if new_check:
            self._live.add(t)
        for k in sorted(self._live):
            if k < t and (k in self._refuted or k in self._found):
                self.session.release(query_atom(k))
                self._live.discard(k)
        if t != self.active:
            self.plans = []
            self._unblocked = []
        self.active = t

    def _stuck_result(self, models: int, limit: float | None) -> Result:
        """The TIMEOUT of a grounding abandoned at the deadline, reported once; afterwards
        the planner refuses to go on (its clingo control belongs to the grounding)."""
        if self._stuck_told:
            self.session.ensure_usable()
        self._stuck_told = True
        after = f" after {limit:g} s" if limit is not None else ""
        return self._finish(Status.TIMEOUT, f"time-out{after} while {self._stuck} "
                                            "(clingo cannot cancel a grounding)", models)

    def _require_query(self, t: int) -> None:
        if not self.session.is_external(query_atom(t)):
            raise SolveError(f"the program does not declare `#external query({t}).` in its "
                             "check part (docs/asp.md), so it cannot ask for the goal")

    def advance(self) -> int:
        """Ground the next horizon (step(t+1) and check(t+1)) and move the query there,
        without solving; the new horizon."""
        if self._stuck is not None:
            self.session.ensure_usable()
        t = 0 if self.active is None else self.active + 1
        self._move_to(t, self.deadline)
        self._require_query(t)
        return t

    # ---- solving

    def _solve(self, horizon: int, *, models: int = 1, keep: Iterable[str] = PLAN_ATOMS,
               deadline: float | None = None, project: bool = False,
               give_up: Callable[[], bool] | None = None) -> SolveOutcome:
        start = time.perf_counter()
        try:
            outcome = self.session.solve(models=models, keep=keep, deadline=deadline,
                                         project=project, give_up=give_up)
        except KeyboardInterrupt:
            self.solve_calls += 1
            self.solve_seconds += time.perf_counter() - start
            self.interrupted = horizon
            raise
        self.solve_calls += 1
        self.solve_seconds += outcome.seconds
        return outcome

    def _solve_query(self, t: int, models: int, deadline: float | None) -> SolveOutcome:
        """Solve with `query(t)` true: one step of the statistics. The call gives up
        (`SolveOutcome.given_up`) once the caller abandons the search or, with `idle_end`,
        once its `lower_bound` refutes `t` (no plan has `t` steps or fewer)."""
        query = query_atom(t)
        self.session.assign(query, True)
        try:
            outcome = self._solve(t, models=models, deadline=deadline, project=models > 1,
                                  keep=PLAN_ATOMS | self.keep_atoms,
                                  give_up=self._give_up(t))
        finally:
            self.session.assign(query, False)
            self.horizon = t
        step = StepStats(t, self._pending_ground, outcome.seconds, outcome.result,
                         outcome.conflicts, outcome.choices)
        self._pending_ground = 0.0
        self.steps.append(step)
        if self.on_step is not None:
            self.on_step(step)
        return outcome

    def _give_up(self, t: int) -> Callable[[], bool] | None:
        """When a solve call of query(`t`) is no longer worth finishing (None: never)."""
        abandon = self.abandon
        bound = self.lower_bound if self.idle_end else None
        if abandon is None and bound is None:
            return None
        return lambda: (abandon is not None and abandon()) or \
            (bound is not None and bound() > t)

    def abandoned(self) -> bool:
        """Whether the caller asked the search to stop (`abandon`)."""
        return self.abandon is not None and self.abandon()

    def _within_loop_budget(self) -> bool:
        """The loop-free test runs while its total effort (conflicts plus choices) stays
        within `LOOP_BUDGET` of the queries' (plus `LOOP_SLACK`): on large programs (a
        roadmap's regions in every state) each test can cost more than the query itself.
        A count, not seconds, so that the answer does not depend on the machine's load.
        Skipping a test is sound: it only delays the proof, since every refuted horizon
        stays refuted and a later test concludes from all of them."""
        queries = sum(step.conflicts + step.choices for step in self.steps)
        return self.loop_effort <= LOOP_BUDGET * queries + LOOP_SLACK

    def _loops_too_big(self, t: int) -> bool:
        """Would the lazily ground loop(1..t) pass `LOOP_RULES_LIMIT`? Then they are not
        ground (or stop growing) and the termination tests stop: they need all of them."""
        return self.session.has_loop_part and self._loop_rules(t) > LOOP_RULES_LIMIT

    def _loop_rules(self, t: int) -> int:
        """About how many rules loop(1..t) has: for each pair of states, two per fluent atom
        of a state (counted once, from the holds/2 and val/3 atoms ground so far)."""
        if self._state_atoms is None:
            atoms = self.session.ctl.symbolic_atoms
            count = sum(1 for _ in atoms.by_signature("holds", 2)) + \
                sum(1 for _ in atoms.by_signature("val", 3))
            self._state_atoms = max(1, count // (self.grounded_steps + 1))
        return t * (t + 1) // 2 * 2 * self._state_atoms

    def _ground_loops(self, deadline: float | None) -> None:
        """Ground the loop-freedom rules `loop(k)` of every step ground so far (the first
        termination test; `_move_to` grounds them with each later step). Their time is the
        test's: it counts in `loop_seconds` (and its budget), not in the next step's."""
        self._loops_on = True
        end = self.grounded_steps + 1
        for low in range(self.session.grounded_loops + 1, end, _CHUNK):
            try:
                seconds = self._ground([("loop", [k]) for k in range(low, min(low + _CHUNK, end))],
                                       deadline, for_step=False)
            except GroundingTimeout:
                self._stuck = "grounding the loop-freedom rules for the termination test"
                raise
            self.loop_seconds += seconds
            self.loop_ground_seconds += seconds

    def _probe(self, t: int, deadline: float | None) -> SolveOutcome:
        """The termination test at `t`: is there any (loop-free) execution of length t?"""
        if self.session.has_loop_part and t > 0 and not self._loops_on:
            self._ground_loops(deadline)  # at t = 0 there is no earlier state to differ from
        if self.has_loopfree:
            self.session.assign(LOOPFREE, True)
        try:
            probe = self._solve(t, keep={"goal"} if t == 0 else (), deadline=deadline)
        finally:
            if self.has_loopfree:
                self.session.assign(LOOPFREE, False)
        self.loop_checks += 1
        self.loop_seconds += probe.seconds
        self.loop_effort += probe.conflicts + probe.choices
        return probe

    def block_plans(self) -> None:
        """Forbid the plans found at the current horizon `t` (each as the constraint
        `:- query(t), occurs(a1,1), ..., occurs(at,t).`, added through clingo's backend,
        no grounding): the next solve at `t` finds others. The constraints mention
        `query(t)`, so they are void at every other horizon."""
        if self.active is None or not self._unblocked:
            return
        self.session.forbid(query_atom(self.active), self._unblocked)
        self._unblocked = []

    # ---- results

    def _deadline(self, timeout: float | None) -> tuple[float | None, float | None]:
        """The deadline of an operation and the time-out it stands for."""
        validate_timeout(timeout)
        if timeout is None:
            return self.deadline, self.timeout
        deadline = time.perf_counter() + timeout
        if self.deadline is not None and self.deadline <= deadline:
            return self.deadline, self.timeout
        return deadline, timeout

    def stats(self, horizon: int | None = None, extra: dict[str, Any] | None = None) -> Stats:
        """The statistics so far (`horizon`: the plan's length; default the last solved)."""
        rules, atoms = self.session.size()
        data: dict[str, Any] = {
            "loopfree_checks": self.loop_checks,
            "loopfree_seconds": round(self.loop_seconds, 6),
            "loopfree_ground_seconds": round(self.loop_ground_seconds, 6),
            "loopfree_skipped": self.loop_skipped,
            "loopfree_effort": self.loop_effort,
            "threads": self.session.threads,
        }
        data.update(extra or {})
        return Stats(
            horizon=horizon if horizon is not None else self.horizon,
            ground_rules=rules,
            atoms=atoms,
            ground_seconds=self.ground_seconds,
            solve_seconds=self.solve_seconds,
            total_seconds=time.perf_counter() - self.start,
            steps=tuple(self.steps),
            extra=tuple(data.items()),
        )

    def _finish(self, status: Status, reason: str, models: int, horizon: int | None = None,
                plans: Sequence[Sequence[str]] = (), atoms: tuple[tuple[str, ...], ...] = (),
                **extra: Any) -> Result:
        stats = self.stats(horizon, {"loopfree_external": self.has_loopfree,
                                     "models_requested": models, **extra})
        self.last = Result(status, horizon, tuple(tuple(p) for p in plans), stats, reason,
                           atoms)
        return self.last

    def _settled(self, models: int, limit: float | None) -> Result | None:
        """The answer of an operation that cannot search (`search`, `solve_at`): the
        TIMEOUT of an abandoned grounding, or UNSOLVABLE once that is proven; None when the
        planner can go on."""
        if self._stuck is not None:
            return self._stuck_result(models, limit)
        if self._proof is not None:
            return self._unsolvable(models)
        return None

    def _unsolvable(self, models: int) -> Result:
        assert self._proof is not None
        reason, extra = self._proof
        return self._finish(Status.UNSOLVABLE, reason, models, **extra)

    def _prove(self, models: int, reason: str, **extra: Any) -> Result:
        self._proof = (reason, extra)
        return self._unsolvable(models)

    def _found_plans(self, t: int, outcome: SolveOutcome, models: int) -> Result:
        plans = [decode_plan(model, t, idle_end=self.idle_end) for model in outcome.models]
        atoms = tuple(tuple(sorted(str(a) for a in model if a.name in self.keep_atoms))
                      for model in outcome.models) if self.keep_atoms else ()
        self._found.add(t)
        self.plans.extend(plans)
        self._unblocked.extend(outcome.models)
        reason = ""
        if outcome.timed_out and models > 1:
            reason = f"time-out after {len(plans)} of {models} plans"
        length = len(plans[0]) if self.idle_end and plans else t
        return self._finish(Status.PLAN_FOUND, reason, models, length, plans, atoms)

    def _timed_out(self, models: int, timeout: float | None, t: int, doing: str) -> Result:
        return self._finish(Status.TIMEOUT, f"time-out after {timeout:g} s at horizon {t} "
                                             f"while {doing}", models)

    def _unknown(self, models: int, timeout: float | None, t: int,
                 outcome: SolveOutcome) -> Result:
        if outcome.timed_out:
            return self._timed_out(models, timeout, t, "solving")
        if outcome.given_up:
            return self._stopped(models, t)
        return self._finish(Status.TIMEOUT, f"clingo stopped without an answer at horizon {t} "
                                            "(a search limit in clingo_args?)", models)

    def _stopped(self, models: int, t: int) -> Result:
        return self._finish(Status.TIMEOUT, f"stopped at horizon {t}: the caller had its "
                                            "answer", models)

    @staticmethod
    def _expired(deadline: float | None) -> bool:
        return deadline is not None and time.perf_counter() >= deadline
