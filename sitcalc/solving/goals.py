"""The goal a program plans for: `goal_formula` (the theory's goals as one formula),
`parse_goal` (goal text, checked against the theory), and the analysis of the static-goal
test (`static_goal_fluents`: the goal mentions only fluents no action can change, so if it is
false in s0 no plan exists; planner.py)."""

from __future__ import annotations

from collections.abc import Iterable

from sitcalc.check.theory import Theory
from sitcalc.language.ast import (
    And,
    App,
    Arith,
    Atom,
    BoolConst,
    Compare,
    Formula,
    SSAxiom,
    SymbolKind,
    Term,
    Var,
)
from sitcalc.language.variables import formula_terms, subformulas


def goal_formula(theory: Theory, goal: Formula | None = None) -> Formula:
    """The goal a program compiled from `theory` plans for: `goal`, else the conjunction of
    the theory's goals (none: `true`)."""
    if goal is not None:
        return goal
    parts = tuple(g.formula for g in theory.goals)
    if not parts:
        return BoolConst(True)
    return parts[0] if len(parts) == 1 else And(parts)


def _same_term(a: Term, b: Term) -> bool:
    if isinstance(a, Var) and isinstance(b, Var):
        return a.name == b.name
    if isinstance(a, App) and isinstance(b, App):
        return (a.name == b.name and len(a.args) == len(b.args)
                and all(_same_term(x, y) for x, y in zip(a.args, b.args, strict=True)))
    return a == b


def _is_frame_axiom(axiom: SSAxiom) -> bool:
    """`f(X, do(A, S)) <-> f(X, S)` or `f(X, do(A, S)) = Y <-> f(X, S) = Y`, nothing else."""
    head = axiom.fluent
    body = axiom.body

    def same_fluent(term: Term) -> bool:
        return isinstance(term, App) and _same_term(term, head) and (
            term.sit is None or (isinstance(term.sit, Var) and term.sit.name == axiom.sit.name))

    if axiom.value is None:
        return isinstance(body, Atom) and same_fluent(body.term)
    if not isinstance(body, Compare) or body.op != "=":
        return False
    value = axiom.value
    return ((same_fluent(body.left) and _same_term(body.right, value))
            or (same_fluent(body.right) and _same_term(body.left, value)))


def changeable_fluents(theory: Theory) -> frozenset[str]:
    """Fluents some action may change (conservatively): any fluent with an effect axiom on
    it, with a successor state axiom other than the bare frame axiom, or shared."""
    names: set[str] = set()
    for axiom in theory.effects:
        for effect in axiom.effects:
            names.add(effect.fluent.name)
    for ssa in theory.ssas:
        if not _is_frame_axiom(ssa):
            names.add(ssa.fluent.name)
    for sig in theory.fluents:
        if sig.shared:
            names.add(sig.name)
    return frozenset(names)


def _term_apps(term: Term) -> Iterable[App]:
    if isinstance(term, App):
        yield term
        for arg in term.args:
            yield from _term_apps(arg)
    elif isinstance(term, Arith):
        yield from _term_apps(term.left)
        yield from _term_apps(term.right)


def _formula_apps(phi: Formula) -> Iterable[App]:
    for term in formula_terms(phi):
        yield from _term_apps(term)
    for sub in subformulas(phi):
        yield from _formula_apps(sub)


def static_goal_fluents(theory: Theory, goal: Formula) -> tuple[str, ...] | None:
    """The fluents `goal` mentions, if no action can change any of them; else None."""
    changeable = changeable_fluents(theory)
    symbols = theory.symbol_map
    fluent_kinds = (SymbolKind.FLUENT, SymbolKind.FUNCTIONAL)
    mentioned: set[str] = set()
    for app in _formula_apps(goal):
        sig = symbols.get(app.name)
        is_fluent = app.kind in fluent_kinds or (sig is not None and sig.kind in fluent_kinds)
        if not is_fluent:
            continue
        if app.name in changeable or sig is None:
            return None
        mentioned.add(app.name)
    return tuple(sorted(mentioned))


def parse_goal(theory: Theory, text: str) -> Formula:
    """Parse and check goal text (`?-` and a final `.` allowed); errors show the text as
    given, with the column in it."""
    from sitcalc.check import check_formula
    from sitcalc.errors import SourceError
    from sitcalc.language.parse import parse_formula

    body = text.strip()
    if body.startswith("?-"):
        body = " " * (len(text) - len(text.lstrip()) + 2) + body[2:]  # keep the columns
    try:
        formula = parse_formula(body)
    except SourceError as error:
        lines = text.splitlines()
        if error.pos is not None and error.pos.file == "<goal>" and \
                1 <= error.pos.line <= len(lines):
            error.line_text = lines[error.pos.line - 1].expandtabs(1)
        raise
    return check_formula(theory, formula, where="goal", text=text)
