"""The searches of the incremental solver: clingo multi-shot over the parts `base`,
`step(t)`, `check(t)` (and `loop(t)`, for the termination test).

A search grounds `base` and `check(0)`, then for `t = 1, 2, ...` grounds `step(t)` and
`check(t)`, releases `query(t-1)`, assigns `query(t)` true and solves. The first horizon with
an answer set gives a shortest plan (docs/asp.md: a model of `base ∪ step(1..n) ∪ check(n)`
with `query(n)` true is exactly a plan of length `n`). With `min_horizon = m` the horizons
below `m` are ground but not solved. The loop is `IncrementalPlanner.search`; the planner
object keeps the control for more (the REPL's `:step` and `:next`: `step`, `solve_at`,
`next_plan`), and `solve_program` (solver.py) is one search on a fresh planner.

UNSOLVABLE is reported only when proven, by one of three tests:

* Relaxed reachability (compiled programs). The compiler's base part derives
  `goal_reachable` when the goal holds in the delete relaxation, an over-approximation of
  every reachable state. If the program has rules for it and grounding base derives nothing,
  the goal holds in no reachable state. Decided before any solve call.
* Loop-freedom (the termination test of SAT planning). After horizon `n` has no plan, solve
  once more with `query(n)` false and the external `loopfree` true: is there an execution of
  length `n` whose states `0..n` are pairwise different? If not, every longer execution
  revisits a state, so every plan can be shortened, by cutting out a loop, to a loop-free
  plan of length `< n`; no plan of length `0..n` exists, so there is no plan at all. The
  rules it reads are the program's `loop(t)` part, ground with every step; with `idle_end`,
  only for steps `1..n` when the test first runs and with every later step, never in a
  search that ends before a test. It runs
  after a refuted horizon while its total effort stays within `LOOP_BUDGET` of the queries'
  plus `LOOP_SLACK` (skips counted in `Stats.extra["loopfree_skipped"]`): one more solve call
  on the program already ground (its time is in `Stats.extra["loopfree_seconds"]`). Effort
  is clasp's count of its search, conflicts plus choices, never the clock: with one solver
  thread the same program gets the same tests, so the same status and reason, however
  loaded the machine (`--timeout` is the only wall-clock limit). On a CPMP program with a
  full roadmap a single test cost more than the queries (48 of 61 s on the 80,000-vertex
  phone). Measured: at most 15 ms on the shipped examples, though up to three quarters of
  their tiny solve time; 3-34 % of the solve time on IPC blocks/gripper/logistics/miconic
  instances, the smaller share the harder the instance. A
  program without `#external loopfree.` gets a weaker sound test: no execution of length
  `n` at all. With `min_horizon > 0` the argument needs the skipped horizons refuted too,
  which cannot be done once later steps are ground (each step must hold an action, so a
  short plan into a dead end would be missed): then no UNSOLVABLE is concluded. With
  `idle_end` (plans of at most `t` steps) a refuted `query(n)` covers every shorter horizon,
  so the test concludes without that, and it runs only where the horizon has doubled since
  its last run, the first time since `min_horizon` (`IncrementalPlanner._search_idle`).
* Static goal (needs `theory` and `goal`). If the goal mentions no fluent an action can
  change (no effect axiom on it, or a successor state axiom that is the bare frame axiom;
  shared fluents count as changeable) and it is false in `s0`, no plan exists. "False in
  `s0`" is read from the answer set at horizon 0 (`query(0)` unsatisfiable, `goal(0)`
  absent from a model without the query), by the same semantics as the planner.

Otherwise, at `max_horizon`: NO_PLAN_WITHIN_HORIZON. `timeout` bounds the wall time of the
whole call: every solve runs asynchronously and is cancelled at the deadline; clingo cannot
cancel a grounding, so each one runs in a worker thread that is abandoned at the deadline
(or on Ctrl-C) -> TIMEOUT within about `_POLL` seconds (session.py). The abandoned grounding
finishes in the background; its planner refuses further work, the interpreter waits for it
at exit, and `cpmp` leaves with `os._exit` (`grounding_in_progress`).
"""

from __future__ import annotations

from collections.abc import Callable

