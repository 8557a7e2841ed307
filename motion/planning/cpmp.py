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

This module is the orchestrator (`plan`, `CpmpResult`) and re-exports the public names of
the stages, one module each in motion/planning/: problem.py (`CpmpProblem`, `load_problem`),
analysis.py (`analyse`: step 2), effects.py (the shared atoms an action may switch),
program.py (`motion_program`: step 3), diagnostics.py (`diagnose`), realize.py (`realize`,
`decode_motion`, `check_plan`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import field, replace
from typing import Any

import sitcalc
from motion.extraction import facts as F
from motion.extraction.abstraction import Abstraction
from motion.planning.analysis import ImpossibleAction, MotionAnalysis, analyse
from motion.planning.diagnostics import Diagnostics, InvalidAction, diagnose, invalidated_actions
from motion.planning.effects import shared_effects
from motion.planning.problem import CpmpProblem, load_problem, make_problem, reanalyse
from motion.planning.program import (
    check_condition,
    initial_present,
    motion_program,
    present_rules,
    resolve_goal,
)
from motion.planning.realize import (
    StepMotion,
    check_plan,
    decode_motion,
    fix_plan,
    plan_states,
    realize,
)
from sitcalc.errors import SolveError
from sitcalc.frozen import frozen
from sitcalc.language.ast import Formula
from sitcalc.solving.result import Result, Status
from sitcalc.timers import timing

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
    "initial_present",
    "invalidated_actions",
    "load_problem",
    "make_problem",
    "motion_program",
    "plan",
    "plan_states",
    "present_rules",
    "realize",
    "reanalyse",
    "resolve_goal",
    "shared_effects",
]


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
    with timing("compile", seconds):
        diag = diagnostics if diagnostics is not None else diagnose(problem)
        formula = resolve_goal(problem.theory, goal)
        program = motion_program(problem, formula, abstraction=abstraction)
    if on_stage:
        on_stage("solving")
    with timing("solve", seconds):
        result = sitcalc.solve_program(
            program,
            theory=problem.analysis.theory,
            goal=goal_formula(problem.theory, formula),
            keep_atoms=(F.PRESENT.name, F.SVAL.name),
            **solve_options,
        )
    start = problem.analysis.exact.start
    if result.status is not Status.PLAN_FOUND or result.plan is None:
        with timing("logic_only", seconds):
            result = _motion_reason(problem, result)
            if result.status is not Status.TIMEOUT:
                diag = _explain(problem, formula, diag, solve_options)
        return CpmpResult(
            result.status, None, result, start, diagnostics=diag, seconds=tuple(seconds)
        )
    with timing("decode_regions", seconds):
        _, present, valuations = decode_motion(result.atoms[0], result.plan, start)
        blocked, steps = realize(problem, result.plan, valuations, present)
        if blocked is not None:
            raise SolveError(
                f"internal: the plan clingo found cannot be realized at step "
                f"{blocked} on the exact quotient: {' '.join(result.plan)}"
            )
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
