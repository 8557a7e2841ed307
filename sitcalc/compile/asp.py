"""The ASP side of the compiler: terms (`AVar`, `ASym`, `AParam`, `AFun`, `ABin`), literals,
rules, domains of values, and the operations on them (folding ground comparisons, keys of
auxiliary predicates, the rules a program uses, value pools as clingo reads them).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import Literal

from sitcalc.check.theory import value_key
from sitcalc.frozen import frozen
from sitcalc.language.ast import Value
from sitcalc.language.parse import INT_MAX

# =========================================================================== ASP terms


@frozen
class AVar:
    """An ASP variable."""

    name: str


@frozen
class ASym:
    """A constant (`key1`) or an integer."""

    value: str | int


@frozen
class AParam:
    """The parameter `t` of the parts step(t) and check(t)."""


@frozen
class AFun:
    """A function term `name(args)` (a fluent, action or compound constant)."""

    name: str
    args: tuple[ATerm, ...]


@frozen
class ABin:
    """Integer arithmetic `left op right`."""

    op: str  # "+" | "-"
    left: ATerm
    right: ATerm


ATerm = AVar | ASym | AParam | AFun | ABin

T = AParam()
PREV = ABin("-", T, ASym(1))
ZERO = ASym(0)


def fun(name: str, args: Sequence[ATerm]) -> ATerm:
    return AFun(name, tuple(args)) if args else ASym(name)


def render_term(term: ATerm) -> str:
    if isinstance(term, AVar):
        return term.name
    if isinstance(term, ASym):
        return str(term.value)
    if isinstance(term, AParam):
        return "t"
    if isinstance(term, AFun):
        return f"{term.name}({','.join(render_term(a) for a in term.args)})"
    right = render_term(term.right)
    if isinstance(term.right, ABin) or (
        isinstance(term.right, ASym) and isinstance(term.right.value, int) and term.right.value < 0
    ):
        right = f"({right})"
    return f"{render_term(term.left)}{term.op}{right}"


def term_vars(term: ATerm) -> Iterator[str]:
    if isinstance(term, AVar):
        yield term.name
    elif isinstance(term, AFun):
        for arg in term.args:
            yield from term_vars(arg)
    elif isinstance(term, ABin):
        yield from term_vars(term.left)
        yield from term_vars(term.right)


def has_param(term: ATerm) -> bool:
    if isinstance(term, AParam):
        return True
    if isinstance(term, AFun):
        return any(has_param(a) for a in term.args)
    if isinstance(term, ABin):
        return has_param(term.left) or has_param(term.right)
    return False


def has_sym(term: ATerm, name: str) -> bool:
    if isinstance(term, ASym):
        return term.value == name
    if isinstance(term, AFun):
        return any(has_sym(a, name) for a in term.args)
    if isinstance(term, ABin):
        return has_sym(term.left, name) or has_sym(term.right, name)
    return False


def subst(term: ATerm, mapping: Mapping[str, ATerm]) -> ATerm:
    if isinstance(term, AVar):
        return mapping.get(term.name, term)
    if isinstance(term, AFun):
        return AFun(term.name, tuple(subst(a, mapping) for a in term.args))
    if isinstance(term, ABin):
        return ABin(term.op, subst(term.left, mapping), subst(term.right, mapping))
    return term


def replace_sym(term: ATerm, name: str, by: ATerm) -> ATerm:
    if isinstance(term, ASym) and term.value == name:
        return by
    if isinstance(term, AFun):
        return AFun(term.name, tuple(replace_sym(a, name, by) for a in term.args))
    if isinstance(term, ABin):
        return ABin(term.op, replace_sym(term.left, name, by), replace_sym(term.right, name, by))
    return term


def ground_value(term: ATerm) -> ATerm | None:
    """The term with integer arithmetic evaluated, if it is ground (else None)."""
    if isinstance(term, ASym):
        return term
    if isinstance(term, AFun):
        args = [ground_value(a) for a in term.args]
        if any(a is None for a in args):
            return None
        return AFun(term.name, tuple(a for a in args if a is not None))
    if isinstance(term, ABin):
        left, right = ground_value(term.left), ground_value(term.right)
        if isinstance(left, ASym) and isinstance(right, ASym):
            a, b = left.value, right.value
            if isinstance(a, int) and isinstance(b, int):
                return ASym(a + b if term.op == "+" else a - b)
        return None
    return None


# =========================================================================== literals and rules


NEGATED_OP = {"=": "!=", "!=": "=", "<": ">=", ">=": "<", ">": "<=", "<=": ">"}


@frozen
class Lit:
    """`pred(args)` ("pos"), `not pred(args)` ("neg"), a comparison ("cmp": args = left,
    right), a conditional literal `pred(args) : cond` ("cond", with its local variables) or
    a lower bound on a count `op #count{local : cond}` ("count": `op` is the bound)."""

    kind: str
    pred: str = ""
    args: tuple[ATerm, ...] = ()
    op: str = ""
    cond: tuple[Lit, ...] = ()
    local: tuple[str, ...] = ()

    def atom_text(self) -> str:
        if not self.args:
            return self.pred
        return f"{self.pred}({','.join(render_term(a) for a in self.args)})"

    def text(self) -> str:
        if self.kind == "pos":
            return self.atom_text()
        if self.kind == "neg":
            return "not " + self.atom_text()
        if self.kind == "cmp":
            return f"{render_term(self.args[0])} {self.op} {render_term(self.args[1])}"
        if self.kind == "count":
            cond = ", ".join(c.text() for c in self.cond)
            return f"{self.op} #count{{{','.join(self.local)} : {cond}}}"
        return self.atom_text() + " : " + ", ".join(c.text() for c in self.cond)

    def vars(self) -> Iterator[str]:
        local = set(self.local)
        for arg in self.args:
            for name in term_vars(arg):
                if name not in local:
                    yield name
        for c in self.cond:
            for name in c.vars():
                if name not in local:
                    yield name

    def map_terms(self, func: Callable[[ATerm], ATerm]) -> Lit:
        return Lit(self.kind, self.pred, tuple(func(a) for a in self.args), self.op,
                   tuple(c.map_terms(func) for c in self.cond), self.local)

    def has_param(self) -> bool:
        return any(has_param(a) for a in self.args) or any(c.has_param() for c in self.cond)

    def has_sym(self, name: str) -> bool:
        return any(has_sym(a, name) for a in self.args) or any(c.has_sym(name) for c in self.cond)


def pos(pred: str, *args: ATerm) -> Lit:
    return Lit("pos", pred, tuple(args))


def cmp(op: str, left: ATerm, right: ATerm) -> Lit:
    return Lit("cmp", args=(left, right), op=op)


def negate(lit: Lit) -> Lit:
    if lit.kind == "pos":
        return Lit("neg", lit.pred, lit.args)
    if lit.kind == "neg":
        return Lit("pos", lit.pred, lit.args)
    if lit.kind == "cmp":
        return Lit("cmp", args=lit.args, op=NEGATED_OP[lit.op])
    raise AssertionError("a conditional literal or a count cannot be negated")


@frozen
class Rule:
    """One ASP rule: `head :- body.`, or an integrity constraint when `head` is None."""

    head: Lit | None
    body: tuple[Lit, ...]

    def text(self) -> str:
        # a conditional literal's condition would swallow the literals after a `,`
        sep = "; " if any(lit.kind == "cond" for lit in self.body) else ", "
        body = sep.join(lit.text() for lit in self.body)
        if self.head is None:
            return f":- {body}."
        if not body:
            return f"{self.head.text()}."
        return f"{self.head.text()} :- {body}."

    def map_terms(self, func: Callable[[ATerm], ATerm]) -> Rule:
        head = self.head.map_terms(func) if self.head is not None else None
        return Rule(head, tuple(lit.map_terms(func) for lit in self.body))

    def lits(self) -> Iterator[Lit]:
        if self.head is not None:
            yield self.head
        yield from self.body


# =========================================================================== domains


@frozen
class ActionDom:
    """The domain of an action variable: the ground actions."""


ACTIONS = ActionDom()
# the relaxed reading reads a universal condition as true where its auxiliary predicate would
# range over more tuples than this (`_Compiler.quant`)
RELAXED_AUX_LIMIT = 1_000_000
Dom = tuple[Value, ...] | ActionDom


def sort_values(values: Iterable[Value]) -> tuple[Value, ...]:
    return tuple(sorted(set(values), key=value_key))


_SETS: dict[int, tuple[tuple[Value, ...], frozenset[Value]]] = {}


def value_set(dom: tuple[Value, ...]) -> frozenset[Value]:
    """`frozenset(dom)`, cached: the checker shares one tuple per value set."""
    hit = _SETS.get(id(dom))
    if hit is not None and hit[0] is dom:
        return hit[1]
    if len(_SETS) > 100_000:
        _SETS.clear()
    result = frozenset(dom)
    _SETS[id(dom)] = (dom, result)
    return result


def subdomain(small: Dom, big: Dom) -> bool:
    if isinstance(small, ActionDom) or isinstance(big, ActionDom):
        return isinstance(small, ActionDom) and isinstance(big, ActionDom)
    if small is big:
        return True
    return value_set(small) <= value_set(big)


def value_term(value: Value) -> ASym:
    return ASym(value)


VAR_RE = re.compile(r"_*[A-Z][A-Za-z0-9_']*")


# =========================================================================== helpers


def tuple_count(doms: Iterable[Dom]) -> int:
    """How many tuples the product of `doms` has (an action domain counts as one value)."""
    return math.prod(1 if isinstance(d, ActionDom) else len(d) for d in doms)


def fold_compare(lit: Lit) -> bool | None:
    """The truth of a ground comparison (None when it is not ground or not decidable here)."""
    left, right = (ground_value(a) for a in lit.args)
    if left is None or right is None:
        return None
    if lit.op in ("=", "!="):
        return (left == right) == (lit.op == "=")
    if isinstance(left, ASym) and isinstance(right, ASym):
        a, b = left.value, right.value
        if isinstance(a, int) and isinstance(b, int):
            return {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b}[lit.op]
    return None


# What defines an auxiliary predicate: its part and its rules, with the head's name left out
# and the variables renamed in order of appearance (head arguments first).
AuxKey = tuple[str, tuple[str, ...]]


def aux_key(part: str, head_vars: Sequence[str], rules: Sequence[Rule]) -> AuxKey:
    texts = []
    for rule in rules:
        order = list(head_vars)
        for lit in rule.lits():
            for var in _lit_var_names(lit):
                if var not in order:
                    order.append(var)
        mapping = {v: f"V{i}" for i, v in enumerate(order)}
        assert rule.head is not None
        head = Lit(rule.head.kind, "@", rule.head.args)
        texts.append(Rule(_renamed(head, mapping),
                          tuple(_renamed(lit, mapping) for lit in rule.body)).text())
    return part, tuple(sorted(texts))


def _renamed(lit: Lit, mapping: dict[str, str]) -> Lit:
    """`lit` with its variables renamed by `mapping`, local ones included."""
    terms = {old: AVar(new) for old, new in mapping.items()}
    return Lit(lit.kind, lit.pred, tuple(subst(a, terms) for a in lit.args), lit.op,
               tuple(_renamed(c, mapping) for c in lit.cond),
               tuple(mapping.get(v, v) for v in lit.local))


def _lit_var_names(lit: Lit) -> Iterator[str]:
    """Every variable of `lit`, local ones included, in order of appearance."""
    for arg in lit.args:
        yield from term_vars(arg)
    for c in lit.cond:
        yield from _lit_var_names(c)


def used_rules(rules: list[tuple[str, Rule]]) -> list[tuple[str, Rule]]:
    """The rules without those of auxiliary predicates no other rule reads (their user was
    simplified away)."""
    rules = list(rules)
    while True:
        read = {lit.pred for _, rule in rules for lit in rule.body}
        kept = [(part, rule) for part, rule in rules
                if rule.head is None or not rule.head.pred.startswith("aux_")
                or rule.head.pred in read]
        if len(kept) == len(rules):
            return kept
        rules = kept


def split_compare(lit: Lit) -> list[Lit] | None | Literal[False]:
    """`f(a, b) = f(c, d)` as `a = c, b = d` (unique names); `f(a, b) != f(a, d)` as
    `b != d`. False: never true; None: nothing to split."""
    left, right = lit.args
    if lit.op not in ("=", "!=") or not (isinstance(left, AFun) and isinstance(right, AFun)):
        return None
    if left.name != right.name or len(left.args) != len(right.args):
        return False if lit.op == "=" else []
    pairs = [(a, b) for a, b in zip(left.args, right.args, strict=True) if a != b]
    if lit.op == "=":
        return [cmp("=", a, b) for a, b in pairs]
    if len(pairs) == 1:
        return [cmp("!=", *pairs[0])]
    return None if pairs else False


def value_text(value: Value) -> str:
    return str(value)


def ground_text(atom: tuple[str, tuple[Value, ...]]) -> str:
    name, args = atom
    if not args:
        return name
    return f"{name}({','.join(value_text(a) for a in args)})"


def pool(values: Sequence[Value]) -> str:
    """`0..3` for an integer range, `(a;b;c)` (one value: `a`) otherwise."""
    values = sort_values(values)
    if len(values) >= 3 and all(isinstance(v, int) for v in values):
        ints = [int(v) for v in values]
        if ints == list(range(ints[0], ints[-1] + 1)):
            if ints[-1] == INT_MAX:  # clingo's `lo..2147483647` never ends (its loop wraps)
                return f"({ints[0]}..{INT_MAX - 1};{INT_MAX})"
            return f"{ints[0]}..{ints[-1]}"
    if len(values) == 1:
        return value_text(values[0])
    return "(" + ";".join(value_text(v) for v in values) + ")"
