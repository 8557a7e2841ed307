"""The checker: a parsed `TheoryFile` in, a checked `Theory` out (or every error found).

Public API (others call exactly these):

* `check(tf) -> Theory`, raising `CheckErrors` with every `CheckError` found;
* `check_formula(theory, formula, where="goal") -> Formula`: a goal or query formula;
* `check_action(theory, term) -> App`: a ground action term (from a query);
* `extend(theory, statements) -> Theory`: recheck the theory with statements appended.

The checked AST (see `ast.py`) differs from the parser's in these ways:

* every `App` has its `kind`; the situation argument of a fluent is moved out of `args`. In
  a `Theory` `App.sit` is always `None`: in precondition and successor state axioms the
  situation is the axiom's `S` (written or suppressed, the same), elsewhere no situation
  may be written, and initial statements (`s0`) become `Theory.init_true`/`init_values`;
* every `Var` has `kind` (`"object"`, `"action"`, `"situation"`) and, for objects, `domain`:
  the sorted tuple (integers ascending, then constants) of the values it ranges over, the
  intersection of the sorts of every position it fills and of its written sort. Action
  variables (`domain=None`) occur only in successor state axioms; situation variables only
  as `PossAxiom.sit` and `SSAxiom.sit`;
* every `VarDecl` of a `Quant` has as `sort` a `SetLit` of its variable's domain, whatever
  was written (`None` for a quantified action variable), and every `Member` collection is a
  `SetLit` of sorted values (a sort name is expanded). Their items carry no position.

Decisions where the language contract is silent:

* Names: constants, fluents, rigids and actions share one namespace (a constant may not be
  named like a symbol); sort names are a namespace of their own. `s0`, `do`, `poss` are
  reserved. Every use must come after its declaration (after includes are spliced in).
* Sorts of variables come only from argument positions, functional fluent values (also
  `f(..) = Y` and `Y = f(..)`) and written sorts: `X = c`, `X = Y` and `X in {..}` do not
  sort a variable. A variable in arithmetic or in `< <= > >=` must have integer values only.
  A functional fluent may be compared, used in arithmetic or be an effect's value, but not
  be an argument of another symbol.
* Free variables (the contract: universally quantified over the statement): in effect
  axioms, `initially`, `always`, facts with `s0`, goals and query formulas they are read
  universally (a goal `on(X, table)` asks for every X). In a precondition or successor state
  axiom, a variable of the body that is not an argument of the head is read existentially,
  `poss(a(X), S) <-> p(X, Y)` as `poss(a(X), S) <-> exists Y. p(X, Y)`: that is the universal
  closure of the "if" half of the axiom, as in Prolog and Golog, and the only reading under
  which the "iff" makes sense. The checked axiom carries that `exists` explicitly. A name may
  not be both free and quantified in one statement, nor be quantified again inside its own
  scope.
* Axiom heads: `poss(a(X1, ..), S)` and `f(X1, .., do(A, S)) (= Y)` take distinct variables.
  Effects may cause shared fluents; rigids never change and cannot be effects.
* Initial situation: `initially` takes a conjunction (optionally under `forall`) of
  relational literals and `f(..) = v` with `v` a constant, integer, variable or integer
  arithmetic; a fact is a ground rigid atom or such a literal with explicit `s0`. Rigid facts
  are positive (closed world). A shared fluent must be relational and needs no value.
* Orders in `Theory`: sorts and symbols in declaration order, ground atoms and values sorted,
  axioms in statement order, so the same text always gives the same theory.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, is_dataclass, replace

from .ast import (
    NOPOS,
    S0,
    ActionDecl,
    Always,
    And,
    App,
    Arith,
    Atom,
    BoolConst,
    Compare,
    Do,
    Effect,
    EffectAxiom,
    Fact,
    FluentDecl,
    Formula,
    Goal,
    Iff,
    Implies,
    Include,
    Initially,
    Int,
    Member,
    Not,
    Or,
    Pos,
    PossAxiom,
    Quant,
    RangeLit,
    RigidDecl,
    SetLit,
    SortDecl,
    SortName,
    SortRef,
    SSAxiom,
    Statement,
    SymbolKind,
    Term,
    TheoryFile,
    UnionSort,
    Value,
    Var,
    VarDecl,
    child_fields,
    nodes,
)
from .errors import CheckError, CheckErrors
from .frozen import frozen
from .parse import INT_MAX, INT_MIN, MAX_RANGE
from .theory import GroundAtom, Signature, Theory
from .unparse import show_term as show

__all__ = ["check", "check_action", "check_formula", "extend"]

K = SymbolKind
RESERVED = frozenset({"s0", "do", "poss"})
# Names the contract allows but the compiled program cannot carry: `not` is a keyword of
# clingo's input language even as a term (`p(not)` is a syntax error there).
ASP_RESERVED = frozenset({"not"})


def _asp_reserved(name: str) -> str:
    return (f"'{name}' cannot be used as a name: it is a keyword of clingo, the ASP solver "
            f"theories are compiled for; rename it (for instance {name}_)")
_EVERYTHING = 1 << 62  # statement index from which every declaration is visible
_MAX_LISTED = 8  # ground atoms named in one message

_WORD = {
    K.FLUENT: "fluent",
    K.FUNCTIONAL: "functional fluent",
    K.RIGID: "rigid",
    K.ACTION: "action",
    K.CONSTANT: "constant",
}

Domain = frozenset[Value]


# --------------------------------------------------------------------------- helpers


def _value_key(value: Value) -> tuple[int, int, str]:
    if isinstance(value, int):
        return (0, value, "")
    return (1, 0, value)


def _sorted(values: Iterable[Value]) -> tuple[Value, ...]:
    return _sorted_set(values if isinstance(values, frozenset) else frozenset(values))


@functools.lru_cache(maxsize=4096)
def _sorted_set(values: frozenset[Value]) -> tuple[Value, ...]:
    # the same domains recur in every statement of a theory: sort each one once
    return tuple(sorted(values, key=_value_key))


def _atom_key(atom: GroundAtom) -> tuple[str, tuple[tuple[int, int, str], ...]]:
    return (atom[0], tuple(_value_key(v) for v in atom[1]))


def _atom_text(atom: GroundAtom) -> str:
    name, args = atom
    return f"{name}({', '.join(str(a) for a in args)})" if args else name


def _a(word: str) -> str:
    """`word` with its indefinite article: "an action", "a fluent"."""
    return f"an {word}" if word[:1] in "aeiou" else f"a {word}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def sort_text(ref: SortRef) -> str:
    """How a sort was written: `button`, `{a, b}`, `0..3`, `button + level`."""
    if isinstance(ref, SortName):
        return ref.name
    if isinstance(ref, RangeLit):
        return f"{ref.lo}..{ref.hi}"
    if isinstance(ref, SetLit):
        return "{" + ", ".join(show(item) for item in ref.items) + "}"
    return " + ".join(sort_text(part) for part in ref.parts)


def _value_text(values: Iterable[Value]) -> str:
    items = _sorted(values)
    if len(items) > _MAX_LISTED:
        return "{" + ", ".join(str(v) for v in items[:_MAX_LISTED]) + ", ...}"
    return "{" + ", ".join(str(v) for v in items) + "}"


def _suggest(name: str, candidates: Iterable[str]) -> str:
    import difflib  # only an error needs it

    close = difflib.get_close_matches(name, sorted(set(candidates)), n=1, cutoff=0.6)
    return f"; did you mean {close[0]}?" if close else ""


def _set_of(values: Iterable[Value], pos: Pos) -> SetLit:
    """A checked `SetLit` of sorted values; its items carry no position of their own."""
    return SetLit(_set_items(_sorted(values)), pos)


@functools.lru_cache(maxsize=4096)
def _set_items(values: tuple[Value, ...]) -> tuple[Term, ...]:
    return tuple(Int(v) if isinstance(v, int) else App(v, (), NOPOS, None, K.CONSTANT)
                 for v in values)


def _source_lines(text: str) -> list[str]:
    """The lines of a source as the parser counts them: split at '\n' only (not at the form
    feeds, vertical tabs or Unicode separators `str.splitlines` also splits at, which may
    stand in comments), a CRLF's '\r' dropped."""
    return [line.removesuffix("\r") for line in text.split("\n")]


