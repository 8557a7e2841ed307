"""The compiler: a checked `Theory` -> an ASP `Program` in the parts `base`, `step(t)`, `check(t)`
and `loop(t)` (the fixed loop-freedom rules, read only by the solver's termination test).

The vocabulary of the emitted program is documented in docs/asp.md; the fixed rules (action
choice, explanation closure, functional fluents, loop-freedom, the goal switch) are in
`encodings/sitcalc.lp` and are merged into the parts here. What this module emits:

* base: sorts and anonymous domains, the ground fluent/functional/shared atoms, rigid facts,
  the initial state, relaxed reachability (`r_true/r_false/r_val/r_occ`, so that `action/1`
  holds only for actions that can ever be executed), state constraints at state 0, and the
  auxiliary predicates that do not depend on the step.
* step(t): `poss/2` from the precondition axioms, `cause_pos/cause_neg/assign` from effect
  axioms, `holds/val` from successor state axioms, state constraints at state `t`.
* check(t): `goal(t)`.

First-order formulas become normal rules by the Lloyd-Topor transformation: conjunctions are
rule bodies, disjunctions several rules, negation `not`, universal quantifiers (and negated
existential ones) `not aux_<n>_<hint>(...)` over an auxiliary predicate that collects the
counterexamples. Every variable gets a domain literal (`sort(S, X)` or `dom(K, X)`) unless a
positive literal already binds it within its domain, so every rule is safe. The output is
deterministic: same theory, same text.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import fields, is_dataclass, replace
from typing import Literal

from .ast import (
    LEAF_TYPES,
    S0,
    Always,
    And,
    App,
    Arith,
    Atom,
    BoolConst,
    Compare,
    Do,
    EffectAxiom,
    Formula,
    Iff,
    Implies,
    Int,
    Member,
    Not,
    Or,
    Pos,
    PossAxiom,
    Quant,
    RangeLit,
    SetLit,
    SortName,
    SortRef,
    SSAxiom,
    SymbolKind,
    Term,
    UnionSort,
    Value,
    Var,
    VarDecl,
)
from .errors import CheckError
from .frozen import frozen
from .parse import INT_MAX
from .program import PARTS, Program
from .resources import encoding_parts
from .theory import Signature, Theory
from .unparse import show_formula, show_statement, show_term

__all__ = ["compile_theory", "compile_text", "fixed_parts", "show_formula", "show_term"]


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


def value_key(value: Value) -> tuple[int, int, str]:
    return (0, value, "") if isinstance(value, int) else (1, 0, value)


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


# =========================================================================== AST helpers


_SKIPPED = frozenset({"pos", "domain", "sort", "kind"})  # hold no variables


@functools.cache
def _child_fields(cls: type) -> tuple[str, ...]:
    """The fields of an AST class that can hold variables (computed once a class, as
    `parse._child_fields` does for the nesting check)."""
    return tuple(f.name for f in fields(cls) if f.name not in _SKIPPED)


def all_var_names(node: object) -> set[str]:
    """Every variable name written anywhere in `node` (a statement, formula or term)."""
    names: set[str] = set()
    stack = [node]
    while stack:
        item = stack.pop()
        if isinstance(item, LEAF_TYPES):
            continue
        if isinstance(item, tuple):
            stack.extend(item)
            continue
        if isinstance(item, Var | VarDecl):
            names.add(item.name)
        if is_dataclass(item) and not isinstance(item, type):
            stack.extend(getattr(item, name) for name in _child_fields(type(item)))
    return names


def term_var_nodes(term: Term | None) -> Iterator[Var]:
    """Object and action variables of a term (situation arguments are not looked into)."""
    if isinstance(term, Var):
        if term.kind != "situation":
            yield term
    elif isinstance(term, App):
        for arg in term.args:
            yield from term_var_nodes(arg)
    elif isinstance(term, Arith):
        yield from term_var_nodes(term.left)
        yield from term_var_nodes(term.right)


def formula_terms(phi: Formula) -> Iterator[Term]:
    if isinstance(phi, Atom):
        yield phi.term
    elif isinstance(phi, Compare):
        yield phi.left
        yield phi.right
    elif isinstance(phi, Member):
        yield phi.term
        if isinstance(phi.collection, SetLit):
            yield from phi.collection.items


def subformulas(phi: Formula) -> tuple[Formula, ...]:
    if isinstance(phi, Not):
        return (phi.body,)
    if isinstance(phi, And | Or):
        return phi.parts
    if isinstance(phi, Implies | Iff):
        return (phi.left, phi.right)
    if isinstance(phi, Quant):
        return (phi.body,)
    return ()


def free_var_nodes(phi: Formula | None, bound: frozenset[str] = frozenset()) -> Iterator[Var]:
    """The free (object and action) variables of `phi`, in order of occurrence."""
    if phi is None:
        return
    for term in formula_terms(phi):
        for var in term_var_nodes(term):
            if var.name not in bound:
                yield var
    if isinstance(phi, Quant):
        bound = bound | {d.name for d in phi.vars}
    for sub in subformulas(phi):
        yield from free_var_nodes(sub, bound)


def find_var(phi: Formula, name: str) -> Var | None:
    """The first occurrence of variable `name` free in `phi`."""
    for var in free_var_nodes(phi):
        if var.name == name:
            return var
    return None


def contains_iff(phi: Formula) -> bool:
    """Whether `phi` has a `<->` anywhere inside (iteratively: formulas may nest deeply)."""
    stack = [phi]
    while stack:
        item = stack.pop()
        if isinstance(item, Iff):
            return True
        stack.extend(subformulas(item))
    return False


def unique(items: Iterable[str]) -> list[str]:
    seen: dict[str, None] = {}
    for item in items:
        seen.setdefault(item, None)
    return list(seen)


def _comment(pos: Pos | None, text: str) -> str:
    text = " ".join(text.split())
    if len(text) > 160:
        text = text[:157] + "..."
    where = f"{pos.file}:{pos.line}: " if pos is not None and pos.line > 0 else ""
    return f"% {where}{text}"


# =========================================================================== the fixed encoding


def fixed_parts() -> dict[str, str]:
    """The rules of `encodings/sitcalc.lp`, split by `#program` into base, step, check and
    loop."""
    return encoding_parts("sitcalc.lp")


# =========================================================================== the compiler


class Ctx:
    """Where a formula is compiled: the state it is evaluated in, the part its auxiliary
    rules go to, the variable names in scope, and whether it is the relaxed (reachability)
    reading."""

    def __init__(self, time: ATerm, part: str, names: dict[str, str], relaxed: bool = False,
                 action: str | None = None):
        self.time = time
        self.part = part
        self.names = names
        self.relaxed = relaxed
        self.action = action  # successor state axioms: the variable of the action done at t

    def with_names(self, names: dict[str, str]) -> Ctx:
        return Ctx(self.time, self.part, names, self.relaxed, self.action)


class Stmt:
    """The compilation of one statement: its variables (ASP names and domains) and rules."""

    def __init__(self, user_names: set[str]):
        self.user_names = user_names
        self.assigned: set[str] = set()
        self.env: dict[str, Dom] = {}
        self.names: dict[str, str] = {}
        self.rules: list[tuple[str, Rule]] = []
        self.aux_keys: dict[str, AuxKey] = {}  # this statement's auxiliary predicates

    def fresh(self, base: str, own: bool = False) -> str:
        stem = base if VAR_RE.fullmatch(base) else "V" + base.lstrip("_")
        if not VAR_RE.fullmatch(stem):
            stem = "V"
        candidates = [stem] if (own or stem not in self.user_names) else []
        index = 1
        while True:
            for name in candidates:
                if name not in self.assigned:
                    self.assigned.add(name)
                    return name
            candidates = [f"{stem}{index}"]
            if candidates[0] in self.user_names:
                candidates = []
            index += 1

    def declare(self, var: Var) -> str:
        """A statement-level (free) variable: its ASP name and domain."""
        if var.name in self.names:
            return self.names[var.name]
        name = self.fresh(var.name, own=True)
        self.names[var.name] = name
        self.env[name] = var_domain(var)
        return name

    def local(self, base: str, dom: Dom, own: bool = False) -> str:
        name = self.fresh(base, own)
        self.env[name] = dom
        return name

    def new_pass(self) -> None:
        """Start compiling the statement again (another reading, other rules): local
        variable names may be reused."""
        self.assigned = set(self.names.values())


def var_domain(var: Var) -> Dom:
    if var.kind == "action":
        return ACTIONS
    if var.domain is None:
        raise CheckError(f"internal: variable {var.name} has no domain (is the theory checked?)",
                         var.pos)
    return tuple(var.domain)


def _drop_optional_occurs(head: Lit | None, lits: list[Lit], var: str) -> None:
    """Remove `occurs(var, T)` from `lits` when no other literal (nor the head) uses `var`."""
    occ = pos("occurs", AVar(var), T)
    if occ in lits:
        others = [v for lit in lits if lit != occ for v in lit.vars()]
        if head is not None:
            others.extend(head.vars())
        if var not in others:
            lits.remove(occ)


class Compiler:
    def __init__(self, theory: Theory):
        self.theory = theory
        self.sigs = theory.symbol_map
        self.sort_map = theory.sort_map
        self.sort_by_set: dict[frozenset[Value], str] = {}
        for name, values in theory.sorts:
            self.sort_by_set.setdefault(frozenset(values), name)
        self.doms: dict[frozenset[Value], int] = {}
        self.dom_values: dict[int, tuple[Value, ...]] = {}
        self.aux_count = 0
        # auxiliary predicates of statements already emitted, by their definition (Compiler.
        # make_aux): a later statement with the same subformula reads the same predicate
        self.aux_shared: dict[AuxKey, str] = {}
        self.aux_types: dict[str, tuple[Dom | None, ...]] = {}
        self.blocks: dict[str, list[str]] = {part: [] for part in PARTS}
        self.uses_t = False
        changed = {e.fluent.name for ax in theory.effects for e in ax.effects}
        changed |= {ssa.fluent.name for ssa in theory.ssas}
        changed |= {s.name for s in theory.fluents if s.shared}
        self.static = frozenset(s.name for s in theory.fluents if s.name not in changed)
        self.ssa_defined = frozenset(ssa.fluent.name for ssa in theory.ssas)

    # ------------------------------------------------------------------ symbols and domains

    def sig(self, name: str, pos: Pos | None = None) -> Signature:
        sig = self.sigs.get(name)
        if sig is None:
            raise CheckError(f"internal: unknown symbol {name}", pos)
        return sig

    def domain_lit(self, dom: Dom, var: str) -> Lit | None:
        """The literal that ranges `var` over `dom` (None for an empty domain)."""
        if isinstance(dom, ActionDom):
            return pos("action", AVar(var))
        if not dom:
            return None
        name = self.sort_by_set.get(value_set(dom))
        if name is not None:
            return pos("sort", ASym(name), AVar(var))
        return pos("dom", ASym(self.dom_id(dom)), AVar(var))

    def dom_id(self, dom: tuple[Value, ...]) -> int:
        key = value_set(dom)
        if key not in self.doms:
            self.doms[key] = len(self.doms) + 1
            self.dom_values[self.doms[key]] = sort_values(dom)
        return self.doms[key]

    def set_lit(self, values: tuple[Value, ...], term: ATerm) -> Lit | None:
        if not values:
            return None
        name = self.sort_by_set.get(value_set(values))
        if name is not None:
            return pos("sort", ASym(name), term)
        return pos("dom", ASym(self.dom_id(values)), term)

    def lit_domain(self, lit: Lit) -> tuple[Value, ...] | None:
        """The value set a `sort/2` or `dom/2` literal ranges over."""
        key = lit.args[0]
        assert isinstance(key, ASym)
        if lit.pred == "sort":
            return self.sort_map.get(str(key.value), ())
        return self.dom_values.get(int(key.value), ())

    def fluent_typed(self, term: ATerm) -> list[tuple[str, Dom]]:
        if not isinstance(term, AFun):
            return []
        sig = self.sigs.get(term.name)
        if sig is None or len(sig.args) != len(term.args):
            return []
        return [(a.name, tuple(d)) for a, d in zip(term.args, sig.args, strict=True)
                if isinstance(a, AVar)]

    def typed(self, lit: Lit) -> list[tuple[str, Dom]]:
        """The variables a positive literal binds, each with the domain it stays within."""
        p, args = lit.pred, lit.args
        if p in ("holds", "r_true", "r_false", "fluent", "inertial", "shared", "functional",
                 "cause_pos", "cause_neg"):
            return self.fluent_typed(args[0])
        if p in ("val", "r_val", "value", "assign"):
            out = self.fluent_typed(args[0])
            if isinstance(args[0], AFun | ASym) and isinstance(args[1], AVar):
                name = args[0].name if isinstance(args[0], AFun) else str(args[0].value)
                sig = self.sigs.get(name)
                if sig is not None and sig.value is not None and p != "assign":
                    out.append((args[1].name, tuple(sig.value)))
            return out
        if p in ("occurs", "poss", "r_occ", "action"):
            if isinstance(args[0], AVar):
                return [(args[0].name, ACTIONS)]
            return self.fluent_typed(args[0])
        if p == "rigid":
            return self.fluent_typed(args[0])
        if p in ("sort", "dom") and isinstance(args[1], AVar):
            values = self.lit_domain(lit)
            return [(args[1].name, tuple(values or ()))]
        types = self.aux_types.get(p)
        if types is not None:
            return [(a.name, d) for a, d in zip(args, types, strict=False)
                    if isinstance(a, AVar) and d is not None]
        return []

    # ------------------------------------------------------------------ rules

    def finalize(self, st: Stmt, head: Lit | None, body: Iterable[Lit],
                 optional_occurs: str | None = None) -> Rule | None:
        """Simplify a rule (substitute equalities, fold ground comparisons) and add the
        domain literals that make it safe. None: the body can never be true."""
        lits = list(body)
        while True:
            step = self._simplify_once(st, head, lits)
            if step is None:
                return None
            if step is False:
                break
            head, lits = step
        deduped: list[Lit] = []
        for lit in lits:
            if lit not in deduped:
                deduped.append(lit)
        lits = deduped
        if head is not None and head in lits:  # `h :- h, ...` derives nothing
            return None
        if optional_occurs is not None:
            _drop_optional_occurs(head, lits, optional_occurs)
        domains = self._domain_lits(st, head, lits)
        if domains is None:
            return None
        return Rule(head, tuple(lits + domains))

    def _domain_lits(self, st: Stmt, head: Lit | None, lits: list[Lit]) -> list[Lit] | None:
        """The domain literals that make a rule over `head` and `lits` safe, for the variables
        no positive literal already binds to a subdomain. None: a domain is empty."""
        guaranteed: set[str] = set()
        for lit in lits:
            if lit.kind == "pos":
                for name, dom in self.typed(lit):
                    if name in st.env and subdomain(dom, st.env[name]):
                        guaranteed.add(name)
        wanted = unique(
            [v for v in (head.vars() if head is not None else ())]
            + [v for lit in lits for v in lit.vars()]
        )
        added: list[Lit] = []
        for name in wanted:
            if name in guaranteed:
                continue
            if name not in st.env:
                raise CheckError(f"internal: ASP variable {name} has no domain")
            dlit = self.domain_lit(st.env[name], name)
            if dlit is None:
                return None
            added.append(dlit)
        return added

    def _simplify_once(self, st: Stmt, head: Lit | None, lits: list[Lit]
                       ) -> tuple[Lit | None, list[Lit]] | None | Literal[False]:
        """One simplification: a new (head, body), None (false body) or False (no change)."""
        for i, lit in enumerate(lits):
            rest = lits[:i] + lits[i + 1:]
            if lit.kind == "cmp":
                folded = fold_compare(lit)
                if folded is True:
                    return head, rest
                if folded is False:
                    return None
                split = split_compare(lit)
                if split is not None:
                    if split is False:
                        return None
                    return head, lits[:i] + split + lits[i + 1:]
                if lit.op == "=":
                    found = self._substitution(st, lit)
                    if found is False:
                        return None
                    if found is not None:
                        name, term = found
                        mapping = {name: term}

                        def apply(t: ATerm, m: dict[str, ATerm] = mapping) -> ATerm:
                            return subst(t, m)

                        new_head = head.map_terms(apply) if head is not None else None
                        return new_head, [x.map_terms(apply) for x in rest]
            elif lit.kind in ("pos", "neg") and lit.pred in ("sort", "dom"):
                value = ground_value(lit.args[1])
                if isinstance(value, ASym) or isinstance(value, AFun):
                    values = self.lit_domain(lit) or ()
                    inside = isinstance(value, ASym) and value.value in value_set(values)
                    if inside == (lit.kind == "pos"):
                        return head, rest
                    return None
        return False

    def _substitution(self, st: Stmt, lit: Lit) -> tuple[str, ATerm] | None | Literal[False]:
        left, right = lit.args
        for var, term in ((left, right), (right, left)):
            if not isinstance(var, AVar) or var.name in set(term_vars(term)):
                continue
            dom = st.env.get(var.name)
            if dom is None:
                continue
            if isinstance(dom, ActionDom):
                if isinstance(term, AFun | ASym):
                    return var.name, term
                if isinstance(term, AVar) and isinstance(st.env.get(term.name), ActionDom):
                    return var.name, term
                continue
            value = ground_value(term)
            if isinstance(value, ASym):
                if value.value in value_set(dom):
                    return var.name, value
                return False
            if isinstance(term, AVar):
                other = st.env.get(term.name)
                if other is not None and subdomain(other, dom):
                    return var.name, term
        return None

    def add_rule(self, st: Stmt, part: str, head: Lit | None, body: Iterable[Lit],
                 optional_occurs: str | None = None) -> None:
        rule = self.finalize(st, head, body, optional_occurs)
        if rule is not None:
            st.rules.append((part, rule))

    def emit(self, comment: str, st: Stmt) -> None:
        """Append the statement's rules, grouped by part, each group under `comment`."""
        texts: dict[str, list[str]] = {part: [] for part in PARTS}
        for part, rule in used_rules(st.rules):
            if rule.head is not None and rule.head.pred in st.aux_keys:
                self.aux_shared.setdefault(st.aux_keys[rule.head.pred], rule.head.pred)
            if part != "base" and any(lit.has_sym("t") for lit in rule.lits()):
                rule = self._escape_t(rule)
            texts[part].append(rule.text())
        for part in PARTS:
            if texts[part]:
                self.blocks[part].append(comment + "\n" + "\n".join(texts[part]))

    def _escape_t(self, rule: Rule) -> Rule:
        """The user's constant `t` would be replaced by the step number in step(t) and
        check(t): read it from the base fact `const_t(t)` instead."""
        self.uses_t = True
        used = {v for lit in rule.lits() for v in lit.vars()}
        name = "CONST_T"
        while name in used:
            name += "_"
        var = AVar(name)

        def swap(term: ATerm) -> ATerm:
            return replace_sym(term, "t", var)

        rule = rule.map_terms(swap)
        return Rule(rule.head, rule.body + (pos("const_t", var),))

    # ------------------------------------------------------------------ terms

    def when(self, app: App, ctx: Ctx) -> ATerm | None:
        """The state a fluent occurrence is read in; None: read it relaxed (reachability).
        A fluent no axiom changes is read in state 0."""
        sit = app.sit
        if isinstance(sit, Do):
            raise CheckError("a situation term other than s0 or the axiom's situation "
                             f"cannot stand here: {show_term(app)}", app.pos)
        if app.name in self.static or isinstance(sit, S0):
            return ZERO
        return None if ctx.relaxed else ctx.time

    def kind_of(self, app: App) -> SymbolKind:
        if app.kind != SymbolKind.UNKNOWN:
            return app.kind
        sig = self.sigs.get(app.name)
        return sig.kind if sig is not None else SymbolKind.CONSTANT

    def term(self, st: Stmt, term: Term, ctx: Ctx) -> tuple[ATerm, list[Lit]]:
        """The ASP term for `term` and the lookups (`val/3` literals) it needs."""
        if isinstance(term, Var):
            if term.kind == "situation":
                raise CheckError(f"a situation cannot stand here: {term.name}", term.pos)
            name = ctx.names.get(term.name)
            if name is None:
                name = st.declare(term)
                ctx.names.setdefault(term.name, name)
            return AVar(name), []
        if isinstance(term, Int):
            return ASym(term.value), []
        if isinstance(term, Arith):
            left, ll = self.term(st, term.left, ctx)
            right, rl = self.term(st, term.right, ctx)
            return ABin(term.op, left, right), ll + rl
        if isinstance(term, App):
            kind = self.kind_of(term)
            if kind == SymbolKind.CONSTANT:
                if term.args:
                    raise CheckError(f"internal: constant {term.name} with arguments", term.pos)
                return ASym(term.name), []
            args, looks = self.terms(st, term.args, ctx)
            if kind == SymbolKind.ACTION:
                return fun(term.name, args), looks
            if kind == SymbolKind.FUNCTIONAL:
                sig = self.sig(term.name, term.pos)
                flu = fun(term.name, args)
                var = st.local("V", tuple(sig.value or ()))
                time = self.when(term, ctx)
                if time is None:
                    look = pos("r_val", flu, AVar(var))
                else:
                    look = pos("val", flu, AVar(var), time)
                return AVar(var), looks + [look]
            raise CheckError(f"{term.name} is a {kind.value}, not a term", term.pos)
        raise CheckError(f"a situation cannot stand here: {show_term(term)}",
                         getattr(term, "pos", None))

    def terms(self, st: Stmt, terms: Sequence[Term], ctx: Ctx) -> tuple[list[ATerm], list[Lit]]:
        out: list[ATerm] = []
        looks: list[Lit] = []
        for t in terms:
            a, lk = self.term(st, t, ctx)
            out.append(a)
            looks.extend(lk)
        return out, looks

    # ------------------------------------------------------------------ formulas

    def bodies(self, st: Stmt, phi: Formula, ctx: Ctx, positive: bool) -> list[list[Lit]]:
        """Lloyd-Topor: rule bodies whose disjunction is `phi` (or `~phi`)."""
        if isinstance(phi, BoolConst):
            return [[]] if phi.value == positive else []
        if isinstance(phi, Atom):
            return self.atom(st, phi, ctx, positive)
        if isinstance(phi, Compare):
            return self.compare(st, phi, ctx, positive)
        if isinstance(phi, Member):
            return self.member(st, phi, ctx, positive)
        if isinstance(phi, Not):
            return self.bodies(st, phi.body, ctx, not positive)
        if isinstance(phi, And | Or):
            conj = isinstance(phi, And) == positive
            parts = [self.bodies(st, p, ctx, positive) for p in phi.parts]
            if conj:
                return self.conjoin(st, parts, list(phi.parts), ctx)
            return [b for alts in parts for b in alts]
        if isinstance(phi, Implies):
            return self.bodies(st, Or((Not(phi.left), phi.right)), ctx, positive)
        if isinstance(phi, Iff):
            a, b = phi.left, phi.right
            if not (contains_iff(a) or contains_iff(b)):
                if positive:
                    alt = Or((And((a, b)), And((Not(a), Not(b)))))
                else:
                    alt = Or((And((a, Not(b))), And((Not(a), b))))
                return self.bodies(st, alt, ctx, True)
            return self.nested_iff(st, a, b, ctx, positive)
        if isinstance(phi, Quant):
            return self.quant(st, phi, ctx, positive)
        raise CheckError(f"internal: not a formula: {phi!r}")

    def nested_iff(self, st: Stmt, a: Formula, b: Formula, ctx: Ctx, positive: bool
                   ) -> list[list[Lit]]:
        """`a <-> b` when an operand holds another `<->`. Rewriting into `a & b | ~a & ~b`
        reads both operands twice, so a chain of n `<->` would give 2^n bodies. Here an
        operand that holds a `<->` (or has several bodies) is compiled once, into an
        auxiliary predicate `aux` whose negation `not aux` is its false reading, and the
        chain stays linear. The relaxed (monotone) reading has no `not`: such an operand
        reads `true` both ways there, a coarser over-approximation that stays sound."""
        readings: list[tuple[list[list[Lit]], list[list[Lit]]]] = []
        for side in (a, b):
            if not contains_iff(side):
                true_reading = self.bodies(st, side, ctx, True)
                if len(true_reading) <= 1 or ctx.relaxed:
                    readings.append((true_reading, self.bodies(st, side, ctx, False)))
                    continue
            elif ctx.relaxed:
                readings.append(([[]], [[]]))
                continue
            else:
                true_reading = self.bodies(st, side, ctx, True)
            aux = self.make_aux(st, true_reading, self.free(st, side, ctx), ctx, "iff")
            if aux is None:  # the operand is never true
                readings.append(([], [[]]))
            else:
                readings.append(([[aux]], [[negate(aux)]]))
        pairs = ((0, 0), (1, 1)) if positive else ((0, 1), (1, 0))
        result: list[list[Lit]] = []
        for left, right in pairs:
            result += self.conjoin(st, [readings[0][left], readings[1][right]], [a, b], ctx)
        return result

    def atom(self, st: Stmt, phi: Atom, ctx: Ctx, positive: bool) -> list[list[Lit]]:
        app = phi.term
        kind = self.kind_of(app)
        args, looks = self.terms(st, app.args, ctx)
        term = fun(app.name, args)
        if kind == SymbolKind.RIGID:
            lit = pos("rigid", term)
            return [looks + [lit if positive else negate(lit)]]
        if kind != SymbolKind.FLUENT:
            raise CheckError(f"{app.name} is not a relational fluent or rigid", app.pos)
        time = self.when(app, ctx)
        if time is None:
            return [looks + [pos("r_true" if positive else "r_false", term)]]
        lit = pos("holds", term, time)
        return [looks + [lit if positive else negate(lit)]]

    def functional_app(self, term: Term) -> bool:
        return isinstance(term, App) and self.kind_of(term) == SymbolKind.FUNCTIONAL

    def compare(self, st: Stmt, phi: Compare, ctx: Ctx, positive: bool) -> list[list[Lit]]:
        if phi.op in ("=", "!="):
            for side, other in ((phi.left, phi.right), (phi.right, phi.left)):
                if not self.functional_app(side) or self.functional_app(other):
                    continue
                assert isinstance(side, App)
                want = (phi.op == "=") == positive
                time = self.when(side, ctx)
                if time is None and not want:
                    break
                args, looks = self.terms(st, side.args, ctx)
                value, vlooks = self.term(st, other, ctx)
                flu = fun(side.name, args)
                lit = pos("r_val", flu, value) if time is None else pos("val", flu, value, time)
                return [looks + vlooks + [lit if want else negate(lit)]]
        left, ll = self.term(st, phi.left, ctx)
        right, rl = self.term(st, phi.right, ctx)
        lit = cmp(phi.op, left, right)
        if not positive:
            lit = negate(lit)
        folded = fold_compare(lit)
        if folded is not None:
            return [ll + rl] if folded else []
        return [ll + rl + [lit]]

    def member(self, st: Stmt, phi: Member, ctx: Ctx, positive: bool) -> list[list[Lit]]:
        coll = phi.collection
        if isinstance(coll, SortName):
            values: tuple[Value, ...] | None = self.sort_map.get(coll.name)
            if values is None:
                raise CheckError(f"internal: unknown sort {coll.name}", coll.pos)
        else:
            consts: list[Value] = []
            for item in coll.items:
                if isinstance(item, Int):
                    consts.append(item.value)
                elif isinstance(item, App) and not item.args and self.sigs.get(item.name) is None:
                    consts.append(item.name)
                else:
                    alt = Or(tuple(Compare("=", phi.term, i, phi.pos) for i in coll.items))
                    return self.bodies(st, alt, ctx, positive)
            values = sort_values(consts)
        term, looks = self.term(st, phi.term, ctx)
        lit = self.set_lit(values, term)
        if lit is None:  # the empty set
            return [] if positive else [looks]
        return [looks + [lit if positive else negate(lit)]]

    def conjoin(self, st: Stmt, parts: list[list[list[Lit]]], asts: list[Formula], ctx: Ctx
                ) -> list[list[Lit]]:
        """The bodies of a conjunction. One conjunct with several alternatives is distributed
        (several rules); further ones become auxiliary predicates."""
        distributed = False
        alts: list[list[list[Lit]]] = []
        for bodies, ast in zip(parts, asts, strict=True):
            if not bodies:
                return []
            if len(bodies) > 1:
                if distributed:
                    aux = self.make_aux(st, bodies, self.free(st, ast, ctx), ctx, "or")
                    if aux is None:
                        return []
                    bodies = [[aux]]
                distributed = True
            alts.append(bodies)
        result: list[list[Lit]] = [[]]
        for bodies in alts:
            result = [r + b for r in result for b in bodies]
        return result

    def free(self, st: Stmt, phi: Formula, ctx: Ctx) -> list[str]:
        """ASP names of the free variables of `phi` in scope `ctx`, in order of occurrence."""
        out: list[str] = []
        for var in free_var_nodes(phi):
            name = ctx.names.get(var.name)
            if name is None:
                name = st.declare(var)
                ctx.names.setdefault(var.name, name)
            out.append(name)
        return unique(out)

    def bind(self, st: Stmt, phi: Quant, ctx: Ctx) -> tuple[Ctx, list[str]]:
        names = dict(ctx.names)
        bound: list[str] = []
        for decl in phi.vars:
            var = find_var(phi.body, decl.name)
            if var is not None:
                dom = var_domain(var)
            elif decl.sort is not None:
                dom = self.resolve_sort(decl.sort)
            else:
                raise CheckError(f"internal: quantified variable {decl.name} has no sort",
                                 decl.pos)
            name = st.local(decl.name, dom, own=True)
            names[decl.name] = name
            bound.append(name)
        return ctx.with_names(names), bound

    def resolve_sort(self, ref: SortRef) -> tuple[Value, ...]:
        if isinstance(ref, SortName):
            return self.sort_map.get(ref.name, ())
        if isinstance(ref, RangeLit):
            return tuple(range(ref.lo, ref.hi + 1))
        if isinstance(ref, SetLit):
            out: list[Value] = []
            for item in ref.items:
                if isinstance(item, Int):
                    out.append(item.value)
                elif isinstance(item, App):
                    out.append(item.name)
            return sort_values(out)
        assert isinstance(ref, UnionSort)
        return sort_values(v for p in ref.parts for v in self.resolve_sort(p))

    def quant(self, st: Stmt, phi: Quant, ctx: Ctx, positive: bool) -> list[list[Lit]]:
        free = self.free(st, phi, ctx)
        inner, bound = self.bind(st, phi, ctx)
        existential = (phi.kind == "exists") == positive  # exists X. phi, ~forall X. phi
        if any(not isinstance(st.env[v], ActionDom) and not st.env[v] for v in bound):
            return [] if existential else [[]]  # over an empty sort
        if existential:
            return self.bodies(st, phi.body, inner, positive)
        # forall X. phi: every X satisfies phi; ~exists X. phi: every X satisfies ~phi
        body_positive = phi.kind == "forall"
        hint = phi.kind
        if ctx.relaxed:
            # monotone reading for reachability: aux(F, X) : dom(X)
            doms = [st.env[v] for v in bound]
            if any(isinstance(d, ActionDom) or not d for d in doms):
                return [[]]
            # reachability may over-approximate: a condition whose auxiliary predicate would
            # range over more than RELAXED_AUX_LIMIT tuples (an action of many parameters,
            # whose instances the rule binds otherwise, as PDDL's reachable-instance guards
            # do) is read as true rather than ground over the product of its sorts
            if _tuples(st.env[v] for v in free + bound) > RELAXED_AUX_LIMIT:
                return [[]]
            bodies = self.bodies(st, phi.body, inner, body_positive)
            aux = self.make_aux(st, bodies, free + bound, ctx, "all")
            if aux is None:
                return []
            cond = tuple(lit for v in bound if (lit := self.domain_lit(st.env[v], v)))
            return [[Lit("cond", aux.pred, aux.args, cond=cond, local=tuple(bound))]]
        counter = self.bodies(st, phi.body, inner, not body_positive)
        aux = self.make_aux(st, counter, free, ctx, hint)
        if aux is None:  # no counterexample
            return [[]]
        return [[negate(aux)]]

    def make_aux(self, st: Stmt, bodies: list[list[Lit]], head_vars: list[str], ctx: Ctx,
                 hint: str) -> Lit | None:
        """A new auxiliary predicate defined by `bodies`, over `head_vars` (and the step when a
        body depends on it). None when no body can be true."""
        if not bodies:
            return None
        act = ctx.action
        if act is not None and act in head_vars:
            # The action of step t is unique: bind it inside instead of passing it in, so the
            # caller's rule need not range over every action.
            head_vars = [v for v in head_vars if v != act]
            bind = pos("r_occ", AVar(act)) if ctx.relaxed else pos("occurs", AVar(act), T)
            bodies = [b + [bind] if any(act in lit.vars() for lit in b) else b for b in bodies]
        timed = any(lit.has_param() for body in bodies for lit in body)
        name = f"aux_{self.aux_count + 1}_{hint}"
        args = tuple(AVar(v) for v in head_vars) + ((T,) if timed else ())
        self.aux_types[name] = tuple(st.env[v] for v in head_vars) + ((None,) if timed else ())
        head = Lit("pos", name, args)
        part = ctx.part if timed else "base"
        rules = [r for b in bodies if (r := self.finalize(st, head, b)) is not None]
        if not rules:
            del self.aux_types[name]
            return None
        # the same subformula compiled before (another action's symmetry clause, a repeated
        # condition) is defined by the same rules up to variable names: read that predicate
        key = aux_key(part, head_vars, rules)
        known = next((n for n, k in st.aux_keys.items() if k == key), None) \
            or self.aux_shared.get(key)
        if known is not None:
            del self.aux_types[name]
            return Lit("pos", known, args)
        self.aux_count += 1
        st.aux_keys[name] = key
        st.rules.extend((part, r) for r in rules)
        return head

    # ------------------------------------------------------------------ statements

    def stmt(self, *nodes: object, free: Iterable[Var] = ()) -> Stmt:
        names: set[str] = set()
        for node in nodes:
            names |= all_var_names(node)
        st = Stmt(names)
        for var in free:
            st.declare(var)
        return st

    def ctx(self, st: Stmt, time: ATerm, part: str, relaxed: bool = False) -> Ctx:
        st.new_pass()
        return Ctx(time, part, dict(st.names), relaxed)

    def compile_declarations(self) -> None:
        th = self.theory
        lines = []
        for name, values in th.sorts:
            if values:
                lines.append(f"sort({name},{pool(values)}).")
        if lines:
            self.blocks["base"].append("% sorts\n" + "\n".join(lines))
        st = Stmt(set())
        for sig in th.symbols:
            if sig.kind not in (SymbolKind.FLUENT, SymbolKind.FUNCTIONAL):
                continue
            args = []
            for i, dom in enumerate(sig.args):  # rules are finalized one by one: reuse names
                st.env[f"X{i + 1}"] = tuple(dom)
                args.append(AVar(f"X{i + 1}"))
            term = fun(sig.name, args)
            if sig.kind == SymbolKind.FLUENT:
                self.add_rule(st, "base", pos("fluent", term), [])
                decl = pos("fluent", term)
            else:
                self.add_rule(st, "base", pos("functional", term), [])
                decl = pos("functional", term)
                st.env["V"] = tuple(sig.value or ())
                self.add_rule(st, "base", pos("value", term, AVar("V")), [decl] if args else [])
            guard = [decl] if args else []
            if sig.name not in self.ssa_defined:
                self.add_rule(st, "base", pos("inertial", term), guard)
            if sig.shared:
                self.add_rule(st, "base", pos("shared", term), guard)
        self.emit("% fluents (inertial: defined by effect axioms, not by a successor state "
                  "axiom)", st)
        if th.rigid_facts:
            facts = sorted(th.rigid_facts, key=atom_key)
            self.blocks["base"].append(
                "% rigid facts\n" + "\n".join(f"rigid({ground_text(a)})." for a in facts))
        init = [f"holds({ground_text(a)},0)." for a in sorted(th.init_true, key=atom_key)]
        init += [f"val({ground_text(a)},{value_text(v)},0)."
                 for a, v in sorted(th.init_values, key=lambda p: atom_key(p[0]))]
        if init:
            self.blocks["base"].append("% initial situation s0\n" + "\n".join(init))

    def compile_actions(self) -> None:
        by_action: dict[str, list[PossAxiom]] = {}
        for ax in self.theory.poss:
            by_action.setdefault(ax.action.name, []).append(ax)
        for sig in self.theory.actions:
            axioms = by_action.get(sig.name, [])
            inline = len(axioms) == 1 and _covers_all(axioms[0])
            for ax in axioms:
                self.compile_poss(ax, inline)
            self.compile_default_poss(sig, axioms)

    def compile_default_poss(self, sig: Signature, axioms: list[PossAxiom]) -> None:
        """Ground actions of `sig` that no precondition axiom covers: always possible."""
        if any(_covers_all(ax) for ax in axioms):
            return  # an axiom covers every ground action of the symbol
        variables = tuple(Var(f"X{i + 1}", domain=tuple(d)) for i, d in enumerate(sig.args))
        matches: list[Formula] = []
        for ax in axioms:
            conds: list[Formula] = []
            seen: dict[str, int] = {}
            for i, arg in enumerate(ax.action.args):
                if isinstance(arg, Var) and arg.name not in seen:
                    seen[arg.name] = i
                elif isinstance(arg, Var):
                    conds.append(Compare("=", variables[i], variables[seen[arg.name]]))
                else:
                    conds.append(Compare("=", variables[i], arg))
            matches.append(And(tuple(conds)))
        uncovered: Formula = Not(Or(tuple(matches))) if matches else BoolConst(True)
        st = self.stmt(*variables, free=variables)
        head = fun(sig.name, [AVar(st.names[v.name]) for v in variables])
        for body in self.bodies(st, uncovered, self.ctx(st, ZERO, "base", True), True):
            self.add_rule(st, "base", pos("r_occ", head), body)
        for body in self.bodies(st, uncovered, self.ctx(st, PREV, "step"), True):
            self.add_rule(st, "step", pos("poss", head, T), [pos("action", head)] + body)
        what = "no precondition axiom" if not axioms else "not covered by its axiom"
        self.emit(f"% action {sig.name}: {what}, always possible", st)

    def compile_poss(self, ax: PossAxiom, inline: bool = False) -> None:
        """`poss(a(X),t) :- action(a(X)), <body at t-1>.` (one rule per disjunct). With
        `inline` (the action's only axiom, for all its ground actions) and a body that is one
        conjunction over the action's own variables, each literal becomes a constraint on
        occurs/2 instead, and poss/2 is not derived for the action (`poss_inline(A)` in
        base): clingo then propagates a false precondition literal straight to the action,
        with no auxiliary atom per action and step."""
        free = list(term_var_nodes(ax.action)) + list(free_var_nodes(ax.body))
        st = self.stmt(ax.action, ax.body, free=free)
        ctx = self.ctx(st, ZERO, "base", relaxed=True)
        head, looks = self.term(st, ax.action, ctx)
        for body in self.bodies(st, ax.body, ctx, True):
            self.add_rule(st, "base", pos("r_occ", head), looks + body)
        ctx = self.ctx(st, PREV, "step")
        head, looks = self.term(st, ax.action, ctx)
        bodies = list(self.bodies(st, ax.body, ctx, True))
        own = set(term_vars(head))
        if (inline and not looks and len(bodies) == 1
                and all(lit.kind != "cond" and set(lit.vars()) <= own for lit in bodies[0])):
            self.add_rule(st, "base", pos("poss_inline", head), [pos("action", head)])
            for lit in bodies[0]:
                self.add_rule(st, "step", None, [pos("occurs", head, T), negate(lit)])
        else:
            for body in bodies:
                self.add_rule(st, "step", pos("poss", head, T),
                              [pos("action", head)] + looks + body)
        self.emit(_comment(ax.pos, show_statement(ax, self.sort_by_set)), st)

    def compile_effect(self, ax: EffectAxiom) -> None:
        free = list(term_var_nodes(ax.action))
        for e in ax.effects:
            free.extend(term_var_nodes(e.fluent))
            free.extend(term_var_nodes(e.value))
        free.extend(free_var_nodes(ax.condition))
        st = self.stmt(ax.action, ax.effects, ax.condition, free=free)
        condition = ax.condition if ax.condition is not None else BoolConst(True)
        for relaxed in (False, True):
            if relaxed:
                ctx, part, occurs = self.ctx(st, ZERO, "base", True), "base", "r_occ"
            else:
                ctx, part, occurs = self.ctx(st, PREV, "step"), "step", "occurs"
            action, alooks = self.term(st, ax.action, ctx)
            occ = pos(occurs, action, T) if not relaxed else pos(occurs, action)
            conds = self.bodies(st, condition, ctx, True)
            for effect in ax.effects:
                sig = self.sig(effect.fluent.name, effect.pos)
                args, looks = self.terms(st, effect.fluent.args, ctx)
                flu = fun(effect.fluent.name, args)
                extra: list[Lit] = []
                declared = pos("functional" if sig.kind == SymbolKind.FUNCTIONAL else "fluent",
                               flu)
                if not self.in_sorts(st, args, sig):
                    # an effect on an atom outside the fluent's argument sorts: not executable
                    if relaxed:
                        extra.append(declared)
                    else:
                        for cond in conds:
                            self.add_rule(st, part, None,
                                          [occ] + alooks + looks + cond + [negate(declared)])
                if sig.kind == SymbolKind.FUNCTIONAL:
                    if effect.value is None:
                        raise CheckError(f"internal: effect on {sig.name} without a value",
                                         effect.pos)
                    value, vlooks = self.term(st, effect.value, ctx)
                    looks = looks + vlooks
                    if relaxed:
                        head = pos("r_val", flu, value)
                        extra = [pos("value", flu, value)]
                    else:
                        head = pos("assign", flu, value, T)
                elif relaxed:
                    head = pos("r_true" if effect.positive else "r_false", flu)
                else:
                    head = pos("cause_pos" if effect.positive else "cause_neg", flu, T)
                for cond in conds:
                    self.add_rule(st, part, head, [occ] + alooks + looks + cond + extra)
        self.emit(_comment(ax.pos, show_statement(ax, self.sort_by_set)), st)

    def in_sorts(self, st: Stmt, args: Sequence[ATerm], sig: Signature) -> bool:
        """Whether the arguments surely lie in the argument sorts of `sig`."""
        for arg, dom in zip(args, sig.args, strict=True):
            if isinstance(arg, AVar):
                have = st.env.get(arg.name)
                if have is None or not subdomain(have, dom):
                    return False
            elif isinstance(arg, ASym):
                if arg.value not in value_set(dom):
                    return False
            else:
                return False
        return True

    def compile_ssa(self, ax: SSAxiom) -> None:
        free = list(term_var_nodes(ax.fluent)) + list(term_var_nodes(ax.value))
        free.append(Var(ax.action_var.name, ax.action_var.pos, None, "action"))
        free.extend(free_var_nodes(ax.body))
        st = self.stmt(ax.fluent, ax.action_var, ax.value, ax.body, free=free)
        action = st.names[ax.action_var.name]
        sig = self.sig(ax.fluent.name, ax.fluent.pos)
        # exact reading
        ctx = self.ctx(st, PREV, "step")
        ctx.action = action
        args, looks = self.terms(st, ax.fluent.args, ctx)
        flu = fun(ax.fluent.name, args)
        occ = pos("occurs", AVar(action), T)
        if sig.kind == SymbolKind.FUNCTIONAL:
            if ax.value is None:
                raise CheckError(f"internal: axiom for {sig.name} without a value", ax.pos)
            value, vlooks = self.term(st, ax.value, ctx)
            head = pos("val", flu, value, T)
            looks = looks + vlooks
        else:
            head = pos("holds", flu, T)
        for body in self.bodies(st, ax.body, ctx, True):
            self.add_rule(st, "step", head, [occ] + looks + body, optional_occurs=action)
        # relaxed reading
        ctx = self.ctx(st, ZERO, "base", True)
        ctx.action = action
        args, looks = self.terms(st, ax.fluent.args, ctx)
        flu = fun(ax.fluent.name, args)
        rocc = pos("r_occ", AVar(action))
        if sig.kind == SymbolKind.FUNCTIONAL:
            assert ax.value is not None
            value, vlooks = self.term(st, ax.value, ctx)
            heads = [(pos("r_val", flu, value), True, [pos("value", flu, value)] + vlooks)]
        else:
            heads = [(pos("r_true", flu), True, []), (pos("r_false", flu), False, [])]
        for rhead, positive, extra in heads:
            for body in self.bodies(st, ax.body, ctx, positive):
                self.add_rule(st, "base", rhead, [rocc] + looks + body + extra,
                              optional_occurs=None)
        self.emit(_comment(ax.pos, show_statement(ax, self.sort_by_set)), st)

    def compile_constraint(self, ax: Always) -> None:
        st = self.stmt(ax.formula, free=free_var_nodes(ax.formula))
        for body in self.bodies(st, ax.formula, self.ctx(st, ZERO, "base"), False):
            self.add_rule(st, "base", None, body)
        mark = len(st.rules)
        step_bodies = self.bodies(st, ax.formula, self.ctx(st, T, "step"), False)
        if any(lit.has_param() for body in step_bodies for lit in body):
            for body in step_bodies:
                self.add_rule(st, "step", None, body)
        else:  # mentions no fluent an action changes: state 0 decides it
            del st.rules[mark:]
        st.rules = [(part, _halve_symmetric(self.at_most_one(st, rule)))
                    for part, rule in st.rules]
        self.emit(_comment(ax.pos, show_statement(ax, self.sort_by_set)), st)

    def at_most_one(self, st: Stmt, rule: Rule) -> Rule:
        """`:- holds(f(C,X),T), holds(f(D,X),T), C != D` (two values of one argument of a
        fluent true at once; C and D occur nowhere else but in the same domain literals) as
        `:- 2 #count{C : holds(f(C,X),T)}`: the same constraint, with one count for each X
        instead of a rule for each pair. For an invariant "at most one block on X" (Fast
        Downward's mutex groups, as the PDDL translation writes them) that is O(n^2) ground
        atoms a step for n blocks instead of O(n^3) rules. Only where C has more than
        `AMO_PAIRWISE_MAX` values: clasp propagates the pairwise (binary) form better, and
        miconic s6 and s7 (14 floors) solved about 2x slower with the count. Any other rule
        is returned as it is."""
        if rule.head is not None:
            return rule
        body = list(rule.body)
        for neq, c, d in _variable_inequalities(body):
            found = _differ_in_one(body, c, d) or _differ_in_one(body, d, c)
            if found is None:
                continue
            one, other, c, d = found
            dom = st.env[c]
            if isinstance(dom, ActionDom) or len(value_set(dom)) <= AMO_PAIRWISE_MAX:
                return rule
            doms = {name: [x for x in body if _is_domain_of(x, name)] for name in (c, d)}
            rename: dict[str, ATerm] = {c: AVar(d)}
            renamed = [x.map_terms(functools.partial(subst, mapping=rename)) for x in doms[c]]
            if sorted(map(Lit.text, renamed)) != sorted(map(Lit.text, doms[d])):
                continue
            used = {one, other, neq, *doms[c], *doms[d]}
            rest = [x for x in body if x not in used]
            if any(name in (c, d) for x in rest for name in x.vars()):
                continue
            count = Lit("count", op="2", cond=(one, *doms[c]), local=(c,))
            rewritten = self.finalize(st, None, [*rest, count])
            return rule if rewritten is None else rewritten
        return rule

    def compile_goal(self, goal: Formula | None) -> None:
        if goal is None:
            formulas = tuple(g.formula for g in self.theory.goals)
            if not formulas:
                goal = BoolConst(True)
            else:
                goal = formulas[0] if len(formulas) == 1 else And(formulas)
            pos_ = self.theory.goals[0].pos if self.theory.goals else None
        else:
            pos_ = getattr(goal, "pos", None)
        free = unique(v.name for v in free_var_nodes(goal))
        if free:  # free variables of a goal are universally quantified
            goal = Quant("forall", tuple(VarDecl(n) for n in free), goal)
        st = self.stmt(goal)
        for body in self.bodies(st, goal, self.ctx(st, ZERO, "base", True), True):
            self.add_rule(st, "base", pos("goal_reachable"), body)
        bodies = list(self.bodies(st, goal, self.ctx(st, T, "check"), True))
        for body in bodies:
            self.add_rule(st, "check", pos("goal", T), body)
        if len(bodies) == 1 and all(lit.kind in ("pos", "neg") and not list(lit.vars())
                                    for lit in bodies[0]):
            # a conjunction of ground literals: each is also required on its own, so clingo
            # propagates it without going through goal(t) (which the solver still reads)
            for lit in bodies[0]:
                self.add_rule(st, "check", None, [pos("query", T), negate(lit)])
        self.emit(_comment(pos_, "goal " + show_formula(goal, 0, self.sort_by_set)), st)

    def compile(self, goal: Formula | None) -> Program:
        self.compile_declarations()
        self.compile_actions()
        for ssa in self.theory.ssas:
            self.compile_ssa(ssa)
        for effect in self.theory.effects:
            self.compile_effect(effect)
        for constraint in self.theory.constraints:
            self.compile_constraint(constraint)
        self.compile_goal(goal)
        base = self.blocks["base"]
        extra: list[str] = []
        if self.dom_values:
            extra.append("% domains of variables and value sets that are no declared sort\n"
                         + "\n".join(f"dom({k},{pool(v)})." for k, v in
                                     sorted(self.dom_values.items())))
        if self.uses_t:
            extra.append("% the constant t (the name t stands for the step in step(t))\n"
                         "const_t(t).")
        head_blocks = 1 if base and base[0].startswith("% sorts") else 0
        base = base[:head_blocks] + extra + base[head_blocks:]
        fixed = fixed_parts()
        chunks = {
            "base": [fixed["base"], *base],
            "step": [fixed["step"], *self.blocks["step"]],
            "check": [fixed["check"], *self.blocks["check"]],
            "loop": [fixed["loop"], *self.blocks["loop"]],
        }
        program = Program()
        for part in PARTS:
            program = program.add(part, [c + ("\n" if not c.endswith("\n") else "")
                                         for c in chunks[part]])
        return program


