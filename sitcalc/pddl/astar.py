"""A lower bound on the plan length from a state-space search: A* with LM-cut over the
relaxed grounding of a task (`Prepared.ground`), compiled with numba (`astar_kernel`).

This is what `solve_pddl` does where the horizon search is hard (a solve call past the first
pass's conflict limit): clingo refutes a horizon by exhausting every plan of that many steps,
which costs most just below the optimum when LM-cut's bound is weak (driverlog p02: bound 13,
optimum 19, 160,239 conflicts to refute 18 steps); A* with the same heuristic proves the
bound by expanding the states of least f (6,000 states there). The search is over the
actions' certain preconditions, their effects and the goal's certain atoms: every real
transition is one of its transitions, so its shortest path is never longer than the shortest
plan. Its answer is therefore always a lower bound (the shortest plan's length itself when
the task is STRIPS, whose preconditions are all certain), and clingo still finds and checks
the plan, from that horizon. Tasks with conditional effects are not searched.

Without numba (the `search` extra) or a relaxed grounding, `search_bound` answers SKIPPED.
"""

from __future__ import annotations

import atexit
import dataclasses
import enum
import importlib.util
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from sitcalc.frozen import frozen
from sitcalc.pddl.model import FAtom, FEq, FNot, Formula, FTrue, conjuncts
from sitcalc.pddl.relaxed import required_literals

if TYPE_CHECKING:
    from sitcalc.pddl.relaxed import GAtom, Prepared


class BoundStatus(enum.Enum):
    """How the search ended."""

    SOLVED = "solved"  # a goal state reached: `value` is the searched system's optimum
    STOPPED = "stopped"  # out of time or memory: `value` is the greatest least f seen
    NO_PLAN = "no plan"  # every reachable state expanded, none a goal: the task has no plan
    SKIPPED = "skipped"  # not searched (`reason` says why)


@frozen
class SearchBound:
    """What `search_bound` found: a lower bound on the length of every plan."""

    status: BoundStatus
    value: int = 0
    expanded: int = 0
    states: int = 0
    seconds: float = 0.0
    reason: str = ""
    # whether the searched transitions are the task's own (STRIPS: every precondition and
    # the goal conjunctions of atoms and equalities); then SOLVED's value is the optimum
    exact: bool = False
    # SOLVED: the ground actions of a shortest path found (PDDL names and arguments); a
    # shortest plan when `exact`
    plan: tuple[GAtom, ...] = ()


# Memory for the search's arrays (states, hash table, open list), and the most expansions
# between two looks at the clock.
MEMORY_BYTES = 1 << 30
CHUNK_EXPANSIONS = 100_000


def available() -> bool:
    """Whether numba and numpy are installed (the `search` extra)."""
    return all(importlib.util.find_spec(m) is not None for m in ("numba", "numpy"))


def search_bound(prepared: Prepared, seconds: float, memory: int = MEMORY_BYTES,
                 stop: threading.Event | None = None,
                 progress: Callable[[int], None] | None = None) -> SearchBound:
    """A* with LM-cut from the initial state for at most `seconds` (and `memory` bytes of
    arrays), or until `stop` is set; the bound it proves (module docstring). `progress` is
    called with the bound proven so far, about ten times a second."""
    started = time.perf_counter()
    if not available():
        return SearchBound(BoundStatus.SKIPPED, reason="numba is not installed")
    task = _arrays(prepared)
    if isinstance(task, str):
        return SearchBound(BoundStatus.SKIPPED, reason=task)
    bound, path = _run(task, _Limits(started + seconds, memory, stop, progress), started)
    ground = prepared.ground or []
    return dataclasses.replace(bound, exact=_exact(prepared),
                               plan=tuple(ground[o].name for o in path))


# The forked search is started this many seconds before its delay is over, to load numba
# (`warm_up`) in the meantime.
WARM_UP = 0.5