class _Errors:
    """Collects located errors (each once) with the offending line from the sources."""

    def __init__(self, sources: Iterable[tuple[str, str]], extra_text: str | None = None):
        self.items: list[CheckError] = []
        self._seen: set[tuple[str, Pos | None]] = set()
        self._lines = {path: _source_lines(text) for path, text in sources}
        self._extra = _source_lines(extra_text) if extra_text is not None else None

    def add(self, message: str, pos: Pos | None) -> None:
        key = (message, pos)
        if key in self._seen:
            return
        self._seen.add(key)
        self.items.append(CheckError(message, pos, self._line(pos)))

    def _line(self, pos: Pos | None) -> str | None:
        if pos is None or pos.line < 1:
            return None
        lines = self._lines.get(pos.file, self._extra)
        if lines is None or pos.line > len(lines):
            return None
        return lines[pos.line - 1].expandtabs(1)

    def __len__(self) -> int:
        return len(self.items)

    def raise_if_any(self) -> None:
        if self.items:
            raise CheckErrors(tuple(self.items))


class _OutOfRange(Exception):
    """An arithmetic term may leave clingo's integers (reported; its statement's check of
    the bounds stops)."""


# --------------------------------------------------------------------------- tables


@dataclass
class _SortInfo:
    """A sort while the checker resolves it: its declaration and, once known, its values."""

    name: str
    decl: SortDecl | None
    index: int
    pos: Pos
    values: Domain | None = None  # None: not (yet) known or broken (already reported)


