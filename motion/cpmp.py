"""CPMP end to end: the combination T(ATM, BAT) of a theory with a world's roadmap, solved.

    problem = load_problem("examples/phone/phone_motion.sc", "examples/phone/world.toml")
    result = plan(problem)                       # the theory's goals, shortest plan first
    result.status, result.plan, result.steps     # steps: the transition and region per step

This is the paper's NaiveSolution up to LocalMotionPlan (motion/localplan.py decodes the
result into a joint trajectory):

1. `FindActionFromMP`: the roadmap (`motion.cache.load_or_build`, the fast checker) and its
   extraction (`motion.extract.extract`) give the motion facts (docs/motion-facts.md).
2. `T(ATM, BAT)`: the compiled theory (`sitcalc.compile`) plus the facts plus
   `encodings/cpmp.lp` plus `present(O,T)` rules compiled from every movable obstacle's
   `present_while` formula with the theory's own compiler (docs/cpmp.md).
3. `GeneralPlanner`: `sitcalc.solve_program`, the same multi-shot horizon loop as `cpmp
   solve`; robot moves are not plan steps. The regions and transitions of the plan are read
   from one more solve of the found horizon with the plan fixed (`plan_step/2`), because the
   solver's `Result` carries the plan only.

Diagnostics (before solving): the shared atoms the world must label, the start region's
label against s0, and the *invalidated actions* (the paper's BAT -> BAT'): ground actions
whose effect axioms can switch shared atoms but which no transition of the roadmap can
realize (no transition switches on only atoms the action may make true and switches off
only atoms it may make false). When no plan is found, the theory alone is solved too: if it
has a plan, the motion side blocks it, and the first step of that plan motion cannot
realize is named.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import clingo

import sitcalc
from sitcalc.ast import App, Arith, Formula, Int, Var
from sitcalc.errors import CpmpError, MotionError, SolveError, WorldError
from sitcalc.frozen import frozen
from sitcalc.program import PARTS, Program
from sitcalc.resources import encoding_parts
from sitcalc.result import Result, Status
from sitcalc.theory import Theory

if TYPE_CHECKING:
    from .cache import CacheInfo
    from .extract import Extraction
    from .roadmap import Roadmap
    from .world import World

__all__ = [
    "CpmpProblem",
    "CpmpResult",
    "Diagnostics",
    "InvalidAction",
    "StepMotion",
    "check_condition",
    "check_plan",
    "decode_motion",
    "diagnose",
    "fix_plan",
    "load_problem",
    "make_problem",
    "motion_program",
    "plan",
    "present_rules",
    "resolve_goal",
]

_DECODE_ATOMS = frozenset({"occurs", "at", "use", "present", "sval"})


# --------------------------------------------------------------------------- the problem


@dataclass(frozen=True, eq=False)
class CpmpProblem:
    """A theory, a world, the world's roadmap and its extracted motion facts."""

    theory: Theory
    world: World
    roadmap: Roadmap
    extraction: Extraction
    cache: CacheInfo | None = None
    backend: str = "fast"
    seconds: tuple[tuple[str, float], ...] = ()  # load / roadmap / extract stages
    coverage: Mapping[str, Any] = field(default_factory=dict)

    def roadmap_stats(self) -> dict[str, Any]:
        stats = self.extraction.stats
        return {
            "vertices": self.roadmap.num_vertices,
            "edges": self.roadmap.num_edges,
            "regions": stats.regions,
            "links": stats.links,
            "transitions": stats.transitions,
            "transition_edges": stats.transition_edges,
            "ambiguous_edges": stats.ambiguous_edges,
            "pruned_regions": stats.pruned_regions,
            "start_region": self.extraction.start_region,
            "cache": None if self.cache is None else self.cache.status,
            "settings": self.roadmap.settings.to_json(),
            "backend": self.backend,
        }


