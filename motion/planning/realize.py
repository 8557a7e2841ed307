"""A plan of the theory realized by motion: the steps read back from a model
(`decode_motion`), the states of a plan run in the theory (`plan_states`), the plan realized
on the exact quotient in Python (`realize`: the same plan always gives the same steps), and
the same question asked of clingo with the plan fixed (`check_plan`)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import clingo

from motion.extraction import facts as F
from motion.extraction.abstraction import Abstraction
from motion.planning.problem import CpmpProblem
from motion.planning.program import motion_program, present_in
from sitcalc.compile.program import Program
from sitcalc.errors import SolveError
from sitcalc.frozen import frozen


@frozen
class StepMotion:
    """How step `step` (1-based) is realized: by move `transition` of the exact quotient
    from class `source` (None: the action changes no shared atom and the robot stays),
    ending in class `region` (`problem.analysis.exact`)."""

    step: int
    action: str
    transition: str | None
    source: str | None
    region: str

    def to_json(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "action": self.action,
            "transition": self.transition,
            "source": self.source,
            "region": self.region,
        }


def _session(program: Program) -> Any:
    from sitcalc.solving.solver import Session

    return Session(program)


def fix_plan(program: Program, actions: Iterable[str]) -> Program:
    """`program` with the logic plan fixed: `plan_step(A, k)` facts for encodings/cpmp.lp."""
    return program.add_facts(
        "base", [f"plan_step({a},{k})" for k, a in enumerate(actions, start=1)]
    )


def decode_motion(
    atoms: Iterable[str], actions: tuple[str, ...], start_region: str
) -> tuple[tuple[StepMotion, ...], tuple[frozenset[str], ...], tuple[frozenset[str], ...]]:
    """Read at/use/present/sval of a plan's model (kept by the solver: `Result.atoms`): the
    steps as that model has them (the classes and moves of the abstraction solved), the
    obstacles present and the valuations of states 0..n."""
    n = len(actions)
    at: dict[int, str] = {}
    use: dict[int, str] = {}
    present: dict[int, set[str]] = {t: set() for t in range(n + 1)}
    sval: dict[int, set[str]] = {t: set() for t in range(n + 1)}
    for text in atoms:
        s = clingo.parse_term(text)
        args = s.arguments
        if len(args) != 2 or args[1].type != clingo.SymbolType.Number:
            continue
        t = args[1].number
        if F.AT.matches(s):
            at[t] = str(args[0])
        elif F.USE.matches(s):
            use[t] = str(args[0])
        elif F.PRESENT.matches(s) and t in present:
            present[t].add(str(args[0]).strip('"'))
        elif F.SVAL.matches(s) and t in sval:
            sval[t].add(str(args[0]))
    if at and at.get(0) != start_region:
        raise SolveError(f"internal: the robot does not start in {start_region}")
    steps = [
        StepMotion(t, actions[t - 1], use.get(t), None, at.get(t, "")) for t in range(1, n + 1)
    ]
    return (
        tuple(steps),
        tuple(frozenset(present[t]) for t in range(n + 1)),
        tuple(frozenset(sval[t]) for t in range(n + 1)),
    )


def _with_sources(
    steps: tuple[StepMotion, ...], abstraction: Abstraction
) -> tuple[StepMotion, ...]:
    source_of = {m.id: m.source for m in abstraction.moves}
    return tuple(
        StepMotion(
            s.step,
            s.action,
            s.transition,
            source_of.get(s.transition) if s.transition else None,
            s.region,
        )
        for s in steps
    )


def plan_states(
    problem: CpmpProblem, actions: Iterable[str]
) -> tuple[int | None, tuple[frozenset[str], ...], tuple[frozenset[str], ...]]:
    """Run `actions` in the theory (sitcalc.progression.evaluate): (None, valuations, present) of
    states 0..n (the labeled shared atoms true, the movable obstacles present), or the 1-based step
    the theory itself refuses and the states before it."""
    from motion.extraction.extract import asp_atom
    from sitcalc.progression.evaluate import atom_str, execute

    run = execute(problem.theory, list(actions))
    shared = {sig.name for sig in problem.theory.shared}
    labeled = set(problem.extraction.atoms)
    valuations = tuple(
        frozenset(
            a for a in (asp_atom(atom_str(x)) for x in state.true if x[0] in shared) if a in labeled
        )
        for state in run.states
    )
    present = tuple(present_in(problem, run.states))
    blocked = None if run.ok else (run.index + 1 if run.index is not None else 1)
    return blocked, valuations, present


def realize(
    problem: CpmpProblem,
    actions: Iterable[str],
    valuations: tuple[frozenset[str], ...] | None = None,
    present: tuple[frozenset[str], ...] | None = None,
    abstraction: Abstraction | None = None,
) -> tuple[int | None, tuple[StepMotion, ...]]:
    """Realize a plan of the theory by motion on the abstraction (the exact quotient unless
    given): the semantics of encodings/cpmp.lp with the actions fixed, in Python. The
    valuations and obstacles of states 0..n are the plan's (`plan_states` when not given).

    The classes the robot may be in after each step are propagated forward; one run is read
    back from the last step, taking the first class (and the first move into it) that
    continues a run: the same plan always gives the same steps. Returns (None, steps), or
    (t, ()) when step t (1-based) cannot be realized (or the theory refuses it)."""
    actions = tuple(actions)
    if valuations is None or present is None:
        refused, valuations, present = plan_states(problem, actions)
        if refused is not None:
            return refused, ()
    a = abstraction or problem.analysis.exact
    classes = {c.id: c for c in a.classes}
    order = {c.id: k for k, c in enumerate(a.classes)}
    moves_from: dict[str, list[Any]] = {}
    for m in a.moves:
        moves_from.setdefault(m.source, []).append(m)

    def ok(class_id: str, t: int) -> bool:
        c = classes[class_id]
        return c.label == valuations[t] and not (c.blocked & present[t])

    n = len(actions)
    reached: list[dict[str, None]] = [{a.start: None}]
    for t in range(1, n + 1):
        here: dict[str, None] = {}
        if valuations[t] == valuations[t - 1]:
            here = {c: None for c in reached[t - 1] if ok(c, t)}
        else:
            for c in reached[t - 1]:
                for m in moves_from.get(c, ()):
                    if (
                        not (m.before & present[t - 1])
                        and not (m.after & present[t])
                        and ok(m.target, t)
                    ):
                        here[m.target] = None
        if not here:
            return t, ()
        reached.append(here)
    region = min(reached[n], key=order.__getitem__)
    steps: list[StepMotion] = []
    for t in range(n, 0, -1):
        if valuations[t] == valuations[t - 1]:
            steps.append(StepMotion(t, actions[t - 1], None, None, region))
            continue
        move = next(
            m
            for m in a.moves
            if m.target == region
            and m.source in reached[t - 1]
            and not (m.before & present[t - 1])
            and not (m.after & present[t])
        )
        steps.append(StepMotion(t, actions[t - 1], move.id, move.source, region))
        region = move.source
    return None, tuple(reversed(steps))


def check_plan(
    problem: CpmpProblem, actions: Iterable[str], program: Program | None = None
) -> int | None:
    """The first step (1-based) of a plan of the theory that motion cannot realize, or None
    when the robot can realize all of them (goal not required), decided by clingo: the
    motion program grounded step by step with the plan fixed (the first unsatisfiable
    prefix). `realize` answers the same in Python (a test compares them). The actions must
    be executable in the theory; a step the theory itself refuses is reported the same way."""
    actions = tuple(actions)
    program = program or motion_program(problem)
    session = _session(fix_plan(program, actions))
    session.ground([("base", [])])
    for t in range(1, len(actions) + 1):
        session.ground([("step", [t])])
        outcome = session.solve(models=1, keep=())
        if outcome.result == "UNSAT":
            return t
        if outcome.result != "SAT":
            raise SolveError(f"clingo gave no answer checking step {t}")
    return None
