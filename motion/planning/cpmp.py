"""CPMP end to end: the combination T(ATM, BAT) of a theory with a world's roadmap, solved.

    problem = load_problem("examples/phone/phone_motion.sc", "examples/phone/world.toml")
    result = plan(problem)                       # the theory's goals, shortest plan first
    result.status, result.plan, result.steps     # steps: the move and class per step

This is the paper's NaiveSolution up to LocalMotionPlan (motion/decoding/localplan.py decodes the
result into a joint trajectory):

1. `FindActionFromMP`: the roadmap (`motion.roadmaps.cache.load_or_build`, the fast checker) and its
   extraction (`motion.extraction.extract.extract`) give the motion facts (docs/motion-facts.md).
2. The compact abstraction (`analyse`, motion/extraction/abstraction.py): regions the theory can
   never use and transitions no action explains are dropped, reachability within a state is
   computed outside ASP (moves), regions no plan can tell apart are merged (the exact,
   bisimulation quotient) and the result is reduced by simulation (`compact`: what clingo
   reads). The labeled atoms motion never switches are *frozen* at their s0 value, and the
   ground actions that would switch one unconditionally can never be realized: they are
   removed from the theory clingo is given (`MotionAnalysis.theory`), so the compiler's
   relaxed reachability answers "no plan" before any search when the goal needs one.
3. `T(ATM, BAT)`: that theory compiled (`sitcalc.compile`) plus the abstraction's facts plus
   `encodings/cpmp.lp` plus `present(O,T)` rules compiled from every movable obstacle's
   `present_while` formula with the theory's own compiler (docs/cpmp.md).
4. `GeneralPlanner`: `sitcalc.solve_program`, the same multi-shot horizon loop as `cpmp
   solve`; robot moves are not plan steps. The plan found is realized on the exact quotient
   in Python (`realize`): the same plan always gives the same steps, whichever model clingo
   found.

Diagnostics (before solving): the shared atoms the world must label, the start region's
label against s0, and the *invalidated actions* (the paper's BAT -> BAT'): ground actions
whose effect axioms can switch shared atoms but which no move can realize. When no plan is
found, the theory alone is solved too: if it has a plan, the motion side blocks it, and the
step named is the first whose action no move realizes (else the first the robot cannot
realize in that plan).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import clingo

import sitcalc
from motion.errors import MotionError, WorldError
from motion.extraction import facts as F
from motion.extraction.abstraction import Abstraction, abstract, simulation_reduce
from sitcalc.check.theory import Theory
from sitcalc.compile.program import PARTS, Program
from sitcalc.compile.resources import encoding_parts
from sitcalc.errors import CpmpError, SolveError
from sitcalc.frozen import frozen
from sitcalc.language.ast import (
    And,
    App,
    Arith,
    BoolConst,
    Compare,
    Effect,
    Formula,
    Int,
    Not,
    Or,
    PossAxiom,
    SymbolKind,
    Var,
)
from sitcalc.solving.result import Result, Status

if TYPE_CHECKING:
    from motion.extraction.extract import Extraction
    from motion.roadmaps.cache import CacheInfo
    from motion.roadmaps.roadmap import Roadmap
    from motion.world import World

__all__ = [
    "CpmpProblem",
    "CpmpResult",
    "Diagnostics",
    "ImpossibleAction",
    "InvalidAction",
    "MotionAnalysis",
    "StepMotion",
    "analyse",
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
    "realize",
    "reanalyse",
    "resolve_goal",
]



# --------------------------------------------------------------------------- the analysis


@frozen
class ImpossibleAction:
    """A ground action motion can never realize: it makes `atom` `value` unconditionally,
    and no move ever switches `atom` away from its value in s0 (`frozen`)."""

    action: str
    atom: str
    value: bool

    def to_json(self) -> dict[str, Any]:
        return {"action": self.action, "atom": self.atom, "value": self.value}

    def reason(self) -> str:
        way = "on" if self.value else "off"
        return f"it switches {self.atom} {way}, which no transition of the roadmap switches {way}"


@dataclass(frozen=True, eq=False)
class MotionAnalysis:
    """What the theory and the extraction tell together (module docstring, step 2)."""

    exact: Abstraction  # the bisimulation quotient: every region of a class has its moves
    compact: Abstraction  # reduced by simulation: the facts clingo reads
    theory: Theory  # the theory clingo is given: the problem's without `impossible`
    impossible: tuple[ImpossibleAction, ...]
    frozen_atoms: tuple[tuple[str, bool], ...]  # labeled shared atoms no move switches
    analysed: bool  # every shared fluent has effect axioms (none is defined by an SSA)
    seconds: float

    def to_json(self) -> dict[str, Any]:
        c, e = self.compact.stats, self.exact.stats
        return {
            "classes": c.classes,
            "moves": c.moves,
            "labels": c.labels,
            "exact_classes": e.classes,
            "exact_moves": e.moves,
            "entry_regions": e.entry_regions,
            "unusable_regions": e.unusable_regions,
            "unexplained_transitions": e.unexplained_transitions,
            "impossible_actions": [a.to_json() for a in self.impossible],
            "frozen_atoms": {a: v for a, v in self.frozen_atoms},
            "quotient": e.quotient,
            "seconds": round(self.seconds, 4),
        }


def _unconditional_effects(theory: Theory) -> dict[str, tuple[frozenset[str], frozenset[str]]]:
    """For every ground action: the shared atoms it makes true and false whatever the state
    (effect axioms without a condition), on fluents without a successor state axiom."""
    return _ground_effects(theory, unconditional=True)


def analyse(
    theory: Theory, extraction: Extraction, *, quotient: bool = True, reduce: bool = True
) -> MotionAnalysis:
    """The compact abstraction of `extraction` for `theory`, the frozen atoms and the
    actions motion can never realize (module docstring). `quotient=False` keeps every entry
    region a class of its own and `reduce=False` skips the simulation reduction (the plans
    are the same: for comparisons)."""
    from motion.extraction.extract import asp_atom
    from motion.extraction.shared import shared_atoms
    from sitcalc.progression.evaluate import atom_str, initial_state

    t0 = time.perf_counter()
    shared = set(shared_atoms(theory))
    labeled = set(extraction.atoms)
    usable = shared & labeled
    ssa = {ax.fluent.name for ax in theory.ssas}
    analysed = not any(s.name in ssa for s in theory.shared)
    may = shared_effects(theory)
    sure = _unconditional_effects(theory)
    s0 = {asp_atom(atom_str((n, tuple(a)))) for n, a in initial_state(theory).true}
    removed: dict[str, ImpossibleAction] = {}
    while True:
        possible = [(on, off) for a, (on, off) in may.items() if a not in removed]
        allowed = None
        if analysed:

            def allowed(
                on: frozenset[str],
                off: frozenset[str],
                possible: list[tuple[frozenset[str], frozenset[str]]] = possible,
            ) -> bool:
                return any(on <= may_on and off <= may_off for may_on, may_off in possible)

        exact = abstract(extraction, usable_atoms=usable, allowed=allowed, quotient=quotient)
        frozen_atoms = _frozen_atoms(exact, usable, s0)
        found = _impossible_actions(frozen_atoms, may, sure)
        if found.keys() == removed.keys():
            break
        removed = found
    compact = simulation_reduce(exact) if reduce and quotient else exact
    impossible = tuple(removed[a] for a in sorted(removed))
    return MotionAnalysis(
        exact=exact,
        compact=compact,
        theory=_without_actions(theory, set(removed)),
        impossible=impossible,
        frozen_atoms=tuple(sorted(frozen_atoms.items())),
        analysed=analysed,
        seconds=time.perf_counter() - t0,
    )


def _frozen_atoms(exact: Abstraction, usable: set[str], s0: set[str]) -> dict[str, bool]:
    """The usable atoms no move switches (off when false in s0, on when true): atom -> its
    value in s0."""
    switched_on = {a for m in exact.moves for a in m.on}
    switched_off = {a for m in exact.moves for a in m.off}
    return {
        a: a in s0
        for a in sorted(usable)
        if (a not in s0 and a not in switched_on) or (a in s0 and a not in switched_off)
    }


def _impossible_actions(
    frozen_atoms: Mapping[str, bool],
    may: Mapping[str, tuple[frozenset[str], frozenset[str]]],
    sure: Mapping[str, tuple[frozenset[str], frozenset[str]]],
) -> dict[str, ImpossibleAction]:
    """The actions that surely switch a frozen atom (and may not switch it back on)."""
    found: dict[str, ImpossibleAction] = {}
    for action, (on, off) in sorted(sure.items()):
        may_on = may.get(action, (frozenset(), frozenset()))[0]
        for atom in sorted(on):
            if frozen_atoms.get(atom) is False:
                found.setdefault(action, ImpossibleAction(action, atom, True))
        for atom in sorted(off):
            if frozen_atoms.get(atom) is True and atom not in may_on:
                found.setdefault(action, ImpossibleAction(action, atom, False))
    return found


def _without_actions(theory: Theory, actions: set[str]) -> Theory:
    """`theory` with the ground actions `actions` (as .sc text) never possible: their
    precondition gets `~(X1 = v1 & ...)` for each, an exact test the compiler's relaxed
    reachability reads too (a derived Theory; the file is not changed)."""
    if not actions:
        return theory
    from sitcalc.progression.evaluate import atom_str, ground_actions

    removed: dict[str, list[tuple[Any, ...]]] = {}
    for name, args in ground_actions(theory):
        if atom_str((name, tuple(args))) in actions:
            removed.setdefault(name, []).append(tuple(args))
    poss = {ax.action.name: ax for ax in theory.poss}
    new_poss = [ax for ax in theory.poss if ax.action.name not in removed]
    for sig in theory.actions:
        if sig.name not in removed:
            continue
        axiom = poss.get(sig.name)
        if axiom is None:
            params = tuple(Var(f"MOTION_A{i}", domain=tuple(dom)) for i, dom in enumerate(sig.args))
            axiom = PossAxiom(
                App(sig.name, params, kind=SymbolKind.ACTION),
                Var("S", kind="situation"),
                BoolConst(True),
            )
        cases: list[Formula] = []
        for args in removed[sig.name]:
            tests = tuple(
                Compare("=", p, _constant(v)) for p, v in zip(axiom.action.args, args, strict=True)
            )
            cases.append(And(tests) if len(tests) > 1 else tests[0] if tests else BoolConst(True))
        excluded = Not(Or(tuple(cases)) if len(cases) > 1 else cases[0])
        new_poss.append(replace(axiom, body=And((axiom.body, excluded))))
    return replace(theory, poss=tuple(new_poss))


def _constant(value: Any) -> Any:
    if isinstance(value, int) and not isinstance(value, bool):
        return Int(value)
    return App(str(value), (), kind=SymbolKind.CONSTANT)


# --------------------------------------------------------------------------- the problem


@dataclass(frozen=True, eq=False)
class CpmpProblem:
    """A theory, a world, the world's roadmap, its extracted motion facts and their
    analysis with the theory (the abstraction clingo reads)."""

    theory: Theory
    world: World
    roadmap: Roadmap
    extraction: Extraction
    analysis: MotionAnalysis
    cache: CacheInfo | None = None
    backend: str = "fast"
    seconds: tuple[tuple[str, float], ...] = ()  # load / roadmap / extract / abstract
    coverage: Mapping[str, Any] = field(default_factory=dict)
    extraction_cache: str = "off"  # the extraction from the cache (motion/extraction/derived.py)?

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
            "abstraction": self.analysis.to_json(),
            "cache": None if self.cache is None else self.cache.status,
            "extraction_cache": self.extraction_cache,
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
    quotient: bool = True,
) -> CpmpProblem:
    """Load the theory and the world, build or load the roadmap, extract the motion facts
    and analyse them with the theory."""
    from motion.world import load_world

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
    problem = make_problem(
        theory,
        world,
        backend=backend,
        use_cache=use_cache,
        vertices=vertices,
        seed=seed,
        progress=progress,
        quotient=quotient,
    )
    return replace(
        problem, seconds=(("load_theory", t_theory), ("load_world", t_world)) + problem.seconds
    )


def make_problem(
    theory: Theory,
    world: World,
    *,
    backend: str = "fast",
    use_cache: bool = True,
    vertices: int | None = None,
    seed: int | None = None,
    progress: bool | None = None,
    quotient: bool = True,
) -> CpmpProblem:
    """The problem of a loaded theory and world (the roadmap from the cache when it is there).
    Raises WorldError when the world does not label every shared atom of the theory."""
    from motion.checkers import make_checker
    from motion.extraction.derived import cached_extract
    from motion.extraction.shared import check_coverage
    from motion.roadmaps.cache import load_or_build
    from motion.roadmaps.roadmap import Settings

    coverage = check_coverage(theory, world)  # unlabeled shared atoms: an error, named
    settings = Settings.from_world(world, vertices=vertices, seed=seed)
    t0 = time.perf_counter()
    roadmap, info = load_or_build(
        world,
        lambda: make_checker(world, backend),
        settings,
        backend=backend,
        use_cache=use_cache,
        progress=progress,
    )
    t_roadmap = time.perf_counter() - t0
    t0 = time.perf_counter()
    obstacles = [(o.name, o.condition_text or "") for o in world.movable_obstacles]
    extraction, extraction_cache = cached_extract(roadmap.graph(), info, obstacles,
                                                  world.label_atoms)
    t_extract = time.perf_counter() - t0
    analysis = analyse(theory, extraction, quotient=quotient)
    return CpmpProblem(
        theory,
        world,
        roadmap,
        extraction,
        analysis,
        info,
        backend,
        (("roadmap", t_roadmap), ("extract", t_extract), ("abstract", analysis.seconds)),
        coverage,
        extraction_cache,
    )


def reanalyse(problem: CpmpProblem, *, quotient: bool = True, reduce: bool = True) -> CpmpProblem:
    """The same problem analysed again (`analyse`): with `quotient=False` or `reduce=False`
    the plans are the same, only the abstraction clingo reads is larger."""
    analysis = analyse(problem.theory, problem.extraction, quotient=quotient, reduce=reduce)
    return replace(problem, analysis=analysis)


# --------------------------------------------------------------------------- the program


def check_condition(theory: Theory, world: World, name: str, text: str, parsed: Any) -> Formula:
    """An obstacle's present_while formula, checked against the theory's symbols."""
    from sitcalc.check import check_formula
    from sitcalc.language.parse import parse_formula

    obstacle = next((o for o in world.obstacles if o.name == name), None)
    where = getattr(obstacle, "pos", None)
    try:
        formula = parsed if parsed is not None else parse_formula(text, f"<present_while {name}>")
        return check_formula(theory, formula, where="a present_while formula", text=text)
    except CpmpError as error:
        message = getattr(error, "message", None) or str(error)
        raise WorldError(
            f"obstacle {name!r}: present_while = {text!r} does not fit the theory "
            f"{theory.path}: {message}",
            pos=where,
        ) from None


def present_rules(theory: Theory, world: World, compiler: Any) -> Program:
    """`present(O,0)` (base) and `present(O,t)` (step) rules for every movable obstacle,
    compiled from its present_while formula by `compiler` (the `sitcalc.compile.Compiler`
    that compiled the theory, so auxiliary predicates get fresh names).

    sitcalc.compile has no public formula-to-rules function; this uses the compiler's
    internal statement API the way `compile_constraint` does."""
    from motion.extraction.extract import asp_name
    from sitcalc.compile import ZERO, ASym, T, pos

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
        from sitcalc.solving.solver import parse_goal

        return parse_goal(theory, goal)
    return goal


def motion_program(
    problem: CpmpProblem, goal: Formula | None = None, *, abstraction: Abstraction | None = None
) -> Program:
    """The compiled theory (without the actions motion can never realize) joined to the
    abstraction's facts (the compact one unless `abstraction` is given), present/2 rules and
    encodings/cpmp.lp."""
    from sitcalc.compile import Compiler

    theory = problem.analysis.theory
    compiler = Compiler(theory)
    program = compiler.compile(goal)
    program = program.merge(present_rules(theory, problem.world, compiler))
    program = (abstraction or problem.analysis.compact).add_to(program)
    for part, text in encoding_parts("cpmp.lp").items():
        program = program.add(part, text)
    return program


# --------------------------------------------------------------------------- diagnostics


@frozen
class InvalidAction:
    """A ground action whose shared effects no move can realize (excluded in BAT')."""

    action: str
    may_switch_on: tuple[str, ...]
    may_switch_off: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        return {
            "action": self.action,
            "may_switch_on": list(self.may_switch_on),
            "may_switch_off": list(self.may_switch_off),
        }


@frozen
class Diagnostics:
    invalidated: tuple[InvalidAction, ...] = ()
    never_switched: tuple[str, ...] = ()  # labeled shared atoms no move switches
    unanalysed: tuple[str, ...] = ()  # shared fluents defined by successor state axioms
    unshared_labels: tuple[str, ...] = ()
    impossible: tuple[ImpossibleAction, ...] = ()  # removed from the theory clingo solves
    logic_status: str | None = None  # when motion found no plan: the theory alone
    logic_plan: tuple[str, ...] | None = None
    blocked_step: int | None = None  # the step of logic_plan named (see `plan`)
    blocked_action: str | None = None
    blocked_reason: str | None = None
    message: str = ""

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "invalidated_actions": [a.to_json() for a in self.invalidated],
            "never_switched": list(self.never_switched),
        }
        if self.impossible:
            data["impossible_actions"] = [a.to_json() for a in self.impossible]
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
                "blocked_reason": self.blocked_reason,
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
    return _ground_effects(theory, unconditional=False)