# =========================================================================== helpers


def _tuples(doms: Iterable[Dom]) -> int:
    """How many tuples the product of `doms` has (an action domain counts as one value)."""
    return math.prod(1 if isinstance(d, ActionDom) else len(d) for d in doms)


def _covers_all(ax: PossAxiom) -> bool:
    """The axiom's head is the action with pairwise different variables: it is the
    precondition of every ground action of the symbol."""
    names = [arg.name for arg in ax.action.args if isinstance(arg, Var)]
    return len(names) == len(ax.action.args) and len(set(names)) == len(names)


# The largest argument domain whose at-most-one constraints stay pairwise (Compiler.at_most_one).
AMO_PAIRWISE_MAX = 16


def _variable_inequalities(body: Sequence[Lit]) -> Iterator[tuple[Lit, str, str]]:
    """Each comparison `C != D` of two variables in `body`, with the two names."""
    for lit in body:
        if lit.kind == "cmp" and lit.op == "!=" and all(isinstance(a, AVar) for a in lit.args):
            c, d = (a.name for a in lit.args if isinstance(a, AVar))
            yield lit, c, d


def _differ_in_one(body: Sequence[Lit], c: str, d: str) -> tuple[Lit, Lit, str, str] | None:
    """Two `holds(F, T)` literals of `body` whose fluent terms differ only in one argument,
    the variable `c` in the first and `d` in the second (each occurring once there)."""
    for one in body:
        if one.kind != "pos" or one.pred != "holds" or not isinstance(one.args[0], AFun):
            continue
        fluent = one.args[0]
        if list(term_vars(fluent)).count(c) != 1 or AVar(c) not in fluent.args:
            continue
        index = fluent.args.index(AVar(c))
        args = list(fluent.args)
        args[index] = AVar(d)
        twin = Lit("pos", "holds", (AFun(fluent.name, tuple(args)), *one.args[1:]))
        if twin in body and d not in term_vars(fluent):
            return one, twin, c, d
    return None


