"""Rules as the compiler emits them (`RuleWriter`): domains of variables, the statement being
compiled (`Stmt`) and where a formula is read (`Ctx`); every rule made safe (domain
literals), simplified (substitutions, folded comparisons) and written to its part.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Literal

from sitcalc.check.theory import Signature, Theory
from sitcalc.compile.asp import (
    ACTIONS,
    VAR_RE,
    ActionDom,
    AFun,
    ASym,
    ATerm,
    AuxKey,
    AVar,
    Dom,
    Lit,
    Rule,
    T,
    fold_compare,
    ground_value,
    pos,
    replace_sym,
    sort_values,
    split_compare,
    subdomain,
    subst,
    term_vars,
    used_rules,
    value_set,
)
from sitcalc.compile.nodes import unique
from sitcalc.compile.program import PARTS
from sitcalc.errors import CheckError
from sitcalc.language.ast import Pos, Value, Var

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


class RuleWriter:
    """Rules as the compiler emits them; `FormulaCompiler` adds formulas."""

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