def _ground_effects(
    theory: Theory, *, unconditional: bool
) -> dict[str, tuple[frozenset[str], frozenset[str]]]:
    """The shared atoms each ground action's effect axioms make true and false: all of them
    (conditions ignored), or only those of axioms without a condition, on fluents without a
    successor state axiom (which would override them)."""
    from sitcalc.progression.evaluate import ground_actions

    shared = {s.name for s in theory.shared}
    if unconditional:
        shared -= {ax.fluent.name for ax in theory.ssas}
    on: dict[str, set[str]] = {}
    off: dict[str, set[str]] = {}
    by_name: dict[str, list[tuple[str, tuple[Any, ...]]]] = {}
    for name, args in ground_actions(theory):
        by_name.setdefault(name, []).append((name, tuple(args)))
    for axiom in theory.effects:
        if unconditional and not (axiom.condition is None or axiom.condition == BoolConst(True)):
            continue
        effects = [e for e in axiom.effects if e.fluent.name in shared and e.value is None]
        if not effects:
            continue
        for name, args in by_name.get(axiom.action.name, ()):
            env: dict[str, Any] = {}
            if not _match(axiom.action.args, args, env):
                continue
            _instance_effects(effects, env, _atom_text(name, args), on, off)
    actions = set(on) | set(off)
    return {a: (frozenset(on.get(a, ())), frozenset(off.get(a, ()))) for a in actions}


