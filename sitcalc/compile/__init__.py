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

The package: `asp` (ASP terms, literals, rules), `nodes` (reading the AST), `rules` (safe,
simplified rules: `RuleWriter`), `formulas` (formulas to rule bodies: `FormulaCompiler`),
and here the statements (`Compiler`: declarations, actions, preconditions, effects,
successor state axioms, state constraints, the goal) and the public API.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator, Sequence
from dataclasses import replace

from sitcalc.check.theory import Signature, Theory, atom_key
from sitcalc.compile.asp import (
    PREV,
    ZERO,
    ActionDom,
    AFun,
    ASym,
    ATerm,
    AVar,
    Lit,
    Rule,
    T,
    fun,
    ground_text,
    negate,
    pool,
    pos,
    subdomain,
    subst,
    term_vars,
    value_set,
    value_text,
)
from sitcalc.compile.formulas import FormulaCompiler
from sitcalc.compile.nodes import fixed_parts, rule_comment, unique
from sitcalc.compile.program import PARTS, Program
from sitcalc.compile.rules import Stmt
from sitcalc.errors import CheckError
from sitcalc.language.ast import (
    Always,
    And,
    BoolConst,
    Compare,
    EffectAxiom,
    Formula,
    Not,
    Or,
    PossAxiom,
    Quant,
    SSAxiom,
    SymbolKind,
    Var,
    VarDecl,
)
from sitcalc.language.unparse import show_formula, show_statement, show_term
from sitcalc.language.variables import free_var_nodes, term_var_nodes

__all__ = ["AMO_PAIRWISE_MAX", "ASym", "Compiler", "T", "ZERO", "compile_text", "compile_theory",
           "fixed_parts", "pos", "show_formula", "show_term"]


class Compiler(FormulaCompiler):
    """A theory to its ASP program: the statements, over `FormulaCompiler`'s formulas and
    `RuleWriter`'s rules."""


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
        self.emit(rule_comment(ax.pos, show_statement(ax, self.sort_by_set)), st)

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
        self.emit(rule_comment(ax.pos, show_statement(ax, self.sort_by_set)), st)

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
        self.emit(rule_comment(ax.pos, show_statement(ax, self.sort_by_set)), st)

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
        self.emit(rule_comment(ax.pos, show_statement(ax, self.sort_by_set)), st)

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
        self.emit(rule_comment(pos_, "goal " + show_formula(goal, 0, self.sort_by_set)), st)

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


# =========================================================================== API


def compile_theory(theory: Theory, goal: Formula | None = None) -> Program:
    """The theory as an ASP program: its own rules in base/step/check merged with the fixed
    parts of `encodings/sitcalc.lp`. `goal` (checked) replaces the theory's goals; with
    neither, the goal is `true`."""
    return Compiler(theory).compile(goal)


def compile_text(theory: Theory, goal: Formula | None = None) -> str:
    """The whole program as text (what `cpmp compile` prints)."""
    return compile_theory(theory, goal).text()