def warm_up() -> None:
    """numba and the kernel's machine code loaded (from its cache), by a search of a task of
    one step: most of a search's fixed cost."""
    if available():  # one atom, one action that adds it, the goal that needs it
        _run(_kernel_task(1, [], [([], [0], [])], [0]),
             _Limits(time.perf_counter() + 60.0, MEMORY_BYTES, None, None),
             time.perf_counter())


class BoundSearch:
    """`search_bound` beside the solve, begun after `delay` seconds (at once when `begin`
    or `result` is called first). Where the platform forks, in a process of its own
    (`_Child`), forked at the first call of a method from `WARM_UP` seconds before the
    delay is over, which loads numba meanwhile: numba's start-up (about a second of Python
    and LLVM) then takes nothing from the solve, and a solve done by then never forks.
    Elsewhere, or where other threads run then, in a thread (`_Thread`: numba's loops leave
    Python's lock free, so the search itself runs beside clingo on another core).
    `current` is the bound proven so far (0 before any), `decided` whether the answer
    settles the task; `result` waits for the answer, `stop` ends the search early (its
    bound stays valid)."""

    def __init__(self, prepared: Prepared, seconds: float, delay: float = 0.0,
                 memory: int = MEMORY_BYTES) -> None:
        self._answer = SearchBound(BoundStatus.SKIPPED, reason="not begun: the solve ended "
                                                                "first")
        self._answered = self._stopped = False
        self._job = (prepared, seconds, memory)
        self._start_at = time.perf_counter() + delay
        self._runner: _Child | _Thread | None = None
        if not hasattr(os, "fork"):
            self._runner = _Thread(prepared, seconds, delay, memory)

    def _started(self, now: bool = False) -> _Child | _Thread | None:
        """The runner, started first if it is time (`now`: at once): forked, or a thread
        where other threads run."""
        clock = time.perf_counter()
        if self._runner is None and not self._stopped and \
                (now or clock >= self._start_at - WARM_UP):
            prepared, seconds, memory = self._job
            wait = 0.0 if now else max(0.0, self._start_at - clock)
            self._runner = _Child(prepared, seconds, memory, wait) if _Child.possible() else \
                _Thread(prepared, seconds, wait, memory)
        return self._runner

    def begin(self) -> None:
        """Search now, without waiting out the delay."""
        self._start_at = 0.0
        runner = self._started(now=True)
        if runner is not None:
            runner.go.set()

    def _take(self, wait: float = 0.0) -> bool:
        """Whether the answer is in (waiting at most `wait` seconds for it)."""
        runner = self._started()
        if not self._answered and runner is not None:
            answer = runner.answer(wait)
            if answer is not None:
                self._answer, self._answered = answer, True
        return self._answered

    def decided(self) -> bool:
        """Whether the search has answered for the task: a shortest plan (SOLVED, `exact`)
        or none (NO_PLAN). Then nobody needs to search on."""
        if not self._take():
            return False
        answer = self._answer
        return answer.status is BoundStatus.NO_PLAN or (answer.status is BoundStatus.SOLVED
                                                         and answer.exact)

    def current(self) -> int:
        """The bound proven so far (0 before any): no plan is shorter."""
        if self._take() and self._answer.status is BoundStatus.SOLVED:
            return self._answer.value
        return 0 if self._runner is None else self._runner.bound()

    def result(self, wait: float) -> SearchBound:
        """The search's answer, after at most `wait` more seconds of it; if it is still
        running then, it is stopped and the answer is the bound proven so far (STOPPED)."""
        self.begin()
        if self._take(max(0.0, wait)):
            return self._answer
        bound = self.current()
        self.stop()
        return SearchBound(BoundStatus.STOPPED, bound, reason="out of time")

    def stop(self) -> None:
        """End the search (a process at once; a thread at its next look, within a tenth of a
        second of searching, not while it loads numba). Not waited for: the solve that asks
        is done with it."""
        self._stopped = True
        if self._runner is not None:
            self._runner.stop()


