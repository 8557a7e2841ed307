"""The incremental solver: clingo multi-shot over the parts `base`, `step(t)`, `check(t)`.

`solve_program` grounds `base` and `check(0)`, then for `t = 1, 2, ...` grounds `step(t)` and
`check(t)`, releases `query(t-1)`, assigns `query(t)` true and solves. The first horizon with
an answer set gives a shortest plan (docs/asp.md: a model of `base ∪ step(1..n) ∪ check(n)`
with `query(n)` true is exactly a plan of length `n`). With `min_horizon = m` the horizons
below `m` are ground but not solved. clingo stays behind this module: callers get a
`Result` of plain values.

UNSOLVABLE is reported only when proven, by one of three tests:

* Relaxed reachability (compiled programs). The compiler's base part derives
  `goal_reachable` when the goal holds in the delete relaxation, an over-approximation of
  every reachable state. If the program has rules for it and grounding base derives nothing,
  the goal holds in no reachable state. Decided before any solve call.
* Loop-freedom (the termination test of SAT planning). After horizon `n` has no plan, solve
  once more with `query(n)` false and the external `loopfree` true: is there an execution of
  length `n` whose states `0..n` are pairwise different? If not, every longer execution
  revisits a state, so every plan can be shortened, by cutting out a loop, to a loop-free
  plan of length `< n`; no plan of length `0..n` exists, so there is no plan at all. It runs
  after every refuted horizon: one more solve call on the program already ground (its cost
  is in `Stats.extra["loopfree_seconds"]`. Measured: at most 15 ms on the shipped examples,
  though up to three quarters of their tiny solve time; 3-34 % of the solve time on IPC
  blocks/gripper/logistics/miconic instances, the smaller share the harder the instance). A
  program without `#external loopfree.` gets a weaker sound test: no execution of length
  `n` at all. With `min_horizon > 0` the argument needs the skipped horizons refuted too:
  they are solved when the test fires; if one has a plan, the search goes on without it.
* Static goal (needs `theory` and `goal`). If the goal mentions no fluent an action can
  change (no effect axiom on it, or a successor state axiom that is the bare frame axiom;
  shared fluents count as changeable) and it is false in `s0`, no plan exists. "False in
  `s0`" is read from the answer set at horizon 0 (`query(0)` unsatisfiable, `goal(0)`
  absent from a model without the query), by the same semantics as the planner.

Otherwise, at `max_horizon`: NO_PLAN_WITHIN_HORIZON. `timeout` bounds the wall time of the
whole call: every solve runs asynchronously and is cancelled at the deadline, and the
deadline is checked before and after each grounding step (one grounding step cannot be
interrupted) -> TIMEOUT.
"""

from __future__ import annotations

import re
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import clingo
from clingo import Function, Number

from .ast import (
    And,
    App,
    Arith,
    Atom,
    BoolConst,
    Compare,
    Formula,
    Iff,
    Implies,
    Member,
    Not,
    Or,
    Quant,
    SetLit,
    SSAxiom,
    SymbolKind,
    Term,
    Var,
)
from .decode import PLAN_ATOMS, decode_plan
from .errors import SolveError
from .program import Program
from .result import Result, Stats, Status, StepStats
from .theory import Theory

__all__ = [
    "SolveOutcome",
    "Session",
    "changeable_fluents",
    "goal_formula",
    "solve",
    "solve_program",
    "static_goal_fluents",
]

# Added to the `step` part: project enumerated models on the actions, so `models=N` gives N
# different plans even when a caller's rules add choices of their own. (A `#project
# occurs/2.` in `base` would be evaluated before any occurs/2 atom exists in multi-shot
# grounding and project on nothing.)
_PROJECT = "#project occurs/2."
_POLL = 0.1  # seconds between checks of the deadline and of Ctrl-C while clingo solves


# --------------------------------------------------------------------------- clingo session


@dataclass
class SolveOutcome:
    """One solve call: "SAT", "UNSAT" or "UNKNOWN", the copied models, seconds, and whether
    the deadline cut it short."""

    result: str
    models: list[list[clingo.Symbol]] = field(default_factory=list)
    seconds: float = 0.0
    timed_out: bool = False


