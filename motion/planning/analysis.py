"""The compact abstraction of an extraction for a theory (docs/cpmp.md; motion/planning/cpmp.py,
step 2): regions the theory can never use and transitions no action explains dropped, the
exact (bisimulation) quotient and its simulation reduction; the labeled atoms motion never
switches (*frozen* at their s0 value) and the ground actions that would switch one
unconditionally, removed from the theory clingo is given (`MotionAnalysis.theory`)."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from motion.extraction.abstraction import Abstraction, abstract, simulation_reduce
from motion.planning.effects import shared_effects, unconditional_effects
from sitcalc.check.theory import Theory
from sitcalc.frozen import frozen
from sitcalc.language.ast import (
    And,
    App,
    BoolConst,
    Compare,
    Formula,
    Int,
    Not,
    Or,
    PossAxiom,
    SymbolKind,
    Var,
)

if TYPE_CHECKING:
    from motion.extraction.extract import Extraction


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
    sure = unconditional_effects(theory)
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
