"""Factored planning with a world: PartitionKBtoTree and FactoredPlan over T(ATM, BAT).

    problem = load_problem("examples/glasshouse/glasshouse.sc", "examples/glasshouse/world.toml")
    result = plan(problem)                  # CpmpResult, like motion.planning.cpmp.plan
    cliques = partition_hook(theory, "examples/glasshouse/world.toml")   # for cpmp partition

`sitcalc.factored` plans the logic only; it knows nothing of regions and transitions. This
module puts the roadmap into the theory before factoring it, as the paper's BAT' does:

* **BAT' (`motion_theory`).** Every ground action that may switch shared atoms gets a
  *motion guard* conjoined to its precondition: either its shared effects are already in
  place (it needs no motion: every atom it may make true is true, every atom it may make
  false is false), or the shared valuation is the label of the source region of a transition
  that can realize it (`trans_on` within the atoms it may make true, `trans_off` within those
  it may make false), and the movable obstacles that region and that transition meet are
  absent (their `present_while` formulas are false). An invalidated action of
  `motion.planning.cpmp.diagnose` (no transition at all) keeps only the first alternative: it is
  dropped wherever it would need motion. The guard is a necessary condition of the motion
  encoding (docs/cpmp.md), not a sufficient one: it does not see whether the robot can reach
  the source region inside the current state, nor the target region's obstacles.
* **FactoredPlan.** `sitcalc.factored.solve_factored` on BAT'. Since the guards read the
  shared atoms of the transition's source label, the interaction graph of BAT' joins the
  atoms that one room's transitions tie together: the tree reflects the geometry.
* **Check and decode.** The root plan is realized by motion in the *original* problem:
  `realize` follows encodings/cpmp.lp with the actions fixed, directly on the motion facts
  (the logic states are known, so this is a forward pass over the regions; `realizer=
  "clingo"` grounds the motion program with the plan fixed instead, which costs about what
  the monolithic solve costs). The first step motion cannot realize is named in a
  NO_PLAN_WITHIN_HORIZON result (or, with `fallback=True`, the monolithic
  `motion.planning.cpmp.plan` runs and the result says so). A realized plan gives the atoms
  `motion.planning.cpmp.plan` decodes (`at/use/present/sval`), so `cpmp plan --factored` runs
  LocalPlan and the validation by replay unchanged.

`partition_hook(theory, world_path)` gives `sitcalc.factored.partition` the extra cliques a
world adds: for every class of source regions with one label (a room of the glasshouse), the
shared atoms of that label, the atoms its transitions switch, and the fluents of the
`present_while` formulas of the obstacles those transitions and regions meet.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from motion.errors import WorldError
from motion.extraction import facts
from motion.extraction.extract import Region, asp_atom, asp_name
from motion.planning import cpmp as C
from motion.planning.cpmp import (
    CpmpProblem,
    CpmpResult,
    Diagnostics,
    check_plan,
    diagnose,
    make_problem,
    motion_program,
    shared_effects,
)
from motion.world import load_world
from sitcalc import factored as F
from sitcalc.check import check_formula
from sitcalc.check.theory import GroundAtom, Theory
from sitcalc.errors import CpmpError, FactoredRefusal, SolveError
from sitcalc.factored import partition, solve_factored
from sitcalc.frozen import frozen
from sitcalc.language.ast import (
    And,
    App,
    BoolConst,
    Compare,
    Formula,
    Int,
    Or,
    PossAxiom,
    SymbolKind,
    Var,
)
from sitcalc.language.parse import parse_formula
from sitcalc.progression.evaluate import atom_str, ground_actions, ground_atoms
from sitcalc.solving.result import Result, Status
from sitcalc.solving.solver import GroundingTimeout, Session, query_atom
from sitcalc.timers import timing

__all__ = [
    "Alternative",
    "MotionGuard",
    "guarded_precondition",
    "motion_guards",
    "motion_theory",
    "partition_hook",
    "partition_problem",
    "partition_world",
    "plan",
    "world_cliques",
]

_FACTORED_OPTIONS = ("max_horizon", "timeout", "clingo_args", "heuristic", "threads")


# --------------------------------------------------------------------------- motion guards


@frozen
class Alternative:
    """One way an action can be realized: the shared atoms fixed (`values`: the whole
    source label of a transition, or, without motion, the atoms the action may switch),
    the movable obstacles that must be absent, and the label it stands for."""

    values: tuple[tuple[GroundAtom, bool], ...]
    clear: tuple[str, ...]
    label: str  # "{hand_in(main)}" or "(no motion)"
    # the whole source label (every shared atom): the original precondition is partially
    # evaluated with it; `values` is the part the guard states (empty: the same as values)
    context: tuple[tuple[GroundAtom, bool], ...] = ()


@frozen
class MotionGuard:
    """The motion guard of one ground action (module text): `text` in .sc syntax."""

    action: str
    args: tuple[Any, ...]
    alternatives: tuple[Alternative, ...]
    text: str
    invalidated: bool  # no transition can realize it (it may only run without motion)

    @property
    def sources(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(a.label for a in self.alternatives
                                   if a.label != NO_MOTION))

    def to_json(self) -> dict[str, Any]:
        return {"action": self.action, "guard": self.text, "sources": list(self.sources),
                "invalidated": self.invalidated}


NO_MOTION = "(no motion)"


def _shared_atoms(theory: Theory) -> dict[str, GroundAtom]:
    """The ground shared atoms: their clingo form (as the world labels them) -> the atom."""




    out: dict[str, GroundAtom] = {}
    for sig in theory.shared:
        for atom in ground_atoms(theory, sig.name):
            out[asp_atom(atom_str(atom))] = (atom[0], tuple(atom[1]))
    return out


def _obstacle_texts(problem: CpmpProblem) -> dict[str, str]:
    """Movable obstacle name (as the world and its clingo form write it) -> present_while."""


    out: dict[str, str] = {}
    for obstacle in problem.world.movable_obstacles:
        text = obstacle.condition_text or "false"
        out[obstacle.name] = text
        out[asp_name(obstacle.name)] = text
    return out


def _conj(parts: Iterable[str]) -> str:
    items = [f"({p})" for p in parts]
    return " & ".join(items) if items else "true"


def _values_text(values: Iterable[tuple[GroundAtom, bool]]) -> list[str]:
    return [atom_str(a) if v else f"~{atom_str(a)}" for a, v in values]


def motion_guards(problem: CpmpProblem) -> tuple[MotionGuard, ...]:
    """The motion guard of every ground action with shared effects (module text)."""


    atoms = _shared_atoms(problem.theory)
    labeled = set(problem.extraction.atoms)
    obstacles = _obstacle_texts(problem)
    regions = {r.id: r for r in problem.extraction.regions}
    args_of = {atom_str((n, tuple(a))): tuple(a) for n, a in ground_actions(problem.theory)}
    guards: list[MotionGuard] = []
    groups = _mutex(problem.theory)
    for action, (may_on, may_off) in sorted(shared_effects(problem.theory).items()):
        may_on = frozenset(a for a in may_on if a in labeled)
        may_off = frozenset(a for a in may_off if a in labeled)
        if not may_on and not may_off:
            continue
        alternatives: list[Alternative] = []
        if not may_on & may_off:
            still = [(atoms[a], True) for a in sorted(may_on) if a in atoms]
            still += [(atoms[a], False) for a in sorted(may_off) if a in atoms]
            alternatives.append(Alternative(tuple(still), (), NO_MOTION))
        alternatives += _motion_alternatives(problem, may_on, may_off, atoms, regions,
                                             obstacles, groups)
        texts = [_conj(_values_text(alt.values)
                       + [f"~({obstacles[o]})" for o in alt.clear]) for alt in alternatives]
        body = " | ".join(f"({t})" for t in texts) or "false"
        invalidated = not any(a.label != NO_MOTION for a in alternatives)
        guards.append(MotionGuard(action, args_of.get(action, ()), tuple(alternatives), body,
                                  invalidated))
    return tuple(guards)


def _motion_alternatives(
    problem: CpmpProblem,
    may_on: frozenset[str],
    may_off: frozenset[str],
    atoms: Mapping[str, GroundAtom],
    regions: Mapping[str, Region],
    obstacles: Mapping[str, str],
    groups: tuple[frozenset[GroundAtom], ...],
) -> list[Alternative]:
    """One alternative per distinct (source label, obstacles to clear) of the transitions
    that switch on and off only atoms in `may_on` and `may_off`."""


    alternatives: list[Alternative] = []
    seen: set[tuple[Any, ...]] = set()
    for x in problem.extraction.transitions:
        if not (x.on <= may_on and x.off <= may_off):
            continue
        source = regions[x.source]
        if not source.label <= set(atoms):  # an unshared label is never usable
            continue
        # the whole source label, except the atoms an at-most-one invariant makes false
        # already (another atom of their group is true in the label): the guard keeps
        # its meaning in every reachable state, and the interaction graph does not join
        # every guarded action to every shared atom (in the generated k-room worlds,
        # `at(r1) ... at(rk)`, that made the width k)
        context = tuple((atoms[a], a in source.label) for a in sorted(atoms))
        implied = _implied_false({atoms[a] for a in source.label if a in atoms}, groups)
        values = tuple((atom, v) for atom, v in context if v or atom not in implied)
        clear = tuple(sorted(o for o in set(source.blocked) | set(x.needs_clear)
                             if o in obstacles))
        if (values, clear) in seen:
            continue
        seen.add((values, clear))
        label = "{" + ", ".join(sorted(atom_str(atoms[a]) for a in source.label)) + "}"
        alternatives.append(Alternative(values, clear, label, context))
    return alternatives


def _mutex(theory: Theory) -> tuple[frozenset[GroundAtom], ...]:
    """The theory's at-most-one invariants over ground atoms (sitcalc.factored finds them:
    true initially, kept by every action); none when the theory is too big to ground."""


    try:
        model = F.ground_model(theory, None)
    except F.GiveUp:
        return ()
    return tuple(frozenset((name, tuple(args)) for name, args in group)
                 for group in model.mutex)


def _implied_false(true_atoms: set[GroundAtom],
                   groups: Sequence[frozenset[GroundAtom]]) -> set[GroundAtom]:
    """The atoms an at-most-one group makes false when `true_atoms` hold."""
    out: set[GroundAtom] = set()
    for group in groups:
        if group & true_atoms:
            out |= group - true_atoms
    return out


def _checked(theory: Theory, text: str, action: str) -> Formula:
    try:
        return check_formula(theory, parse_formula(text, f"<motion guard of {action}>"),
                             where="a motion guard", text=text, free_vars=False)
    except CpmpError as error:
        message = getattr(error, "message", None) or str(error)
        raise SolveError(f"internal: the motion guard of {action} does not check: "
                         f"{message}") from None


def _constant(value: Any) -> Any:
    if isinstance(value, bool):
        raise SolveError(f"internal: {value!r} is not a constant")
    if isinstance(value, int):
        return Int(value)
    return App(str(value), (), kind=SymbolKind.CONSTANT)


def guarded_precondition(problem: CpmpProblem, guard: MotionGuard) -> str:
    """The precondition of `guard.action` in BAT', as ground .sc text: for each alternative,
    its shared values and absent obstacles, and the original precondition *partially
    evaluated* with those shared values (sitcalc.factored's grounder), so an alternative
    mentions only the fluents that matter from that source label (from the main room,
    `go(bean)` reads door d1, not d2)."""


    theory = problem.theory
    obstacles = _obstacle_texts(problem)
    axiom = next((ax for ax in theory.poss if ax.action.name == guard.action.split("(")[0]),
                 None)
    texts: list[str] = []
    for alt in guard.alternatives:
        known = dict(alt.context or alt.values)
        pre: F.GF = F.TRUE
        if axiom is not None:
            gr = F.Grounder(theory, known)
            env: dict[str, Any] = {}
            if not gr.match(axiom.action.args, guard.args, env):
                continue
            pre = gr.closed(axiom.body, env)
        if pre == F.FALSE:
            continue
        parts = _values_text(alt.values) + [f"~({obstacles[o]})" for o in alt.clear]
        if pre != F.TRUE:
            parts.append(F.g_show(pre))
        texts.append(_conj(parts))
    return " | ".join(f"({t})" for t in texts) or "false"


def motion_theory(problem: CpmpProblem,
                  guards: Sequence[MotionGuard] | None = None) -> Theory:
    """BAT': the problem's theory with every guarded ground action's precondition replaced by
    `guarded_precondition` (a derived `Theory`; the file is not changed). Ground actions
    without shared effects keep their precondition."""


    theory = problem.theory
    guards = motion_guards(problem) if guards is None else guards
    by_action = {g.action: g for g in guards}
    if not by_action:
        return theory
    poss = {ax.action.name: ax for ax in theory.poss}
    names = {name for name, args in ground_actions(theory)
             if atom_str((name, tuple(args))) in by_action}
    new_poss: list[PossAxiom] = [ax for ax in theory.poss if ax.action.name not in names]
    for sig in theory.actions:
        if sig.name not in names:
            continue
        axiom = poss.get(sig.name)
        if axiom is None:
            params = tuple(Var(f"MOTION_A{i}", domain=tuple(dom))
                           for i, dom in enumerate(sig.args))
            axiom = PossAxiom(App(sig.name, params, kind=SymbolKind.ACTION),
                              Var("S", kind="situation"), BoolConst(True))
        cases: list[Formula] = []
        for name, args in ground_actions(theory):
            if name != sig.name:
                continue
            tests: tuple[Formula, ...] = tuple(
                Compare("=", p, _constant(v))
                for p, v in zip(axiom.action.args, args, strict=True))
            guard = by_action.get(atom_str((name, tuple(args))))
            if guard is None:
                cases.append(And(tests + (axiom.body,)))
            else:
                text = guarded_precondition(problem, guard)
                cases.append(And(tests + (_checked(theory, text, guard.action),)))
        new_poss.append(replace(axiom, body=Or(tuple(cases))))
    return replace(theory, poss=tuple(new_poss))


# --------------------------------------------------------------------------- partition hook


def world_cliques(problem: CpmpProblem) -> tuple[frozenset[GroundAtom], ...]:
    """The interaction groups the world adds (module text): one clique per label class of
    transition source regions (a room), as ground fluent atoms `(name, args)`."""
    atoms = _shared_atoms(problem.theory)
    obstacles = _obstacle_texts(problem)
    regions = {r.id: r for r in problem.extraction.regions}
    fluents_of: dict[str, frozenset[GroundAtom]] = {}
    groups: dict[frozenset[str], set[GroundAtom]] = {}
    for x in problem.extraction.transitions:
        source = regions[x.source]
        if not source.label <= set(atoms):  # never usable with this theory
            continue
        group = groups.setdefault(frozenset(source.label), set())
        group |= {atoms[a] for a in set(source.label) | set(x.on) | set(x.off) if a in atoms}
        for o in set(source.blocked) | set(x.needs_clear):
            if o in obstacles:
                if o not in fluents_of:
                    fluents_of[o] = _condition_atoms(problem.theory, obstacles[o])
                group |= fluents_of[o]
    return tuple(frozenset(g) for _, g in sorted(groups.items(), key=lambda kv: sorted(kv[0]))
                 if len(g) > 1)


def _condition_atoms(theory: Theory, text: str) -> frozenset[GroundAtom]:
    """The ground fluent atoms a present_while formula mentions (ground it with
    sitcalc.factored's grounder: quantifiers expanded)."""




    formula = check_formula(theory, parse_formula(text, "<present_while>"),
                            where="a present_while formula", text=text)
    try:
        g = F.Grounder(theory).closed(formula, {})
    except Exception:  # noqa: BLE001 - an ungroundable condition adds no clique
        return frozenset()
    return frozenset(a for a in F.g_atoms(g) if isinstance(a, tuple) and a[0] != "$ph")


def partition_hook(theory: Theory, world_path: str | Path, *, vertices: int | None = None,
                   backend: str = "fast") -> tuple[frozenset[GroundAtom], ...]:
    """The extra cliques `cpmp partition THEORY.sc WORLD.toml` adds (`world_cliques` of the
    world's roadmap, built or read from the cache)."""




    if not Path(world_path).is_file():
        raise WorldError(f"no world file {str(world_path)!r}")
    problem = make_problem(theory, load_world(world_path), backend=backend, vertices=vertices)
    return world_cliques(problem)


def partition_world(theory: Theory, world_path: str | Path, *, heuristic: str = "min-fill",
                    goal: Formula | str | None = None, vertices: int | None = None,
                    backend: str = "fast") -> Any:
    """PartitionKBtoTree of BAT' (the theory with its motion guards) plus the world's
    cliques: the partition FactoredPlan with this world uses (`sitcalc.factored.Partition`).
    On the glasshouse, door d2 (which no transition needs) leaves the root."""




    if not Path(world_path).is_file():
        raise WorldError(f"no world file {str(world_path)!r}")
    problem = make_problem(theory, load_world(world_path), backend=backend, vertices=vertices)
    return partition_problem(problem, heuristic=heuristic, goal=goal)


def partition_problem(problem: CpmpProblem, *, heuristic: str = "min-fill",
                      goal: Formula | str | None = None) -> Any:
    """`partition_world` of a loaded problem."""


    cliques = world_cliques(problem)
    return partition(motion_theory(problem), heuristic=heuristic, goal=goal,
                     motion_hook=lambda _theory: cliques)


# --------------------------------------------------------------------------- FactoredPlan


def _with_extra(result: Result, status: Status | None = None, reason: str | None = None,
                plans: tuple[tuple[str, ...], ...] | None = None,
                **extra: Any) -> Result:
    data = dict(result.stats.extra)
    data.update(extra)
    st = replace(result.stats, extra=tuple(data.items()))
    return replace(result, status=status or result.status,
                   reason=result.reason if reason is None else reason,
                   plans=result.plans if plans is None else plans, stats=st)


def plan(problem: CpmpProblem, goal: Formula | str | None = None, *,
         diagnostics: Diagnostics | None = None, depth: int = 2, fallback: bool = False,
         realizer: str = "direct", deepen: bool = True,
         **solve_options: Any) -> CpmpResult:
    """FactoredPlan over BAT' (module text); returns the `CpmpResult` `motion.planning.cpmp.plan`
    returns. `solve_options`: `max_horizon`, `timeout`, `clingo_args`, `heuristic`,
    `threads` go to `sitcalc.factored.solve_factored`; the monolithic options (`min_horizon`,
    `models`, `on_step`, `loop_check`) are used only by the fallback.

    `depth`: at most this many interactions per node; with `deepen` (default) depths 1, 2,
    ... `depth` are tried in turn and the first with a plan is kept (`stats.extra
    ["depths_tried"]`), else exactly `depth`.

    `realizer`: how the logic plan is realized by motion and decoded: "direct" (`realize`,
    on the motion facts in Python) or "clingo" (the motion program ground to the plan's
    length with the plan fixed; `check_plan` names the blocked step).

    `stats.extra` of the result: everything `solve_factored` reports plus `motion_guards`
    (how many ground actions got one), `motion_checked` (the plan was fixed in the motion
    encoding and realized), and, when it was not, `motion_blocked_step`; with a fallback,
    `factored_fallback` (the reason) and the monolithic plan."""




    if realizer not in ("direct", "clingo"):
        raise SolveError(f"unknown realizer {realizer!r}; expected direct or clingo")
    seconds: list[tuple[str, float]] = []
    with timing("bat_prime", seconds):
        diag = diagnostics if diagnostics is not None else diagnose(problem)
        formula = C.resolve_goal(problem.theory, goal)
        guards = motion_guards(problem)
        derived = motion_theory(problem, guards)
    with timing("factored", seconds):
        options = {k: v for k, v in solve_options.items() if k in _FACTORED_OPTIONS}
        # depth 1, 2, ... up to `depth` (deepen=True): the first depth with a plan; a shallower
        # search is much cheaper where it suffices (the generated chain worlds), and it fails
        # fast where it does not (the glasshouse needs depth 2)
        depths = list(range(min(1, depth), depth + 1)) if deepen else [depth]
        tried: list[int] = []
        deadline = _deadline(solve_options)
        for d in depths:
            if deadline is not None:
                options["timeout"] = max(deadline - time.perf_counter(), 0.001)
            try:
                logic = solve_factored(derived, formula, depth=d, **options)
            except FactoredRefusal as refusal:  # no depth changes it
                if not fallback:
                    raise
                tried.append(d)
                logic = Result(Status.NO_PLAN_WITHIN_HORIZON, reason=str(refusal))
                break
            tried.append(d)
            if logic.status in (Status.PLAN_FOUND, Status.TIMEOUT, Status.UNSOLVABLE):
                break
    start = problem.analysis.exact.start
    info: dict[str, Any] = {"motion_guards": len(guards),
            "motion_invalidated": [g.action for g in guards if g.invalidated],
            "depths_tried": tried}

    def give_up(result: Result, reason: str) -> CpmpResult:
        if fallback and result.status is not Status.TIMEOUT:
            with timing("fallback", seconds):
                mono = C.plan(problem, formula, diagnostics=diag, **solve_options)
            merged = _with_extra(mono.result, reason=f"factored planning failed ({reason}); "
                                 "monolithic plan", factored_fallback=reason, **info)
            return replace(mono, result=merged, seconds=tuple(seconds) + mono.seconds)
        status = result.status if result.status is not Status.PLAN_FOUND \
            else Status.NO_PLAN_WITHIN_HORIZON
        out = _with_extra(result, status, reason, (), **info)
        out = replace(out, horizon=None)
        return CpmpResult(status, None, out, start, diagnostics=diag, seconds=tuple(seconds))

    if logic.status is not Status.PLAN_FOUND or logic.plan is None:
        return give_up(logic, logic.reason or logic.status.value)
    actions = tuple(logic.plan)
    t0 = time.perf_counter()
    blocked: int | None
    if realizer == "direct":
        blocked, found = realize(problem, actions)
        atoms: list[str] | None = None if blocked is not None else found
    else:
        program = motion_program(problem, formula)
        try:
            atoms = _realize(program, actions, _deadline(solve_options))
        except _RealizeTimeout as why:
            seconds.append(("motion_check", time.perf_counter() - t0))
            out = _with_extra(logic, Status.TIMEOUT, f"time-out realizing the factored plan "
                              f"by motion ({why})", (), **info)
            out = replace(out, horizon=None)
            return CpmpResult(Status.TIMEOUT, None, out, start, diagnostics=diag,
                              seconds=tuple(seconds))
        blocked = None
        if atoms is None:  # not realizable: which step, as check_plan says
            blocked = check_plan(problem, actions, program)
            if blocked is None:
                raise SolveError("internal: the factored plan is realized step by step but "
                                 f"not with its goal in the motion encoding: "
                                 f"{' '.join(actions)}")
    seconds.append(("motion_check", time.perf_counter() - t0))
    if blocked is not None:
        reason = (f"the factored plan of {len(actions)} actions cannot be realized by motion: "
                  f"step {blocked}, {actions[blocked - 1]} (the motion guards of BAT' are "
                  "necessary, not sufficient: the robot cannot reach the transition's source "
                  "in that state)")
        return give_up(_with_extra(logic, motion_blocked_step=blocked,
                                   motion_blocked_action=actions[blocked - 1]), reason)
    with timing("decode_regions", seconds):
        assert atoms is not None
        _, present, valuations = C.decode_motion(atoms, actions, start)
        unrealized, steps = C.realize(problem, actions, valuations, present)
        if unrealized is not None:
            raise SolveError(f"internal: the factored plan is realized by the motion program but "
                             f"not on the exact quotient at step {unrealized}: {' '.join(actions)}")
    result = _with_extra(logic, motion_checked=True, **info)
    return CpmpResult(Status.PLAN_FOUND, actions, result, start, steps, present, valuations,
                      diag, tuple(seconds))


def realize(problem: CpmpProblem, actions: Sequence[str]) -> tuple[int | None, list[str]]:
    """Realize a fixed plan of the theory by motion, directly on the abstraction (no clingo):
    `motion.planning.cpmp.realize`, the semantics of encodings/cpmp.lp with the actions known (the
    logic states are the plan's, `evaluate.execute`; the classes the robot may be in are
    propagated forward and one run is read back).

    Returns (None, atoms) with the atoms the decoder reads (`at/use/present/sval`, as
    clingo prints them, in the classes and moves of the exact quotient), or (t, []) when
    step t (1-based) cannot be realized. The same answer as `motion.planning.cpmp.check_plan` plus
    the decoding solve (which ground the motion program to the plan's length twice):
    tests/test_factored_motion.py compares them."""



    refused, valuations, present = C.plan_states(problem, actions)
    if refused is not None:
        return refused, []
    blocked, steps = C.realize(problem, actions, valuations, present)
    if blocked is not None:
        return blocked, []
    n = len(actions)
    at = [problem.analysis.exact.start] + [s.region for s in steps]
    atoms = [facts.AT.fact(at[t], t) for t in range(n + 1)]
    atoms += [facts.USE.fact(s.transition, s.step) for s in steps if s.transition is not None]
    atoms += [facts.PRESENT.fact(asp_name(o), t) for t in range(n + 1) for o in sorted(present[t])]
    atoms += [facts.SVAL.fact(a, t) for t in range(n + 1) for a in sorted(valuations[t])]
    return None, atoms


def _deadline(options: Mapping[str, Any]) -> float | None:
    timeout = options.get("timeout")
    return None if timeout is None else time.perf_counter() + float(timeout)


def _realize(program: Any, actions: Sequence[str], deadline: float | None = None
             ) -> list[str] | None:
    """One grounding of the motion program with the plan fixed (`plan_step/2`) up to its
    length and one solve with the goal required there: the atoms the decoder reads
    (`at/use/present/sval`, as text), or None when motion cannot realize the plan (or the
    deadline passed). `motion.planning.cpmp.check_plan` and a second solve at the plan's length
    ground the program twice; this is the same model in one."""




    n = len(actions)
    session = Session(C.fix_plan(program, actions))
    parts: list[tuple[str, list[int]]] = [("base", [])]
    parts += [("step", [t]) for t in range(1, n + 1)]
    parts.append(("check", [n]))
    try:
        session.ground(parts, deadline=deadline)
    except GroundingTimeout as error:
        raise _RealizeTimeout(str(error)) from None
    session.assign(query_atom(n), True)
    out = session.solve(models=1, keep=facts.DECODE_ATOMS, deadline=deadline)
    if out.timed_out:
        raise _RealizeTimeout(f"solving the motion program at horizon {n}")
    if out.result != "SAT" or not out.models:
        return None
    return [str(s) for s in out.models[0]]


class _RealizeTimeout(Exception):
    pass


def compare(problem: CpmpProblem, goal: Formula | str | None = None, *, depth: int = 2,
            **solve_options: Any) -> Mapping[str, Any]:
    """Monolithic vs factored on one problem: status, plan length, seconds (for the docs and
    the tests)."""


    diag = diagnose(problem)
    t0 = time.perf_counter()
    mono = C.plan(problem, goal, diagnostics=diag, **solve_options)
    t_mono = time.perf_counter() - t0
    t0 = time.perf_counter()
    fact = plan(problem, goal, diagnostics=diag, depth=depth, **solve_options)
    t_fact = time.perf_counter() - t0
    extra = dict(fact.result.stats.extra)
    return {
        "monolithic": {"status": mono.status.value,
                       "length": None if mono.plan is None else len(mono.plan),
                       "seconds": round(t_mono, 3), "rules": mono.result.stats.ground_rules},
        "factored": {"status": fact.status.value,
                     "length": None if fact.plan is None else len(fact.plan),
                     "seconds": round(t_fact, 3), "rules": fact.result.stats.ground_rules,
                     "treewidth": extra.get("treewidth"), "nodes": extra.get("nodes"),
                     "reason": fact.result.reason},
    }