def load_problem(
    theory_path: str | Path,
    world_path: str | Path,
    *,
    backend: str = "fast",
    use_cache: bool = True,
    vertices: int | None = None,
    seed: int | None = None,
    progress: bool | None = None,
) -> CpmpProblem:
    """Load the theory and the world, build or load the roadmap, extract the motion facts."""
    from .world import load_world

    t0 = time.perf_counter()
    if not Path(theory_path).is_file():
        raise CpmpError(f"{theory_path}: no such file")
    theory = sitcalc.load(theory_path)
    t_theory = time.perf_counter() - t0
    t0 = time.perf_counter()
    if not Path(world_path).is_file():
        raise WorldError(f"no world file {str(world_path)!r}")
    world = load_world(world_path)
    t_world = time.perf_counter() - t0
    problem = make_problem(theory, world, backend=backend, use_cache=use_cache,
                           vertices=vertices, seed=seed, progress=progress)
    return _with_seconds(problem, (("load_theory", t_theory), ("load_world", t_world)))


def make_problem(
    theory: Theory,
    world: World,
    *,
    backend: str = "fast",
    use_cache: bool = True,
    vertices: int | None = None,
    seed: int | None = None,
    progress: bool | None = None,
) -> CpmpProblem:
    """The problem of a loaded theory and world (the roadmap from the cache when it is there).
    Raises WorldError when the world does not label every shared atom of the theory."""
    from .cache import load_or_build
    from .cli import check_coverage
    from .collision import make_checker
    from .extract import extract
    from .roadmap import Settings

    coverage = check_coverage(theory, world)  # unlabeled shared atoms: an error, named
    settings = Settings.from_world(world, vertices=vertices, seed=seed)
    t0 = time.perf_counter()
    roadmap, info = load_or_build(world, lambda: make_checker(world, backend), settings,
                                  backend=backend, use_cache=use_cache, progress=progress)
    t_roadmap = time.perf_counter() - t0
    t0 = time.perf_counter()
    obstacles = [(o.name, o.condition_text or "") for o in world.movable_obstacles]
    extraction = extract(roadmap.graph(), obstacles, world.label_atoms)
    t_extract = time.perf_counter() - t0
    return CpmpProblem(theory, world, roadmap, extraction, info, backend,
                       (("roadmap", t_roadmap), ("extract", t_extract)), coverage)


def _with_seconds(problem: CpmpProblem, before: tuple[tuple[str, float], ...]) -> CpmpProblem:
    return CpmpProblem(problem.theory, problem.world, problem.roadmap, problem.extraction,
                       problem.cache, problem.backend, before + problem.seconds,
                       problem.coverage)


# --------------------------------------------------------------------------- the program


def check_condition(theory: Theory, world: World, name: str, text: str,
                     parsed: Any) -> Formula:
    """An obstacle's present_while formula, checked against the theory's symbols."""
    from sitcalc.check import check_formula
    from sitcalc.parse import parse_formula

    obstacle = next((o for o in world.obstacles if o.name == name), None)
    where = getattr(obstacle, "pos", None)
    try:
        formula = parsed if parsed is not None else parse_formula(text, f"<present_while {name}>")
        return check_formula(theory, formula, where="a present_while formula", text=text)
    except CpmpError as error:
        message = getattr(error, "message", None) or str(error)
        raise WorldError(f"obstacle {name!r}: present_while = {text!r} does not fit the theory "
                         f"{theory.path}: {message}", pos=where) from None


def present_rules(theory: Theory, world: World, compiler: Any) -> Program:
    """`present(O,0)` (base) and `present(O,t)` (step) rules for every movable obstacle,
    compiled from its present_while formula by `compiler` (the `sitcalc.compile.Compiler`
    that compiled the theory, so auxiliary predicates get fresh names).

    sitcalc.compile has no public formula-to-rules function; this uses the compiler's
    internal statement API the way `compile_constraint` does."""
    from sitcalc.compile import ZERO, ASym, T, pos

    from .extract import asp_name

    compiler.blocks = {part: [] for part in PARTS}
    for obstacle in world.movable_obstacles:
        text = obstacle.condition_text or ""
        formula = check_condition(theory, world, obstacle.name, text, obstacle.condition)
        name = asp_name(obstacle.name)
        st = compiler.stmt(formula)
        for body in compiler.bodies(st, formula, compiler.ctx(st, ZERO, "base"), True):
            compiler.add_rule(st, "base", pos("present", ASym(name), ZERO), body)
        for body in compiler.bodies(st, formula, compiler.ctx(st, T, "step"), True):
            compiler.add_rule(st, "step", pos("present", ASym(name), T), body)
        compiler.emit(f"% obstacle {obstacle.name} is present while {text}", st)
    program = Program()
    for part in PARTS:
        program = program.add(part, "\n".join(compiler.blocks[part]) + "\n")
    return program