def _instance_effects(effects: list[Effect], env: dict[str, Any], action: str,
                      on: dict[str, set[str]], off: dict[str, set[str]]) -> None:
    """Record the atoms `effects` make true (`on`) and false (`off`) for the ground `action`
    (its parameters bound in `env`), for every value of the effects' other variables."""
    from motion.extraction.extract import asp_atom

    free: dict[str, Var] = {}
    for effect in effects:
        _vars_of(effect.fluent, free)
    rest = [v for n, v in free.items() if n not in env]
    domains = [tuple(v.domain or ()) for v in rest]
    for combo in itertools.product(*domains):
        local = dict(env)
        local.update({v.name: value for v, value in zip(rest, combo, strict=True)})
        for effect in effects:
            try:
                atom = asp_atom(_eval_term(effect.fluent, local))
            except (KeyError, MotionError):
                continue
            (on if effect.positive else off).setdefault(action, set()).add(atom)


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
            if _eval_term(pattern, env) != value:
                return False
        except KeyError:
            return False
    return True


def invalidated_actions(theory: Theory, abstraction: Abstraction) -> tuple[InvalidAction, ...]:
    """Ground actions that may switch labeled shared atoms but that no move can realize (no
    move switches on only atoms the action may make true and off only atoms it may make
    false)."""
    labeled = set(abstraction.atoms)
    out: list[InvalidAction] = []
    changes = {(m.on, m.off) for m in abstraction.moves}
    for action, (may_on, may_off) in sorted(shared_effects(theory).items()):
        may_on = frozenset(a for a in may_on if a in labeled)
        may_off = frozenset(a for a in may_off if a in labeled)
        if not may_on and not may_off:
            continue
        if any(t_on <= may_on and t_off <= may_off for t_on, t_off in changes):
            continue
        out.append(InvalidAction(action, tuple(sorted(may_on)), tuple(sorted(may_off))))
    return tuple(out)


