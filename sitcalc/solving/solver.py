"""The incremental solver: clingo multi-shot over the parts `base`, `step(t)`, `check(t)` (and
`loop(t)`, for the termination test).

`solve_program` grounds `base` and `check(0)`, then for `t = 1, 2, ...` grounds `step(t)` and
`check(t)`, releases `query(t-1)`, assigns `query(t)` true and solves. The first horizon with
an answer set gives a shortest plan (docs/asp.md: a model of `base ∪ step(1..n) ∪ check(n)`
with `query(n)` true is exactly a plan of length `n`). With `min_horizon = m` the horizons
below `m` are ground but not solved. The loop is `IncrementalPlanner.search`; the planner
object keeps the control for more (the REPL's `:step` and `:next`: `step`, `solve_at`,
`next_plan`), and `solve_program` is one search on a fresh planner. clingo stays behind this
module: callers get a `Result` of plain values.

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
(or on Ctrl-C) -> TIMEOUT within about `_POLL` seconds. The abandoned grounding finishes in
the background; its planner refuses further work, the interpreter waits for it at exit, and
`cpmp` leaves with `os._exit` (`grounding_in_progress`).
"""

from __future__ import annotations

import atexit
import re
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import clingo
from clingo import Function, Number

from sitcalc.check.theory import Theory
from sitcalc.compile.program import Program
from sitcalc.errors import SolveError
from sitcalc.language.ast import (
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
from sitcalc.solving.decode import PLAN_ATOMS, decode_plan
from sitcalc.solving.result import Result, Stats, Status, StepStats

__all__ = [
    "IncrementalPlanner",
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
_POLL = 0.1  # seconds between checks of the deadline and of Ctrl-C while clingo works
_CHUNK = 1000  # steps ground in one ground call at most (between deadline checks)
_CLINGO_INT = 2**31 - 1  # clingo's integers (and so horizons) are 32-bit
MAX_HORIZON = _CLINGO_INT


class GroundingTimeout(SolveError):
    """The deadline passed while clingo was grounding (the session is abandoned)."""


# Grounding workers still running: clingo cannot cancel a grounding, so a timed-out or
# interrupted one finishes in its daemon thread. The interpreter must not exit under it
# (libclingo's static data is destroyed at exit while the worker still uses it: a crash),
# so at exit it waits for them; `cpmp` itself leaves with os._exit (`grounding_in_progress`).
_WORKERS: set[threading.Thread] = set()
_WORKERS_LOCK = threading.Lock()


def grounding_in_progress() -> bool:
    """Whether an abandoned grounding still runs in a worker thread."""
    with _WORKERS_LOCK:
        return any(worker.is_alive() for worker in _WORKERS)


@atexit.register
def _wait_for_grounding() -> None:  # pragma: no cover - runs at interpreter exit
    with _WORKERS_LOCK:
        workers = list(_WORKERS)
    for worker in workers:
        worker.join()


def _parts_text(parts: Sequence[tuple[str, Sequence[int]]]) -> str:
    names = [f"{name}({', '.join(map(str, args))})" if args else name for name, args in parts]
    if len(names) > 4:
        names = names[:2] + ["...", names[-1]]
    return ", ".join(names)


# --------------------------------------------------------------------------- clingo session


@dataclass
class SolveOutcome:
    """One solve call: "SAT", "UNSAT" or "UNKNOWN", the copied models, seconds, and whether
    the deadline cut it short."""

    result: str
    models: list[list[clingo.Symbol]] = field(default_factory=list)
    seconds: float = 0.0
    timed_out: bool = False
    conflicts: int = 0  # clasp's conflicts and decisions in this call (all threads)
    choices: int = 0


class Session:
    """A clingo `Control` holding one program, with errors turned into `SolveError`.

    Internal to the solver and the query module; nothing clingo-typed leaves them.
    """

    def __init__(self, program: Program, clingo_args: Sequence[str] = (),
                 extra_step: str = _PROJECT, lazy_loops: bool = False) -> None:
        self.messages: deque[str] = deque(maxlen=50)  # the latest clingo messages
        try:
            self.ctl = clingo.Control(list(clingo_args), logger=self._log,
                                      message_limit=1_000_000)
        except RuntimeError as error:
            raise SolveError(f"clingo rejected the arguments {list(clingo_args)}: "
                             f"{_first_line(error)}") from None
        # the solver threads clingo runs (`--parallel-mode=N[,mode]`; default 1)
        solve = cast(clingo.Configuration, self.ctl.configuration.solve)
        self.threads = int(str(solve.parallel_mode).split(",")[0])
        self._add("base", [], program.part_text("base"))
        # the loop(t) part: its own part, ground on demand, with `lazy_loops`; else part of
        # step(t), ground with every step (the same ground program as one written that way)
        loops = program.part_text("loop")
        self.has_loop_part = lazy_loops and bool(loops.strip())
        step = program.part_text("step") + "\n" + extra_step
        if not self.has_loop_part:
            step += "\n" + loops
        self._add("step", ["t"], step)
        self._add("check", ["t"], program.part_text("check"))
        if self.has_loop_part:
            self._add("loop", ["t"], loops)
        self.grounded_steps = 0
        self.grounded_loops = 0  # loop(1..grounded_loops) is ground
        self.grounded_checks: set[int] = set()
        self.abandoned = ""  # why the control was left to a grounding worker, if it was
        self.abandoned_after = 0.0  # seconds the abandoned grounding had run
        self._size = (0, 0)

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

    def ground(self, parts: Sequence[tuple[str, Sequence[int]]], *,
               deadline: float | None = None) -> float:
        """Ground `parts`; the seconds it took. clingo cannot cancel a grounding, so it runs
        in a worker thread (clingo releases the GIL) while this thread waits in short,
        interruptible waits: a Ctrl-C (KeyboardInterrupt) or the `deadline` (a
        `time.perf_counter()` value; `GroundingTimeout`) returns at once and abandons the
        session, whose control the worker keeps until its grounding ends. An abandoned
        session refuses every further operation (SolveError)."""
        self._usable()
        for name, args in parts:
            for value in args:
                if not -_CLINGO_INT <= value <= _CLINGO_INT:
                    raise SolveError(f"cannot ground {name}({value}): clingo's integers end "
                                     f"at {_CLINGO_INT}")
        start = time.perf_counter()
        numbered = [(name, [Number(a) for a in args]) for name, args in parts]
        failure: list[BaseException] = []
        done = threading.Event()
        ctl = self.ctl

        def work() -> None:
            try:
                ctl.ground(numbered)
            except BaseException as error:  # handed to the waiting thread
                failure.append(error)
            finally:
                done.set()
                with _WORKERS_LOCK:
                    _WORKERS.discard(worker)

        worker = threading.Thread(target=work, name="clingo-ground", daemon=True)
        with _WORKERS_LOCK:
            _WORKERS.add(worker)
        worker.start()
        try:
            while not done.wait(_POLL if deadline is None
                                else max(0.0, min(_POLL, deadline - time.perf_counter()))):
                if deadline is not None and time.perf_counter() >= deadline:
                    self.abandoned = "a grounding step ran out of time"
                    self.abandoned_after = time.perf_counter() - start
                    raise GroundingTimeout(f"grounding {_parts_text(parts)} did not finish "
                                           "before the deadline")
        except KeyboardInterrupt:
            if not done.is_set():
                self.abandoned = "a grounding step was interrupted"
            raise
        if failure:
            error = failure[0]
            if isinstance(error, RuntimeError):
                raise SolveError("grounding failed:\n" + self._recent()) from None
            if isinstance(error, MemoryError):
                raise SolveError(f"out of memory while grounding {_parts_text(parts)}") from None
            raise error
        for name, args in parts:
            if name == "step":
                self.grounded_steps = max(self.grounded_steps, args[0])
            elif name == "check":
                self.grounded_checks.add(args[0])
            elif name == "loop":
                self.grounded_loops = max(self.grounded_loops, args[0])
        return time.perf_counter() - start

    def _usable(self) -> None:
        if self.abandoned:
            raise SolveError(f"this clingo session cannot be used any more: {self.abandoned} "
                             "(clingo cannot cancel grounding); start a new one")

    def is_external(self, symbol: clingo.Symbol) -> bool:
        self._usable()
        atom = self.ctl.symbolic_atoms[symbol]
        return atom is not None and atom.is_external

    def assign(self, symbol: clingo.Symbol, value: bool) -> None:
        self._usable()
        self.ctl.assign_external(symbol, value)

    def release(self, symbol: clingo.Symbol) -> None:
        self._usable()
        self.ctl.release_external(symbol)

    def forbid(self, guard: clingo.Symbol, models: Iterable[Sequence[clingo.Symbol]]) -> None:
        """For each model (a list of atoms), the integrity constraint `:- guard, atom1, ...`,
        added through clingo's backend (no grounding). Atoms unknown to the program are
        left out; `guard` must be an atom of the program."""
        self._usable()
        atoms = self.ctl.symbolic_atoms
        head = atoms[guard]
        if head is None:
            raise SolveError(f"cannot forbid models under {guard}: it is not in the program")
        with self.ctl.backend() as backend:
            for model in models:
                literals = [head.literal]
                for symbol in model:
                    atom = atoms[symbol]
                    if atom is not None:
                        literals.append(atom.literal)
                backend.add_rule([], literals)

    def solve(self, *, models: int = 1, keep: Iterable[str] = PLAN_ATOMS,
              deadline: float | None = None, project: bool = False,
              assumptions: Sequence[tuple[clingo.Symbol, bool]] = ()) -> SolveOutcome:
        """Solve once; copy the atoms named in `keep` out of each model (at most `models`,
        0 for all). The deadline (a `time.perf_counter()` value) cancels the search."""
        self._usable()
        keep = frozenset(keep)
        config = cast(clingo.Configuration, self.ctl.configuration.solve)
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
        # Ctrl-C while clingo solves: in the main thread its SIGINT only sets a flag that the
        # wait loop reads, so the KeyboardInterrupt is raised once the solve is cancelled and
        # its handle closed. Raised anywhere inside (in ctl.solve, before the handle exists)
        # it would leave the control solving, and the caller's next call on it (releasing
        # the query) would fail with clingo's "Program updates not supported!".
        stop = _SigintFlag()
        try:
            with stop, self.ctl.solve(on_model=on_model, async_=True,
                                      assumptions=list(assumptions)) as handle:
                try:
                    # Short waits, so Python sees Ctrl-C between them.
                    while not stop.raised:
                        if deadline is None:
                            if handle.wait(_POLL):
                                break
                            continue
                        remaining = deadline - time.perf_counter()
                        if remaining <= 0 or handle.wait(min(_POLL, remaining)):
                            break
                    if not handle.wait(0):
                        handle.cancel()
                        timed_out = not stop.raised
                except KeyboardInterrupt:
                    handle.cancel()
                    raise
                result = handle.get()
        except RuntimeError:
            raise SolveError("solving failed:\n" + self._recent()) from None
        if stop.raised:
            raise KeyboardInterrupt
        seconds = time.perf_counter() - start
        if result.satisfiable:
            status = "SAT"
        elif result.unsatisfiable:
            status = "UNSAT"
        else:
            status = "UNKNOWN"
        if status == "UNSAT" and result.interrupted:  # pragma: no cover - defensive
            status = "UNKNOWN"
        conflicts, choices = self._effort()
        return SolveOutcome(status, copied, seconds, timed_out and status != "UNSAT",
                            conflicts, choices)

    def _effort(self) -> tuple[int, int]:
        """The conflicts and choices of the last solve call (clingo's solving statistics, a
        count of the search's work that, with one thread, does not vary from run to run)."""
        try:
            solvers = self.ctl.statistics["solving"]["solvers"]
            return int(solvers["conflicts"]), int(solvers["choices"])
        except (KeyError, TypeError, RuntimeError):
            return 0, 0

    def size(self) -> tuple[int, int]:
        """Ground rules and atoms of the program so far (clingo's problem.lp statistics; those
        of the last solve once the session is abandoned)."""
        if self.abandoned:
            return self._size
        try:
            lp = self.ctl.statistics["problem"]["lp"]
            self._size = int(lp["rules"]), int(lp["atoms"])
        except (KeyError, TypeError, RuntimeError):
            pass
        return self._size


class _SigintFlag:
    """While entered in the main thread with Python's default SIGINT handler: a Ctrl-C sets
    `raised` instead of raising KeyboardInterrupt at whatever bytecode runs. Elsewhere (a
    thread, a handler of the caller's own) it changes nothing."""

    def __init__(self) -> None:
        self.raised = False
        self._previous: Any = None

    def _handler(self, signum: int, frame: Any) -> None:
        self.raised = True

    def __enter__(self) -> _SigintFlag:
        if threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None


def _first_line(error: BaseException) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def query_atom(t: int) -> clingo.Symbol:
    return Function("query", [Number(t)])


LOOPFREE = Function("loopfree")
LOOP_BUDGET = 0.5  # the loop-free tests may cost at most half the queries' effort ...
LOOP_SLACK = 20_000  # ... plus this many conflicts and choices (small programs test always)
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
# The loop(t) rules ground lazily (idle_end) stop, and so do the termination tests, where they
# would pass about this many: they compare state t with each earlier state, fluent by fluent,
# so they grow with the square of the horizon (a few GB of clingo memory at this size).
LOOP_RULES_LIMIT = 4_000_000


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


def _validate(max_horizon: int, min_horizon: int, timeout: float | None, models: int) -> None:
    _validate_max(max_horizon)
    _validate_min(min_horizon)
    if min_horizon > max_horizon:
        raise SolveError(f"min_horizon {min_horizon} is larger than max_horizon {max_horizon}")
    _validate_timeout(timeout)
    _validate_models(models)


MAX_THREADS = 64  # clingo's limit on solver threads


def with_threads(clingo_args: Sequence[str], threads: int) -> list[str]:
    """`clingo_args` with `--parallel-mode=threads` (none for one thread): clingo then runs
    a portfolio of `threads` solvers with different configurations, the first answer wins."""
    if not (isinstance(threads, int) and not isinstance(threads, bool)
            and 1 <= threads <= MAX_THREADS):
        raise SolveError(f"threads must be an integer from 1 to {MAX_THREADS}, "
                         f"not {threads!r}")
    if threads == 1:
        return list(clingo_args)
    if any(a.startswith(("--parallel-mode", "-t")) for a in clingo_args):
        raise SolveError(f"threads={threads} and a --parallel-mode (-t) in clingo_args "
                         f"{list(clingo_args)}: give one of them")
    return [*clingo_args, f"--parallel-mode={threads}"]


def _is_count(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _validate_max(max_horizon: int) -> None:
    if not _is_count(max_horizon):
        raise SolveError(f"max_horizon must be a non-negative integer, not {max_horizon!r}")


def _validate_min(min_horizon: int) -> None:
    if not _is_count(min_horizon):
        raise SolveError(f"min_horizon must be a non-negative integer, not {min_horizon!r}")
    if min_horizon > MAX_HORIZON:
        raise SolveError(f"min_horizon {min_horizon} is beyond clingo's integers "
                         f"(at most {MAX_HORIZON})")


def _validate_timeout(timeout: float | None) -> None:
    if timeout is None:
        return
    if isinstance(timeout, bool) or not isinstance(timeout, int | float) or not timeout > 0:
        raise SolveError(f"timeout must be a positive number of seconds, not {timeout!r}")


def _validate_models(models: int) -> None:
    if not _is_count(models) or models < 1:
        raise SolveError(f"models must be a positive integer, not {models!r}")
    if models > _CLINGO_INT:
        raise SolveError(f"models {models} is beyond clingo's integers (at most {_CLINGO_INT})")


class IncrementalPlanner:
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

    def __init__(self, program: Program, theory: Theory | None = None, *,
                 goal: Formula | None = None, min_horizon: int = 0,
                 timeout: float | None = None,
                 on_step: Callable[[StepStats], None] | None = None,
                 clingo_args: Sequence[str] = (), loop_check: bool = True,
                 keep_atoms: Sequence[str] = (), started: float | None = None,
                 idle_end: bool = False, threads: int = 1) -> None:
        _validate_min(min_horizon)
        clingo_args = with_threads(clingo_args, threads)
        if idle_end and "idle_end" not in program.part_text("step"):
            raise SolveError("idle_end needs a program whose step part reads `idle_end` "
                             "(one compiled with encodings/sitcalc.lp)")
        # idle_end: plans may end before the horizon (encodings/sitcalc.lp), so query(t) asks
        # for a plan of at most t steps; `search` then skips ahead (`_search_idle`)
        self.idle_end = idle_end
        if idle_end:
            program = program.add("base", "idle_end.")
        _validate_timeout(timeout)
        # the clock of `timeout` (a time.perf_counter() value; default now)
        self.start = time.perf_counter() if started is None else started
        self.timeout = timeout
        self.deadline = self.start + timeout if timeout is not None else None
        self.program = program
        self.min_horizon = min_horizon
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
            self.session._usable()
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
            self.session._usable()
        t = 0 if self.active is None else self.active + 1
        self._move_to(t, self.deadline)
        self._require_query(t)
        return t

    # ---- solving

    def _solve(self, horizon: int, *, models: int = 1, keep: Iterable[str] = PLAN_ATOMS,
               deadline: float | None = None, project: bool = False) -> SolveOutcome:
        start = time.perf_counter()
        try:
            outcome = self.session.solve(models=models, keep=keep, deadline=deadline,
                                         project=project)
        except KeyboardInterrupt:
            self.solve_calls += 1
            self.solve_seconds += time.perf_counter() - start
            self.interrupted = horizon
            raise
        self.solve_calls += 1
        self.solve_seconds += outcome.seconds
        return outcome

    def _solve_query(self, t: int, models: int, deadline: float | None) -> SolveOutcome:
        """Solve with `query(t)` true: one step of the statistics."""
        query = query_atom(t)
        self.session.assign(query, True)
        try:
            outcome = self._solve(t, models=models, deadline=deadline, project=models > 1,
                                  keep=PLAN_ATOMS | self.keep_atoms)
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
        _validate_timeout(timeout)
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
        return self._finish(Status.TIMEOUT, f"clingo stopped without an answer at horizon {t} "
                                            "(a search limit in clingo_args?)", models)

    @staticmethod
    def _expired(deadline: float | None) -> bool:
        return deadline is not None and time.perf_counter() >= deadline

    # ---- the operations

    def search(self, max_horizon: int = 50, *, models: int = 1,
               timeout: float | None = None) -> Result:
        """A shortest plan of length `min_horizon..max_horizon`; up to `models` different
        plans of that length. The statuses and reasons are those of `solve_program`.

        The search starts at the current horizon (0 at first; the next one once the current
        is decided): the planner never goes back, so after `solve_at` or `advance` skipped
        horizons the plan is the shortest from there on, and a second call resumes the
        first (NO_PLAN_WITHIN_HORIZON at `n`: from `n+1`; a plan at `t`: from `t+1`)."""
        _validate_max(max_horizon)
        _validate_models(models)
        self.interrupted = None
        deadline, limit = self._deadline(timeout)
        if self._stuck is not None:
            return self._stuck_result(models, limit)
        if self._proof is not None:
            return self._unsolvable(models)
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
        if self.static is not None:
            t = 0  # the static-goal test reads horizon 0
        while True:
            stopped = self._reach(t, self._query_behind, deadline, limit, models)
            if stopped is not None:
                return self._with_best(stopped, best, low)
            outcome = self._solve_query(t, models, deadline)
            if outcome.result == "UNKNOWN":
                return self._with_best(self._unknown(models, limit, t, outcome), best, low)
            if outcome.result == "SAT":
                self._found.add(t)
                length = len(decode_plan(outcome.models[0], t, idle_end=True))
                best = (t, outcome)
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
        if not _is_count(horizon):
            raise SolveError(f"the horizon must be a non-negative integer, not {horizon!r}")
        if horizon > MAX_HORIZON:
            raise SolveError(f"horizon {horizon} is beyond clingo's integers "
                             f"(at most {MAX_HORIZON})")
        _validate_models(models)
        self._idle_only("solve_at")
        self.interrupted = None
        deadline, limit = self._deadline(timeout)
        if self._stuck is not None:
            return self._stuck_result(models, limit)
        if self._proof is not None:
            return self._unsolvable(models)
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
        _validate_models(models)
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
    run.

    With a `timeout`, the call returns within about `_POLL` seconds of it, even while clingo
    grounds a big step (the grounding then finishes in a background thread).
    """
    _validate(max_horizon, min_horizon, timeout, models)
    planner = IncrementalPlanner(program, theory, goal=goal, min_horizon=min_horizon,
                                 timeout=timeout, on_step=on_step, clingo_args=clingo_args,
                                 loop_check=loop_check, keep_atoms=keep_atoms,
                                 started=started, idle_end=idle_end, threads=threads)
    return planner.search(max_horizon, models=models)


# --------------------------------------------------------------------------- theories


def solve(theory: Theory, goal: Formula | str | None = None, **options: Any) -> Result:
    """A shortest plan for `goal` (a formula, `.sc` text, or None for the theory's goals).

    Options are those of `solve_program` (max_horizon, min_horizon, timeout, models, on_step,
    clingo_args, loop_check). The timeout counts from this call: compiling is part of it.
    """
    from sitcalc.compile import compile_theory

    started = time.perf_counter()
    _validate(options.get("max_horizon", 50), options.get("min_horizon", 0),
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


def parse_goal(theory: Theory, text: str) -> Formula:
    """Parse and check goal text (`?-` and a final `.` allowed); errors show the text as
    given, with the column in it."""
    from sitcalc.check import check_formula
    from sitcalc.errors import SourceError
    from sitcalc.language.parse import parse_formula

    body = text.strip()
    if body.startswith("?-"):
        body = " " * (len(text) - len(text.lstrip()) + 2) + body[2:]  # keep the columns
    try:
        formula = parse_formula(body)
    except SourceError as error:
        lines = text.splitlines()
        if error.pos is not None and error.pos.file == "<goal>" and \
                1 <= error.pos.line <= len(lines):
            error.line_text = lines[error.pos.line - 1].expandtabs(1)
        raise
    return check_formula(theory, formula, where="goal", text=text)