class _Thread:
    """`search_bound` in a daemon thread of this process."""

    def __init__(self, prepared: Prepared, seconds: float, delay: float, memory: int) -> None:
        self.go, self._stop = threading.Event(), threading.Event()
        self._value = 0
        self._answer: SearchBound | None = None
        self._thread = threading.Thread(target=self._work, args=(prepared, seconds, delay,
                                                                 memory),
                                        name="cpmp-astar", daemon=True)
        self._thread.start()

    def _work(self, prepared: Prepared, seconds: float, delay: float, memory: int) -> None:
        self.go.wait(delay)
        if not self._stop.is_set():
            self._answer = search_bound(prepared, seconds, memory, self._stop, self._progress)

    def _progress(self, value: int) -> None:
        self._value = max(self._value, value)

    def bound(self) -> int:
        return self._value

    def answer(self, wait: float) -> SearchBound | None:
        if wait > 0:
            self._thread.join(wait)
        return self._answer

    def stop(self) -> None:
        self._stop.set()
        self.go.set()


class _Child:
    """`search_bound` in a forked process: it shares the parent's memory as it was (the
    prepared task is not copied or sent), reports its bound through a shared page and its
    answer (pickled) through a pipe, and is killed when the solve is done with it (or
    leaves by itself once its parent is gone)."""

    @staticmethod
    def possible() -> bool:
        """Forking is safe here: the platform forks and no other Python thread runs (one
        holding a lock at the fork would leave it held in the child). clingo's own solving
        threads may run: the child calls nothing of clingo's."""
        return hasattr(os, "fork") and threading.active_count() == 1

    def __init__(self, prepared: Prepared, seconds: float, memory: int, wait: float) -> None:
        import mmap

        self._shared = mmap.mmap(-1, 8)
        self._answer_read, answer_write = os.pipe()
        go_read, go_write = os.pipe()
        self.go = _Go(go_write)
        for stream in (sys.stdout, sys.stderr):  # nothing buffered for the child to repeat
            stream.flush()
        self._pid = os.fork()
        if self._pid == 0:  # pragma: no cover - the child (coverage does not follow forks)
            os.close(self._answer_read)
            os.close(go_write)
            _child_search(prepared, seconds, memory, self._shared, answer_write, go_read, wait)
        os.close(answer_write)
        os.close(go_read)
        self._data = bytearray()
        _CHILDREN.add(self._pid)

    def bound(self) -> int:
        return int.from_bytes(self._shared[:8], "little", signed=True)

    def answer(self, wait: float) -> SearchBound | None:
        import pickle
        import select

        if self._answer_read < 0:
            return None
        while select.select([self._answer_read], [], [], wait)[0]:
            chunk = os.read(self._answer_read, 1 << 16)
            if not chunk:  # the child is done: its answer whole, or none (it died)
                os.close(self._answer_read)
                self._answer_read = -1
                self._reap()
                try:
                    answer: SearchBound = pickle.loads(bytes(self._data))
                except (pickle.UnpicklingError, EOFError, ValueError):
                    return None
                return answer
            self._data += chunk
            wait = 1.0  # the rest follows at once
        return None

    def stop(self) -> None:
        if self._pid in _CHILDREN:
            try:
                os.kill(self._pid, signal.SIGKILL)
            except ProcessLookupError:  # pragma: no cover - already gone
                pass
            self._reap()
        if self._answer_read >= 0:
            os.close(self._answer_read)
            self._answer_read = -1
        self.go.close()

    def _reap(self) -> None:
        if self._pid in _CHILDREN:
            _CHILDREN.discard(self._pid)
            try:
                os.waitpid(self._pid, 0)
            except ChildProcessError:  # pragma: no cover - reaped elsewhere
                pass


class _Go:
    """The parent's end of a child's go-ahead pipe: `set` starts its search now."""

    def __init__(self, fd: int) -> None:
        self._fd = fd

    def set(self) -> None:
        if self._fd >= 0:
            try:
                os.write(self._fd, b"g")
            except OSError:  # pragma: no cover - the child is gone
                pass
            self.close()

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