def diagnose(problem: CpmpProblem) -> Diagnostics:
    """What can be said before solving. Raises MotionError when the start configuration does
    not fit s0 (its label differs from s0's shared valuation, or an obstacle present in s0
    blocks it)."""
    _check_start(problem)
    exact = problem.analysis.exact
    switched = {a for m in exact.moves for a in (m.on | m.off)}
    shared_labeled = set(problem.coverage.get("shared_atoms", ())) or set(exact.atoms)
    never = tuple(sorted(a for a in shared_labeled if a not in switched))
    ssa_defined = {ax.fluent.name for ax in problem.theory.ssas}
    unanalysed = tuple(sorted(s.name for s in problem.theory.shared if s.name in ssa_defined))
    return Diagnostics(
        invalidated=invalidated_actions(problem.theory, exact),
        never_switched=never,
        unanalysed=unanalysed,
        unshared_labels=tuple(problem.coverage.get("unshared_labels", ())),
        impossible=problem.analysis.impossible,
    )


def initial_present(problem: CpmpProblem) -> frozenset[str]:
    """The movable obstacles present in s0 (their formulas evaluated by
    sitcalc.progression.evaluate)."""
    from sitcalc.progression.evaluate import initial_state

    return _present_in(problem, [initial_state(problem.theory)])[0]