class Session:
    """A clingo `Control` holding one program, with errors turned into `SolveError`.

    Internal to the solver and the query module; nothing clingo-typed leaves them.
    """

    def __init__(self, program: Program, clingo_args: Sequence[str] = (),
                 extra_step: str = _PROJECT) -> None:
        self.messages: deque[str] = deque(maxlen=50)  # the latest clingo messages
        try:
            self.ctl = clingo.Control(list(clingo_args), logger=self._log,
                                      message_limit=1_000_000)
        except RuntimeError as error:
            raise SolveError(f"clingo rejected the arguments {list(clingo_args)}: "
                             f"{_first_line(error)}") from None
        self._add("base", [], program.part_text("base"))
        self._add("step", ["t"], program.part_text("step") + "\n" + extra_step)
        self._add("check", ["t"], program.part_text("check"))
        self.grounded_steps = 0
        self.grounded_checks: set[int] = set()

    def _log(self, code: clingo.MessageCode, message: str) -> None:
        self.messages.append(message.strip())

    def _add(self, part: str, params: list[str], text: str) -> None:
        try:
            self.ctl.add(part, params, text)
        except RuntimeError:
            raise SolveError(f"the {part} part of the program is not valid clingo input:\n"
                             + self._recent()) from None

    def _recent(self) -> str:
        return "\n".join(list(self.messages)[-10:]) or "(clingo gave no message)"

    def ground(self, parts: Sequence[tuple[str, Sequence[int]]]) -> float:
        start = time.perf_counter()
        try:
            self.ctl.ground([(name, [Number(a) for a in args]) for name, args in parts])
        except RuntimeError:
            raise SolveError("grounding failed:\n" + self._recent()) from None
        for name, args in parts:
            if name == "step":
                self.grounded_steps = max(self.grounded_steps, args[0])
            elif name == "check":
                self.grounded_checks.add(args[0])
        return time.perf_counter() - start

    def is_external(self, symbol: clingo.Symbol) -> bool:
        atom = self.ctl.symbolic_atoms[symbol]
        return atom is not None and atom.is_external

    def assign(self, symbol: clingo.Symbol, value: bool) -> None:
        self.ctl.assign_external(symbol, value)

    def release(self, symbol: clingo.Symbol) -> None:
        self.ctl.release_external(symbol)

    def solve(self, *, models: int = 1, keep: Iterable[str] = PLAN_ATOMS,
              deadline: float | None = None, project: bool = False,
              assumptions: Sequence[tuple[clingo.Symbol, bool]] = ()) -> SolveOutcome:
        """Solve once; copy the atoms named in `keep` out of each model (at most `models`,
        0 for all). The deadline (a `time.perf_counter()` value) cancels the search."""
        keep = frozenset(keep)
        config = self.ctl.configuration.solve
        config.models = str(models)
        config.project = "project" if project else "no"
        copied: list[list[clingo.Symbol]] = []

        def on_model(model: clingo.Model) -> None:
            if keep:
                copied.append([s for s in model.symbols(atoms=True) if s.name in keep])
            else:
                copied.append([])

        start = time.perf_counter()
        timed_out = False
        try:
            with self.ctl.solve(on_model=on_model, async_=True,
                                assumptions=list(assumptions)) as handle:
                try:
                    # Short waits, so Python sees Ctrl-C between them.
                    while True:
                        if deadline is None:
                            if handle.wait(_POLL):
                                break
                            continue
                        remaining = deadline - time.perf_counter()
                        if remaining <= 0 or handle.wait(min(_POLL, remaining)):
                            break
                    if not handle.wait(0):
                        handle.cancel()
                        timed_out = True
                except KeyboardInterrupt:
                    handle.cancel()
                    raise
                result = handle.get()
        except RuntimeError:
            raise SolveError("solving failed:\n" + self._recent()) from None
        seconds = time.perf_counter() - start
        if result.satisfiable:
            status = "SAT"
        elif result.unsatisfiable:
            status = "UNSAT"
        else:
            status = "UNKNOWN"
        if status == "UNSAT" and result.interrupted:  # pragma: no cover - defensive
            status = "UNKNOWN"
        return SolveOutcome(status, copied, seconds, timed_out and status != "UNSAT")

    def size(self) -> tuple[int, int]:
        """Ground rules and atoms of the program so far (clingo's problem.lp statistics)."""
        try:
            lp = self.ctl.statistics["problem"]["lp"]
            return int(lp["rules"]), int(lp["atoms"])
        except (KeyError, TypeError, RuntimeError):
            return 0, 0


def _first_line(error: BaseException) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def query_atom(t: int) -> clingo.Symbol:
    return Function("query", [Number(t)])


LOOPFREE = Function("loopfree")


# --------------------------------------------------------------------------- static goals


def goal_formula(theory: Theory, goal: Formula | None = None) -> Formula:
    """The goal a program compiled from `theory` plans for: `goal`, else the conjunction of
    the theory's goals (none: `true`)."""
    if goal is not None:
        return goal
    parts = tuple(g.formula for g in theory.goals)
    if not parts:
        return BoolConst(True)
    return parts[0] if len(parts) == 1 else And(parts)