# the searching children still alive (killed at exit if a solve did not stop its own)
_CHILDREN: set[int] = set()


@atexit.register
def _kill_children() -> None:  # pragma: no cover - runs at interpreter exit
    for pid in list(_CHILDREN):
        try:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        except OSError:
            pass
    _CHILDREN.clear()


def _child_search(prepared: Prepared, seconds: float, memory: int, shared: Any,
                  answer: int, go: int, wait: float) -> None:  # pragma: no cover - in the child
    """The forked process of `_Child`: loads numba (`warm_up`), waits `wait` seconds or for
    the go-ahead, searches, puts its bound into the shared page as it rises and its answer
    into the pipe, and leaves (without the parent's exit handlers). Ctrl-C is the parent's
    to handle."""
    import pickle
    import select

    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        parent = os.getppid()
        until = time.perf_counter() + wait
        warm_up()
        select.select([go], [], [], max(0.0, until - time.perf_counter()))

        def progress(bound: int) -> None:
            if os.getppid() != parent:  # the parent is gone: nobody reads the answer
                os._exit(0)
            shared[:8] = max(bound, int.from_bytes(shared[:8], "little", signed=True)
                             ).to_bytes(8, "little", signed=True)

        data = pickle.dumps(search_bound(prepared, seconds, memory, None, progress))
        view = memoryview(data)
        while view:
            view = view[os.write(answer, view):]
    except BaseException:
        code = 1
    finally:
        os._exit(code)


def _exact(prepared: Prepared) -> bool:
    """Whether the certain literals of every precondition and of the goal are all of it:
    each a conjunction of atoms, negated atoms, (in)equalities and truth (what grounding
    decides)."""
    def plain(f: Formula) -> bool:
        return all(isinstance(part, FAtom | FEq | FTrue)
                   or (isinstance(part, FNot) and isinstance(part.body, FAtom | FEq))
                   for part in conjuncts(f))

    return plain(prepared.goal) and all(plain(a.pre) for a in prepared.actions)


def _arrays(prepared: Prepared) -> dict[str, Any] | str:
    """The task as the kernel's arrays, or why it cannot be searched."""
    ground = prepared.ground
    if ground is None:
        return "no relaxed grounding (too big)"
    possible, goal_atoms, goal_barred = required_literals(prepared.goal, {}, prepared.static)
    if not possible:
        return "the goal is statically false"
    if any(e.conditional for g in ground for e in g.effects):
        return "conditional effects"
    number: dict[GAtom, int] = {}

    def ids(atoms: Any) -> list[int]:
        return [number.setdefault(a, len(number)) for a in atoms]

    # an atom a precondition or the goal needs false has a complement that is true exactly
    # when the atom is not (the positive form Fast Downward's variables give it): then
    # LM-cut counts what makes it false, and the kernel tests atoms only
    barred = sorted(goal_barred.union(*(g.neg for g in ground)))
    complement = {a: ("@not", (a[0], *a[1])) for a in barred}
    init = ids(sorted(prepared.init)) + ids(complement[a] for a in barred
                                            if a not in prepared.init)
    actions: list[tuple[list[int], list[int], list[int]]] = []
    for g in ground:
        added = {a for e in g.effects for a in e.adds}
        deleted = {a for e in g.effects for a in e.dels} - added  # add after delete
        adds = ids(sorted(added)) + ids(complement[a] for a in sorted(deleted)
                                        if a in complement)
        dels = ids(sorted(deleted)) + ids(complement[a] for a in sorted(added)
                                          if a in complement)
        pre = ids(sorted(g.pre)) + ids(complement[a] for a in sorted(g.neg))
        actions.append((pre, sorted(set(adds)), sorted(set(dels))))
    goal = ids(sorted(goal_atoms)) + ids(complement[a] for a in sorted(goal_barred))
    return _kernel_task(len(number), init, actions, goal)