def resolve_goal(theory: Theory, goal: Formula | str | None) -> Formula | None:
    """A goal given as text, parsed and checked against `theory`; a formula or None as is."""
    if isinstance(goal, str):
        from sitcalc.solver import parse_goal

        return parse_goal(theory, goal)
    return goal


def motion_program(problem: CpmpProblem, goal: Formula | None = None) -> Program:
    """The compiled theory joined to the motion facts, present/2 rules and cpmp.lp."""
    from sitcalc.compile import Compiler

    compiler = Compiler(problem.theory)
    program = compiler.compile(goal)
    program = program.merge(present_rules(problem.theory, problem.world, compiler))
    program = problem.extraction.add_to(program)
    for part, text in encoding_parts("cpmp.lp").items():
        program = program.add(part, text)
    return program


# --------------------------------------------------------------------------- diagnostics


@frozen
class InvalidAction:
    """A ground action whose shared effects no transition can realize (excluded in BAT')."""

    action: str
    may_switch_on: tuple[str, ...]
    may_switch_off: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        return {"action": self.action, "may_switch_on": list(self.may_switch_on),
                "may_switch_off": list(self.may_switch_off)}


@frozen
class Diagnostics:
    invalidated: tuple[InvalidAction, ...] = ()
    never_switched: tuple[str, ...] = ()  # labeled shared atoms no transition switches
    unanalysed: tuple[str, ...] = ()  # shared fluents defined by successor state axioms
    unshared_labels: tuple[str, ...] = ()
    logic_status: str | None = None  # when motion found no plan: the theory alone
    logic_plan: tuple[str, ...] | None = None
    blocked_step: int | None = None  # first step of logic_plan motion cannot realize
    blocked_action: str | None = None
    message: str = ""

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "invalidated_actions": [a.to_json() for a in self.invalidated],
            "never_switched": list(self.never_switched),
        }
        if self.unanalysed:
            data["unanalysed_shared_fluents"] = list(self.unanalysed)
        if self.unshared_labels:
            data["unshared_labels"] = list(self.unshared_labels)
        if self.logic_status is not None:
            data["logic_only"] = {
                "status": self.logic_status,
                "plan": list(self.logic_plan) if self.logic_plan is not None else None,
                "blocked_step": self.blocked_step,
                "blocked_action": self.blocked_action,
            }
        if self.message:
            data["message"] = self.message
        return data


def _value_text(value: Any) -> str:
    return str(value)


def _atom_text(name: str, args: Iterable[Any]) -> str:
    args = tuple(args)
    return name if not args else f"{name}({','.join(_value_text(a) for a in args)})"


def _eval_term(term: Any, env: Mapping[str, Any]) -> Any:
    if isinstance(term, Var):
        return env[term.name]
    if isinstance(term, Int):
        return term.value
    if isinstance(term, Arith):
        left, right = _eval_term(term.left, env), _eval_term(term.right, env)
        if not isinstance(left, int) or not isinstance(right, int):
            raise KeyError(term.op)
        return left + right if term.op == "+" else left - right
    if isinstance(term, App):
        if not term.args:
            return term.name
        return _atom_text(term.name, (_eval_term(a, env) for a in term.args))
    raise KeyError(type(term).__name__)


def _vars_of(term: Any, out: dict[str, Var]) -> None:
    if isinstance(term, Var):
        out.setdefault(term.name, term)
    elif isinstance(term, App):
        for arg in term.args:
            _vars_of(arg, out)
    elif isinstance(term, Arith):
        _vars_of(term.left, out)
        _vars_of(term.right, out)


