"""The connectives and quantifiers of checked formulas, read once.

`Semantics[R]` walks a checked formula with one handler a node class (a dispatch table, as
unified-planning's `model/walkers` do). It writes the meaning of `true`/`false`, `~`, `&`,
`|`, `->`, `<->`, `forall`, `exists` and of a statement's free variables once, over an
algebra its readings give (`constant`, `negate`, `conj`, `disj`, `equiv`); a reading gives
the leaves (atoms, comparisons, membership) and the domains of variables. Two readings:

* `evaluate.Evaluator`, R = bool: a formula decided in one state (the reference semantics);
* `factored.grounding.Grounder`, R = a ground formula: what is left of a formula when only
  some fluents are known.

`conj` and `disj` take their operands lazily and stop at the first that decides them, so
a reading's short-circuit is the same everywhere (`a -> b` does not read `b` when `a` is
false). A new formula node is one handler here plus its leaf in the readings, if it is one.

The leaves' operations on values are defined here once too, for both readings: what a
comparison (`compare_values`) and arithmetic (`arith_value`) give, the kind of an
application (`symbol_kind`), and how an axiom's argument patterns bind to ground values
(`match_args`). Where they are undefined (an ordering of non-integers) they say so (None)
and each reading decides: the evaluator reports an error, the grounder reads false.
"""

from __future__ import annotations

import itertools
import operator
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import Any, Final, Generic, NoReturn, Protocol, TypeVar

from sitcalc.errors import CheckError
from sitcalc.language.ast import (
    And,
    App,
    Atom,
    BoolConst,
    Compare,
    Formula,
    Iff,
    Implies,
    Member,
    Not,
    Or,
    Quant,
    SymbolKind,
    Term,
    Var,
)

__all__ = [
    "NO_VALUE",
    "ORDERINGS",
    "Semantics",
    "arith_value",
    "bindings",
    "compare_values",
    "match_args",
    "symbol_kind",
]

R = TypeVar("R")


def bindings(env: Mapping[str, Any], names: Sequence[str], domains: Sequence[Sequence[Any]]
             ) -> Iterator[dict[str, Any]]:
    """`env` extended by every combination of values of `names` (in product order)."""
    for combo in itertools.product(*domains):
        bound = dict(env)
        bound.update(zip(names, combo, strict=True))
        yield bound


class Semantics(Generic[R]):
    """The formula walk; subclasses give the algebra, the leaves and the domains."""

    __slots__ = ()

    # ----------------------------------------------------------------- the walk
    def formula(self, phi: Formula, env: Mapping[str, Any]) -> R:
        handler = _HANDLERS.get(type(phi))
        if handler is None:
            self.unexpected(phi)
        return handler(self, phi, env)

    def closed(self, phi: Formula, env: Mapping[str, Any]) -> R:
        """`phi` with its free variables not in `env` universally quantified (the reading of
        a statement's free variables)."""
        free = [v for v in self.free_vars(phi) if v.name not in env]
        if not free:
            return self.formula(phi, env)
        names = [v.name for v in free]
        domains = [self.var_domain(v) for v in free]
        return self.conj(self.formula(phi, b) for b in bindings(env, names, domains))

    def _bool(self, phi: BoolConst, env: Mapping[str, Any]) -> R:
        return self.constant(phi.value)

    def _not(self, phi: Not, env: Mapping[str, Any]) -> R:
        return self.negate(self.formula(phi.body, env))

    def _and(self, phi: And, env: Mapping[str, Any]) -> R:
        return self.conj(self.formula(p, env) for p in phi.parts)

    def _or(self, phi: Or, env: Mapping[str, Any]) -> R:
        return self.disj(self.formula(p, env) for p in phi.parts)

    def _implies(self, phi: Implies, env: Mapping[str, Any]) -> R:
        def operands() -> Iterator[R]:
            yield self.negate(self.formula(phi.left, env))
            yield self.formula(phi.right, env)
        return self.disj(operands())

    def _iff(self, phi: Iff, env: Mapping[str, Any]) -> R:
        return self.equiv(self.formula(phi.left, env), self.formula(phi.right, env))

    def _quant(self, phi: Quant, env: Mapping[str, Any]) -> R:
        names = [d.name for d in phi.vars]
        domains = [self.quant_domain(phi, name) for name in names]
        bodies = (self.formula(phi.body, b) for b in bindings(env, names, domains))
        if phi.kind == "forall":
            return self.conj(bodies)
        if phi.kind == "exists":
            return self.disj(bodies)
        raise CheckError(f"unknown quantifier {phi.kind}", phi.pos)

    # ----------------------------------------------------------------- the algebra
    def constant(self, value: bool) -> R:
        raise NotImplementedError

    def negate(self, value: R) -> R:
        raise NotImplementedError

    def conj(self, values: Iterable[R]) -> R:
        raise NotImplementedError

    def disj(self, values: Iterable[R]) -> R:
        raise NotImplementedError

    def equiv(self, left: R, right: R) -> R:
        raise NotImplementedError

    # ----------------------------------------------------------------- the leaves
    def atom(self, phi: Atom, env: Mapping[str, Any]) -> R:
        raise NotImplementedError

    def compare(self, phi: Compare, env: Mapping[str, Any]) -> R:
        raise NotImplementedError

    def member(self, phi: Member, env: Mapping[str, Any]) -> R:
        raise NotImplementedError

    # ----------------------------------------------------------------- domains
    def free_vars(self, phi: Formula) -> Sequence[Var]:
        raise NotImplementedError

    def var_domain(self, var: Var) -> Sequence[Any]:
        raise NotImplementedError

    def quant_domain(self, quant: Quant, name: str) -> Sequence[Any]:
        raise NotImplementedError

    def unexpected(self, phi: object) -> NoReturn:
        raise CheckError(f"unexpected formula {phi!r}")  # pragma: no cover