@dataclass
class _SymInfo:
    """A declared fluent, rigid or action: its argument and value domains."""

    name: str
    kind: SymbolKind
    args: tuple[Domain | None, ...]
    arg_sorts: tuple[str, ...]
    value: Domain | None
    value_sort: str | None
    shared: bool
    pos: Pos
    index: int

    @property
    def arity(self) -> int:
        return len(self.args)

    @property
    def word(self) -> str:
        return _WORD[self.kind]

    def takes(self) -> str:
        if not self.args:
            return "takes no arguments"
        return f"takes {_plural(self.arity, 'argument')} ({', '.join(self.arg_sorts)})"


@frozen
class _Position:
    """A sorted place a term fills: an argument of a symbol or a functional fluent's value."""

    domain: Domain | None  # None: the symbol is broken (already reported)
    sort: str
    what: str


@dataclass
class _Tables:
    """The sorts, symbols and constants a theory declares (also rebuilt from a checked one)."""

    sorts: dict[str, _SortInfo]
    symbols: dict[str, _SymInfo]
    constants: dict[str, tuple[int, Pos]]  # first statement that introduces it

    @staticmethod
    def of_theory(theory: Theory) -> _Tables:
        sorts = {name: _SortInfo(name, None, -1, Pos("<theory>", 0, 0), frozenset(values))
                 for name, values in theory.sorts}
        symbols = {}
        for sig in theory.symbols:
            symbols[sig.name] = _SymInfo(
                sig.name, sig.kind, tuple(frozenset(a) for a in sig.args), sig.arg_sorts,
                frozenset(sig.value) if sig.value is not None else None, sig.value_sort,
                sig.shared, sig.pos or Pos("<theory>", 0, 0), -1)
        constants = {c: (-1, Pos("<theory>", 0, 0)) for c in theory.constants}
        return _Tables(sorts, symbols, constants)


# --------------------------------------------------------------------------- sorts


class _SortEval:
    """Evaluates written sorts against the tables, reporting problems."""

    def __init__(self, tables: _Tables, errors: _Errors):
        self.t = tables
        self.errors = errors

    def values(self, ref: SortRef, index: int, *, introduce: bool,
               defining: str | None = None) -> Domain | None:
        """The values of `ref` as seen from statement `index`; None if broken (reported).

        `introduce`: inline sets of a declaration introduce their constants; elsewhere
        (quantifiers, membership) they must name known constants.
        """
        if isinstance(ref, SortName):
            return self._named(ref, index, defining)
        if isinstance(ref, RangeLit):
            if ref.hi - ref.lo + 1 > MAX_RANGE:
                self.errors.add(f"the range {ref.lo}..{ref.hi} has {ref.hi - ref.lo + 1:,} "
                                f"values; at most {MAX_RANGE:,} are supported (every value "
                                "is grounded)", ref.pos)
                return None
            return frozenset(range(ref.lo, ref.hi + 1))
        if isinstance(ref, SetLit):
            return self.set_values(ref, index, introduce=introduce)
        if isinstance(ref, UnionSort):
            result: set[Value] = set()
            broken = False
            for part in ref.parts:
                vals = self.values(part, index, introduce=introduce, defining=defining)
                if vals is None:
                    broken = True
                else:
                    result |= vals
            return None if broken else frozenset(result)
        self.errors.add("this is not a sort", getattr(ref, "pos", None))  # pragma: no cover
        return None

    def _named(self, ref: SortName, index: int, defining: str | None) -> Domain | None:
        info = self.t.sorts.get(ref.name)
        if info is None:
            self.errors.add(f"unknown sort {ref.name}{_suggest(ref.name, self.t.sorts)}",
                            ref.pos)
            return None
        if info.index < index:
            return info.values
        if ref.name == defining:
            self.errors.add(f"sort {ref.name} is defined in terms of itself", ref.pos)
        elif defining is not None and info.decl is not None and self._reaches(
                info.decl, defining, set()):
            self.errors.add(f"sorts {defining} and {ref.name} are defined in terms of each "
                            f"other (a cycle of unions)", ref.pos)
        else:
            self.errors.add(f"sort {ref.name} is used before it is declared (at {info.pos})",
                            ref.pos)
        return None

    def _reaches(self, decl: SortDecl, target: str, seen: set[str]) -> bool:
        for name in _sort_names(decl.expr):
            if name == target:
                return True
            info = self.t.sorts.get(name)
            if name not in seen and info is not None and info.decl is not None:
                seen.add(name)
                if self._reaches(info.decl, target, seen):
                    return True
        return False

    def set_values(self, ref: SetLit, index: int, *, introduce: bool) -> Domain | None:
        result: set[Value] = set()
        broken = False
        for item in ref.items:
            if isinstance(item, Int):
                result.add(item.value)
            elif isinstance(item, App) and not item.args:
                if introduce:
                    if item.name in RESERVED:
                        self.errors.add(f"{item.name} is reserved and cannot be a constant",
                                        item.pos)
                        broken = True
                        continue
                    if item.name in ASP_RESERVED:  # reported, then used as written
                        self.errors.add(_asp_reserved(item.name), item.pos)
                    self.t.constants.setdefault(item.name, (index, item.pos))
                    result.add(item.name)
                elif self._known_constant(item, index):
                    result.add(item.name)
                else:
                    broken = True
            elif isinstance(item, Var):
                self.errors.add(f"a set lists constants and integers; {item.name} is a "
                                f"variable", item.pos)
                broken = True
            else:
                self.errors.add(f"a set lists constants and integers; {show(item)} is "
                                f"neither", getattr(item, "pos", ref.pos))
                broken = True
        return None if broken else frozenset(result)

    def _known_constant(self, item: App, index: int) -> bool:
        known = self.t.constants.get(item.name)
        if known is not None:
            if known[0] < index:
                return True
            self.errors.add(f"constant {item.name} is used before the sort that introduces "
                            f"it (at {known[1]})", item.pos)
            return False
        sym = self.t.symbols.get(item.name)
        if sym is not None:
            self.errors.add(f"{item.name} is {_a(sym.word)}, not a constant", item.pos)
            return False
        self.errors.add(f"unknown constant {item.name}{_suggest(item.name, self.t.constants)}",
                        item.pos)
        return False


