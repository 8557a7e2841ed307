"""The clingo adapter: a `Session` is one `clingo.Control` holding one program (the parts
`base`, `step(t)`, `check(t)` and, ground on demand, `loop(t)`), with clingo's errors turned
into `SolveError` and its answers into plain values (`SolveOutcome`). Internal to the solving
modules and the few callers that ground programs of their own; nothing clingo-typed leaves
them.

Every solve runs asynchronously and is cancelled at its deadline; clingo cannot cancel a
grounding, so each one runs in a worker thread that is abandoned at the deadline (or on
Ctrl-C): `GroundingTimeout` within about `_POLL` seconds. The abandoned grounding finishes in
the background; its session refuses further work, the interpreter waits for it at exit, and
`cpmp` leaves with `os._exit` (`grounding_in_progress`).
"""

from __future__ import annotations

import atexit
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import clingo
from clingo import Function, Number

from sitcalc.compile.program import Program
from sitcalc.errors import SolveError
from sitcalc.solving.decode import PLAN_ATOMS
from sitcalc.solving.options import CLINGO_INT

# Added to the `step` part: project enumerated models on the actions, so `models=N` gives N
# different plans even when a caller's rules add choices of their own. (A `#project
# occurs/2.` in `base` would be evaluated before any occurs/2 atom exists in multi-shot
# grounding and project on nothing.)
_PROJECT = "#project occurs/2."
_POLL = 0.1  # seconds between checks of the deadline and of Ctrl-C while clingo works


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


@dataclass
class SolveOutcome:
    """One solve call: "SAT", "UNSAT" or "UNKNOWN", the copied models, seconds, and whether
    the deadline (`timed_out`) or the caller (`given_up`: `Session.solve`'s `give_up`) cut
    it short."""

    result: str
    models: list[list[clingo.Symbol]] = field(default_factory=list)
    seconds: float = 0.0
    timed_out: bool = False
    conflicts: int = 0  # clasp's conflicts and decisions in this call (all threads)
    choices: int = 0
    given_up: bool = False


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
        self.ensure_usable()
        for name, args in parts:
            for value in args:
                if not -CLINGO_INT <= value <= CLINGO_INT:
                    raise SolveError(f"cannot ground {name}({value}): clingo's integers end "
                                     f"at {CLINGO_INT}")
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

    def ensure_usable(self) -> None:
        if self.abandoned:
            raise SolveError(f"this clingo session cannot be used any more: {self.abandoned} "
                             "(clingo cannot cancel grounding); start a new one")

    def is_external(self, symbol: clingo.Symbol) -> bool:
        self.ensure_usable()
        atom = self.ctl.symbolic_atoms[symbol]
        return atom is not None and atom.is_external

    def assign(self, symbol: clingo.Symbol, value: bool) -> None:
        self.ensure_usable()
        self.ctl.assign_external(symbol, value)

    def release(self, symbol: clingo.Symbol) -> None:
        self.ensure_usable()
        self.ctl.release_external(symbol)

    def forbid(self, guard: clingo.Symbol, models: Iterable[Sequence[clingo.Symbol]]) -> None:
        """For each model (a list of atoms), the integrity constraint `:- guard, atom1, ...`,
        added through clingo's backend (no grounding). Atoms unknown to the program are
        left out; `guard` must be an atom of the program."""
        self.ensure_usable()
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
              assumptions: Sequence[tuple[clingo.Symbol, bool]] = (),
              give_up: Callable[[], bool] | None = None) -> SolveOutcome:
        """Solve once; copy the atoms named in `keep` out of each model (at most `models`,
        0 for all). The deadline (a `time.perf_counter()` value) cancels the search, and so
        does `give_up` (asked about every `_POLL` seconds) once it answers True."""
        self.ensure_usable()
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
        timed_out = given_up = False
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
                        else:
                            remaining = deadline - time.perf_counter()
                            if remaining <= 0 or handle.wait(min(_POLL, remaining)):
                                break
                        if give_up is not None and give_up():
                            given_up = True
                            break
                    if not handle.wait(0):
                        handle.cancel()
                        timed_out = not stop.raised and not given_up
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
                            conflicts, choices, given_up and status == "UNKNOWN")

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
