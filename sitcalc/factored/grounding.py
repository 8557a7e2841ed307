"""Partial evaluation of checked formulas into ground formulas (`formulas`).

`evaluate` decides a formula in one state; the factored planner needs what is left of a
formula when only some fluents are known. `Grounder` reads formulas as `evaluate` does: the
same walk of the connectives and quantifiers (`semantics.Semantics`), the same domains of
variables and quantifiers (`evaluate.var_domain`, `evaluate.quant_domain`), the same values
of comparisons and arithmetic and the same matching of argument patterns (`semantics`). It
decides rigid atoms, comparisons, membership and the fluents in `known`, and keeps the other
fluents as atoms. A term whose value depends on unknown
functional fluents has *cases*: a value under a conjunction of assumed fluent values.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, NoReturn

from sitcalc.check.theory import Theory
from sitcalc.errors import SolveError
from sitcalc.factored.formulas import FALSE, GF, TRUE, GAtom, GEq, Key, g_and, g_not, g_or
from sitcalc.language.ast import (
    App,
    Arith,
    Atom,
    Compare,
    Formula,
    Int,
    Member,
    Quant,
    SortName,
    SymbolKind,
    Term,
    Var,
)
from sitcalc.language.semantics import (
    NO_VALUE,
    Semantics,
    arith_value,
    compare_values,
    match_args,
    symbol_kind,
)
from sitcalc.language.variables import free_vars
from sitcalc.progression.evaluate import ground_actions, quant_domain, var_domain

__all__ = ["Cases", "Conds", "Grounder", "conds_gf", "merge"]

Conds = tuple[tuple[Key, Any], ...]  # assumed values of functional fluent atoms
Cases = list[tuple[Conds, Any]]  # a term's values, each under its assumptions


def merge(a: Conds, b: Conds) -> Conds | None:
    """Both assumptions at once, or None when they contradict."""
    d = dict(a)
    for k, v in b:
        if k in d and d[k] != v:
            return None
        d[k] = v
    return tuple(d.items())


def conds_gf(conds: Conds) -> GF:
    return g_and(GEq(k, v) for k, v in conds)


def _pairs(left: Cases, right: Cases) -> list[tuple[Conds, Any, Any]]:
    """The compatible combinations of two terms' cases."""
    out = []
    for (c1, a), (c2, b) in itertools.product(left, right):
        merged = merge(c1, c2)
        if merged is not None:
            out.append((merged, a, b))
    return out