def _present_in(problem: CpmpProblem, states: Iterable[Any]) -> list[frozenset[str]]:
    from sitcalc.progression.evaluate import holds

    conditions = [
        (
            o.name,
            check_condition(
                problem.theory, problem.world, o.name, o.condition_text or "", o.condition
            ),
        )
        for o in problem.world.movable_obstacles
    ]
    return [
        frozenset(name for name, phi in conditions if holds(problem.theory, phi, s)) for s in states
    ]


def _check_start(problem: CpmpProblem) -> None:
    from motion.extraction.extract import asp_atom
    from sitcalc.progression.evaluate import initial_state

    ex = problem.extraction
    start = next(r for r in ex.regions if r.id == ex.start_region)
    state = initial_state(problem.theory)
    shared = set(problem.coverage.get("shared_atoms", ()))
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


@frozen
class CpmpResult:
    status: Status
    plan: tuple[str, ...] | None
    result: Result
    start_region: str  # the start class of the exact quotient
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
    present = tuple(_present_in(problem, run.states))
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


def plan(
    problem: CpmpProblem,
    goal: Formula | str | None = None,
    *,
    diagnostics: Diagnostics | None = None,
    on_stage: Callable[[str], None] | None = None,
    abstraction: Abstraction | None = None,
    **solve_options: Any,
) -> CpmpResult:
    """A shortest plan of the theory that the robot can realize in the world.

    `solve_options` are those of `sitcalc.solve_program` (max_horizon, min_horizon, timeout,
    models, on_step, clingo_args, loop_check, threads). `diagnostics`: reuse what `diagnose`
    found. `abstraction`: solve with another abstraction of the problem's (the exact
    quotient, say) instead of the compact one; the steps always come from the exact one."""
    from sitcalc.solving.solver import goal_formula

    seconds: list[tuple[str, float]] = []
    t0 = time.perf_counter()
    diag = diagnostics if diagnostics is not None else diagnose(problem)
    formula = resolve_goal(problem.theory, goal)
    program = motion_program(problem, formula, abstraction=abstraction)
    seconds.append(("compile", time.perf_counter() - t0))
    if on_stage:
        on_stage("solving")
    t0 = time.perf_counter()
    result = sitcalc.solve_program(
        program,
        theory=problem.analysis.theory,
        goal=goal_formula(problem.theory, formula),
        keep_atoms=(F.PRESENT.name, F.SVAL.name),
        **solve_options,
    )
    seconds.append(("solve", time.perf_counter() - t0))
    start = problem.analysis.exact.start
    if result.status is not Status.PLAN_FOUND or result.plan is None:
        t0 = time.perf_counter()
        result = _motion_reason(problem, result)
        if result.status is not Status.TIMEOUT:
            diag = _explain(problem, formula, diag, solve_options)
        seconds.append(("logic_only", time.perf_counter() - t0))
        return CpmpResult(
            result.status, None, result, start, diagnostics=diag, seconds=tuple(seconds)
        )
    t0 = time.perf_counter()
    _, present, valuations = decode_motion(result.atoms[0], result.plan, start)
    blocked, steps = realize(problem, result.plan, valuations, present)
    if blocked is not None:
        raise SolveError(
            f"internal: the plan clingo found cannot be realized at step "
            f"{blocked} on the exact quotient: {' '.join(result.plan)}"
        )
    seconds.append(("decode_regions", time.perf_counter() - t0))
    return CpmpResult(
        result.status, result.plan, result, start, steps, present, valuations, diag, tuple(seconds)
    )


