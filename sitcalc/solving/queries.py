"""Queries: plans (`?- GOAL.`), projection (`holds(PHI, do([...], s0))`) and legality
(`legal(do([...], s0))`).

Projection and legality are answered by clingo on the compiled program, the same semantics
as the planner: the actions are fixed by facts `occurs(ai, i)` and the program is ground
one step at a time. The prefix `a1 .. ai` is executable iff `base ∪ step(1..i)` has an answer
set, so the first step without one is the first failing action. Why it fails is then read
off the state before it (decoded from clingo's answer set) by the reference interpreter
(`sitcalc.progression.evaluate.progress`): `"precondition"`, `"constraint <file:line>"` (the
violated `always` statement) or `"conflicting values for <atom>"` (two values for a functional
fluent, or a value outside its sort).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sitcalc.check.theory import GroundAtom, Theory
from sitcalc.compile.program import Program
from sitcalc.errors import CpmpError, QueryError, SolveError
from sitcalc.language.ast import (
    App,
    Arith,
    Formula,
    HoldsQuery,
    Int,
    LegalQuery,
    PlanQuery,
    Query,
    Var,
)
from sitcalc.progression.evaluate import Failure, State, atom_str, ground_actions, progress
from sitcalc.solving.decode import STATE_ATOMS, decode_state
from sitcalc.solving.result import QueryAnswer, Result
from sitcalc.solving.session import LOOPFREE, Session, query_atom
from sitcalc.solving.solver import solve

__all__ = ["Replay", "execute_program", "holds", "legal", "query"]

_PLAN_OPTIONS = ("max_horizon", "min_horizon", "timeout", "models", "on_step", "loop_check",
                 "threads")


def query(theory: Theory, text_or_query: str | Query, **solve_options: Any
          ) -> QueryAnswer | Result:
    """Answer a query given as text (`?-` and the final `.` optional) or as a parsed `Query`.

    A plan query returns the `Result` of `sitcalc.solve` (`solve_options` go there);
    `holds` and `legal` return a `QueryAnswer` (of the options only `clingo_args` applies).
    """
    text: str | None = None
    if isinstance(text_or_query, str):
        from sitcalc.language.parse import parse_query

        text = text_or_query
        parsed = parse_query(text)
    else:
        parsed = text_or_query
    if isinstance(parsed, PlanQuery):
        from sitcalc.check import check_formula

        goal = check_formula(theory, parsed.goal, where="goal", text=text)
        return solve(theory, goal, **solve_options)
    clingo_args = solve_options.get("clingo_args", ())
    unknown = set(solve_options) - {"clingo_args", *_PLAN_OPTIONS}
    if unknown:
        raise SolveError(f"unknown query options: {', '.join(sorted(unknown))}")
    if isinstance(parsed, HoldsQuery):
        from sitcalc.check import check_formula

        actions = _check_actions(theory, parsed.actions, text)
        formula = check_formula(theory, parsed.formula, where="query", text=text)
        return holds(theory, formula, actions, clingo_args=clingo_args)
    if isinstance(parsed, LegalQuery):
        actions = _check_actions(theory, parsed.actions, text)
        return legal(theory, actions, clingo_args=clingo_args)
    raise QueryError(f"not a query: {parsed!r}")  # pragma: no cover - parser guarantees


# --------------------------------------------------------------------------- actions


def _value(term: object) -> object:
    if isinstance(term, Int):
        return term.value
    if isinstance(term, App) and not term.args:
        return term.name
    if isinstance(term, Arith):
        left, right = _value(term.left), _value(term.right)
        if isinstance(left, int) and isinstance(right, int):
            return left + right if term.op == "+" else left - right
    if isinstance(term, Var):
        raise QueryError(f"an action in a query must be ground; {term.name} is a variable",
                         term.pos)
    raise QueryError(f"not a ground action argument: {term!r}", getattr(term, "pos", None))


def _check_actions(theory: Theory, actions: Sequence[App], text: str | None
                   ) -> tuple[GroundAtom, ...]:
    from sitcalc.check import check_action

    known = frozenset(ground_actions(theory))
    ground: list[GroundAtom] = []
    for term in actions:
        checked = check_action(theory, term, text=text)
        action = (checked.name, tuple(_value(a) for a in checked.args))
        if action not in known:
            raise QueryError(f"{atom_str(action)} is not a ground action of the theory "  # type: ignore[arg-type]
                             "(an argument is outside its sort)", term.pos, _line(text, term))
        ground.append(action)  # type: ignore[arg-type]
    return tuple(ground)


def _line(text: str | None, term: App) -> str | None:
    if text is None or term.pos.line < 1:
        return None
    lines = text.splitlines()
    return lines[term.pos.line - 1] if term.pos.line <= len(lines) else None


# --------------------------------------------------------------------------- execution by ASP


@dataclass
class Replay:
    """How far clingo could execute a fixed action sequence.

    `executable` actions were executed (all `total` of them when `ok`). When the sequence is
    executable, `session` is ground for all of it, `check(total)` included, ready for the
    goal query; otherwise `state` is the state before the first failing action (None: the
    initial state itself has no answer set).
    """

    executable: int
    total: int
    session: Session | None = None
    state: State | None = None

    @property
    def ok(self) -> bool:
        return self.executable == self.total and self.session is not None


def _fixed(program: Program, actions: Sequence[GroundAtom]) -> Program:
    facts = [f"occurs({atom_str(a)},{i})" for i, a in enumerate(actions, start=1)]
    return program.add_facts("base", facts) if facts else program


def _replay_session(program: Program, clingo_args: Sequence[str]) -> Session:
    # An occurrence fact for an action the program does not list (the compiler lists only
    # the relaxed-reachable ones) must not be executable either.
    session = Session(program, clingo_args, extra_step=":- occurs(A,t), not action(A).")
    session.ground([("base", [])])
    if session.is_external(LOOPFREE):
        session.release(LOOPFREE)  # false for good: later steps ground without its rules
    return session


def _advance(session: Session, steps: range) -> int | None:
    """Ground and solve one step at a time; the first step without an answer set, if any.

    Solving after every step matters: clingo's grounder then knows the state each step
    leads to (the solver fixes it at the top level), so a step grounds only the atoms of one
    state, not of every state the choice rule might reach."""
    for step in steps:
        session.ground([("step", [step])])
        if session.solve(keep=()).result != "SAT":
            return step
    return None


def execute_program(program: Program, actions: Sequence[GroundAtom],
                    clingo_args: Sequence[str] = ()) -> Replay:
    """Run `program` with the occurrences fixed by facts `occurs(ai, i)`, one step at a
    time; the first step without an answer set is the first failing action. The state
    before it is decoded from a second run up to the step before (copying the atoms of every
    model on the way would cost time quadratic in the length)."""
    fixed = _fixed(program, actions)
    n = len(actions)
    session = _replay_session(fixed, clingo_args)
    if session.solve(keep=()).result != "SAT":
        return Replay(0, n)  # the initial state itself is invalid
    failed = _advance(session, range(1, n + 1))
    if failed is None:
        session.ground([("check", [n])])
        return Replay(n, n, session=session)
    executed = failed - 1
    before = _replay_session(fixed, clingo_args)
    if _advance(before, range(1, executed + 1)) is not None:  # pragma: no cover
        raise SolveError("clingo's answer changed between two runs of the same steps")
    outcome = before.solve(keep=STATE_ATOMS)
    if outcome.result != "SAT":  # pragma: no cover - it was satisfiable just now
        raise SolveError(f"clingo gave no state after {executed} actions")
    return Replay(executed, n, state=decode_state(outcome.models[0], executed))


# --------------------------------------------------------------------------- why an action fails

_ATOM_PATTERNS = (
    re.compile(r"gives (\S+) (?:no value|several values)"),
    re.compile(r"affects (\S+), which is outside"),
    re.compile(r"would set (\S+) = "),
    re.compile(r"assigns two values to (\S+):"),
)


def _reason(theory: Theory, state: State, action: GroundAtom) -> str:
    """Why `action` is not executable in `state`, in the words of the query contract."""
    try:
        outcome = progress(theory, state, action)
    except CpmpError as error:  # the reference interpreter cannot evaluate it
        return f"not executable ({error})"
    if not isinstance(outcome, Failure):
        return ("not executable (the compiled program has no successor state, though the "
                "reference interpreter finds one)")
    if outcome.kind == "precondition":
        return "precondition"
    if outcome.kind == "constraint":
        if outcome.pos is None:
            return "constraint"
        return f"constraint {outcome.pos.file}:{outcome.pos.line}"
    for pattern in _ATOM_PATTERNS:
        match = pattern.search(outcome.detail)
        if match:
            return f"conflicting values for {match.group(1)}"
    return f"conflicting values ({outcome.detail})"


def _failure_answer(kind: str, theory: Theory, run: Replay,
                    actions: Sequence[GroundAtom], prefix: str = "") -> QueryAnswer:
    if run.state is None:
        return QueryAnswer(False, kind, reason=prefix + "the initial situation violates the "
                           "program's constraints")
    index = run.executable
    action = actions[index]
    reason = _reason(theory, run.state, action)
    return QueryAnswer(False, kind, index=index, action=atom_str(action), reason=prefix + reason)


# --------------------------------------------------------------------------- the queries


def legal(theory: Theory, actions: Sequence[GroundAtom], *,
          clingo_args: Sequence[str] = (), program: Program | None = None) -> QueryAnswer:
    """Whether `do([a1, ..., an], s0)` is executable; if not, which action fails first (0-based
    `index`, `action` in `.sc` syntax) and why (`reason`).

    `program` is the compiled theory (default: `compile_theory(theory)`); an extended program
    (motion facts) answers legality under its extra rules too.
    """
    if program is None:
        from sitcalc.compile import compile_theory

        program = compile_theory(theory, None)
    run = execute_program(program, actions, clingo_args)
    if run.ok:
        return QueryAnswer(True, "legal")
    return _failure_answer("legal", theory, run, actions)


def holds(theory: Theory, formula: Formula, actions: Sequence[GroundAtom], *,
          clingo_args: Sequence[str] = (), program: Program | None = None) -> QueryAnswer:
    """Whether the checked `formula` holds in `do([a1, ..., an], s0)`: false, with the failing
    action and the reason, when the sequence is not executable.

    `program` must be the theory compiled with `formula` as its goal (the default).
    """
    if program is None:
        from sitcalc.compile import compile_theory

        program = compile_theory(theory, formula)
    run = execute_program(program, actions, clingo_args)
    if not run.ok:
        return _failure_answer("holds", theory, run, actions, prefix="not executable: ")
    n = len(actions)
    session = run.session
    assert session is not None
    if not session.is_external(query_atom(n)):
        raise SolveError(f"the program does not declare `#external query({n}).`")
    session.assign(query_atom(n), True)
    outcome = session.solve(keep=())
    if outcome.result == "UNKNOWN":  # pragma: no cover - no time limit here
        raise SolveError("clingo gave no answer to the projection query")
    return QueryAnswer(outcome.result == "SAT", "holds")