def _halve_symmetric(rule: Rule) -> Rule:
    """An integrity constraint `:- B, C != D` whose body `B` swapping the variables C and D
    maps onto itself (`:- holds(on(C,X),t), holds(on(D,X),t), C != D`, two blocks on X) as
    `:- B, C < D`: the same constraint, since a pair that satisfies `B` satisfies it swapped
    too, and half the ground rules (each unordered pair once, not twice)."""
    if rule.head is not None or any(x.kind not in ("pos", "neg", "cmp") for x in rule.body):
        return rule
    for neq, c, d in _variable_inequalities(rule.body):
        swap: dict[str, ATerm] = {c: AVar(d), d: AVar(c)}
        rest = [x for x in rule.body if x is not neq]
        swapped = [x.map_terms(functools.partial(subst, mapping=swap)) for x in rest]
        if sorted(map(Lit.text, swapped)) == sorted(map(Lit.text, rest)):
            less = replace(neq, op="<")
            return Rule(None, tuple(less if x is neq else x for x in rule.body))
    return rule


def _is_domain_of(lit: Lit, name: str) -> bool:
    return lit.kind == "pos" and lit.pred in ("sort", "dom") and lit.args[1] == AVar(name)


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


def atom_key(atom: tuple[str, tuple[Value, ...]]) -> tuple[str, tuple[tuple[int, int, str], ...]]:
    return atom[0], tuple(value_key(v) for v in atom[1])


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


# =========================================================================== API


def compile_theory(theory: Theory, goal: Formula | None = None) -> Program:
    """The theory as an ASP program: its own rules in base/step/check merged with the fixed
    parts of `encodings/sitcalc.lp`. `goal` (checked) replaces the theory's goals; with
    neither, the goal is `true`."""
    return Compiler(theory).compile(goal)


def compile_text(theory: Theory, goal: Formula | None = None) -> str:
    """The whole program as text (what `cpmp compile` prints)."""
    return compile_theory(theory, goal).text()