_HANDLERS: dict[type, Callable[[Any, Any, Mapping[str, Any]], Any]] = {
    Atom: lambda s, phi, env: s.atom(phi, env),
    BoolConst: Semantics._bool,
    Not: Semantics._not,
    And: Semantics._and,
    Or: Semantics._or,
    Implies: Semantics._implies,
    Iff: Semantics._iff,
    Compare: lambda s, phi, env: s.compare(phi, env),
    Member: lambda s, phi, env: s.member(phi, env),
    Quant: Semantics._quant,
}


# --------------------------------------------------------------------------- the leaves' values

ORDERINGS: Final[Mapping[str, Callable[[int, int], bool]]] = {
    "<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
}


def compare_values(op: str, left: object, right: object) -> bool | None:
    """`left op right`: `=` and `!=` on any values, the orderings (`ORDERINGS`) on integers;
    None where that is undefined (an ordering of non-integers, an unknown operator)."""
    if op == "=":
        return left == right
    if op == "!=":
        return left != right
    order = ORDERINGS.get(op)
    if order is None or not isinstance(left, int) or not isinstance(right, int):
        return None
    return order(left, right)


def arith_value(op: str, left: object, right: object) -> int | None:
    """`left op right` for `+` and `-` on integers; None where that is undefined."""
    if not isinstance(left, int) or not isinstance(right, int):
        return None
    if op == "+":
        return left + right
    if op == "-":
        return left - right
    return None


class Declared(Protocol):
    """A symbol's declaration as `symbol_kind` reads it (`check.theory.Signature`)."""

    @property
    def kind(self) -> SymbolKind: ...


def symbol_kind(app: App, sigs: Mapping[str, Declared]) -> SymbolKind:
    """The kind of an application: the checker's, else its symbol's declaration's (an
    undeclared name is a constant)."""
    if app.kind != SymbolKind.UNKNOWN:
        return app.kind
    sig = sigs.get(app.name)
    return sig.kind if sig is not None else SymbolKind.CONSTANT


NO_VALUE: Final = object()  # what `match_args`'s `value_of` gives a term without one value


def match_args(pattern: Sequence[Term], values: Sequence[Any], env: dict[str, Any],
               value_of: Callable[[Term, Mapping[str, Any]], Any]) -> bool:
    """Bind the variables of argument patterns to ground values (into `env`); False if the
    lengths differ, a variable is bound to another value, a value lies outside a variable's
    range (`push(K) causes pressed(K)` with `K` in the intersection of button and key speaks
    only of the keys), or an argument that is not a variable has another value (`value_of`:
    its value under `env`, or NO_VALUE when it has none)."""
    if len(pattern) != len(values):
        return False
    for term, value in zip(pattern, values, strict=True):
        if isinstance(term, Var):
            if term.domain is not None and term.kind == "object" and value not in term.domain:
                return False  # the variable ranges over the intersection of its sorts
            if term.name in env:
                if env[term.name] != value:
                    return False
            else:
                env[term.name] = value
        elif value_of(term, env) != value:
            return False
    return True
