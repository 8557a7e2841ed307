"""One statement's check: the variables it binds (`Binder`), its terms and formulas
(symbols, situations, sorts of positions), the resolution of variables' domains and its
arithmetic against clingo's integers (`Stmt`).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import is_dataclass, replace
from typing import TYPE_CHECKING

from sitcalc.check.messages import (
    RESERVED,
    Domain,
    K,
    OutOfRange,
    an,
    set_of,
    sort_text,
    sorted_values,
    suggest,
)
from sitcalc.check.tables import Position, SymInfo
from sitcalc.language.ast import (
    NOPOS,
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
    Pos,
    Quant,
    SetLit,
    SortName,
    SymbolKind,
    Term,
    Value,
    Var,
    VarDecl,
    child_fields,
    nodes,
)
from sitcalc.language.parse import INT_MAX, INT_MIN
from sitcalc.language.unparse import show_term as show
from sitcalc.language.variables import term_var_nodes

if TYPE_CHECKING:
    from sitcalc.check.checker import Checker


# --------------------------------------------------------------------------- variables


class _Binder:
    """One variable of a statement (free, or bound by one quantifier)."""

    def __init__(self, ident: int, name: str, pos: Pos, *, quantified: bool,
                 fixed: str | None = None, written: Domain | None = None,
                 written_sort: str | None = None) -> None:
        self.id = ident
        self.name = name
        self.pos = pos
        self.quantified = quantified
        self.fixed = fixed  # "action" | "situation" | None
        self.written = written
        self.written_sort = written_sort
        self.positions: list[Position] = []
        self.links: list[_Binder] = []  # other variables it is compared with
        self.action_pos: Pos | None = None
        self.object_pos: Pos | None = None
        self.int_pos: Pos | None = None
        self.poisoned = False  # an error about its statement already covers it
        self.domain: tuple[Value, ...] | None = None
        self.kind = "object"


# --------------------------------------------------------------------------- one statement

CMP, INT, ARG = "cmp", "int", "arg"  # contexts of terms


class Stmt:
    """Checks the formulas and terms of one statement (scopes, positions, situations)."""

    def __init__(self, ck: Checker, index: int, where: str, *, sit_mode: str = "none",
                 sit_var: str | None = None, free: str = "universal",
                 head: str | None = None, action_vars: bool = False) -> None:
        self.ck = ck
        self.t = ck.tables
        self.errors = ck.errors
        self.index = index
        self.where = where  # "goal", "the precondition axiom of push", ...
        self.sit_mode = sit_mode  # "none" | "initial" | "poss" | "ssa"
        self.sit_var = sit_var
        self.free_policy = free  # "universal" | "error" | "head"
        self.head = head  # what the head variables are arguments of (for messages)
        self.action_vars = action_vars
        self.binders: list[_Binder] = []
        self.free: dict[str, _Binder] = {}
        self.body_free: list[_Binder] = []  # free variables first met in the formula
        self.scopes: list[dict[str, _Binder]] = []
        self.quantified_names: dict[str, int] = {}  # name -> first quantified binder
        self.poison = 0

    def quantify_free(self, formula: Formula, kind: str) -> Formula:
        """Bind the formula's own free object variables (checked) by one `kind` quantifier."""
        decls = tuple(VarDecl(b.name, set_of(b.domain, b.pos), b.pos)
                      for b in self.body_free
                      if not b.poisoned and b.kind == "object" and b.domain is not None)
        if not decls:
            return formula
        return Quant(kind, decls, formula, getattr(formula, "pos", NOPOS))

    # ----------------------------------------------------------------- variables
    def _new(self, name: str, pos: Pos, **kw: object) -> _Binder:
        b = _Binder(len(self.binders), name, pos, **kw)  # type: ignore[arg-type]
        self.binders.append(b)
        return b

    def head_var(self, var: Var, fixed: str | None = None) -> _Binder:
        b = self._new(var.name, var.pos, quantified=False, fixed=fixed)
        self.free[var.name] = b
        return b

    def _find(self, name: str) -> _Binder | None:
        for scope in reversed(self.scopes):
            if name in scope:
                return scope[name]
        return self.free.get(name)

    def use(self, var: Var) -> _Binder:
        b = self._find(var.name)
        if b is None:
            b = self._new(var.name, var.pos, quantified=False)
            self.free[var.name] = b
            if self.free_policy == "error":
                self.errors.add(f"{self.where} has a free variable {var.name}; quantify it "
                                f"(exists {var.name}. ... or forall {var.name}. ...)", var.pos)
                b.poisoned = True
            elif self.free_policy == "head":
                self.errors.add(f"variable {var.name} in {self.where} is not an argument of "
                                f"{self.head}; quantify it (exists {var.name}. ...)", var.pos)
                b.poisoned = True
            else:
                self.body_free.append(b)
        if self.poison:
            b.poisoned = True
        return b

    def node(self, var: Var, b: _Binder) -> Var:
        return Var(var.name, var.pos, None, f"#{b.id}")

    def object_var(self, var: Var, position: Position | None = None,
                   integer: bool = False) -> Var:
        b = self.use(var)
        if b.fixed == "situation":
            self.errors.add(f"{var.name} is the situation of {self.where}; it cannot stand "
                            f"here", var.pos)
            b.poisoned = True
            return var
        if b.object_pos is None:
            b.object_pos = var.pos
        if position is not None:
            if position.domain is None:
                b.poisoned = True
            else:
                b.positions.append(position)
        if integer and b.int_pos is None:
            b.int_pos = var.pos
        return self.node(var, b)

    # ----------------------------------------------------------------- symbols
    def lookup(self, name: str, pos: Pos) -> SymInfo | SymbolKind | None:
        """The symbol `name` denotes (K.CONSTANT for a constant), or None (reported)."""
        sym = self.t.symbols.get(name)
        if sym is not None:
            if sym.index >= self.index:
                self.errors.add(f"{sym.word} {name} is used before it is declared "
                                f"(at {sym.pos})", pos)
                return None
            return sym
        const = self.t.constants.get(name)
        if const is not None:
            if const[0] >= self.index:
                self.errors.add(f"constant {name} is used before the sort that introduces it "
                                f"(at {const[1]})", pos)
                return None
            return K.CONSTANT
        if name in RESERVED:
            self.errors.add(f"{name} cannot stand here", pos)
            return None
        candidates = list(self.t.symbols) + list(self.t.constants)
        self.errors.add(f"unknown symbol {name}{suggest(name, candidates)}", pos)
        return None

    def _peek(self, term: Term) -> SymbolKind | None:
        """The kind of symbol an App names, without reporting anything."""
        if not isinstance(term, App):
            return None
        sym = self.t.symbols.get(term.name)
        if sym is not None:
            return sym.kind
        return K.CONSTANT if term.name in self.t.constants else None

    def poisoned_args(self, args: Iterable[Term]) -> tuple[Term, ...]:
        """Check arguments of an erroneous application without sorting their variables."""
        self.poison += 1
        try:
            return tuple(self.term(a, None, ARG) for a in args)
        finally:
            self.poison -= 1

    def symbol_app(self, app: App, sym: SymInfo) -> App:
        """A fluent, rigid or action application: arity, argument sorts, the situation."""
        args = list(app.args)
        sit: Term | None = None
        if sym.kind in (K.FLUENT, K.FUNCTIONAL) and args:
            last = args[-1]
            if isinstance(last, S0 | Do) or (len(args) == sym.arity + 1
                                              and isinstance(last, Var)):
                sit = args.pop()
        if len(args) != sym.arity:
            self.errors.add(f"{sym.word} {sym.name} {sym.takes()}, but is given "
                            f"{len(args)}", app.pos)
            return App(app.name, self.poisoned_args(args), app.pos, None, sym.kind)
        checked = tuple(
            self.term(arg, Position(sym.args[k], sym.arg_sorts[k],
                                     f"argument {k + 1} of {sym.name}"), ARG)
            for k, arg in enumerate(args))
        csit = self.situation(sit, sym) if sit is not None else None
        return App(app.name, checked, app.pos, csit, sym.kind)

    def situation(self, sit: Term, sym: SymInfo) -> S0 | None:
        """Check a written situation argument; the checked `App.sit` (None or S0)."""
        if isinstance(sit, Var):
            what = f"the situation {sit.name}"
        elif isinstance(sit, S0):
            what = "s0"
        else:
            what = show(sit)
        pos = getattr(sit, "pos", None)
        if self.sit_mode in ("poss", "ssa"):
            if isinstance(sit, Var) and sit.name == self.sit_var:
                return None
            if self.sit_mode == "ssa":
                self.errors.add(f"{self.where} is not uniform in {self.sit_var}: it mentions "
                                f"{what}", pos)
            else:
                self.errors.add(f"{self.where} may only mention the situation "
                                f"{self.sit_var}, not {what}", pos)
            return None
        if self.sit_mode == "initial":
            if isinstance(sit, S0):
                return sit
            self.errors.add(f"only the initial situation s0 can appear in {self.where}, not "
                            f"{what}", pos)
            return None
        self.errors.add(f"a situation term cannot appear in {self.where}: {what} (the "
                        f"situation is implicit; write {sym.name} without it)", pos)
        return None

    # ----------------------------------------------------------------- terms
    def term(self, t: Term, position: Position | None, ctx: str) -> Term:
        """Check a term filling `position` (if sorted) in context `ctx`.

        `ARG`: argument of a symbol or value of a functional fluent (sorted position);
        `CMP`: operand of `=`/`!=` or of `in`; `INT`: operand of `< <= > >= + -`.
        """
        if isinstance(t, Var):
            return self.object_var(t, position, integer=(ctx == INT))
        if isinstance(t, Int):
            if position is not None and position.domain is not None and \
                    t.value not in position.domain:
                self._mismatch(str(t.value), position, t.pos)
            return t
        if isinstance(t, S0 | Do):
            self.errors.add(f"a situation term cannot stand here: {show(t)}", t.pos)
            return t
        if isinstance(t, Arith):
            left = self.term(t.left, None, INT)
            right = self.term(t.right, None, INT)
            if position is not None and position.domain is not None and not any(
                    isinstance(v, int) for v in position.domain):
                self.errors.add(f"sort mismatch: {show(t)} is an integer, but {position.what} "
                                f"is in {position.sort}, which has no integers", t.pos)
            return Arith(t.op, left, right, t.pos)
        if isinstance(t, App):
            return self.app_term(t, position, ctx)
        self.errors.add(f"unexpected term {show(t)}", getattr(t, "pos", None))
        return t

    def _mismatch(self, text: str, position: Position, pos: Pos) -> None:
        self.errors.add(f"sort mismatch: {text} is not in {position.sort}, the sort of "
                        f"{position.what}", pos)

    def app_term(self, t: App, position: Position | None, ctx: str) -> Term:
        res = self.lookup(t.name, t.pos)
        if res is None:
            return App(t.name, self.poisoned_args(t.args), t.pos)
        if res == K.CONSTANT:
            if t.args:
                self.errors.add(f"constant {t.name} takes no arguments", t.pos)
                return App(t.name, self.poisoned_args(t.args), t.pos, None, K.CONSTANT)
            if ctx == INT:
                self.errors.add(f"{t.name} is not an integer; arithmetic and < <= > >= work "
                                f"on integers", t.pos)
            elif position is not None and position.domain is not None and \
                    t.name not in position.domain:
                self._mismatch(t.name, position, t.pos)
            return App(t.name, (), t.pos, None, K.CONSTANT)
        assert isinstance(res, SymInfo)
        sym = res
        if sym.kind == K.FUNCTIONAL:
            checked = self.symbol_app(t, sym)
            if ctx == ARG:
                what = position.what if position is not None else "an argument"
                self.errors.add(f"functional fluent {t.name} cannot be {what}; compare it "
                                f"with a variable instead ({t.name} = X & ...)", t.pos)
            elif ctx == INT and sym.value is not None and any(
                    isinstance(v, str) for v in sym.value):
                self.errors.add(f"the values of {t.name} ({sym.value_sort}) are not all "
                                f"integers; arithmetic and < <= > >= work on integers", t.pos)
            return checked
        if sym.kind in (K.FLUENT, K.RIGID):
            self.errors.add(f"{sym.word} {t.name} is true or false; it cannot be used as a "
                            f"value", t.pos)
            return App(t.name, self.poisoned_args(t.args), t.pos, None, sym.kind)
        # an action where an object is expected
        self.errors.add(f"action {t.name} cannot stand here; an action term can only be "
                        f"compared with an action variable", t.pos)
        return App(t.name, self.poisoned_args(t.args), t.pos, None, sym.kind)

    def action_term(self, t: App) -> App:
        res = self.lookup(t.name, t.pos)
        if res is None:
            return App(t.name, self.poisoned_args(t.args), t.pos)
        if not isinstance(res, SymInfo) or res.kind != K.ACTION:
            word = "constant" if res == K.CONSTANT else res.word  # type: ignore[union-attr]
            self.errors.add(f"{t.name} is {an(word)}, not an action", t.pos)
            return App(t.name, self.poisoned_args(t.args), t.pos)
        return self.symbol_app(t, res)

    # ----------------------------------------------------------------- formulas
    def formula(self, f: Formula) -> Formula:
        if isinstance(f, BoolConst):
            return f
        if isinstance(f, Atom):
            return self.atom(f)
        if isinstance(f, Compare):
            return self.compare(f)
        if isinstance(f, Member):
            return self.member(f)
        if isinstance(f, Not):
            return Not(self.formula(f.body), f.pos)
        if isinstance(f, And):
            return And(tuple(self.formula(p) for p in f.parts), f.pos)
        if isinstance(f, Or):
            return Or(tuple(self.formula(p) for p in f.parts), f.pos)
        if isinstance(f, Implies):
            return Implies(self.formula(f.left), self.formula(f.right), f.pos)
        if isinstance(f, Iff):
            return Iff(self.formula(f.left), self.formula(f.right), f.pos)
        if isinstance(f, Quant):
            return self.quant(f)
        self.errors.add("this is not a formula", getattr(f, "pos", None))
        return f

    def atom(self, f: Atom) -> Formula:
        app = f.term
        res = self.lookup(app.name, app.pos)
        if res is None:
            return Atom(App(app.name, self.poisoned_args(app.args), app.pos), f.pos)
        if res == K.CONSTANT:
            self.errors.add(f"{app.name} is a constant, not a fluent or rigid; it has no "
                            f"truth value", app.pos)
            return f
        assert isinstance(res, SymInfo)
        if res.kind == K.FUNCTIONAL:
            self.errors.add(f"{app.name} is a functional fluent: it has a value, not a truth "
                            f"value; compare it ({app.name} = ...)", app.pos)
            self.poisoned_args(app.args)
            return f
        if res.kind == K.ACTION:
            self.errors.add(f"{app.name} is an action, not a fluent or rigid; it has no truth "
                            f"value", app.pos)
            self.poisoned_args(app.args)
            return f
        return Atom(self.symbol_app(app, res), f.pos)

    def compare(self, f: Compare) -> Formula:
        if f.op not in ("=", "!="):
            return Compare(f.op, self.term(f.left, None, INT), self.term(f.right, None, INT),
                           f.pos)
        lk, rk = self._peek(f.left), self._peek(f.right)
        if K.ACTION in (lk, rk):
            return Compare(f.op, self._action_side(f.left, f.right),
                           self._action_side(f.right, f.left), f.pos)
        if isinstance(f.left, Var) and isinstance(f.right, Var):
            lb, rb = self.use(f.left), self.use(f.right)
            for b, v in ((lb, f.left), (rb, f.right)):
                if b.fixed == "situation":
                    self.errors.add(f"{v.name} is the situation of {self.where}; it cannot "
                                    f"be compared", v.pos)
            lb.links.append(rb)
            rb.links.append(lb)
            return Compare(f.op, self.node(f.left, lb), self.node(f.right, rb), f.pos)
        if K.FUNCTIONAL in (lk, rk):
            left, right = f.left, f.right
            if lk != K.FUNCTIONAL:
                left, right = right, left
            checked_fl = self.term(left, None, CMP)
            sym = self.t.symbols[left.name]  # type: ignore[union-attr]
            if self._peek(right) == K.FUNCTIONAL:
                checked_other = self.term(right, None, CMP)
            else:
                value_pos = Position(sym.value, sym.value_sort or "?", f"the value of "
                                      f"{sym.name}")
                checked_other = self.term(right, value_pos, ARG)
            if lk == K.FUNCTIONAL:
                return Compare(f.op, checked_fl, checked_other, f.pos)
            return Compare(f.op, checked_other, checked_fl, f.pos)
        return Compare(f.op, self.term(f.left, None, CMP), self.term(f.right, None, CMP),
                       f.pos)

    def _action_side(self, side: Term, other: Term) -> Term:
        if isinstance(side, App) and self._peek(side) == K.ACTION:
            return self.action_term(side)
        if isinstance(side, Var):
            b = self.use(side)
            if b.fixed == "situation":
                self.errors.add(f"{side.name} is the situation of {self.where}; it cannot be "
                                f"compared with an action", side.pos)
                return side
            if b.action_pos is None:
                b.action_pos = side.pos
            return self.node(side, b)
        self.errors.add(f"{show(side)} is not an action; it cannot be compared with the action "
                        f"{show(other)}", getattr(side, "pos", None))
        return self.poisoned_args((side,))[0]

    def member(self, f: Member) -> Formula:
        checked = self.term(f.term, None, CMP)
        coll = f.collection
        values: Domain | None
        if isinstance(coll, SortName):
            values = self.ck.sort_eval.values(coll, self.index, introduce=False)
        else:
            values = self.ck.sort_eval.set_values(coll, self.index, introduce=False)
        return Member(checked, set_of(values or (), coll.pos), f.pos)

    def quant(self, f: Quant) -> Formula:
        scope: dict[str, _Binder] = {}
        decls: list[VarDecl] = []
        for d in f.vars:
            if d.name in scope:
                self.errors.add(f"{d.name} is quantified twice here", d.pos)
                scope[d.name].poisoned = True
            elif self._find(d.name) is not None:
                self.errors.add(f"{d.name} is already a variable here; give the quantified "
                                f"variable another name", d.pos)
            written: Domain | None = None
            broken = False
            if d.sort is not None:
                written = self.ck.sort_eval.values(d.sort, self.index, introduce=False)
                broken = written is None
                if written is not None and not written:
                    self.errors.add(f"the sort of {d.name} has no values", d.pos)
                    broken = True
            b = self._new(d.name, d.pos, quantified=True, written=written,
                          written_sort=sort_text(d.sort) if d.sort is not None else None)
            b.poisoned = broken or self.poison > 0
            scope[d.name] = b
            self.quantified_names.setdefault(d.name, b.id)
            decls.append(VarDecl(d.name, SortName(f"#{b.id}", d.pos), d.pos))
        self.scopes.append(scope)
        try:
            body = self.formula(f.body)
        finally:
            self.scopes.pop()
        return Quant(f.kind, tuple(decls), body, f.pos)

    # ----------------------------------------------------------------- resolution
    def resolve(self) -> None:
        """Give every variable its kind and domain (reporting what cannot be inferred)."""
        parent = list(range(len(self.binders)))

        def root(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for b in self.binders:
            for other in b.links:
                parent[root(b.id)] = root(other.id)
        action_roots = {root(b.id) for b in self.binders
                        if b.fixed == "action" or b.action_pos is not None}
        for name, first in self.quantified_names.items():
            free = self.free.get(name)
            # a free use before the quantifier was reported by `quant`
            if free is not None and free.id > first and not free.poisoned:
                self.errors.add(f"{name} is used both free and quantified in this statement; "
                                f"rename one of them", free.pos)
        for b in self.binders:
            if b.fixed == "situation":
                b.kind = "situation"
                continue
            if root(b.id) in action_roots:
                self._resolve_action(b)
            else:
                self._resolve_object(b)

    def _resolve_action(self, b: _Binder) -> None:
        b.kind = "action"
        if b.poisoned:
            return
        if not self.action_vars:
            self.errors.add(f"{b.name} stands for an action here; action variables can only "
                            f"appear in successor state axioms", b.action_pos or b.pos)
            return
        if b.object_pos is not None or b.positions:
            where = f" (at {b.action_pos})" if b.action_pos is not None else ""
            self.errors.add(f"{b.name} is used as an action{where} and as an object",
                            b.object_pos or b.pos)
        elif b.written is not None:
            self.errors.add(f"{b.name} stands for an action; it cannot have the sort "
                            f"{b.written_sort}", b.pos)

    def _resolve_object(self, b: _Binder) -> None:
        if b.poisoned:
            return
        sources: list[tuple[Domain, str]] = []
        if b.written is not None:
            sources.append((b.written, f"{b.written_sort} (its quantifier)"))
        for p in b.positions:
            if p.domain is not None:
                sources.append((p.domain, f"{p.sort} ({p.what})"))
        if not sources:
            self.errors.add(f"cannot infer the sort of {b.name}: it is not an argument of a "
                            f"fluent, rigid or action, nor the value of a functional fluent; "
                            f"give it a sort (exists {b.name}: sortname. ...)", b.pos)
            return
        domain = frozenset.intersection(*(d for d, _ in sources))
        if not domain:
            seen: list[str] = []
            for _, text in sources:
                if text not in seen:
                    seen.append(text)
            self.errors.add(f"{b.name} has no possible value: {' and '.join(seen)} have no "
                            f"value in common", b.pos)
            return
        if b.int_pos is not None and any(isinstance(v, str) for v in domain):
            others = ", ".join(str(v) for v in sorted_values(domain) if isinstance(v, str))
            self.errors.add(f"{b.name} is used as an integer but can be {others}, which are "
                            f"not integers", b.int_pos)
            return
        b.domain = sorted_values(domain)

    def finish(self, node: object) -> object:
        """The statement's checked node: the placeholders of the first pass replaced by the
        resolved variables, and its arithmetic checked against clingo's integers."""
        done = self._resolved(node)
        self.integer_bounds(done)
        return done

    def integer_bounds(self, node: object) -> None:
        """Report arithmetic whose value may leave clingo's 32-bit integers (which wrap
        silently: 2147483647 + 1 would be -2147483648): from the values its operands range
        over (variables' domains, functional fluents' value sorts). The first such term of
        the statement is reported, innermost first."""
        try:
            for item in nodes(node):
                if isinstance(item, Arith):
                    self._bounds(item)
        except OutOfRange:
            pass

    def _bounds(self, term: Term) -> tuple[int, int] | None:
        """The least and greatest integer `term` may be; None when unknown (an error reported
        elsewhere). A term out of range is reported and raises `OutOfRange`."""
        if isinstance(term, Int):
            return term.value, term.value
        if isinstance(term, Var):
            ints = [v for v in term.domain or () if isinstance(v, int)]
            return (min(ints), max(ints)) if ints else None
        if isinstance(term, App):
            sym = self.t.symbols.get(term.name)
            ints = [v for v in (sym.value or ()) if isinstance(v, int)] if sym else []
            return (min(ints), max(ints)) if ints else None
        if isinstance(term, Arith):
            left = self._bounds(term.left)
            right = self._bounds(term.right) if left is not None else None
            if left is None or right is None:
                return None
            if term.op == "+":
                low, high = left[0] + right[0], left[1] + right[1]
            else:
                low, high = left[0] - right[1], left[1] - right[0]
            if low < INT_MIN or high > INT_MAX:
                self.errors.add(
                    f"{show(term)} may be any integer in {low}..{high}, which leaves the "
                    f"integers the solver (clingo) represents, {INT_MIN}..{INT_MAX} (it would "
                    "wrap around); give its operands smaller sorts", term.pos)
                raise OutOfRange
            return low, high
        return None

    def _resolved(self, node: object) -> object:
        """Replace the placeholders of the first pass by the resolved variables."""
        if isinstance(node, Var):
            if node.kind.startswith("#"):
                b = self.binders[int(node.kind[1:])]
                return Var(node.name, node.pos, b.domain, b.kind)
            return node
        if isinstance(node, VarDecl):
            if isinstance(node.sort, SortName) and node.sort.name.startswith("#"):
                b = self.binders[int(node.sort.name[1:])]
                sort = set_of(b.domain, node.pos) if b.domain is not None else None
                return VarDecl(node.name, sort, node.pos)
            return node
        if isinstance(node, tuple):
            return tuple(self._resolved(x) for x in node)
        if isinstance(node, Pos | SetLit | Int | BoolConst | S0) or not is_dataclass(node):
            return node  # (checked sets hold values only, never variables)
        changes = {}
        cls: type = type(node)
        for name in child_fields(cls):
            value = getattr(node, name)
            if isinstance(value, str | Pos | SymbolKind | int | bool) or value is None:
                continue
            new = self._resolved(value)
            if new is not value:
                changes[name] = new
        return replace(node, **changes) if changes else node  # type: ignore[type-var]


# --------------------------------------------------------------------------- small helpers


def object_vars(term: Term | None) -> Iterator[Var]:
    """The object variables of a term, every occurrence."""
    return (v for v in term_var_nodes(term) if v.kind == "object")


def distinct_vars(variables: Iterable[Var]) -> list[Var]:
    seen: dict[str, Var] = {}
    for v in variables:
        seen.setdefault(v.name, v)
    return list(seen.values())


def ground_value(term: Term, env: dict[str, Value]) -> Value | None:
    if isinstance(term, Var):
        return env.get(term.name)
    if isinstance(term, Int):
        return term.value
    if isinstance(term, App) and term.kind == K.CONSTANT:
        return term.name
    if isinstance(term, Arith):
        left, right = ground_value(term.left, env), ground_value(term.right, env)
        if not isinstance(left, int) or not isinstance(right, int):
            return None
        return left + right if term.op == "+" else left - right
    return None


def all_vars(node: object) -> Iterator[Var]:
    if isinstance(node, Var):
        yield node
    elif isinstance(node, App):
        for a in node.args:
            yield from all_vars(a)
    elif isinstance(node, Arith):
        yield from all_vars(node.left)
        yield from all_vars(node.right)