def shared_effects(theory: Theory) -> dict[str, tuple[frozenset[str], frozenset[str]]]:
    """For every ground action with effect axioms on shared fluents: the shared atoms it may
    make true and may make false (conditions ignored: an over-approximation)."""
    from sitcalc.evaluate import ground_actions

    from .extract import asp_atom

    shared = {s.name for s in theory.shared}
    on: dict[str, set[str]] = {}
    off: dict[str, set[str]] = {}
    by_name: dict[str, list[tuple[str, tuple[Any, ...]]]] = {}
    for name, args in ground_actions(theory):
        by_name.setdefault(name, []).append((name, tuple(args)))
    for axiom in theory.effects:
        effects = [e for e in axiom.effects if e.fluent.name in shared and e.value is None]
        if not effects:
            continue
        for name, args in by_name.get(axiom.action.name, ()):
            env: dict[str, Any] = {}
            if not _match(axiom.action.args, args, env):
                continue
            free: dict[str, Var] = {}
            for effect in effects:
                _vars_of(effect.fluent, free)
            rest = [v for n, v in free.items() if n not in env]
            domains = [tuple(v.domain or ()) for v in rest]
            action = _atom_text(name, args)
            for combo in itertools.product(*domains):
                local = dict(env)
                local.update({v.name: value for v, value in zip(rest, combo, strict=True)})
                for effect in effects:
                    try:
                        atom = asp_atom(_eval_term(effect.fluent, local))
                    except (KeyError, MotionError):
                        continue
                    (on if effect.positive else off).setdefault(action, set()).add(atom)
    actions = set(on) | set(off)
    return {a: (frozenset(on.get(a, ())), frozenset(off.get(a, ()))) for a in actions}


def _match(patterns: tuple[Any, ...], values: tuple[Any, ...], env: dict[str, Any]) -> bool:
    if len(patterns) != len(values):
        return False
    for pattern, value in zip(patterns, values, strict=True):
        if isinstance(pattern, Var):
            if pattern.name in env and env[pattern.name] != value:
                return False
            env[pattern.name] = value
            continue
        try:
            if _eval_term(pattern, env) != (value if not isinstance(value, str) else value):
                return False
        except KeyError:
            return False
    return True


def invalidated_actions(theory: Theory, extraction: Extraction) -> tuple[InvalidAction, ...]:
    """Ground actions that may switch shared atoms but that no transition can realize."""
    labeled = set(extraction.atoms)
    out: list[InvalidAction] = []
    moves = [(t.on, t.off) for t in extraction.transitions]
    for action, (may_on, may_off) in sorted(shared_effects(theory).items()):
        may_on = frozenset(a for a in may_on if a in labeled)
        may_off = frozenset(a for a in may_off if a in labeled)
        if not may_on and not may_off:
            continue
        if any(t_on <= may_on and t_off <= may_off for t_on, t_off in moves):
            continue
        out.append(InvalidAction(action, tuple(sorted(may_on)), tuple(sorted(may_off))))
    return tuple(out)


def diagnose(problem: CpmpProblem) -> Diagnostics:
    """What can be said before solving. Raises MotionError when the start configuration does
    not fit s0 (its label differs from s0's shared valuation, or an obstacle present in s0
    blocks it)."""
    _check_start(problem)
    ex = problem.extraction
    switched = {a for t in ex.transitions for a in (t.on | t.off)}
    shared_labeled = set(problem.coverage.get("shared_atoms", ())) or set(ex.atoms)
    never = tuple(sorted(a for a in shared_labeled if a not in switched))
    ssa_defined = {ax.fluent.name for ax in problem.theory.ssas}
    unanalysed = tuple(sorted(s.name for s in problem.theory.shared if s.name in ssa_defined))
    return Diagnostics(
        invalidated=invalidated_actions(problem.theory, ex),
        never_switched=never,
        unanalysed=unanalysed,
        unshared_labels=tuple(problem.coverage.get("unshared_labels", ())),
    )