class Grounder(Semantics[GF]):
    """Partial evaluation of checked formulas into ground formulas (`semantics.Semantics`):
    rigid atoms, comparisons, membership and the fluents in `known` are decided; the other
    fluents stay."""

    def __init__(self, theory: Theory, known: Mapping[Key, Any] | None = None) -> None:
        self.theory = theory
        self.sigs = theory.symbol_map
        self.rigid = frozenset((n, tuple(a)) for n, a in theory.rigid_facts)
        self.known: Mapping[Key, Any] = known or {}
        self.actions = ground_actions(theory)

    def kind(self, app: App) -> SymbolKind:
        return symbol_kind(app, self.sigs)

    # ----------------------------------------------------------------- terms
    def cases(self, term: Term, env: Mapping[str, Any]) -> Cases:
        if isinstance(term, Int):
            return [((), term.value)]
        if isinstance(term, Var):
            if term.name not in env:
                raise SolveError(f"internal error: variable {term.name} unbound")
            return [((), env[term.name])]
        if isinstance(term, App):
            return self._app_cases(term, env)
        if isinstance(term, Arith):  # no case where the value is undefined (non-integers)
            pairs = _pairs(self.cases(term.left, env), self.cases(term.right, env))
            return [(c, value) for c, a, b in pairs
                    if (value := arith_value(term.op, a, b)) is not None]
        raise SolveError(f"internal error: unexpected term {term!r}")

    def _app_cases(self, term: App, env: Mapping[str, Any]) -> Cases:
        kind = self.kind(term)
        if kind == SymbolKind.CONSTANT and not term.args:
            return [((), term.name)]
        arg_cases = self.args_cases(term.args, env)
        if kind != SymbolKind.FUNCTIONAL:
            return [(conds, (term.name, args)) for conds, args in arg_cases]
        values = self.sigs[term.name].value or ()
        out: Cases = []
        for conds, args in arg_cases:
            key = (term.name, args)
            if key in self.known:
                out.append((conds, self.known[key]))
                continue
            for v in values:
                merged = merge(conds, ((key, v),))
                if merged is not None:
                    out.append((merged, v))
        return out

    def args_cases(self, args: Sequence[Term], env: Mapping[str, Any]
                   ) -> list[tuple[Conds, tuple[Any, ...]]]:
        out: list[tuple[Conds, tuple[Any, ...]]] = [((), ())]
        for arg in args:
            nxt = []
            for conds, vals in out:
                for c2, v in self.cases(arg, env):
                    merged = merge(conds, c2)
                    if merged is not None:
                        nxt.append((merged, vals + (v,)))
            out = nxt
        return out

    # ----------------------------------------------------------------- the algebra
    def constant(self, value: bool) -> GF:
        return TRUE if value else FALSE

    def negate(self, value: GF) -> GF:
        return g_not(value)

    def conj(self, values: Iterable[GF]) -> GF:
        return g_and(values)

    def disj(self, values: Iterable[GF]) -> GF:
        return g_or(values)

    def equiv(self, left: GF, right: GF) -> GF:
        return g_or([g_and([left, right]), g_and([g_not(left), g_not(right)])])

    # ----------------------------------------------------------------- the leaves
    def atom(self, phi: Atom, env: Mapping[str, Any]) -> GF:
        app = phi.term
        rigid = self.kind(app) == SymbolKind.RIGID
        parts = []
        for conds, args in self.args_cases(app.args, env):
            key = (app.name, args)
            lit: GF
            if rigid:
                lit = TRUE if key in self.rigid else FALSE
            elif key in self.known:
                lit = TRUE if self.known[key] else FALSE
            else:
                lit = GAtom(key)
            parts.append(g_and([conds_gf(conds), lit]))
        return g_or(parts)

    def compare(self, phi: Compare, env: Mapping[str, Any]) -> GF:
        pairs = _pairs(self.cases(phi.left, env), self.cases(phi.right, env))
        # an undefined comparison (an ordering of non-integers) is false
        return g_or(conds_gf(c) for c, a, b in pairs if compare_values(phi.op, a, b))

    def member(self, phi: Member, env: Mapping[str, Any]) -> GF:
        items: Cases
        if isinstance(phi.collection, SortName):
            items = [((), v) for v in set(self.theory.sort_map.get(phi.collection.name, ()))]
        else:
            items = []
            for item in phi.collection.items:
                items += self.cases(item, env)
        pairs = _pairs(self.cases(phi.term, env), items)
        return g_or(conds_gf(c) for c, a, b in pairs if a == b)

    # ----------------------------------------------------------------- domains
    def free_vars(self, phi: Formula) -> tuple[Var, ...]:
        return free_vars(phi)

    def var_domain(self, var: Var) -> tuple[Any, ...]:
        return var_domain(self.theory, var)

    def quant_domain(self, quant: Quant, name: str) -> tuple[Any, ...]:
        return quant_domain(self.theory, quant, name)

    def unexpected(self, phi: object) -> NoReturn:
        raise SolveError(f"internal error: unexpected formula {phi!r}")

    # ----------------------------------------------------------------- statements
    def match(self, pattern: Sequence[Term], values: Sequence[Any], env: dict[str, Any]) -> bool:
        """Bind the variables of argument patterns to ground values (`semantics.match_args`,
        as `evaluate` does); an argument matches only with one value under no assumption."""
        return match_args(pattern, values, env, self._single_value)

    def _single_value(self, term: Term, env: Mapping[str, Any]) -> Any:
        cases = self.cases(term, env)
        return cases[0][1] if len(cases) == 1 and not cases[0][0] else NO_VALUE