def _same_term(a: Term, b: Term) -> bool:
    if isinstance(a, Var) and isinstance(b, Var):
        return a.name == b.name
    if isinstance(a, App) and isinstance(b, App):
        return (a.name == b.name and len(a.args) == len(b.args)
                and all(_same_term(x, y) for x, y in zip(a.args, b.args, strict=True)))
    return a == b


def _is_frame_axiom(axiom: SSAxiom) -> bool:
    """`f(X, do(A, S)) <-> f(X, S)` or `f(X, do(A, S)) = Y <-> f(X, S) = Y`, nothing else."""
    head = axiom.fluent
    body = axiom.body

    def same_fluent(term: Term) -> bool:
        return isinstance(term, App) and _same_term(term, head) and (
            term.sit is None or (isinstance(term.sit, Var) and term.sit.name == axiom.sit.name))

    if axiom.value is None:
        return isinstance(body, Atom) and same_fluent(body.term)
    if not isinstance(body, Compare) or body.op != "=":
        return False
    value = axiom.value
    return ((same_fluent(body.left) and _same_term(body.right, value))
            or (same_fluent(body.right) and _same_term(body.left, value)))


def changeable_fluents(theory: Theory) -> frozenset[str]:
    """Fluents some action may change (conservatively): any fluent with an effect axiom on
    it, with a successor state axiom other than the bare frame axiom, or shared."""
    names: set[str] = set()
    for axiom in theory.effects:
        for effect in axiom.effects:
            names.add(effect.fluent.name)
    for ssa in theory.ssas:
        if not _is_frame_axiom(ssa):
            names.add(ssa.fluent.name)
    for sig in theory.fluents:
        if sig.shared:
            names.add(sig.name)
    return frozenset(names)


def _term_apps(term: Term) -> Iterable[App]:
    if isinstance(term, App):
        yield term
        for arg in term.args:
            yield from _term_apps(arg)
    elif isinstance(term, Arith):
        yield from _term_apps(term.left)
        yield from _term_apps(term.right)


def _formula_apps(phi: Formula) -> Iterable[App]:
    if isinstance(phi, Atom):
        yield from _term_apps(phi.term)
    elif isinstance(phi, Compare):
        yield from _term_apps(phi.left)
        yield from _term_apps(phi.right)
    elif isinstance(phi, Member):
        yield from _term_apps(phi.term)
        if isinstance(phi.collection, SetLit):
            for item in phi.collection.items:
                yield from _term_apps(item)
    elif isinstance(phi, Not):
        yield from _formula_apps(phi.body)
    elif isinstance(phi, And | Or):
        for part in phi.parts:
            yield from _formula_apps(part)
    elif isinstance(phi, Implies | Iff):
        yield from _formula_apps(phi.left)
        yield from _formula_apps(phi.right)
    elif isinstance(phi, Quant):
        yield from _formula_apps(phi.body)


def static_goal_fluents(theory: Theory, goal: Formula) -> tuple[str, ...] | None:
    """The fluents `goal` mentions, if no action can change any of them; else None."""
    changeable = changeable_fluents(theory)
    symbols = theory.symbol_map
    fluent_kinds = (SymbolKind.FLUENT, SymbolKind.FUNCTIONAL)
    mentioned: set[str] = set()
    for app in _formula_apps(goal):
        sig = symbols.get(app.name)
        is_fluent = app.kind in fluent_kinds or (sig is not None and sig.kind in fluent_kinds)
        if not is_fluent:
            continue
        if app.name in changeable or sig is None:
            return None
        mentioned.add(app.name)
    return tuple(sorted(mentioned))


# --------------------------------------------------------------------------- the horizon loop


@dataclass
class _Run:
    session: Session
    start: float
    deadline: float | None
    timeout: float | None
    on_step: Callable[[StepStats], None] | None
    steps: list[StepStats] = field(default_factory=list)
    ground_seconds: float = 0.0
    solve_seconds: float = 0.0
    pending_ground: float = 0.0
    loop_checks: int = 0
    loop_seconds: float = 0.0
    last_horizon: int | None = None

    def expired(self) -> bool:
        return self.deadline is not None and time.perf_counter() >= self.deadline

    def ground(self, parts: Sequence[tuple[str, Sequence[int]]]) -> None:
        seconds = self.session.ground(parts)
        self.ground_seconds += seconds
        self.pending_ground += seconds

    def record(self, horizon: int, solve_seconds: float, result: str) -> None:
        step = StepStats(horizon, self.pending_ground, solve_seconds, result)
        self.pending_ground = 0.0
        self.steps.append(step)
        self.last_horizon = horizon
        if self.on_step is not None:
            self.on_step(step)

    def stats(self, horizon: int | None, extra: dict[str, Any]) -> Stats:
        rules, atoms = self.session.size()
        data = {
            "loopfree_checks": self.loop_checks,
            "loopfree_seconds": round(self.loop_seconds, 6),
        }
        data.update(extra)
        return Stats(
            horizon=horizon if horizon is not None else self.last_horizon,
            ground_rules=rules,
            atoms=atoms,
            ground_seconds=self.ground_seconds,
            solve_seconds=self.solve_seconds,
            total_seconds=time.perf_counter() - self.start,
            steps=tuple(self.steps),
            extra=tuple(data.items()),
        )