def initial_present(problem: CpmpProblem) -> frozenset[str]:
    """The movable obstacles present in s0 (their formulas evaluated by sitcalc.evaluate)."""
    from sitcalc.evaluate import holds, initial_state

    state = initial_state(problem.theory)
    out = set()
    for obstacle in problem.world.movable_obstacles:
        formula = check_condition(problem.theory, problem.world, obstacle.name,
                                   obstacle.condition_text or "", obstacle.condition)
        if holds(problem.theory, formula, state):
            out.add(obstacle.name)
    return frozenset(out)


def _check_start(problem: CpmpProblem) -> None:
    from sitcalc.evaluate import initial_state

    ex = problem.extraction
    start = next(r for r in ex.regions if r.id == ex.start_region)
    state = initial_state(problem.theory)
    shared = set(problem.coverage.get("shared_atoms", ()))
    from .extract import asp_atom

    s0 = {asp_atom(_atom_text(n, a)) for n, a in state.true} & shared
    label = set(start.label)
    if label != s0:
        raise MotionError(
            f"the start configuration of {problem.world.file} does not fit s0 of "
            f"{problem.theory.path}: the world labels it {{{', '.join(sorted(label))}}}, "
            f"s0 has the shared atoms {{{', '.join(sorted(s0))}}} true"
        )
    blocking = set(start.blocked) & initial_present(problem)
    if blocking:
        raise MotionError(
            f"the start configuration of {problem.world.file} meets "
            f"{', '.join(sorted(blocking))}, present in s0"
        )


# --------------------------------------------------------------------------- solving


@frozen
class StepMotion:
    """How step `step` (1-based) is realized: by transition `transition` from region
    `source` (None: the action changes no shared atom and the robot stays), ending in
    region `region`."""

    step: int
    action: str
    transition: str | None
    source: str | None
    region: str

    def to_json(self) -> dict[str, Any]:
        return {"step": self.step, "action": self.action, "transition": self.transition,
                "source": self.source, "region": self.region}


@frozen
class CpmpResult:
    status: Status
    plan: tuple[str, ...] | None
    result: Result
    start_region: str
    steps: tuple[StepMotion, ...] = ()
    present: tuple[frozenset[str], ...] = ()  # movable obstacles present in states 0..n
    valuations: tuple[frozenset[str], ...] = ()  # shared labeled atoms true in states 0..n
    diagnostics: Diagnostics = field(default_factory=Diagnostics)
    seconds: tuple[tuple[str, float], ...] = ()

    def to_json(self) -> dict[str, Any]:
        data = self.result.to_json()
        data["motion"] = {
            "start_region": self.start_region,
            "steps": [s.to_json() for s in self.steps],
        }
        data["diagnostics"] = self.diagnostics.to_json()
        data["seconds"] = {k: round(v, 4) for k, v in self.seconds}
        return data


def _session(program: Program) -> Any:
    from sitcalc.solver import Session

    return Session(program)


def fix_plan(program: Program, actions: Iterable[str]) -> Program:
    """`program` with the logic plan fixed: `plan_step(A, k)` facts for encodings/cpmp.lp."""
    return program.add_facts("base", [f"plan_step({a},{k})"
                                      for k, a in enumerate(actions, start=1)])


def decode_motion(atoms: Iterable[str], actions: tuple[str, ...], start_region: str
            ) -> tuple[tuple[StepMotion, ...], tuple[frozenset[str], ...],
                       tuple[frozenset[str], ...]]:
    """Read at/use/present/sval of the plan's model (kept by the solver: `Result.atoms`)."""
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
        if s.name == "at":
            at[t] = str(args[0])
        elif s.name == "use":
            use[t] = str(args[0])
        elif s.name == "present" and t in present:
            present[t].add(str(args[0]).strip('"'))
        elif s.name == "sval" and t in sval:
            sval[t].add(str(args[0]))
    if at.get(0) != start_region:
        raise SolveError(f"internal: the robot does not start in {start_region}")
    steps = [StepMotion(t, actions[t - 1], use.get(t), None, at[t]) for t in range(1, n + 1)]
    return (tuple(steps), tuple(frozenset(present[t]) for t in range(n + 1)),
            tuple(frozenset(sval[t]) for t in range(n + 1)))