def _motion_reason(problem: CpmpProblem, result: Result) -> Result:
    """The solver's reason, with the actions motion can never realize when the relaxed
    reachability test answered (it saw the theory without them)."""
    impossible = problem.analysis.impossible
    if result.status is not Status.UNSOLVABLE or not impossible:
        return result
    if not dict(result.stats.extra).get("relaxed_unreachable"):
        return result
    names = ", ".join(a.action for a in impossible)
    reason = (
        "the goal is unreachable even in the delete relaxation once the actions the "
        f"robot can never realize are left out ({names}: each switches a shared atom "
        "that no transition of the roadmap switches)"
    )
    return replace(result, reason=reason)


def _unrealizable_step(
    problem: CpmpProblem, actions: tuple[str, ...], diag: Diagnostics
) -> tuple[int, str] | None:
    """The first step of a plan of the theory whose action no move realizes there: an
    impossible or invalidated action that changes a labeled shared atom at that step. The
    step and why."""
    _, valuations, _ = plan_states(problem, actions)
    impossible = {a.action: a for a in diag.impossible}
    invalid = {a.action: a for a in diag.invalidated}
    for t, action in enumerate(actions, start=1):
        if t >= len(valuations) or valuations[t] == valuations[t - 1]:
            continue
        if action in impossible:
            return t, impossible[action].reason()
        if action in invalid:
            on = sorted(valuations[t] - valuations[t - 1])
            off = sorted(valuations[t - 1] - valuations[t])
            what = ", ".join([f"{a} on" for a in on] + [f"{a} off" for a in off])
            return t, f"no transition of the roadmap switches {what} alone"
    return None


