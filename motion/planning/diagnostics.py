"""What can be said before solving (docs/cpmp.md, "Diagnostics"): the start region's label
against s0, the shared atoms no move switches, and the *invalidated actions* (the paper's
BAT -> BAT'): ground actions whose effect axioms can switch shared atoms but which no move can
realize."""

from __future__ import annotations

from typing import Any

from motion.errors import MotionError
from motion.extraction.abstraction import Abstraction
from motion.planning.analysis import ImpossibleAction
from motion.planning.effects import atom_text, shared_effects
from motion.planning.problem import CpmpProblem
from motion.planning.program import initial_present
from sitcalc.check.theory import Theory
from sitcalc.frozen import frozen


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


def _check_start(problem: CpmpProblem) -> None:
    from motion.extraction.extract import asp_atom
    from sitcalc.progression.evaluate import initial_state

    ex = problem.extraction
    start = next(r for r in ex.regions if r.id == ex.start_region)
    state = initial_state(problem.theory)
    shared = set(problem.coverage.get("shared_atoms", ()))
    s0 = {asp_atom(atom_text(n, a)) for n, a in state.true} & shared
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