def _with_sources(steps: tuple[StepMotion, ...], extraction: Extraction
                  ) -> tuple[StepMotion, ...]:
    source_of = {x.id: x.source for x in extraction.transitions}
    return tuple(StepMotion(s.step, s.action, s.transition,
                            source_of.get(s.transition) if s.transition else None, s.region)
                 for s in steps)


def check_plan(problem: CpmpProblem, actions: Iterable[str], program: Program | None = None
               ) -> int | None:
    """The first step (1-based) of a plan of the theory that motion cannot realize, or None
    when the robot can realize all of them (goal not required). The actions must be
    executable in the theory; a step the theory itself refuses is reported the same way."""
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


def plan(problem: CpmpProblem, goal: Formula | str | None = None,
         *, diagnostics: Diagnostics | None = None,
         on_stage: Callable[[str], None] | None = None,
         **solve_options: Any) -> CpmpResult:
    """A shortest plan of the theory that the robot can realize in the world.

    `solve_options` are those of `sitcalc.solve_program` (max_horizon, min_horizon, timeout,
    models, on_step, clingo_args, loop_check, threads). `diagnostics`: reuse what `diagnose`
    found."""
    from sitcalc.solver import goal_formula

    seconds: list[tuple[str, float]] = []
    t0 = time.perf_counter()
    diag = diagnostics if diagnostics is not None else diagnose(problem)
    formula = resolve_goal(problem.theory, goal)
    program = motion_program(problem, formula)
    seconds.append(("compile", time.perf_counter() - t0))
    if on_stage:
        on_stage("solving")
    t0 = time.perf_counter()
    result = sitcalc.solve_program(program, theory=problem.theory,
                                   goal=goal_formula(problem.theory, formula),
                                   keep_atoms=_DECODE_ATOMS, **solve_options)
    seconds.append(("solve", time.perf_counter() - t0))
    start = problem.extraction.start_region
    if result.status is not Status.PLAN_FOUND or result.plan is None:
        t0 = time.perf_counter()
        if result.status is not Status.TIMEOUT:
            diag = _explain(problem, program, formula, diag, solve_options)
        seconds.append(("logic_only", time.perf_counter() - t0))
        return CpmpResult(result.status, None, result, start, diagnostics=diag,
                          seconds=tuple(seconds))
    t0 = time.perf_counter()
    steps, present, valuations = decode_motion(result.atoms[0], result.plan, start)
    steps = _with_sources(steps, problem.extraction)
    seconds.append(("decode_regions", time.perf_counter() - t0))
    return CpmpResult(result.status, result.plan, result, start, steps, present, valuations,
                      diag, tuple(seconds))


def _explain(problem: CpmpProblem, program: Program, formula: Formula | None,
             diag: Diagnostics, options: Mapping[str, Any]) -> Diagnostics:
    """No plan with motion: does the theory alone have one, and where does motion stop it?"""
    keep = {k: v for k, v in options.items()
            if k in ("max_horizon", "min_horizon", "timeout", "clingo_args", "threads")}
    logic = sitcalc.solve(problem.theory, formula, **keep)
    if logic.status is not Status.PLAN_FOUND or logic.plan is None:
        return _replace(diag, logic_status=logic.status.value,
                        message=f"the theory alone has no plan either ({logic.status.value}"
                        + (f": {logic.reason}" if logic.reason else "") + ")")
    blocked = check_plan(problem, logic.plan, program)
    names = [a.action for a in diag.invalidated]
    message = (f"the theory alone has a plan of {len(logic.plan)} actions; the motion side "
               "blocks it")
    action = None
    if blocked is not None:
        action = logic.plan[blocked - 1]
        message += f": step {blocked}, {action}, cannot be realized by the robot"
    if names:
        message += "; actions no transition can realize: " + ", ".join(names)
    return _replace(diag, logic_status=logic.status.value, logic_plan=logic.plan,
                    blocked_step=blocked, blocked_action=action, message=message)


def _replace(diag: Diagnostics, **changes: Any) -> Diagnostics:
    from dataclasses import replace

    return replace(diag, **changes)