def _kernel_task(n: int, init: list[int], actions: list[tuple[list[int], list[int], list[int]]],
                 goal: list[int]) -> dict[str, Any]:
    """The kernel's arrays of a task over atoms 0..n-1: the initial state's atoms, each
    action's (preconditions, adds, deletes), the goal's atoms."""
    import numpy as np

    words = max(1, (n + 63) // 64)

    def mask(atoms: list[int]) -> Any:
        row = np.zeros(words, dtype=np.uint64)
        for a in atoms:
            row[a >> 6] |= np.uint64(1) << np.uint64(a & 63)
        return row

    def masks(which: int) -> Any:
        return np.array([mask(a[which]) for a in actions], dtype=np.uint64).reshape(
            len(actions), words)

    every = [*actions, (goal or [], [n + 1], [])]  # the goal action last
    pre_lists = [pre or [n] for pre, _, _ in every]
    add_lists = [adds for _, adds, _ in every]
    pre_ptr, pre_idx = _csr(pre_lists)
    add_ptr, add_idx = _csr(add_lists)
    preof_ptr, preof_idx = _csr(_inverse(pre_lists, n + 2))
    addof_ptr, addof_idx = _csr(_inverse(add_lists, n + 2))
    return {
        "n": n, "words": words, "init": mask(init), "goal": mask(goal),
        "premask": masks(0), "addmask": masks(1), "delmask": masks(2),
        "pre_ptr": pre_ptr, "preof_ptr": preof_ptr, "preof_idx": preof_idx,
        "add_ptr": add_ptr, "add_idx": add_idx, "addof_ptr": addof_ptr,
        "addof_idx": addof_idx, "pushes": len(pre_idx) + len(add_idx) + n + 2 + len(every),
    }


def _csr(lists: list[list[int]]) -> tuple[Any, Any]:
    import numpy as np

    ptr = np.zeros(len(lists) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(x) for x in lists])
    flat = np.array([v for x in lists for v in x], dtype=np.int64)
    return ptr, flat


def _inverse(lists: list[list[int]], size: int) -> list[list[int]]:
    """For each atom, the actions whose list holds it."""
    out: list[list[int]] = [[] for _ in range(size)]
    for o, atoms in enumerate(lists):
        for a in atoms:
            out[a].append(o)
    return out


def state_bytes(words: int, states: int) -> int:
    """Bytes of the arrays for `states` states: a state's words, g, h, parent and action,
    two hash slots and two open entries of two words each."""
    return states * (8 * words + 4 * 8 + 2 * 8 + 2 * 16)


# The states the arrays hold at first; they double as the search needs (`_Arrays.grow`).
FIRST_STATES = 1 << 14


class _Arrays:
    """The search's growing arrays: states, their g, the hash table, the open list."""

    def __init__(self, words: int, actions: int) -> None:
        import numpy as np

        self.cap = max(FIRST_STATES, 2 * actions)
        self.states = np.zeros((self.cap, words), dtype=np.uint64)
        self.g = np.zeros(self.cap, dtype=np.int64)
        self.h = np.zeros(self.cap, dtype=np.int64)
        self.parent = np.zeros(self.cap, dtype=np.int64)
        self.via = np.zeros(self.cap, dtype=np.int64)
        self.table = np.zeros(2 * self.cap, dtype=np.int64)
        self.okeys = np.zeros(2 * self.cap, dtype=np.int64)
        self.ovals = np.zeros(2 * self.cap, dtype=np.int64)

    def grow(self, count: int, memory: int) -> bool:
        """Twice the room (the first `count` states kept, rehashed); False past `memory`."""
        import numpy as np

        from sitcalc.pddl.astar_kernel import rehash

        if state_bytes(self.states.shape[1], 2 * self.cap) > memory:
            return False
        self.cap *= 2
        for name in ("states", "g", "h", "parent", "via", "okeys", "ovals"):
            old = getattr(self, name)
            setattr(self, name, np.concatenate([old, np.zeros_like(old)]))
        self.table = np.zeros(2 * self.cap, dtype=np.int64)
        rehash(self.states, count, self.table)
        return True


