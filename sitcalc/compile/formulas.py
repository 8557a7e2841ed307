"""Formulas to rule bodies (`FormulaCompiler`): terms, atoms, comparisons, membership,
connectives and quantifiers by the Lloyd-Topor transformation, with auxiliary predicates
for universal quantifiers and shared subformulas.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from sitcalc.compile.asp import (
    RELAXED_AUX_LIMIT,
    ZERO,
    ABin,
    ActionDom,
    ASym,
    ATerm,
    AVar,
    Lit,
    T,
    aux_key,
    cmp,
    fold_compare,
    fun,
    negate,
    pos,
    sort_values,
    tuple_count,
)
from sitcalc.compile.nodes import all_var_names, contains_iff, find_var, unique
from sitcalc.compile.rules import Ctx, RuleWriter, Stmt, var_domain
from sitcalc.errors import CheckError
from sitcalc.language.ast import (
    S0,
    And,
    App,
    Arith,
    Atom,
    BoolConst,
    Compare,
    Do,
    Formula,
    Iff,
    Implies,
    Int,
    Member,
    Not,
    Or,
    Quant,
    RangeLit,
    SetLit,
    SortName,
    SortRef,
    SymbolKind,
    Term,
    UnionSort,
    Value,
    Var,
)
from sitcalc.language.unparse import show_term
from sitcalc.language.variables import free_var_nodes


class FormulaCompiler(RuleWriter):
    """Formulas to rule bodies; `Compiler` adds the statements."""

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
            if tuple_count(st.env[v] for v in free + bound) > RELAXED_AUX_LIMIT:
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
