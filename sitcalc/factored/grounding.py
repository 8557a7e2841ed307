"""Partial evaluation of checked formulas into ground formulas (`formulas`).

`evaluate` decides a formula in one state; the factored planner needs what is left of a
formula when only some fluents are known. `Grounder` reads formulas as `evaluate` does
(the same domains of variables and quantifiers, `evaluate.var_domain` and
`evaluate.quant_domain`; the same matching of argument patterns), decides rigid atoms,
comparisons, membership and the fluents in `known`, and keeps the other fluents as atoms.
A term whose value depends on unknown functional fluents has *cases*: a value under a
conjunction of assumed fluent values.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from ..ast import (
    And,
    App,
    Arith,
    Atom,
    BoolConst,
    Compare,
    Formula,
    Iff,
    Implies,
    Int,
    Member,
    Not,
    Or,
    Quant,
    SortName,
    SymbolKind,
    Term,
    Var,
)
from ..errors import SolveError
from ..evaluate import free_vars, ground_actions, quant_domain, var_domain
from ..theory import Theory
from .formulas import FALSE, GF, TRUE, GAtom, GEq, Key, g_and, g_not, g_or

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


def _compare(op: str, a: Any, b: Any) -> bool:
    if op == "=":
        return bool(a == b)
    if op == "!=":
        return bool(a != b)
    if not isinstance(a, int) or not isinstance(b, int):
        return False
    return {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b}.get(op, False)


def _pairs(left: Cases, right: Cases) -> list[tuple[Conds, Any, Any]]:
    """The compatible combinations of two terms' cases."""
    out = []
    for (c1, a), (c2, b) in itertools.product(left, right):
        merged = merge(c1, c2)
        if merged is not None:
            out.append((merged, a, b))
    return out


class Grounder:
    """Partial evaluation of checked formulas into ground formulas: rigid atoms, comparisons,
    membership and the fluents in `known` are decided; the other fluents stay."""

    def __init__(self, theory: Theory, known: Mapping[Key, Any] | None = None) -> None:
        self.theory = theory
        self.sigs = theory.symbol_map
        self.rigid = frozenset((n, tuple(a)) for n, a in theory.rigid_facts)
        self.known: Mapping[Key, Any] = known or {}
        self.actions = ground_actions(theory)
        self._formulas: dict[type, Callable[[Any, Mapping[str, Any]], GF]] = {
            BoolConst: self._bool, Atom: self._atom, Compare: self._compare,
            Member: self._member, Not: self._not, And: self._and, Or: self._or,
            Implies: self._implies, Iff: self._iff, Quant: self._quant,
        }

    def kind(self, app: App) -> SymbolKind:
        if app.kind != SymbolKind.UNKNOWN:
            return app.kind
        sig = self.sigs.get(app.name)
        return sig.kind if sig is not None else SymbolKind.CONSTANT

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
        if isinstance(term, Arith):
            return [(c, a + b if term.op == "+" else a - b)
                    for c, a, b in _pairs(self.cases(term.left, env), self.cases(term.right, env))
                    if isinstance(a, int) and isinstance(b, int)]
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

    # ----------------------------------------------------------------- formulas
    def formula(self, phi: Formula, env: Mapping[str, Any]) -> GF:
        handler = self._formulas.get(type(phi))
        if handler is None:
            raise SolveError(f"internal error: unexpected formula {phi!r}")
        return handler(phi, env)

    def _bool(self, phi: BoolConst, env: Mapping[str, Any]) -> GF:
        return TRUE if phi.value else FALSE

    def _atom(self, phi: Atom, env: Mapping[str, Any]) -> GF:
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

    def _compare(self, phi: Compare, env: Mapping[str, Any]) -> GF:
        pairs = _pairs(self.cases(phi.left, env), self.cases(phi.right, env))
        return g_or(conds_gf(c) for c, a, b in pairs if _compare(phi.op, a, b))

    def _member(self, phi: Member, env: Mapping[str, Any]) -> GF:
        items: Cases
        if isinstance(phi.collection, SortName):
            items = [((), v) for v in set(self.theory.sort_map.get(phi.collection.name, ()))]
        else:
            items = []
            for item in phi.collection.items:
                items += self.cases(item, env)
        pairs = _pairs(self.cases(phi.term, env), items)
        return g_or(conds_gf(c) for c, a, b in pairs if a == b)

    def _not(self, phi: Not, env: Mapping[str, Any]) -> GF:
        return g_not(self.formula(phi.body, env))

    def _and(self, phi: And, env: Mapping[str, Any]) -> GF:
        out: list[GF] = []
        for p in phi.parts:
            g = self.formula(p, env)
            if g == FALSE:
                return FALSE
            out.append(g)
        return g_and(out)

    def _or(self, phi: Or, env: Mapping[str, Any]) -> GF:
        out: list[GF] = []
        for p in phi.parts:
            g = self.formula(p, env)
            if g == TRUE:
                return TRUE
            out.append(g)
        return g_or(out)

    def _implies(self, phi: Implies, env: Mapping[str, Any]) -> GF:
        return g_or([g_not(self.formula(phi.left, env)), self.formula(phi.right, env)])

    def _iff(self, phi: Iff, env: Mapping[str, Any]) -> GF:
        left = self.formula(phi.left, env)
        right = self.formula(phi.right, env)
        return g_or([g_and([left, right]), g_and([g_not(left), g_not(right)])])

    def _quant(self, phi: Quant, env: Mapping[str, Any]) -> GF:
        names = [d.name for d in phi.vars]
        domains = [quant_domain(self.theory, phi, name) for name in names]
        exists = phi.kind == "exists"
        parts = []
        for combo in itertools.product(*domains):
            local = dict(env)
            local.update(zip(names, combo, strict=True))
            g = self.formula(phi.body, local)
            if exists and g == TRUE:
                return TRUE
            if not exists and g == FALSE:
                return FALSE
            parts.append(g)
        return g_or(parts) if exists else g_and(parts)

    # ----------------------------------------------------------------- statements
    def var_domain(self, var: Var) -> tuple[Any, ...]:
        return var_domain(self.theory, var)

    def closed(self, phi: Formula, env: Mapping[str, Any]) -> GF:
        """`phi` with its free variables (not in env) universally quantified."""
        rest = [v for v in free_vars(phi) if v.name not in env]
        if not rest:
            return self.formula(phi, env)
        parts = []
        for combo in itertools.product(*(self.var_domain(v) for v in rest)):
            local = dict(env)
            local.update(zip((v.name for v in rest), combo, strict=True))
            g = self.formula(phi, local)
            if g == FALSE:
                return FALSE
            parts.append(g)
        return g_and(parts)

    def match(self, pattern: Sequence[Term], values: Sequence[Any], env: dict[str, Any]) -> bool:
        """Bind the variables of argument patterns to ground values (`evaluate`'s reading:
        a value outside a variable's range does not match)."""
        if len(pattern) != len(values):
            return False
        for term, value in zip(pattern, values, strict=True):
            if isinstance(term, Var):
                if term.domain is not None and term.kind == "object" and value not in term.domain:
                    return False
                if term.name in env and env[term.name] != value:
                    return False
                env[term.name] = value
            else:
                cases = self.cases(term, env)
                if len(cases) != 1 or cases[0][0] or cases[0][1] != value:
                    return False
        return True