def _explain(
    problem: CpmpProblem, formula: Formula | None, diag: Diagnostics, options: Mapping[str, Any]
) -> Diagnostics:
    """No plan with motion: does the theory alone have one, and where does motion stop it?
    The step named is the first whose action no move realizes, else the first the robot
    cannot realize in that plan (`realize`)."""
    keep = {
        k: v
        for k, v in options.items()
        if k in ("max_horizon", "min_horizon", "timeout", "clingo_args", "threads")
    }
    logic = sitcalc.solve(problem.theory, formula, **keep)
    if logic.status is not Status.PLAN_FOUND or logic.plan is None:
        return replace(
            diag,
            logic_status=logic.status.value,
            message=f"the theory alone has no plan either ({logic.status.value}"
            + (f": {logic.reason}" if logic.reason else "")
            + ")",
        )
    message = f"the theory alone has a plan of {len(logic.plan)} actions; the motion side blocks it"
    named = _unrealizable_step(problem, logic.plan, diag)
    if named is None:
        blocked, _ = realize(problem, logic.plan)
        why = None if blocked is None else "the robot cannot realize it after the steps before"
    else:
        blocked, why = named
    action = None
    if blocked is not None:
        action = logic.plan[blocked - 1]
        message += f": step {blocked}, {action}, cannot be realized by the robot ({why})"
    names = [a.action for a in diag.invalidated]
    if names:
        message += "; actions no transition can realize: " + ", ".join(names)
    return replace(
        diag,
        logic_status=logic.status.value,
        logic_plan=logic.plan,
        blocked_step=blocked,
        blocked_action=action,
        blocked_reason=why,
        message=message,
    )
