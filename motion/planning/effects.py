"""The shared atoms each ground action's effect axioms may switch (conditions ignored: an
over-approximation, `shared_effects`) and surely switch (axioms without a condition, on
fluents without a successor state axiom: `unconditional_effects`), read from the theory's
effect axioms by matching ground actions against them."""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping
from typing import Any

from motion.errors import MotionError
from sitcalc.check.theory import Theory
from sitcalc.language.ast import App, Arith, BoolConst, Effect, Int, Var
from sitcalc.language.semantics import NO_VALUE, match_args


def unconditional_effects(theory: Theory) -> dict[str, tuple[frozenset[str], frozenset[str]]]:
    """For every ground action: the shared atoms it makes true and false whatever the state
    (effect axioms without a condition), on fluents without a successor state axiom."""
    return _ground_effects(theory, unconditional=True)


def _value_text(value: Any) -> str:
    return str(value)


def atom_text(name: str, args: Iterable[Any]) -> str:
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
        return atom_text(term.name, (_eval_term(a, env) for a in term.args))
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
            if not match_args(axiom.action.args, args, env, _value_of):
                continue
            _instance_effects(effects, env, atom_text(name, args), on, off)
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


def _value_of(term: Any, env: Mapping[str, Any]) -> Any:
    """A pattern argument's value under `env` (`match_args`), NO_VALUE where it has none."""
    try:
        return _eval_term(term, env)
    except KeyError:
        return NO_VALUE