_GOAL_REACHABLE_RULE = re.compile(r"^\s*goal_reachable\s*(?::-|\.)", re.MULTILINE)
GOAL_REACHABLE = Function("goal_reachable")


def _relaxed_unreachable(program: Program, session: Session) -> bool:
    """Whether the program's relaxed-reachability rules (docs/asp.md: `goal_reachable` in
    base) exist and cannot derive `goal_reachable`. They over-approximate every reachable
    state, so the goal then holds in none."""
    if not _GOAL_REACHABLE_RULE.search(program.part_text("base")):
        return False
    return session.ctl.symbolic_atoms[GOAL_REACHABLE] is None


def _validate(max_horizon: int, min_horizon: int, timeout: float | None, models: int) -> None:
    if not isinstance(max_horizon, int) or max_horizon < 0:
        raise SolveError(f"max_horizon must be a non-negative integer, not {max_horizon!r}")
    if not isinstance(min_horizon, int) or min_horizon < 0:
        raise SolveError(f"min_horizon must be a non-negative integer, not {min_horizon!r}")
    if min_horizon > max_horizon:
        raise SolveError(f"min_horizon {min_horizon} is larger than max_horizon {max_horizon}")
    if timeout is not None and not timeout > 0:
        raise SolveError(f"timeout must be a positive number of seconds, not {timeout!r}")
    if not isinstance(models, int) or models < 1:
        raise SolveError(f"models must be a positive integer, not {models!r}")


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
) -> Result:
    """A shortest plan of `program` of length in `min_horizon..max_horizon`.

    `theory` (the theory the program was compiled from) and `goal` (the checked formula the
    program was compiled with: `goal_formula(theory, ...)`) enable the static-goal test; it
    is skipped unless both are given, since the wrong goal would make it unsound. `models=N`
    asks for up to N different plans of the shortest length. `on_step` is called with each
    solved horizon's statistics. `clingo_args` go to `clingo.Control` (for example
    `["--heuristic=Domain"]`, `["--configuration=trendy"]`). `loop_check=False` turns the
    loop-free test off (then UNSOLVABLE comes only from the static-goal test).
    """
    _validate(max_horizon, min_horizon, timeout, models)
    start = time.perf_counter()
    deadline = start + timeout if timeout is not None else None
    session = Session(program, clingo_args)
    run = _Run(session, start, deadline, timeout, on_step)
    run.ground([("base", []), ("check", [0])])
    has_loopfree = session.is_external(LOOPFREE)

    static: tuple[str, ...] | None = None
    if theory is not None and goal is not None:
        static = static_goal_fluents(theory, goal)

    def finish(status: Status, reason: str, horizon: int | None = None,
               plans: Sequence[Sequence[str]] = (), **extra: Any) -> Result:
        stats = run.stats(horizon, {"loopfree_external": has_loopfree,
                                    "models_requested": models, **extra})
        return Result(status, horizon, tuple(tuple(p) for p in plans), stats, reason)

    def timeout_result(t: int, doing: str) -> Result:
        return finish(Status.TIMEOUT, f"time-out after {timeout:g} s at horizon {t} "
                                      f"while {doing}")

    if _relaxed_unreachable(program, session):
        return finish(Status.UNSOLVABLE,
                      "the goal is unreachable even in the delete relaxation (fluents, once "
                      "made true, false or given a value, keep it): goal_reachable is false",
                      relaxed_unreachable=True)
    refuted: set[int] = set()  # horizons proven to have no plan
    loop_test = loop_check
    loop_note = ""

    for t in range(0, max_horizon + 1):
        if t > 0:
            if run.expired():
                return timeout_result(t, "grounding")
            run.ground([("step", [t]), ("check", [t])])
            if t - 1 in refuted:
                session.release(query_atom(t - 1))
            if run.expired():
                return timeout_result(t, "grounding")
        if not session.is_external(query_atom(t)):
            raise SolveError(f"the program does not declare `#external query({t}).` in its "
                             "check part (docs/asp.md), so it cannot ask for the goal")
        solve_now = t >= min_horizon or (t == 0 and static is not None)
        if not solve_now:
            continue

        session.assign(query_atom(t), True)
        outcome = session.solve(models=models, deadline=deadline, project=models > 1)
        session.assign(query_atom(t), False)
        run.solve_seconds += outcome.seconds
        run.record(t, outcome.seconds, outcome.result)

        if outcome.result == "SAT":
            if t < min_horizon:  # static goal true in s0 (solved only for that test)
                continue
            plans = [decode_plan(m, t) for m in outcome.models]
            reason = ""
            if outcome.timed_out and models > 1:
                reason = f"time-out after {len(plans)} of {models} plans"
            return finish(Status.PLAN_FOUND, reason, t, plans)
        if outcome.result == "UNKNOWN":
            if outcome.timed_out:
                return timeout_result(t, "solving")
            return finish(Status.TIMEOUT, f"clingo stopped without an answer at horizon {t} "
                                          "(a search limit in clingo_args?)")
        refuted.add(t)

        # ---- termination tests: is there any (loop-free) execution of length t?
        if not (loop_test or (t == 0 and static is not None)):
            continue
        if has_loopfree:
            session.assign(LOOPFREE, True)
        keep = {"goal"} if t == 0 else set()
        probe = session.solve(models=1, keep=keep, deadline=deadline)
        if has_loopfree:
            session.assign(LOOPFREE, False)
        run.solve_seconds += probe.seconds
        run.loop_checks += 1
        run.loop_seconds += probe.seconds
        if probe.result == "UNKNOWN":
            if probe.timed_out:
                return timeout_result(t, "testing for termination (loop-free executions)")
            continue
        if probe.result == "SAT":
            if t == 0 and static is not None:
                goal_true = any(s.name == "goal" for s in probe.models[0])
                if not goal_true:
                    names = ", ".join(static) if static else "none"
                    return finish(Status.UNSOLVABLE,
                                  "the goal is false in s0 and mentions only fluents that no "
                                  f"action can change ({names})", static_goal=True)
            if t < min_horizon and t in refuted:
                session.release(query_atom(t))
            continue
        if not loop_test:
            continue
        # probe UNSAT: every plan could be shortened to one of length < t.
        missing = [k for k in range(t) if k not in refuted]
        for k in missing:
            session.assign(query_atom(k), True)
            lower = session.solve(models=1, deadline=deadline)
            session.assign(query_atom(k), False)
            run.solve_seconds += lower.seconds
            if lower.result == "UNKNOWN":
                if lower.timed_out:
                    return timeout_result(t, f"refuting horizon {k} below min_horizon")
                break
            if lower.result == "SAT":
                break
            refuted.add(k)
        if all(k in refuted for k in range(t)):
            kind = "loop-free execution" if has_loopfree else "execution"
            what = ("the initial state violates the program's constraints" if t == 0 else
                    f"no {kind} of length {t} exists, so every longer plan would revisit "
                    f"a state and could be shortened, and no plan of length 0..{t - 1} exists")
            return finish(Status.UNSOLVABLE, what, loopfree_horizon=t)
        # A plan shorter than min_horizon exists; longer ones all contain loops.
        loop_test = False
        loop_note = (f"; every execution of length {t} or more revisits a state (plans exist "
                     f"only below min_horizon {min_horizon} or with loops)")

    low = min_horizon
    return finish(Status.NO_PLAN_WITHIN_HORIZON,
                  f"no plan of length {low}..{max_horizon}" + loop_note)


# --------------------------------------------------------------------------- theories


def solve(theory: Theory, goal: Formula | str | None = None, **options: Any) -> Result:
    """A shortest plan for `goal` (a formula, `.sc` text, or None for the theory's goals).

    Options are those of `solve_program` (max_horizon, min_horizon, timeout, models, on_step,
    clingo_args, loop_check).
    """
    from .compile import compile_theory

    formula = parse_goal(theory, goal) if isinstance(goal, str) else goal
    program = compile_theory(theory, formula)
    return solve_program(program, theory, goal=goal_formula(theory, formula), **options)


def parse_goal(theory: Theory, text: str) -> Formula:
    """Parse and check goal text (`?-` and a final `.` allowed)."""
    from .check import check_formula
    from .parse import parse_formula

    body = text.strip()
    if body.startswith("?-"):
        body = " " * (len(text) - len(text.lstrip()) + 2) + body[2:]  # keep the columns
    return check_formula(theory, parse_formula(body), where="goal", text=text)