def _sort_names(ref: SortRef) -> Iterator[str]:
    if isinstance(ref, SortName):
        yield ref.name
    elif isinstance(ref, UnionSort):
        for part in ref.parts:
            yield from _sort_names(part)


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
        self.positions: list[_Position] = []
        self.links: list[_Binder] = []  # other variables it is compared with
        self.action_pos: Pos | None = None
        self.object_pos: Pos | None = None
        self.int_pos: Pos | None = None
        self.poisoned = False  # an error about its statement already covers it
        self.domain: tuple[Value, ...] | None = None
        self.kind = "object"


# --------------------------------------------------------------------------- one statement

_CMP, _INT, _ARG = "cmp", "int", "arg"  # contexts of terms


class _Stmt:
    """Checks the formulas and terms of one statement (scopes, positions, situations)."""

    def __init__(self, ck: _Checker, index: int, where: str, *, sit_mode: str = "none",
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
        decls = tuple(VarDecl(b.name, _set_of(b.domain, b.pos), b.pos)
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

    def object_var(self, var: Var, position: _Position | None = None,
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
    def lookup(self, name: str, pos: Pos) -> _SymInfo | SymbolKind | None:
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
        self.errors.add(f"unknown symbol {name}{_suggest(name, candidates)}", pos)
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
            return tuple(self.term(a, None, _ARG) for a in args)
        finally:
            self.poison -= 1

    def symbol_app(self, app: App, sym: _SymInfo) -> App:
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
            self.term(arg, _Position(sym.args[k], sym.arg_sorts[k],
                                     f"argument {k + 1} of {sym.name}"), _ARG)
            for k, arg in enumerate(args))
        csit = self.situation(sit, sym) if sit is not None else None
        return App(app.name, checked, app.pos, csit, sym.kind)

    def situation(self, sit: Term, sym: _SymInfo) -> S0 | None:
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
    def term(self, t: Term, position: _Position | None, ctx: str) -> Term:
        """Check a term filling `position` (if sorted) in context `ctx`.

        `_ARG`: argument of a symbol or value of a functional fluent (sorted position);
        `_CMP`: operand of `=`/`!=` or of `in`; `_INT`: operand of `< <= > >= + -`.
        """
        if isinstance(t, Var):
            return self.object_var(t, position, integer=(ctx == _INT))
        if isinstance(t, Int):
            if position is not None and position.domain is not None and \
                    t.value not in position.domain:
                self._mismatch(str(t.value), position, t.pos)
            return t
        if isinstance(t, S0 | Do):
            self.errors.add(f"a situation term cannot stand here: {show(t)}", t.pos)
            return t
        if isinstance(t, Arith):
            left = self.term(t.left, None, _INT)
            right = self.term(t.right, None, _INT)
            if position is not None and position.domain is not None and not any(
                    isinstance(v, int) for v in position.domain):
                self.errors.add(f"sort mismatch: {show(t)} is an integer, but {position.what} "
                                f"is in {position.sort}, which has no integers", t.pos)
            return Arith(t.op, left, right, t.pos)
        if isinstance(t, App):
            return self.app_term(t, position, ctx)
        self.errors.add(f"unexpected term {show(t)}", getattr(t, "pos", None))
        return t

    def _mismatch(self, text: str, position: _Position, pos: Pos) -> None:
        self.errors.add(f"sort mismatch: {text} is not in {position.sort}, the sort of "
                        f"{position.what}", pos)

    def app_term(self, t: App, position: _Position | None, ctx: str) -> Term:
        res = self.lookup(t.name, t.pos)
        if res is None:
            return App(t.name, self.poisoned_args(t.args), t.pos)
        if res == K.CONSTANT:
            if t.args:
                self.errors.add(f"constant {t.name} takes no arguments", t.pos)
                return App(t.name, self.poisoned_args(t.args), t.pos, None, K.CONSTANT)
            if ctx == _INT:
                self.errors.add(f"{t.name} is not an integer; arithmetic and < <= > >= work "
                                f"on integers", t.pos)
            elif position is not None and position.domain is not None and \
                    t.name not in position.domain:
                self._mismatch(t.name, position, t.pos)
            return App(t.name, (), t.pos, None, K.CONSTANT)
        assert isinstance(res, _SymInfo)
        sym = res
        if sym.kind == K.FUNCTIONAL:
            checked = self.symbol_app(t, sym)
            if ctx == _ARG:
                what = position.what if position is not None else "an argument"
                self.errors.add(f"functional fluent {t.name} cannot be {what}; compare it "
                                f"with a variable instead ({t.name} = X & ...)", t.pos)
            elif ctx == _INT and sym.value is not None and any(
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
        if not isinstance(res, _SymInfo) or res.kind != K.ACTION:
            word = "constant" if res == K.CONSTANT else res.word  # type: ignore[union-attr]
            self.errors.add(f"{t.name} is {_a(word)}, not an action", t.pos)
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
        assert isinstance(res, _SymInfo)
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
            return Compare(f.op, self.term(f.left, None, _INT), self.term(f.right, None, _INT),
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
            checked_fl = self.term(left, None, _CMP)
            sym = self.t.symbols[left.name]  # type: ignore[union-attr]
            if self._peek(right) == K.FUNCTIONAL:
                checked_other = self.term(right, None, _CMP)
            else:
                value_pos = _Position(sym.value, sym.value_sort or "?", f"the value of "
                                      f"{sym.name}")
                checked_other = self.term(right, value_pos, _ARG)
            if lk == K.FUNCTIONAL:
                return Compare(f.op, checked_fl, checked_other, f.pos)
            return Compare(f.op, checked_other, checked_fl, f.pos)
        return Compare(f.op, self.term(f.left, None, _CMP), self.term(f.right, None, _CMP),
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
        checked = self.term(f.term, None, _CMP)
        coll = f.collection
        values: Domain | None
        if isinstance(coll, SortName):
            values = self.ck.sort_eval.values(coll, self.index, introduce=False)
        else:
            values = self.ck.sort_eval.set_values(coll, self.index, introduce=False)
        return Member(checked, _set_of(values or (), coll.pos), f.pos)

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
            others = ", ".join(str(v) for v in _sorted(domain) if isinstance(v, str))
            self.errors.add(f"{b.name} is used as an integer but can be {others}, which are "
                            f"not integers", b.int_pos)
            return
        b.domain = _sorted(domain)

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
        except _OutOfRange:
            pass

    def _bounds(self, term: Term) -> tuple[int, int] | None:
        """The least and greatest integer `term` may be; None when unknown (an error reported
        elsewhere). A term out of range is reported and raises `_OutOfRange`."""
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
                raise _OutOfRange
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
                sort = _set_of(b.domain, node.pos) if b.domain is not None else None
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


# --------------------------------------------------------------------------- the checker


@dataclass
class _InitLiteral:
    """One literal of the initial situation: true, false or a functional value."""

    kind: str  # "true" | "false" | "value"
    app: App
    value: Term | None
    pos: Pos


class _Checker:
    def __init__(self, tf: TheoryFile | None, tables: _Tables | None = None,
                 extra_text: str | None = None) -> None:
        self.tf = tf
        self.errors = _Errors(tf.sources if tf is not None else (), extra_text)
        self.tables = tables or _Tables({}, {}, {})
        self.sort_eval = _SortEval(self.tables, self.errors)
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
                    self.errors.add(_asp_reserved(st.name), st.pos)
                if st.name in t.sorts:
                    self.errors.add(f"sort {st.name} is already declared at "
                                    f"{t.sorts[st.name].pos}", st.pos)
                else:
                    t.sorts[st.name] = _SortInfo(st.name, st, index, st.pos)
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
            self.errors.add(_asp_reserved(st.name), st.pos)
            return
        previous = t.symbols.get(st.name)
        if previous is not None:
            self.errors.add(f"{st.name} is already declared at {previous.pos} (as "
                            f"{_a(previous.word)})", st.pos)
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
        t.symbols[st.name] = _SymInfo(st.name, kind, tuple(args),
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
            sc = _Stmt(self, index, "a state constraint")
            formula = self._closed(sc, st.formula)
            self.constraints.append(Always(formula, st.pos))
        elif isinstance(st, Goal):
            sc = _Stmt(self, index, "goal")
            formula = sc.quantify_free(self._closed(sc, st.formula), "forall")
            self.goals.append(Goal(formula, st.pos))
        # declarations were handled by _declare; includes are resolved by the parser
        elif not isinstance(st, SortDecl | FluentDecl | RigidDecl | ActionDecl | Include):
            self.errors.add("unexpected statement", getattr(st, "pos", None))

    def _closed(self, sc: _Stmt, formula: Formula) -> Formula:
        checked = sc.formula(formula)
        sc.resolve()
        return sc.finish(checked)  # type: ignore[return-value]

    def _head_args(self, sc: _Stmt, app: App, sym: _SymInfo, taken: set[str], what: str,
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
                b.positions.append(_Position(sym.args[k], sym.arg_sorts[k],
                                             f"argument {k + 1} of {sym.name}"))
            out.append(sc.node(arg, b))
        return tuple(out) if ok else None

    def _poss(self, index: int, st: PossAxiom) -> None:
        app = st.action
        sym = self.tables.symbols.get(app.name)
        if sym is None or sym.kind != K.ACTION or sym.index >= index:
            sc = _Stmt(self, index, "a precondition axiom")
            res = sc.lookup(app.name, app.pos)
            if isinstance(res, _SymInfo) or res == K.CONSTANT:
                word = "constant" if res == K.CONSTANT else res.word  # type: ignore[union-attr]
                self.errors.add(f"poss takes an action, and {app.name} is {_a(word)}", app.pos)
            return
        where = f"the precondition axiom of {app.name}"
        sit_name = st.sit.name if isinstance(st.sit, Var) else "S"
        if not isinstance(st.sit, Var):
            self.errors.add(f"the situation of a precondition axiom must be a variable "
                            f"(poss({app.name}, S))", getattr(st.sit, "pos", st.pos))
        sc = _Stmt(self, index, where, sit_mode="poss", sit_var=sit_name, free="exists",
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
        sc0 = _Stmt(self, index, "a successor state axiom")
        res = sc0.lookup(head.name, head.pos)
        if res is None:
            return
        if not isinstance(res, _SymInfo) or res.kind not in (K.FLUENT, K.FUNCTIONAL):
            word = "constant" if res == K.CONSTANT else res.word  # type: ignore[union-attr]
            extra = " (it never changes)" if word == "rigid" else ""
            self.errors.add(f"{head.name} is {_a(word)}{extra}; only fluents have successor "
                            f"state axioms", head.pos)
            return
        sym = res
        a_name, s_name = st.action_var.name, st.sit.name
        where = f"the successor state axiom for {sym.name}"
        sc = _Stmt(self, index, where, sit_mode="ssa", sit_var=s_name, free="exists",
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
                    b.positions.append(_Position(sym.value, sym.value_sort or "?",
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
        sc = _Stmt(self, index, "an effect axiom")
        action = sc.action_term(st.action)
        effects: list[Effect] = []
        for eff in st.effects:
            effects.append(self._one_effect(sc, eff))
        condition = sc.formula(st.condition) if st.condition is not None else None
        sc.resolve()
        checked = EffectAxiom(action, tuple(effects), condition, st.pos)  # type: ignore[arg-type]
        self.effects.append(sc.finish(checked))  # type: ignore[arg-type]

    def _one_effect(self, sc: _Stmt, eff: Effect) -> Effect:
        app = eff.fluent
        res = sc.lookup(app.name, app.pos)
        if res is None:
            sc.poisoned_args(app.args)
            return eff
        if not isinstance(res, _SymInfo) or res.kind not in (K.FLUENT, K.FUNCTIONAL):
            word = "constant" if res == K.CONSTANT else res.word  # type: ignore[union-attr]
            extra = " (it never changes)" if word == "rigid" else ""
            self.errors.add(f"{app.name} is {_a(word)}{extra}; an action can only cause fluents",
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
                value = sc.term(eff.value, None, _CMP)
            else:
                value = sc.term(eff.value, _Position(sym.value, sym.value_sort or "?",
                                                     f"the value of {sym.name}"), _ARG)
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
        sc = _Stmt(self, index, where, sit_mode="initial")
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
        variables = [v for v in _vars(app)]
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
            variables = _unique_vars([*_vars(lit.app), *(_vars(lit.value) if lit.value else [])])
            if any(v.domain is None for v in variables):
                continue
            names = [v.name for v in variables]
            for combo in itertools.product(*(v.domain or () for v in variables)):
                env = dict(zip(names, combo, strict=True))
                args = tuple(_ground_value(a, env) for a in lit.app.args)
                if any(a is None for a in args):
                    continue
                atom: GroundAtom = (lit.app.name, args)  # type: ignore[assignment]
                outside = [a for a, dom in zip(args, sym.args, strict=True)
                           if dom is not None and a not in dom]
                if outside:
                    self.errors.add(f"{_atom_text(atom)} is outside the sorts of {sym.name}",
                                    lit.pos)
                    continue
                if lit.kind == "rigid":
                    self.rigid_facts.add(atom)
                elif lit.kind in ("true", "false"):
                    self._initial_truth(atom, lit, polarity, reported)
                else:
                    self._initial_value(atom, lit, env, values, reported)
        true = tuple(sorted((a for a, (t, _) in polarity.items() if t), key=_atom_key))
        vals = tuple(sorted(((a, v) for a, (v, _) in values.items()),
                            key=lambda item: _atom_key(item[0])))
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
            mine = _atom_text(atom) if truth else f"~{_atom_text(atom)}"
            theirs = f"~{_atom_text(atom)}" if truth else _atom_text(atom)
            self.errors.add(f"contradictory initial literals: {mine} here and "
                            f"{theirs} at {previous[1]}", lit.pos)

    def _initial_value(self, atom: GroundAtom, lit: _InitLiteral, env: dict[str, Value],
                       values: dict[GroundAtom, tuple[Value, Pos]],
                       reported: set[tuple[Pos, Pos]]) -> None:
        assert lit.value is not None
        sym = self.tables.symbols[lit.app.name]
        value = _ground_value(lit.value, env)
        if value is None:
            return
        if sym.value is not None and value not in sym.value:
            self.errors.add(f"the initial value {value} of {_atom_text(atom)} is not "
                            f"in {sym.value_sort}", lit.pos)
            return
        previous_value = values.get(atom)
        if previous_value is None:
            values[atom] = (value, lit.pos)
        elif previous_value[0] != value and (lit.pos, previous_value[1]) not in reported:
            reported.add((lit.pos, previous_value[1]))
            self.errors.add(f"{_atom_text(atom)} is given two initial values: "
                            f"{previous_value[0]} (at {previous_value[1]}) and "
                            f"{value}", lit.pos)

    def _missing_values(self, init_values: tuple[tuple[GroundAtom, Value], ...]) -> None:
        given = {atom for atom, _ in init_values}
        for sym in self.tables.symbols.values():
            if sym.kind != K.FUNCTIONAL or sym.shared or sym.name in self.init_broken or any(
                    a is None for a in sym.args):
                continue
            missing: list[GroundAtom] = []
            for combo in itertools.product(*(_sorted(a or ()) for a in sym.args)):
                atom: GroundAtom = (sym.name, tuple(combo))
                if atom not in given:
                    missing.append(atom)
            if not missing:
                continue
            if not sym.args:
                self.errors.add(f"functional fluent {sym.name} has no initial value; give one "
                                f"(initially {sym.name} = ...)", sym.pos)
                continue
            listed = ", ".join(_atom_text(a) for a in missing[:_MAX_LISTED])
            if len(missing) > _MAX_LISTED:
                listed += f" and {len(missing) - _MAX_LISTED} more"
            self.errors.add(f"functional fluent {sym.name} has no initial value for {listed}; "
                            f"give them (initially {_atom_text(missing[0])} = ...)", sym.pos)

    # ----------------------------------------------------------------- the theory
    def _theory(self, init_true: tuple[GroundAtom, ...],
                init_values: tuple[tuple[GroundAtom, Value], ...]) -> Theory:
        assert self.tf is not None
        t = self.tables
        # declaration order (deterministic: the same text gives the same order)
        sorts = tuple((info.name, _sorted(info.values or ()))
                      for info in sorted(t.sorts.values(), key=lambda i: i.index))
        symbols = tuple(
            Signature(sym.name, sym.kind, tuple(_sorted(a or ()) for a in sym.args),
                      sym.arg_sorts,
                      _sorted(sym.value) if sym.value is not None else None,
                      sym.value_sort, sym.shared, sym.pos)
            for sym in sorted(t.symbols.values(), key=lambda s: s.index))
        return Theory(
            path=self.tf.path,
            source=self.tf,
            sorts=sorts,
            constants=tuple(sorted(t.constants)),
            symbols=symbols,
            rigid_facts=tuple(sorted(self.rigid_facts, key=_atom_key)),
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
        from .evaluate import holds, initial_state

        state = initial_state(theory)
        for constraint in theory.constraints:
            try:
                ok = holds(theory, constraint.formula, state)
            except CheckError as error:  # pragma: no cover - a checked formula evaluates
                self.errors.add(error.message, error.pos or constraint.pos)
                continue
            if not ok:
                self.errors.add("state constraint is false in the initial situation",
                                constraint.pos)


# --------------------------------------------------------------------------- small helpers


def _vars(node: object) -> Iterator[Var]:
    if isinstance(node, Var):
        if node.kind == "object":
            yield node
    elif isinstance(node, App):
        for a in node.args:
            yield from _vars(a)
    elif isinstance(node, Arith):
        yield from _vars(node.left)
        yield from _vars(node.right)


def _unique_vars(variables: Iterable[Var]) -> list[Var]:
    seen: dict[str, Var] = {}
    for v in variables:
        seen.setdefault(v.name, v)
    return list(seen.values())


def _ground_value(term: Term, env: dict[str, Value]) -> Value | None:
    if isinstance(term, Var):
        return env.get(term.name)
    if isinstance(term, Int):
        return term.value
    if isinstance(term, App) and term.kind == K.CONSTANT:
        return term.name
    if isinstance(term, Arith):
        left, right = _ground_value(term.left, env), _ground_value(term.right, env)
        if not isinstance(left, int) or not isinstance(right, int):
            return None
        return left + right if term.op == "+" else left - right
    return None


# --------------------------------------------------------------------------- public API


def check(tf: TheoryFile, *, constraints_in_s0: bool = True) -> Theory:
    """Check a parsed theory; the checked `Theory`, or `CheckErrors` with every error.

    `constraints_in_s0=False` leaves out evaluating the state constraints (`always`) in the
    initial situation, for a producer that has proved them there: the PDDL translation's
    invariants are proved by induction, whose base is the initial state."""
    return _Checker(tf).run(constraints_in_s0=constraints_in_s0)


def extend(theory: Theory, statements: tuple[Statement, ...], *,
           sources: tuple[tuple[str, str], ...] = ()) -> Theory:
    """The theory rechecked with `statements` appended (for a REPL that adds statements).

    `sources` are `(file, text)` pairs of the new statements' text, for error lines.
    """
    src = theory.source
    return check(TheoryFile(src.path, src.statements + tuple(statements),
                            src.sources + tuple(sources)))


def check_formula(theory: Theory, formula: Formula, *, where: str = "goal",
                  text: str | None = None, free_vars: bool | None = None) -> Formula:
    """Check a goal or query formula against a checked theory.

    No situation terms are allowed (the situation is implicit). Free variables are
    universally quantified over their inferred sorts, as in a theory's statements; the
    checked formula binds them with an explicit `forall`. With `free_vars=False` a free
    variable is an error instead. `text`, when given, is the source the formula was read
    from (for the line shown under an error).
    """
    ck = _Checker(theory.source, _Tables.of_theory(theory), text)
    sc = _Stmt(ck, _EVERYTHING, where, free="error" if free_vars is False else "universal")
    checked = sc.formula(formula)
    sc.resolve()
    ck.errors.raise_if_any()
    finished = sc.finish(checked)
    ck.errors.raise_if_any()  # arithmetic beyond clingo's integers
    return sc.quantify_free(finished, "forall")  # type: ignore[arg-type]


def check_action(theory: Theory, term: Term, *, text: str | None = None) -> App:
    """Check a ground action term (`push(key1)`) against a checked theory."""
    ck = _Checker(theory.source, _Tables.of_theory(theory), text)
    sc = _Stmt(ck, _EVERYTHING, "an action of a query", free="error")
    if not isinstance(term, App):
        ck.errors.add(f"{show(term)} is not an action", getattr(term, "pos", None))
        ck.errors.raise_if_any()
    assert isinstance(term, App)
    for v in _vars_any(term):
        ck.errors.add(f"an action in a query must be ground; {v.name} is a variable", v.pos)
    ck.errors.raise_if_any()
    checked = sc.action_term(term)
    sc.resolve()
    ck.errors.raise_if_any()
    return sc.finish(checked)  # type: ignore[return-value]


def _vars_any(node: object) -> Iterator[Var]:
    if isinstance(node, Var):
        yield node
    elif isinstance(node, App):
        for a in node.args:
            yield from _vars_any(a)
    elif isinstance(node, Arith):
        yield from _vars_any(node.left)
        yield from _vars_any(node.right)