@dataclasses.dataclass(frozen=True)
class _Limits:
    deadline: float
    memory: int
    stop: threading.Event | None
    progress: Callable[[int], None] | None


def _path(room: _Arrays, goal: int) -> list[int]:
    """The actions from the initial state (number 0) to state `goal`."""
    path = []
    while goal != 0:
        path.append(int(room.via[goal]))
        goal = int(room.parent[goal])
    return path[::-1]


def _run(task: dict[str, Any], limits: _Limits, started: float
         ) -> tuple[SearchBound, list[int]]:
    """The search (`search_bound`) and, SOLVED, the actions of its path."""
    import numpy as np

    from sitcalc.pddl.astar_kernel import DEPTH, INF, astar_run, lmcut, slot

    n, words = task["n"], task["words"]
    actions = len(task["pre_ptr"]) - 1
    # cost, h^max, count, pcf, zone, stack (atoms or actions) and the buckets' heads (one
    # per h^max value: at most the number of actions)
    scratch_i = np.zeros((7, max(actions, n) + 2), dtype=np.int64)
    scratch_b = np.zeros(actions, dtype=np.bool_)
    hkeys = np.zeros(task["pushes"], dtype=np.int64)
    hvals = np.zeros(task["pushes"], dtype=np.int64)
    child = np.zeros(words, dtype=np.uint64)
    arrays = (n, task["pre_ptr"], task["preof_ptr"], task["preof_idx"], task["add_ptr"],
              task["add_idx"], task["addof_ptr"], task["addof_idx"])
    h0 = lmcut(task["init"], *arrays, *scratch_i, scratch_b, hkeys, hvals)
    if h0 >= INF:
        return SearchBound(BoundStatus.NO_PLAN, states=1,
                           seconds=time.perf_counter() - started,
                           reason="the goal is not reachable even with deletes ignored"), []
    room = _Arrays(words, len(task["premask"]))
    room.states[0] = task["init"]
    room.h[0] = h0
    room.table[slot(room.states, room.table, task["init"])] = 1
    meta = np.array([1, 1, 0, -1, h0, -1], dtype=np.int64)
    room.okeys[0], room.ovals[0] = h0 * DEPTH, 0  # the open list's key of f = h0, g = 0
    chunk = 64
    while True:
        begun = time.perf_counter()
        code = astar_run(meta, chunk, task["goal"], task["premask"], task["addmask"],
                         task["delmask"], *arrays, room.states, room.g, room.h, room.parent,
                         room.via, room.table, room.okeys, room.ovals, scratch_i, scratch_b,
                         hkeys, hvals, child)
        now = time.perf_counter()
        if code == 3 and room.grow(int(meta[0]), limits.memory):
            code = 0
        if limits.progress is not None:
            limits.progress(int(meta[4]))
        if code != 0 or now >= limits.deadline or (limits.stop and limits.stop.is_set()):
            break
        # about a tenth of a second between two looks at the clock
        chunk = max(16, min(CHUNK_EXPANSIONS, int(chunk * 0.1 / max(now - begun, 1e-4))))
    seconds = time.perf_counter() - started
    expanded, count = int(meta[2]), int(meta[0])
    if code == 1:
        return (SearchBound(BoundStatus.SOLVED, int(meta[3]), expanded, count, seconds),
                _path(room, int(meta[5])))
    if code == 2:
        return SearchBound(BoundStatus.NO_PLAN, 0, expanded, count, seconds,
                           "every reachable state was expanded and none is a goal state"), []
    why = "out of memory" if code == 3 else "stopped" if limits.stop and limits.stop.is_set() \
        else "out of time"
    return SearchBound(BoundStatus.STOPPED, int(meta[4]), expanded, count, seconds, why), []