from sitcalc.errors import SolveError
from sitcalc.solving.decode import decode_plan
from sitcalc.solving.horizons import HorizonControl
from sitcalc.solving.options import (
    MAX_HORIZON,
    is_count,
    validate_max_horizon,
    validate_models,
)
from sitcalc.solving.result import Result, Status
from sitcalc.solving.session import GroundingTimeout, SolveOutcome

# idle_end: horizons skipped ahead at a time until a plan is found (IPC suite, docs/pddl.md:
# solving time 7.7 s with every horizon, 5.1 s skipping 2, 6.0 s skipping 3)
IDLE_SKIP = 2
# ... and, once refuting a horizon took more than IDLE_HARD conflicts, by 1/IDLE_GROWTH of the
# distance climbed above the lower bound (satisfiable first): a weak lower bound (a plan of 36
# steps from an LM-cut of 7) then costs a few hard refuted horizons, not one every IDLE_SKIP
# steps, each harder than the last; the found plan is still proven shortest by refuting one
# step less (`_search_idle`). Where refuting is cheap (every horizon of the 31 IPC tasks) the
# horizons visited stay those of the fixed step.
IDLE_GROWTH = 2
IDLE_HARD = 10_000


class IncrementalPlanner(HorizonControl):
    """One program on one clingo `Control`, searched horizon by horizon and kept for more.

    `base` is ground once (at construction) and `step(t)`/`check(t)` once each, as horizons
    are reached; `query(t)` is assigned true to solve at `t` and released once `t` is behind
    the planner and decided. `ground_log` lists every part ever ground, in order: no part
    appears twice. The operations, each returning a `Result`:

    * `search(max_horizon)`: the shortest-plan loop with the three UNSOLVABLE tests (module
      docstring), from the first horizon not yet decided; a second call resumes where the
      first stopped (after NO_PLAN_WITHIN_HORIZON, TIMEOUT, or a plan found at `t`: at `t+1`).
      `solve_program` is one `search`.
    * `solve_at(t)`: plans of exactly `t` steps (no termination tests), grounding only what is
      missing; `step()`: `solve_at` the next horizon; `advance()` only grounds it.
    * `next_plan()`: more plans of the current horizon: the plans found there are blocked
      (`block_plans`) and the same horizon is solved again.

    With `idle_end` (programs compiled with encodings/sitcalc.lp, where an idle step changes
    nothing: the PDDL translation) a plan may end before the horizon, `query(t)` asks for a
    plan of at most `t` steps, and `search` is `_search_idle`: it skips ahead `IDLE_SKIP`
    horizons at a time from `min_horizon` and, once it has a plan, asks for a shorter one
    until there is none. Only `search` with one model is offered then.

    Every solve is interruptible: Ctrl-C (KeyboardInterrupt) cancels clingo's solve handle,
    `interrupted` records the horizon, and the KeyboardInterrupt is re-raised; the planner
    stays consistent (query and loop-free externals false again) and usable. A
    KeyboardInterrupt with `interrupted` None came from elsewhere (grounding, which clingo
    cannot interrupt) and leaves the planner in an unknown state. `timeout` bounds the
    planner's whole life from construction; each operation may also take its own.
    """

    # ---- the operations

    def search(self, max_horizon: int = 50, *, models: int = 1,
               timeout: float | None = None) -> Result:
        """A shortest plan of length `min_horizon..max_horizon`; up to `models` different
        plans of that length. The statuses and reasons are those of `solve_program`.

        The search starts at the current horizon (0 at first; the next one once the current
        is decided): the planner never goes back, so after `solve_at` or `advance` skipped
        horizons the plan is the shortest from there on, and a second call resumes the
        first (NO_PLAN_WITHIN_HORIZON at `n`: from `n+1`; a plan at `t`: from `t+1`)."""
        validate_max_horizon(max_horizon)
        validate_models(models)
        self.interrupted = None
        deadline, limit = self._deadline(timeout)
        settled = self._settled(models, limit)
        if settled is not None:
            return settled
        if self.idle_end:
            self._idle_only("search", models)
            return self._search_idle(max_horizon, deadline, limit)
        first = 0
        if self.active is not None:
            decided = self.active in self._refuted or self.active in self._found
            first = self.active + 1 if decided else self.active
        if first > max_horizon:
            raise SolveError(f"max_horizon {max_horizon} is behind the planner's next "
                             f"horizon {first}")
        static = self.static
        for t in range(first, min(max_horizon, MAX_HORIZON) + 1):
            stopped = self._reach(t, self._move_to, deadline, limit, models)
            if stopped is not None:
                return stopped
            if not (t >= self.min_horizon or (t == 0 and static is not None)):
                continue

            outcome = self._solve_query(t, models, deadline)
            if outcome.result == "SAT":
                if t < self.min_horizon:  # static goal true in s0 (solved only for that test)
                    continue
                return self._found_plans(t, outcome, models)
            if outcome.result == "UNKNOWN":
                return self._unknown(models, limit, t, outcome)
            self._refuted.add(t)

            # ---- termination tests: is there any (loop-free) execution of length t?
            tested = self._termination_test(t, deadline, limit, models)
            if isinstance(tested, Result):
                return tested
            if not tested:
                continue
            # probe UNSAT: every plan could be shortened to one of length < t. Horizons below
            # min_horizon that were skipped cannot be refuted now: with steps 1..t ground,
            # every step must hold an action, so a plan of length k < t that ends in a dead
            # end would be missed. Without them the proof is incomplete.
            if all(k in self._refuted for k in range(t)):
                return self._prove_no_execution(t, t - 1, models)
            # A plan shorter than t exists (or may: a resumed search skipped horizons); the
            # longer ones all contain loops.
            self._loop_test = False
            if min(k for k in range(t) if k not in self._refuted) < self.min_horizon:
                why = f"plans exist only below min_horizon {self.min_horizon} or with loops"
            else:
                why = f"a plan without loops would be shorter than {t}"
            self._loop_note = f"; every execution of length {t} or more revisits a state ({why})"

        low = max(self.min_horizon, first)
        return self._finish(Status.NO_PLAN_WITHIN_HORIZON,
                            f"no plan of length {low}..{max_horizon}" + self._loop_note, models)

    def _idle_only(self, operation: str, models: int = 1) -> None:
        """Refuse what an `idle_end` planner cannot do: a query(t) model may hold any actions
        after its plan's end, so plans of one length cannot be enumerated (`models` > 1) or
        asked for at exactly `t` steps; and its search runs once."""
        if not self.idle_end:
            return
        if operation != "search":
            raise SolveError(f"{operation} is not available with idle_end (plans of at most "
                             "t steps): use a planner without it")
        if models != 1:
            raise SolveError("idle_end finds one plan: models must be 1")
        if self.active is not None:
            raise SolveError("an idle_end planner searches once: start a new planner")

    def _query_behind(self, t: int, deadline: float | None) -> None:
        """Make query(t) askable for a horizon behind the steps already ground (idle_end:
        the steps after t are then idle or any actions, which belong to no plan)."""
        if self.active is None or t >= self.active:
            self._move_to(t, deadline)
        elif t not in self.session.grounded_checks:
            try:
                self._ground([("check", [t])], deadline)
            except GroundingTimeout:
                self._stuck = f"grounding horizon {t}"
                raise
            self._live.add(t)

    def _reach(self, t: int, ground: Callable[[int, float | None], None],
               deadline: float | None, limit: float | None, models: int) -> Result | None:
        """Ground what horizon `t` needs (`ground`: `_move_to` or `_query_behind`) and check
        its query: the TIMEOUT to return if the deadline passed before or during that, else
        None."""
        if self.abandoned():
            return self._stopped(models, t)
        if t > 0 and self._expired(deadline):
            return self._timed_out(models, limit, t, "grounding")
        try:
            ground(t, deadline)
        except GroundingTimeout:
            return self._stuck_result(models, limit)
        if t > 0 and self._expired(deadline):
            return self._timed_out(models, limit, t, "grounding")
        self._require_query(t)
        return None

    def _search_idle(self, max_horizon: int, deadline: float | None,
                     limit: float | None) -> Result:
        """`search` with idle_end: query(t) UNSAT proves that no plan has at most t steps,
        and a model at t holds a plan of some length k <= t. From `min_horizon` the horizon
        grows by `IDLE_SKIP` (by more far above `min_horizon` once refuting is hard:
        `IDLE_GROWTH`, `IDLE_HARD`) until a plan is found; then query(k - 1) is asked until
        it is refuted, which proves the last plan shortest. `min_horizon` is a lower bound
        the caller vouches for (no plan is shorter; `pddl.solve_pddl` passes LM-cut's): a
        plan of that length is not asked to be beaten. The termination test
        (`_termination_test`) needs no skipped horizon refuted, since query(t) refutes all
        of them."""
        models = 1
        low = self.min_horizon - 1  # every plan is longer than low (the caller's bound)
        t = min(self.min_horizon, max_horizon)
        best: tuple[int, SolveOutcome] | None = None
        best_length = 0
        if self.static is not None:
            t = 0  # the static-goal test reads horizon 0
        while True:
            low, t = self._vouched(low, t, max_horizon)
            if best is not None and best_length - 1 <= low:
                return self._found_plans(best[0], best[1], models)
            stopped = self._reach(t, self._query_behind, deadline, limit, models)
            if stopped is not None:
                return self._with_best(stopped, best, low)
            outcome = self._solve_query(t, models, deadline)
            if outcome.given_up and not self.abandoned():
                continue  # the caller's bound refuted t meanwhile: on from it (`_vouched`)
            if outcome.result == "UNKNOWN":
                return self._with_best(self._unknown(models, limit, t, outcome), best, low)
            if outcome.result == "SAT":
                self._found.add(t)
                length = len(decode_plan(outcome.models[0], t, idle_end=True))
                best, best_length = (t, outcome), length
                if length - 1 <= low:
                    return self._found_plans(t, outcome, models)
                t = length - 1
                continue
            self._refuted.add(t)
            low = max(low, t)
            if best is not None:
                return self._found_plans(best[0], best[1], models)
            # query(t) refutes every horizon up to t, so one successful test at any t ends the
            # search: testing only where t has doubled since the last test (the first time,
            # since min_horizon) costs little on solvable tasks (where every test fails, and
            # most end before a test, so the loop(t) rules are never ground) and proves at
            # most twice as late
            tested = self._termination_test(
                t, deadline, limit, models,
                skip=t < 2 * max(self._tested_at, self.min_horizon))
            if isinstance(tested, Result):
                return tested
            if tested:
                return self._prove_no_execution(t, t, models)
            if t >= max_horizon:
                return self._finish(Status.NO_PLAN_WITHIN_HORIZON,
                                    f"no plan of length 0..{max_horizon}" + self._loop_note,
                                    models)
            skip = IDLE_SKIP if outcome.conflicts <= IDLE_HARD else \
                max(IDLE_SKIP, (t - self.min_horizon) // IDLE_GROWTH)
            t = min(max(t + skip, self.min_horizon), max_horizon)

    def _vouched(self, low: int, t: int, max_horizon: int) -> tuple[int, int]:
        """`low` and the next horizon `t` raised to the caller's `lower_bound` as it stands
        now (no plan is shorter than it): every plan is longer than `low`."""
        if self.lower_bound is None or (self.static is not None and t == 0):
            return low, t
        vouched = self.lower_bound() - 1
        if vouched <= low:
            return low, t
        return vouched, min(max(t, vouched + 1), max_horizon)

    def _with_best(self, stopped: Result, best: tuple[int, SolveOutcome] | None,
                   low: int) -> Result:
        """A search stopped (TIMEOUT) after it had found a plan: the result carries the
        shortest plan found, not proven shortest (no plan has `low` steps or fewer)."""
        if best is None or stopped.status is not Status.TIMEOUT:
            return stopped
        plan = decode_plan(best[1].models[0], best[0], idle_end=True)
        reason = (f"{stopped.reason}; the plan below has {len(plan)} steps and is not proven "
                  f"shortest (no plan has {low} steps or fewer)")
        return self._finish(Status.TIMEOUT, reason, 1, len(plan), [plan])

    def _termination_test(self, t: int, deadline: float | None, limit: float | None,
                          models: int, skip: bool = False) -> Result | bool:
        """The termination tests after horizon `t` is refuted (`t` the last step ground; the
        module docstring): is there any (loop-free) execution of length t? The Result to
        return (TIMEOUT while testing, UNSOLVABLE by the static goal), True when there is
        none, False when the test did not run (off, over its time budget, or `skip`) or found
        one."""
        static = self.static
        if not (self._loop_test or (t == 0 and static is not None)):
            return False
        if t > 0 and (skip or not self._within_loop_budget() or self._loops_too_big(t)):
            self.loop_skipped += 1
            return False
        self._tested_at = t
        try:
            probe = self._probe(t, deadline)
        except GroundingTimeout:
            return self._stuck_result(models, limit)
        if probe.result == "UNKNOWN":
            if probe.timed_out:
                return self._timed_out(models, limit, t, "testing for termination "
                                                         "(loop-free executions)")
            return False
        if probe.result == "SAT":
            if t == 0 and static is not None and \
                    not any(s.name == "goal" for s in probe.models[0]):
                names = ", ".join(static) if static else "none"
                return self._prove(models, "the goal is false in s0 and mentions only "
                                   f"fluents that no action can change ({names})",
                                   static_goal=True)
            return False
        return self._loop_test

    def _prove_no_execution(self, t: int, refuted: int, models: int) -> Result:
        """UNSOLVABLE: no (loop-free) execution of length `t`, and no plan of length
        0..`refuted`."""
        kind = "loop-free execution" if self.has_loopfree else "execution"
        what = ("the initial state violates the program's constraints" if t == 0 else
                f"no {kind} of length {t} exists, so every longer plan would revisit a state "
                f"and could be shortened, and no plan of length 0..{refuted} exists")
        return self._prove(models, what, loopfree_horizon=t)

    def solve_at(self, horizon: int, *, models: int = 1, timeout: float | None = None
                 ) -> Result:
        """Plans of exactly `horizon` steps (not behind the current horizon), grounding only
        what is missing; no termination tests (UNSOLVABLE only if already proven)."""
        if not is_count(horizon):
            raise SolveError(f"the horizon must be a non-negative integer, not {horizon!r}")
        if horizon > MAX_HORIZON:
            raise SolveError(f"horizon {horizon} is beyond clingo's integers "
                             f"(at most {MAX_HORIZON})")
        validate_models(models)
        self._idle_only("solve_at")
        self.interrupted = None
        deadline, limit = self._deadline(timeout)
        settled = self._settled(models, limit)
        if settled is not None:
            return settled
        if self._expired(deadline):
            return self._timed_out(models, limit, horizon, "grounding")
        try:
            self._move_to(horizon, deadline)
        except GroundingTimeout:
            return self._stuck_result(models, limit)
        self._require_query(horizon)
        self.plans = []
        self._unblocked = []
        outcome = self._solve_query(horizon, models, deadline)
        if outcome.result == "SAT":
            return self._found_plans(horizon, outcome, models)
        if outcome.result == "UNKNOWN":
            return self._unknown(models, limit, horizon, outcome)
        if horizon not in self._found:  # else only the plans blocked by next_plan are left
            self._refuted.add(horizon)
        return self._finish(Status.NO_PLAN_WITHIN_HORIZON, f"no plan of length {horizon}",
                            models)

    def step(self, *, models: int = 1, timeout: float | None = None) -> Result:
        """One more horizon: ground step(t+1) and check(t+1), move the query, solve."""
        t = 0 if self.active is None else self.active + 1
        return self.solve_at(t, models=models, timeout=timeout)

    def next_plan(self, *, models: int = 1, timeout: float | None = None) -> Result:
        """More plans of the current horizon: block those found there and solve again;
        NO_PLAN_WITHIN_HORIZON when there are no more."""
        validate_models(models)
        self._idle_only("next_plan")
        self.interrupted = None
        if self.active is None:
            raise SolveError("no horizon solved yet for this query")
        deadline, limit = self._deadline(timeout)
        if self._stuck is not None:
            return self._stuck_result(models, limit)
        t = self.active
        self.block_plans()
        outcome = self._solve_query(t, models, deadline)
        if outcome.result == "SAT":
            return self._found_plans(t, outcome, models)
        if outcome.result == "UNKNOWN":
            return self._unknown(models, limit, t, outcome)
        return self._finish(Status.NO_PLAN_WITHIN_HORIZON,
                            f"no more plans of length {t} ({len(self.plans)} shown)", models)
