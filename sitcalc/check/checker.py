"""The checker of a whole theory (`Checker`): declarations, axioms, the initial situation and
the state constraints in it; the checked `Theory`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

from sitcalc.check.messages import (
    ASP_RESERVED,
    MAX_LISTED,
    RESERVED,
    Domain,
    Errors,
    K,
    an,
    asp_reserved,
    atom_text,
    sort_text,
    sorted_values,
)
from sitcalc.check.statement import ARG, CMP, Stmt, distinct_vars, ground_value, object_vars
from sitcalc.check.tables import Position, SortEval, SortInfo, SymInfo, Tables
from sitcalc.check.theory import GroundAtom, Signature, Theory, atom_key
from sitcalc.errors import CheckError
from sitcalc.language.ast import (
    ActionDecl,
    Always,
    And,
    App,
    Atom,
    BoolConst,
    Compare,
    Effect,
    EffectAxiom,
    Fact,
    FluentDecl,
    Formula,
    Goal,
    Include,
    Initially,
    Not,
    Pos,
    PossAxiom,
    Quant,
    RigidDecl,
    SortDecl,
    SSAxiom,
    Statement,
    Term,
    TheoryFile,
    Value,
    Var,
    nodes,
)
from sitcalc.language.unparse import show_term as show
from sitcalc.progression import evaluate

# --------------------------------------------------------------------------- the checker


@dataclass
class _InitLiteral:
    """One literal of the initial situation: true, false or a functional value."""

    kind: str  # "true" | "false" | "value"
    app: App
    value: Term | None
    pos: Pos


class Checker:
    def __init__(self, tf: TheoryFile | None, tables: Tables | None = None,
                 extra_text: str | None = None) -> None:
        self.tf = tf
        self.errors = Errors(tf.sources if tf is not None else (), extra_text)
        self.tables = tables or Tables({}, {}, {})
        self.sort_eval = SortEval(self.tables, self.errors)
        self.rigid_facts: set[GroundAtom] = set()
        self.poss: dict[str, PossAxiom] = {}
        self.ssas: dict[str, SSAxiom] = {}
        self.effects: list[EffectAxiom] = []
        self.effect_pos: dict[str, Pos] = {}
        # statement indices (reading order, includes spliced in) of the first effect axiom
        # and of the successor state axiom of each fluent
        self.effect_index: dict[str, int] = {}
        self.ssa_index: dict[str, int] = {}
        self.constraints: list[Always] = []
        self.goals: list[Goal] = []
        self.init_literals: list[_InitLiteral] = []
        self.init_broken: set[str] = set()  # fluents in initial statements with errors

    # ----------------------------------------------------------------- entry
    def run(self, constraints_in_s0: bool = True) -> Theory:
        assert self.tf is not None
        statements = self.tf.statements
        self._declare(statements)
        for index, st in enumerate(statements):
            self._statement(index, st)
        self._one_definition()
        init_true, init_values = self._initial_situation()
        self._missing_values(init_values)
        self.errors.raise_if_any()
        theory = self._theory(init_true, init_values)
        if constraints_in_s0:
            self._constraints_in_s0(theory)
            self.errors.raise_if_any()
        return theory

    # ----------------------------------------------------------------- declarations
    def _declare(self, statements: tuple[Statement, ...]) -> None:
        t = self.tables
        for index, st in enumerate(statements):
            if isinstance(st, SortDecl):
                if st.name in ASP_RESERVED:
                    self.errors.add(asp_reserved(st.name), st.pos)
                if st.name in t.sorts:
                    self.errors.add(f"sort {st.name} is already declared at "
                                    f"{t.sorts[st.name].pos}", st.pos)
                else:
                    t.sorts[st.name] = SortInfo(st.name, st, index, st.pos)
        for index, st in enumerate(statements):
            if isinstance(st, SortDecl):
                info = t.sorts[st.name]
                if info.decl is not st:
                    continue
                values = self.sort_eval.values(st.expr, index, introduce=True,
                                               defining=st.name)
                if values is not None and not values:
                    self.errors.add(f"sort {st.name} has no values",
                                    getattr(st.expr, "pos", st.pos))
                    values = None
                info.values = values
            elif isinstance(st, FluentDecl | RigidDecl | ActionDecl):
                self._declare_symbol(index, st)
        for name, sym in t.symbols.items():
            const = t.constants.get(name)
            if const is None:
                continue
            if const[0] > sym.index:
                self.errors.add(f"constant {name} has the name of the {sym.word} declared at "
                                f"{sym.pos}; constants and fluent, rigid and action symbols "
                                f"need different names", const[1])
            else:
                self.errors.add(f"{sym.word} {name} has the name of a constant (introduced at "
                                f"{const[1]}); constants and fluent, rigid and action symbols "
                                f"need different names", sym.pos)

    def _declare_symbol(self, index: int, st: FluentDecl | RigidDecl | ActionDecl) -> None:
        t = self.tables
        if isinstance(st, FluentDecl):
            kind = K.FUNCTIONAL if st.value is not None else K.FLUENT
        elif isinstance(st, RigidDecl):
            kind = K.RIGID
        else:
            kind = K.ACTION
        if st.name in RESERVED:
            self.errors.add(f"{st.name} is reserved and cannot be declared", st.pos)
            return
        if st.name in ASP_RESERVED:
            self.errors.add(asp_reserved(st.name), st.pos)
            return
        previous = t.symbols.get(st.name)
        if previous is not None:
            self.errors.add(f"{st.name} is already declared at {previous.pos} (as "
                            f"{an(previous.word)})", st.pos)
            return
        args: list[Domain | None] = []
        for k, ref in enumerate(st.args):
            values = self.sort_eval.values(ref, index, introduce=True)
            if values is not None and not values:
                self.errors.add(f"the sort of argument {k + 1} of {st.name} has no values",
                                getattr(ref, "pos", st.pos))
                values = None
            args.append(values)
        value: Domain | None = None
        value_sort: str | None = None
        shared = isinstance(st, FluentDecl) and st.shared
        if isinstance(st, FluentDecl) and st.value is not None:
            value = self.sort_eval.values(st.value, index, introduce=True)
            value_sort = sort_text(st.value)
            if value is not None and not value:
                self.errors.add(f"the value sort of {st.name} has no values",
                                getattr(st.value, "pos", st.pos))
                value = None
            if shared:
                self.errors.add(f"shared fluent {st.name} must be relational (the world "
                                f"labels each ground atom true or false)", st.pos)
        t.symbols[st.name] = SymInfo(st.name, kind, tuple(args),
                                      tuple(sort_text(a) for a in st.args), value, value_sort,
                                      shared, st.pos, index)

    # ----------------------------------------------------------------- statements
    def _statement(self, index: int, st: Statement) -> None:
        if isinstance(st, PossAxiom):
            self._poss(index, st)
        elif isinstance(st, SSAxiom):
            self._ssa(index, st)
        elif isinstance(st, EffectAxiom):
            self._effect(index, st)
        elif isinstance(st, Initially):
            self._initially(index, st)
        elif isinstance(st, Fact):
            self._fact(index, st)
        elif isinstance(st, Always):
            sc = Stmt(self, index, "a state constraint")
            formula = self._closed(sc, st.formula)
            self.constraints.append(Always(formula, st.pos))
        elif isinstance(st, Goal):
            sc = Stmt(self, index, "goal")
            formula = sc.quantify_free(self._closed(sc, st.formula), "forall")
            self.goals.append(Goal(formula, st.pos))
        # declarations were handled by _declare; includes are resolved by the parser
        elif not isinstance(st, SortDecl | FluentDecl | RigidDecl | ActionDecl | Include):
            self.errors.add("unexpected statement", getattr(st, "pos", None))

    def _closed(self, sc: Stmt, formula: Formula) -> Formula:
        checked = sc.formula(formula)
        sc.resolve()
        return sc.finish(checked)  # type: ignore[return-value]

    def _head_args(self, sc: Stmt, app: App, sym: SymInfo, taken: set[str], what: str,
                   form: str) -> tuple[Term, ...] | None:
        """Head arguments that must be distinct variables (poss and SSA heads)."""
        if len(app.args) != sym.arity:
            self.errors.add(f"{sym.word} {sym.name} {sym.takes()}, but is given "
                            f"{len(app.args)}", app.pos)
            return None
        out: list[Term] = []
        ok = True
        for k, arg in enumerate(app.args):
            if not isinstance(arg, Var) or arg.name in taken:
                self.errors.add(f"the arguments of {sym.name} in {what} must be distinct "
                                f"variables (write {form})", getattr(arg, "pos", app.pos))
                ok = False
                continue
            taken.add(arg.name)
            b = sc.head_var(arg)
            b.object_pos = arg.pos
            if sym.args[k] is None:
                b.poisoned = True
            else:
                b.positions.append(Position(sym.args[k], sym.arg_sorts[k],
                                             f"argument {k + 1} of {sym.name}"))
            out.append(sc.node(arg, b))
        return tuple(out) if ok else None

    def _poss(self, index: int, st: PossAxiom) -> None:
        app = st.action
        sym = self.tables.symbols.get(app.name)
        if sym is None or sym.kind != K.ACTION or sym.index >= index:
            sc = Stmt(self, index, "a precondition axiom")
            res = sc.lookup(app.name, app.pos)
            if isinstance(res, SymInfo) or res == K.CONSTANT:
                word = "constant" if res == K.CONSTANT else res.word  # type: ignore[union-attr]
                self.errors.add(f"poss takes an action, and {app.name} is {an(word)}", app.pos)
            return
        where = f"the precondition axiom of {app.name}"
        sit_name = st.sit.name if isinstance(st.sit, Var) else "S"
        if not isinstance(st.sit, Var):
            self.errors.add(f"the situation of a precondition axiom must be a variable "
                            f"(poss({app.name}, S))", getattr(st.sit, "pos", st.pos))
        sc = Stmt(self, index, where, sit_mode="poss", sit_var=sit_name, free="exists",
                   head=app.name)
        sc.head_var(Var(sit_name, getattr(st.sit, "pos", st.pos)), fixed="situation")
        form = f"poss({app.name}({', '.join(f'X{k + 1}' for k in range(sym.arity))}), S)" \
            if sym.arity else f"poss({app.name}, S)"
        args = self._head_args(sc, app, sym, {sit_name}, "a precondition axiom", form)
        body = sc.formula(st.body)
        sc.resolve()
        previous = self.poss.get(app.name)
        if previous is not None:
            self.errors.add(f"action {app.name} already has a precondition axiom (at "
                            f"{previous.pos}); write one axiom with a disjunction", st.pos)
            return
        checked = PossAxiom(App(app.name, args or (), app.pos, None, K.ACTION),
                            Var(sit_name, getattr(st.sit, "pos", st.pos), None, "situation"),
                            body, st.pos)
        finished: PossAxiom = sc.finish(checked)  # type: ignore[assignment]
        self.poss[app.name] = replace(finished, body=sc.quantify_free(finished.body, "exists"))

    def _ssa(self, index: int, st: SSAxiom) -> None:
        head = st.fluent
        sc0 = Stmt(self, index, "a successor state axiom")
        res = sc0.lookup(head.name, head.pos)
        if res is None:
            return
        if not isinstance(res, SymInfo) or res.kind not in (K.FLUENT, K.FUNCTIONAL):
            word = "constant" if res == K.CONSTANT else res.word  # type: ignore[union-attr]
            extra = " (it never changes)" if word == "rigid" else ""
            self.errors.add(f"{head.name} is {an(word)}{extra}; only fluents have successor "
                            f"state axioms", head.pos)
            return
        sym = res
        a_name, s_name = st.action_var.name, st.sit.name
        where = f"the successor state axiom for {sym.name}"
        sc = Stmt(self, index, where, sit_mode="ssa", sit_var=s_name, free="exists",
                   head=f"the head {sym.name}(..., do({a_name}, {s_name}))",
                   action_vars=True)
        if a_name == s_name:
            self.errors.add(f"the action and the situation of {where} must be different "
                            f"variables", st.sit.pos)
        sc.head_var(st.sit, fixed="situation")
        action_b = sc.head_var(st.action_var, fixed="action")
        action_b.action_pos = st.action_var.pos
        form = f"{sym.name}({', '.join([f'X{k + 1}' for k in range(sym.arity)] + ['do(A, S)'])})"
        args = self._head_args(sc, head, sym, {a_name, s_name}, "a successor state axiom", form)
        value: Term | None = None
        if sym.kind == K.FUNCTIONAL:
            if st.value is None:
                self.errors.add(f"{sym.name} is a functional fluent; its successor state axiom "
                                f"gives its value ({form} = Y <-> ...)", head.pos)
            elif not isinstance(st.value, Var) or st.value.name in {a_name, s_name} | {
                    a.name for a in head.args if isinstance(a, Var)}:
                self.errors.add(f"the value in the head of {where} must be a new variable "
                                f"({form} = Y <-> ...)", getattr(st.value, "pos", head.pos))
            else:
                b = sc.head_var(st.value)
                b.object_pos = st.value.pos
                if sym.value is None:
                    b.poisoned = True
                else:
                    b.positions.append(Position(sym.value, sym.value_sort or "?",
                                                 f"the value of {sym.name}"))
                value = sc.node(st.value, b)
        elif st.value is not None:
            self.errors.add(f"{sym.name} is a relational fluent; its successor state axiom "
                            f"has no value ({form} <-> ...)", getattr(st.value, "pos", head.pos))
        body = sc.formula(st.body)
        sc.resolve()
        previous = self.ssas.get(sym.name)
        if previous is not None:
            self.errors.add(f"fluent {sym.name} already has a successor state axiom (at "
                            f"{previous.pos})", st.pos)
            return
        checked = SSAxiom(App(head.name, args or (), head.pos, None, sym.kind),
                          Var(a_name, st.action_var.pos, None, "action"),
                          Var(s_name, st.sit.pos, None, "situation"), value, body, st.pos)
        finished: SSAxiom = sc.finish(checked)  # type: ignore[assignment]
        self.ssas[sym.name] = replace(finished, body=sc.quantify_free(finished.body, "exists"))
        self.ssa_index[sym.name] = index

    def _effect(self, index: int, st: EffectAxiom) -> None:
        sc = Stmt(self, index, "an effect axiom")
        action = sc.action_term(st.action)
        effects: list[Effect] = []
        for eff in st.effects:
            effects.append(self._one_effect(sc, eff))
        condition = sc.formula(st.condition) if st.condition is not None else None
        sc.resolve()
        checked = EffectAxiom(action, tuple(effects), condition, st.pos)  # type: ignore[arg-type]
        self.effects.append(sc.finish(checked))  # type: ignore[arg-type]

    def _one_effect(self, sc: Stmt, eff: Effect) -> Effect:
        app = eff.fluent
        res = sc.lookup(app.name, app.pos)
        if res is None:
            sc.poisoned_args(app.args)
            return eff
        if not isinstance(res, SymInfo) or res.kind not in (K.FLUENT, K.FUNCTIONAL):
            word = "constant" if res == K.CONSTANT else res.word  # type: ignore[union-attr]
            extra = " (it never changes)" if word == "rigid" else ""
            self.errors.add(f"{app.name} is {an(word)}{extra}; an action can only cause fluents",
                            app.pos)
            sc.poisoned_args(app.args)
            return eff
        sym = res
        self.effect_pos.setdefault(sym.name, eff.pos if eff.pos.line else app.pos)
        self.effect_index.setdefault(sym.name, sc.index)
        checked = sc.symbol_app(app, sym)
        value: Term | None = None
        if sym.kind == K.FUNCTIONAL:
            if eff.value is None or not eff.positive:
                self.errors.add(f"{sym.name} is a functional fluent: an effect gives it a value "
                                f"({sym.name} = ...)", app.pos)
            elif sc._peek(eff.value) == K.FUNCTIONAL:
                # `f = g`: the value another functional fluent has (checked when done)
                value = sc.term(eff.value, None, CMP)
            else:
                value = sc.term(eff.value, Position(sym.value, sym.value_sort or "?",
                                                     f"the value of {sym.name}"), ARG)
        elif eff.value is not None:
            self.errors.add(f"{sym.name} is a relational fluent; an effect makes it true or "
                            f"false (~{sym.name}), it has no value", app.pos)
        return Effect(checked, eff.positive, value, eff.pos)

    def _one_definition(self) -> None:
        """A fluent is defined by one SSA or by effect axioms, never both."""
        for name, ssa in self.ssas.items():
            pos = self.effect_pos.get(name)
            if pos is None:
                continue
            if self.effect_index[name] > self.ssa_index[name]:
                self.errors.add(f"fluent {name} has a successor state axiom (at {ssa.pos}) and "
                                f"also this effect axiom; define it one way only", pos)
            else:
                self.errors.add(f"fluent {name} has effect axioms (at {pos}) and also this "
                                f"successor state axiom; define it one way only", ssa.pos)

    # ----------------------------------------------------------------- initial situation
    def _initially(self, index: int, st: Initially) -> None:
        self._initial_statement(index, st.formula, "an initial statement", fact=False)

    def _fact(self, index: int, st: Fact) -> None:
        self._initial_statement(index, st.formula, "a fact", fact=True)

    def _initial_statement(self, index: int, formula: Formula, where: str, fact: bool) -> None:
        sc = Stmt(self, index, where, sit_mode="initial")
        before = len(self.errors)
        checked: Formula = self._closed(sc, formula)
        if len(self.errors) == before:
            self._literals(checked, fact=fact)
        if len(self.errors) != before:
            # a value it may give is unknown: do not also say that it gives none
            self.init_broken.update(n.name for n in nodes(formula) if isinstance(n, App))

    def _literals(self, f: Formula, *, fact: bool) -> None:
        if isinstance(f, And):
            for part in f.parts:
                self._literals(part, fact=fact)
            return
        if isinstance(f, Quant) and f.kind == "forall" and not fact:
            self._literals(f.body, fact=fact)
            return
        if isinstance(f, BoolConst) and f.value and not fact:
            return
        if isinstance(f, Atom) and f.term.kind == K.RIGID:
            self._rigid_literal(f.term, fact)
            return
        negative = isinstance(f, Not) and isinstance(f.body, Atom)
        atom = f.body if isinstance(f, Not) and isinstance(f.body, Atom) else f
        if isinstance(atom, Atom) and atom.term.kind == K.FLUENT:
            self._situated(atom.term, fact)
            self._ground(_InitLiteral("false" if negative else "true", atom.term, None,
                                      f.pos if f.pos.line else atom.term.pos))
            return
        if negative and isinstance(atom, Atom) and atom.term.kind == K.RIGID:
            self.errors.add("rigid facts are positive ground atoms; what is not stated is false",
                            f.pos)
            return
        if isinstance(f, Compare) and f.op == "=" and self._value_literal(f, fact):
            return
        if fact:
            message = ("a fact is a ground rigid atom, or a fluent literal or value in s0 "
                       "(p(a, s0), ~p(a, s0), g(a, s0) = v)")
        else:
            message = ("initially takes a conjunction of fluent literals (f(..), ~f(..)) and "
                       "initial values (g(..) = v)")
        self.errors.add(f"{message}; this is not one", getattr(f, "pos", None))

    def _rigid_literal(self, app: App, fact: bool) -> None:
        if not fact:
            self.errors.add(f"{app.name} is a rigid: state it as a fact "
                            f"({show(app)}.), not in initially", app.pos)
            return
        variables = [v for v in object_vars(app)]
        if variables:
            self.errors.add(f"a rigid fact must be ground; {variables[0].name} is a "
                            f"variable", variables[0].pos)
            return
        self._ground(_InitLiteral("rigid", app, None, app.pos))

    def _value_literal(self, f: Compare, fact: bool) -> bool:
        """Take `g(..) = v` (either way round) as an initial value; False when neither side
        is a functional fluent."""
        fl, other = f.left, f.right
        if not (isinstance(fl, App) and fl.kind == K.FUNCTIONAL):
            fl, other = other, fl
        if not (isinstance(fl, App) and fl.kind == K.FUNCTIONAL):
            return False
        if isinstance(other, App) and other.kind != K.CONSTANT:
            self.errors.add(f"the initial value of {fl.name} must be a constant, not "
                            f"{show(other)}", other.pos)
            return True
        self._situated(fl, fact)
        self._ground(_InitLiteral("value", fl, other, f.pos))
        return True

    def _situated(self, app: App, fact: bool) -> None:
        if fact and app.sit is None:
            args = ", ".join([show(a) for a in app.args] + ["s0"])
            self.errors.add(f"a fluent fact needs the situation s0: write {app.name}({args}) "
                            f"or initially {show(app)}", app.pos)

    def _ground(self, lit: _InitLiteral) -> None:
        self.init_literals.append(lit)

    def _initial_situation(self) -> tuple[tuple[GroundAtom, ...],
                                          tuple[tuple[GroundAtom, Value], ...]]:
        polarity: dict[GroundAtom, tuple[bool, Pos]] = {}
        values: dict[GroundAtom, tuple[Value, Pos]] = {}
        reported: set[tuple[Pos, Pos]] = set()
        for lit in self.init_literals:
            sym = self.tables.symbols[lit.app.name]
            variables = distinct_vars([*object_vars(lit.app),
                                       *(object_vars(lit.value) if lit.value else [])])
            if any(v.domain is None for v in variables):
                continue
            names = [v.name for v in variables]
            for combo in itertools.product(*(v.domain or () for v in variables)):
                env = dict(zip(names, combo, strict=True))
                args = tuple(ground_value(a, env) for a in lit.app.args)
                if any(a is None for a in args):
                    continue
                atom: GroundAtom = (lit.app.name, args)  # type: ignore[assignment]
                outside = [a for a, dom in zip(args, sym.args, strict=True)
                           if dom is not None and a not in dom]
                if outside:
                    self.errors.add(f"{atom_text(atom)} is outside the sorts of {sym.name}",
                                    lit.pos)
                    continue
                if lit.kind == "rigid":
                    self.rigid_facts.add(atom)
                elif lit.kind in ("true", "false"):
                    self._initial_truth(atom, lit, polarity, reported)
                else:
                    self._initial_value(atom, lit, env, values, reported)
        true = tuple(sorted((a for a, (t, _) in polarity.items() if t), key=atom_key))
        vals = tuple(sorted(((a, v) for a, (v, _) in values.items()),
                            key=lambda item: atom_key(item[0])))
        return true, vals

    def _initial_truth(self, atom: GroundAtom, lit: _InitLiteral,
                       polarity: dict[GroundAtom, tuple[bool, Pos]],
                       reported: set[tuple[Pos, Pos]]) -> None:
        truth = lit.kind == "true"
        previous = polarity.get(atom)
        if previous is None:
            polarity[atom] = (truth, lit.pos)
        elif previous[0] != truth and (lit.pos, previous[1]) not in reported:
            reported.add((lit.pos, previous[1]))
            mine = atom_text(atom) if truth else f"~{atom_text(atom)}"
            theirs = f"~{atom_text(atom)}" if truth else atom_text(atom)
            self.errors.add(f"contradictory initial literals: {mine} here and "
                            f"{theirs} at {previous[1]}", lit.pos)

    def _initial_value(self, atom: GroundAtom, lit: _InitLiteral, env: dict[str, Value],
                       values: dict[GroundAtom, tuple[Value, Pos]],
                       reported: set[tuple[Pos, Pos]]) -> None:
        assert lit.value is not None
        sym = self.tables.symbols[lit.app.name]
        value = ground_value(lit.value, env)
        if value is None:
            return
        if sym.value is not None and value not in sym.value:
            self.errors.add(f"the initial value {value} of {atom_text(atom)} is not "
                            f"in {sym.value_sort}", lit.pos)
            return
        previous_value = values.get(atom)
        if previous_value is None:
            values[atom] = (value, lit.pos)
        elif previous_value[0] != value and (lit.pos, previous_value[1]) not in reported:
            reported.add((lit.pos, previous_value[1]))
            self.errors.add(f"{atom_text(atom)} is given two initial values: "
                            f"{previous_value[0]} (at {previous_value[1]}) and "
                            f"{value}", lit.pos)

    def _missing_values(self, init_values: tuple[tuple[GroundAtom, Value], ...]) -> None:
        given = {atom for atom, _ in init_values}
        for sym in self.tables.symbols.values():
            if sym.kind != K.FUNCTIONAL or sym.shared or sym.name in self.init_broken or any(
                    a is None for a in sym.args):
                continue
            missing: list[GroundAtom] = []
            for combo in itertools.product(*(sorted_values(a or ()) for a in sym.args)):
                atom: GroundAtom = (sym.name, tuple(combo))
                if atom not in given:
                    missing.append(atom)
            if not missing:
                continue
            if not sym.args:
                self.errors.add(f"functional fluent {sym.name} has no initial value; give one "
                                f"(initially {sym.name} = ...)", sym.pos)
                continue
            listed = ", ".join(atom_text(a) for a in missing[:MAX_LISTED])
            if len(missing) > MAX_LISTED:
                listed += f" and {len(missing) - MAX_LISTED} more"
            self.errors.add(f"functional fluent {sym.name} has no initial value for {listed}; "
                            f"give them (initially {atom_text(missing[0])} = ...)", sym.pos)

    # ----------------------------------------------------------------- the theory
    def _theory(self, init_true: tuple[GroundAtom, ...],
                init_values: tuple[tuple[GroundAtom, Value], ...]) -> Theory:
        assert self.tf is not None
        t = self.tables
        # declaration order (deterministic: the same text gives the same order)
        sorts = tuple((info.name, sorted_values(info.values or ()))
                      for info in sorted(t.sorts.values(), key=lambda i: i.index))
        symbols = tuple(
            Signature(sym.name, sym.kind, tuple(sorted_values(a or ()) for a in sym.args),
                      sym.arg_sorts,
                      sorted_values(sym.value) if sym.value is not None else None,
                      sym.value_sort, sym.shared, sym.pos)
            for sym in sorted(t.symbols.values(), key=lambda s: s.index))
        return Theory(
            path=self.tf.path,
            source=self.tf,
            sorts=sorts,
            constants=tuple(sorted(t.constants)),
            symbols=symbols,
            rigid_facts=tuple(sorted(self.rigid_facts, key=atom_key)),
            poss=tuple(self.poss.values()),
            ssas=tuple(self.ssas.values()),
            effects=tuple(self.effects),
            init_true=init_true,
            init_values=init_values,
            constraints=tuple(self.constraints),
            goals=tuple(self.goals),
        )

    def _constraints_in_s0(self, theory: Theory) -> None:
        if not theory.constraints:
            return
        state = evaluate.initial_state(theory)
        for constraint in theory.constraints:
            try:
                ok = evaluate.holds(theory, constraint.formula, state)
            except CheckError as error:  # pragma: no cover - a checked formula evaluates
                self.errors.add(error.message, error.pos or constraint.pos)
                continue
            if not ok:
                self.errors.add("state constraint is false in the initial situation",
                                constraint.pos)
