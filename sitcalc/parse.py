"""Parser of `.sc` theories: text -> the AST of `ast.py` (nothing else happens here).

The grammar is `grammar.lark` (LALR). An AST builder, called for each rule as the parser
reduces it, makes the frozen AST nodes, each with the position of its first token. The tables
come from lark and run without it (`lalr.py`); lark's own parser runs only to report a syntax
error. Syntax errors become `ParseError`s that name
`file:line:column` in a theory author's words; `include` statements are resolved here, relative
to the including file, and spliced in place after the `Include` statement.

Conventions of the parser output (the checker refines them, see `ast.py`):

* Every fluent/rigid/action/constant occurrence is an `App` with `kind=UNKNOWN`; a trailing
  situation argument (`S0`, `Do` or a `Var`) stays in `App.args`, except in the head of a
  successor state axiom, whose `SSAxiom.fluent` carries the arguments without `do(A, S)`.
* `do(A, S)` is `Do((A,), S)`; `do([a1, ..., an], S)` is `Do((a1, ..., an), S)` (a1 first);
  `do([], S)` is `S` itself.
* `X in 1..3` (a range after `in`) is `Member(X, SetLit((1, 2, 3)))`.
* Chains of `&` / `|` are flattened into one `And` / `Or`, parenthesised ones included;
  `->` and `<->` associate to the right.
* In `exists X, Y: room, Z. phi` a variable without a written sort takes the sort of the next
  variable that has one (X and Y are rooms); Z, with none after it, has `sort=None`.
* A file included a second time (not in a cycle) is not spliced again: include-once.
"""

from __future__ import annotations

import functools
import os
import re
import threading
from collections.abc import Iterator
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .ast import (
    LEAF_TYPES,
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
    HoldsQuery,
    Iff,
    Implies,
    Include,
    Initially,
    Int,
    LegalQuery,
    Member,
    Not,
    Or,
    PlanQuery,
    Pos,
    PossAxiom,
    Quant,
    Query,
    RangeLit,
    RigidDecl,
    SetLit,
    Sit,
    SortDecl,
    SortName,
    SortRef,
    SSAxiom,
    Statement,
    Term,
    TheoryFile,
    UnionSort,
    Var,
    VarDecl,
)
from .errors import IncludeError, ParseError, QueryError, SourceError
from .frozen import frozen
from .lalr import Tables, Token, Unparsable, run, tables
from .resources import cache_root

if TYPE_CHECKING:
    from lark import Lark
    from lark.exceptions import UnexpectedInput, UnexpectedToken

__all__ = [
    "KEYWORDS",
    "parse_file",
    "parse_formula",
    "parse_query",
    "parse_statements",
    "parse_term",
    "parse_text",
]

KEYWORDS = frozenset(
    "sort fluent action rigid shared poss do initially always goal causes if in forall exists "
    "true false include s0".split()
)

_STARTS = ("start", "formula_text", "term_text", "query_text")
_GRAMMAR = Path(__file__).with_name("grammar.lark")
_PARSER: Lark | None = None
_TABLES: Tables | None = None
_NO_TABLES = False  # lark's internals differ from what `lalr.build` reads: lark parses
_BUILDER: _Builder | None = None
_LOCK = threading.Lock()


def _tables() -> Tables | None:
    """The LALR tables of the grammar, as plain data (`lalr.tables`: cached in
    `resources.cache_root()`, built with lark when the cache is missing or stale); None when
    this lark's internals cannot be read (then lark's own parser parses everything)."""
    global _TABLES, _NO_TABLES
    if _TABLES is None and not _NO_TABLES:
        grammar = _GRAMMAR.read_text(encoding="utf-8")
        try:
            _TABLES = tables(grammar, _parser, _cache_dir())
        except Unparsable:
            _NO_TABLES = True
    return _TABLES


def _builder() -> _Builder:
    global _BUILDER
    if _BUILDER is None:
        _BUILDER = _Builder()
    return _BUILDER


def _parser() -> Lark:
    """The one Lark parser of the process, built on first use (to build the tables, or to
    report a syntax error), with the AST builder run inside it (one pass, no parse tree) and
    the lexer below."""
    global _PARSER
    if _PARSER is None:
        from lark import Lark

        options: dict[str, Any] = {
            "parser": "lalr",
            "lexer": _lark_lexer(),
            "maybe_placeholders": True,
            "transformer": _builder(),
            "start": list(_STARTS),
        }
        grammar = _GRAMMAR.read_text(encoding="utf-8")
        cache = _table_cache(grammar)
        if cache is None:
            _PARSER = Lark(grammar, **options)
        else:
            # lark keeps the LALR tables in `cache` (checked against a hash of the grammar,
            # the options and lark's version; a bad file is rebuilt): building them is most
            # of the start-up time. Lark logs a failed read or write with a traceback, which
            # is not for users: its logger is quiet meanwhile.
            import logging  # here: only this fallback needs it (start-up time)

            lark_log = logging.getLogger("lark")
            level = lark_log.level
            lark_log.setLevel(logging.CRITICAL + 1)
            try:
                _PARSER = Lark(grammar, cache=str(cache), **options)
            finally:
                lark_log.setLevel(level)
    return _PARSER


def _cache_dir() -> Path | None:
    """Where the parse tables are cached: `resources.cache_root()`, or None when it cannot
    be created. `CPMP_NO_PARSER_CACHE=1` turns the cache off."""
    if os.environ.get("CPMP_NO_PARSER_CACHE"):
        return None
    root = cache_root()
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return root


def _table_cache(grammar: str) -> Path | None:
    """Where lark caches its own parser (for syntax errors), next to the tables."""
    root = _cache_dir()
    if root is None:
        return None
    import hashlib

    import lark

    key = hashlib.sha256(f"{grammar}{lark.__version__}".encode()).hexdigest()
    return root / f"sc-grammar-{key[:16]}.lark"


# --------------------------------------------------------------------------- lexer
# The tokens are those of grammar.lark (same names). This lexer is used instead of lark's
# because it is several times faster, and because two lexical rules are context-dependent:
# a keyword is a keyword only as a whole word and everywhere (so `fluent do.` is reported,
# and `q\ninitially` is never `q in itially`), and `-` followed by digits is a negative
# integer except right after a term, where it is subtraction (`X-1` is `X - 1`).

_SCAN = re.compile(
    r"""(?P<WS>[ \t\f\r\n]+)
      | (?P<LINE_COMMENT>%[^\n]*)
      | (?P<BLOCK_COMMENT>/\*[\s\S]*?\*/)
      | (?P<WORD>[a-z][A-Za-z0-9_]*)
      | (?P<VAR>[A-Z_][A-Za-z0-9_]*)
      | (?P<INT>-?[0-9]+)
      | (?P<STRING>"[^"\n]*")
      | (?P<PUNCT><->|->|\?-|!=|<=|>=|\.\.|[.,:()\[\]{}|&~=<>+\-])
    """,
    re.VERBOSE,
)
_ENDS_TERM = frozenset("NAME VAR INT S0 TRUE FALSE _RPAR _RBRACK _RBRACE".split())


class _BadCharacter(Exception):
    def __init__(self, pos: int, line: int, column: int) -> None:
        super().__init__(pos, line, column)
        self.pos, self.line, self.column = pos, line, column


def _lex(data: str, strings: dict[str, str]) -> Iterator[Token]:
    """The tokens of `data` (`strings`: a string terminal's text -> its name);
    `_BadCharacter` at a character no token starts with."""
    match = _SCAN.match
    pos, line, line_start, end = 0, 1, 0, len(data)
    previous = ""
    while pos < end:
        found = match(data, pos)
        if found is None:
            raise _BadCharacter(pos, line, pos - line_start + 1)
        kind: str = found.lastgroup  # type: ignore[assignment]  # every alternative is named
        value = found.group()
        if kind == "WS" or kind == "LINE_COMMENT" or kind == "BLOCK_COMMENT":
            newlines = value.count("\n")
            if newlines:
                line += newlines
                line_start = pos + value.rindex("\n") + 1
            pos = found.end()
            continue
        if kind == "WORD":
            kind = strings.get(value, "NAME")
        elif kind == "PUNCT":
            kind = strings.get(value, "")
            if not kind:  # a character grammar.lark does not know
                raise _BadCharacter(pos, line, pos - line_start + 1)
        elif kind == "INT" and value[0] == "-" and previous in _ENDS_TERM:
            kind, value = "MINUS", "-"
        column = pos - line_start + 1
        length = len(value)
        yield Token(
            kind, value, pos, line, column, line, column + length, pos + length
        )
        previous = kind
        pos += length


def _lark_lexer() -> type:
    """The lexer above as a lark `Lexer` (`lark_lexer.py`; importing it imports lark)."""
    from .lark_lexer import LarkLexer

    return LarkLexer


# --------------------------------------------------------------------------- helpers

_FORMULAS = (BoolConst, Atom, Compare, Member, Not, And, Or, Implies, Iff, Quant)
_TERMS = (Var, Int, App, Arith, S0, Do)


@frozen
class _RawApp:
    """`name(args)` where some argument is a formula: valid only as `holds(PHI, SIT)` in a
    query. Anywhere else it is reported at the first formula argument."""

    name: str
    args: tuple[Any, ...]
    pos: Pos


def _lines(text: str) -> list[str]:
    return [line.rstrip("\r") for line in text.split("\n")]


def _describe(node: Any) -> str:
    if isinstance(node, Var):
        return f"the variable '{node.name}'"
    if isinstance(node, Int):
        return f"the integer {node.value}"
    if isinstance(node, Arith):
        return f"an arithmetic term ('{node.op}')"
    if isinstance(node, S0):
        return "the situation 's0'"
    if isinstance(node, Do):
        return "a situation 'do(...)'"
    if isinstance(node, App | _RawApp):
        return f"'{node.name}(...)'" if node.args else f"'{node.name}'"
    if isinstance(node, Quant):
        return f"a formula ('{node.kind}')"
    if isinstance(node, Not):
        return "a formula ('~')"
    if isinstance(node, And | Or | Implies | Iff):
        op = {And: "&", Or: "|", Implies: "->", Iff: "<->"}[type(node)]
        return f"a formula ('{op}')"
    if isinstance(node, Compare | Member):
        return "a comparison"
    if isinstance(node, BoolConst):
        return f"'{'true' if node.value else 'false'}'"
    return "a formula"


@frozen
class _Paren:
    """A parenthesised expression: its node and the position of the '('."""

    node: Any
    pos: Pos


def _bare(node: Any) -> Any:
    while isinstance(node, _Paren):
        node = node.node
    return node


class _Builder:
    """Builds AST nodes bottom-up, called by the LALR parser as it reduces (no parse tree).

    Formulas and terms share one expression grammar: a node is converted to what its parent
    needs by `formula()` / `term()`, which report a mismatch at the node's position. Each
    node's position is that of its first token: a kept token (keyword, '(', '~', ...) or
    the position of the first child node.
    """

    def __init__(self) -> None:
        self.file = "<none>"
        self.text = ""
        self._line_cache: list[str] | None = None

    def reset(self, file: str, text: str) -> None:
        self.file = file
        self.text = text
        self._line_cache = None

    # ------------------------------------------------------------------ errors, positions

    def line(self, number: int) -> str | None:
        if self._line_cache is None:
            self._line_cache = _lines(self.text)
        if 1 <= number <= len(self._line_cache):
            return self._line_cache[number - 1].expandtabs(1)
        return None

    def error(self, message: str, pos: Pos, cls: type[SourceError] = ParseError) -> SourceError:
        return cls(message, pos, self.line(pos.line))

    def at(self, first: Any) -> Pos:
        """The position of a token or of the first token of a node."""
        if isinstance(first, str):  # a token (ours, or lark's)
            return Pos(self.file, first.line or 1, first.column or 1)  # type: ignore[attr-defined]
        return first.pos  # type: ignore[no-any-return]

    def name(self, token: Token) -> str:
        value = str(token)
        if value in KEYWORDS:
            raise self.error(
                f"'{value}' is reserved and cannot be used as a name", self.at(token)
            )
        return value

    # ------------------------------------------------------------------ conversions

    def formula(self, written: Any) -> Formula:
        node = _bare(written)
        if isinstance(node, _FORMULAS):
            return node
        if isinstance(node, App):
            return Atom(node, node.pos)
        if isinstance(node, _RawApp):
            raise self._raw_error(node)
        raise self.error(f"expected a formula here, found {_describe(node)}", written.pos)

    def term(self, written: Any) -> Term:
        node = _bare(written)
        if isinstance(node, _TERMS):
            return node
        if isinstance(node, _RawApp):
            raise self._raw_error(node)
        raise self.error(f"expected a term here, found {_describe(node)}", written.pos)

    def _raw_error(self, node: _RawApp) -> SourceError:
        bad = next(arg for arg in node.args if not isinstance(arg, _TERMS))
        if isinstance(bad, _RawApp):
            return self._raw_error(bad)
        return self.error(
            f"an argument of '{node.name}' must be a term, found {_describe(bad)}", bad.pos
        )

    # ------------------------------------------------------------------ entry points

    def start(self, children: list[Any]) -> tuple[Statement, ...]:
        return tuple(children)

    def formula_text(self, children: list[Any]) -> Formula:
        return self.formula(children[0])

    def term_text(self, children: list[Any]) -> Term:
        return self.term(children[0])

    def query_text(self, children: list[Any]) -> Query:
        prefix, raw = children
        node = _bare(raw)
        pos = self.at(prefix if prefix is not None else raw)
        if isinstance(node, App | _RawApp):
            if node.name == "holds" and len(node.args) == 2:
                sit = node.args[1]
                if isinstance(sit, S0 | Do | Var):
                    return HoldsQuery(self.formula(node.args[0]), self._query_actions(sit), pos)
            if node.name == "legal" and len(node.args) == 1:
                sit = node.args[0]
                if isinstance(sit, S0 | Do | Var):
                    return LegalQuery(self._query_actions(sit), pos)
        return PlanQuery(self.formula(node), pos)

    def _query_actions(self, sit: Sit) -> tuple[App, ...]:
        # iteratively: do(a1, do(a2, ...)) may nest as deeply as the action sequence is long
        layers: list[Do] = []
        while isinstance(sit, Do):
            layers.append(sit)
            sit = sit.sit
        if isinstance(sit, Var):
            raise self.error(
                f"the situation of a query must be s0 or do([...], s0), not the variable "
                f"'{sit.name}'",
                sit.pos,
                QueryError,
            )
        actions: list[App] = []
        for layer in reversed(layers):  # the innermost do(...) holds the first actions
            for action in layer.actions:
                if not isinstance(action, App):
                    raise self.error(
                        f"expected a ground action term such as push(key1), found "
                        f"{_describe(action)}",
                        action.pos,
                        QueryError,
                    )
                actions.append(action)
        return tuple(actions)

    # ------------------------------------------------------------------ sorts

    def sort_name(self, children: list[Token]) -> SortName:
        return SortName(self.name(children[0]), self.at(children[0]))

    def setlit(self, children: list[Any]) -> SetLit:
        brace, *items = children
        return SetLit(tuple(item for item in items if item is not None), self.at(brace))

    def const(self, children: list[Token]) -> App:
        return App(self.name(children[0]), (), self.at(children[0]))

    def integer(self, token: Token) -> int:
        """The value of an integer literal, refused (at the literal) outside clingo's
        integers, which are 32-bit: clingo would silently wrap it (2147483650 reads as
        -2147483646). Checked on the digits, so a literal of thousands of digits never
        reaches Python's int-string limit."""
        text = str(token)
        digits = text.lstrip("-").lstrip("0")
        if len(digits) <= len(str(INT_MAX)):
            value = int(text)
            if INT_MIN <= value <= INT_MAX:
                return value
        shown = text if len(text) <= 24 else f"{text[:12]}...{text[-6:]} ({len(digits)} digits)"
        raise self.error(f"the integer {shown} is outside the integers the solver (clingo) "
                         f"represents: {INT_MIN}..{INT_MAX}", self.at(token))

    def int(self, children: list[Token]) -> Int:
        return Int(self.integer(children[0]), self.at(children[0]))

    def range(self, children: list[Token]) -> RangeLit:
        return RangeLit(self.integer(children[0]), self.integer(children[1]),
                        self.at(children[0]))

    def union_sort(self, children: list[Any]) -> UnionSort:
        parts: list[SortRef] = []
        for child in children:
            if isinstance(child, str):  # the '+' token
                continue
            parts.extend(child.parts if isinstance(child, UnionSort) else (child,))
        return UnionSort(tuple(parts), self.at(children[0]))

    def sortargs(self, children: list[Any]) -> tuple[SortRef, ...]:
        return tuple(children[1:])

    # ------------------------------------------------------------------ declarations

    def sort_decl(self, children: list[Any]) -> SortDecl:
        keyword, name, _eq, expr = children
        return SortDecl(self.name(name), expr, self.at(keyword))

    def fluent_decl(self, children: list[Any]) -> FluentDecl:
        keyword, name, args, value = children
        return FluentDecl(
            self.name(name),
            args or (),
            value,
            shared=keyword.type == "SHARED",
            pos=self.at(keyword),
        )

    def rigid_decl(self, children: list[Any]) -> RigidDecl:
        keyword, name, args = children
        return RigidDecl(self.name(name), args or (), self.at(keyword))

    def action_decl(self, children: list[Any]) -> ActionDecl:
        keyword, name, args = children
        return ActionDecl(self.name(name), args or (), self.at(keyword))

    def include(self, children: list[Token]) -> Include:
        keyword, string = children
        path = str(string)[1:-1]
        if not path:
            raise self.error("the included file name is empty", self.at(string))
        if "\0" in path:
            raise self.error("the included file name holds a NUL byte, which no file name "
                             "can hold", self.at(string))
        return Include(path, self.at(keyword))

    # ------------------------------------------------------------------ axioms

    def initially(self, children: list[Any]) -> Initially:
        return Initially(self.formula(children[1]), self.at(children[0]))

    def always(self, children: list[Any]) -> Always:
        return Always(self.formula(children[1]), self.at(children[0]))

    def goal(self, children: list[Any]) -> Goal:
        return Goal(self.formula(children[1]), self.at(children[0]))

    def poss_axiom(self, children: list[Any]) -> PossAxiom:
        keyword, _lpar, action, sit, body = children
        action = self.term(action)
        if not isinstance(action, App):
            raise self.error(
                f"a precondition axiom is written poss(a(X), S) with an action term a(X), "
                f"found {_describe(action)}",
                action.pos,
            )
        sit = self.term(sit)
        if not isinstance(sit, Var):
            raise self.error(
                f"the situation of a precondition axiom must be a variable (poss(a, S)), "
                f"found {_describe(sit)}",
                sit.pos,
            )
        return PossAxiom(action, sit, self.formula(body), self.at(keyword))

    def effect_axiom(self, children: list[Any]) -> EffectAxiom:
        action, effects, condition = children
        pos = self.at(action)
        action = self.term(action)
        if not isinstance(action, App):
            raise self.error(
                f"expected an action term before 'causes', found {_describe(action)}",
                action.pos,
            )
        return EffectAxiom(
            action,
            self._effects(effects),
            None if condition is None else self.formula(condition),
            pos,
        )

    def _effects(self, node: Any) -> tuple[Effect, ...]:
        formula = self.formula(node)
        parts = formula.parts if isinstance(formula, And) else (formula,)
        effects = []
        for part in parts:
            if isinstance(part, Atom):
                effects.append(Effect(part.term, True, None, part.pos))
            elif isinstance(part, Not) and isinstance(part.body, Atom):
                effects.append(Effect(part.body.term, False, None, part.pos))
            elif isinstance(part, Compare) and part.op == "=" and isinstance(part.left, App):
                effects.append(Effect(part.left, True, part.right, part.pos))
            else:
                raise self.error(
                    "an effect must be a fluent literal f(X) or ~f(X), or an assignment "
                    f"f(X) = value (effects are joined by '&'), found {_describe(part)}",
                    part.pos,
                )
        return tuple(effects)

    def bare(self, children: list[Any]) -> Statement:
        pos = self.at(children[0])
        node = _bare(children[0])
        if isinstance(node, Iff):
            ssa = self._ssa(node, pos)
            if ssa is not None:
                return ssa
            raise self.error(
                "a statement 'F <-> G' must be a successor state axiom such as "
                "f(X, do(A, S)) <-> ... or f(do(A, S)) = Y <-> ...; precondition axioms "
                "are written poss(a(X), S) <-> ...",
                pos,
            )
        if isinstance(node, App | _RawApp):
            return Fact(self.formula(node), pos)
        if isinstance(node, Not) and isinstance(node.body, Atom):
            return Fact(node, pos)
        if isinstance(node, Compare) and node.op == "=" and isinstance(node.left, App):
            return Fact(node, pos)
        raise self.error(
            f"a statement without a keyword must be a fact such as adjacent(r1, r2). or "
            f"~locked(s0). or floor(s0) = 2., found {_describe(node)}; put 'initially', "
            f"'always' or 'goal' before a formula",
            pos,
        )

    def _ssa(self, node: Iff, pos: Pos) -> SSAxiom | None:
        head = node.left
        value: Term | None = None
        if isinstance(head, Atom):
            app = head.term
        elif isinstance(head, Compare) and head.op == "=" and isinstance(head.left, App):
            app, value = head.left, head.right
        else:
            return None
        if not app.args or not isinstance(app.args[-1], Do):
            return None
        do = app.args[-1]
        if (
            len(do.actions) != 1
            or not isinstance(do.actions[0], Var)
            or not isinstance(do.sit, Var)
        ):
            raise self.error(
                "the situation in the head of a successor state axiom must be do(A, S) with "
                "variables A and S",
                do.pos,
            )
        fluent = App(app.name, app.args[:-1], app.pos)
        return SSAxiom(fluent, do.actions[0], do.sit, value, node.right, pos)

    # ------------------------------------------------------------------ formulas

    def paren(self, children: list[Any]) -> _Paren:
        lpar, node = children
        return _Paren(node, self.at(lpar))

    def iff(self, children: list[Any]) -> Iff:
        left, right = children
        return Iff(self.formula(left), self.formula(right), self.at(left))

    def implies(self, children: list[Any]) -> Implies:
        left, right = children
        return Implies(self.formula(left), self.formula(right), self.at(left))

    def or_(self, children: list[Any]) -> Or:
        parts: list[Formula] = []
        for child in children:
            formula = self.formula(child)
            parts.extend(formula.parts if isinstance(formula, Or) else (formula,))
        return Or(tuple(parts), self.at(children[0]))

    def and_(self, children: list[Any]) -> And:
        parts: list[Formula] = []
        for child in children:
            formula = self.formula(child)
            parts.extend(formula.parts if isinstance(formula, And) else (formula,))
        return And(tuple(parts), self.at(children[0]))

    def not_(self, children: list[Any]) -> Not:
        tilde, body = children
        return Not(self.formula(body), self.at(tilde))

    def quant(self, children: list[Any]) -> Quant:
        keyword, *decls, body = children
        written: list[VarDecl] = decls
        sorted_decls: list[VarDecl] = []
        pending: SortRef | None = None
        for decl in reversed(written):
            if decl.sort is not None:
                pending = decl.sort
                sorted_decls.append(decl)
            else:
                sorted_decls.append(VarDecl(decl.name, pending, decl.pos))
        sorted_decls.reverse()
        return Quant(str(keyword), tuple(sorted_decls), self.formula(body), self.at(keyword))

    def vardecl(self, children: list[Any]) -> VarDecl:
        var, sort = children
        return VarDecl(str(var), sort, self.at(var))

    def compare(self, children: list[Any]) -> Compare:
        left, op, right = children
        return Compare(str(op), self.term(left), self.term(right), self.at(left))

    def member(self, children: list[Any]) -> Member:
        term, collection = children
        if isinstance(collection, RangeLit):
            check_range_size(collection)
            collection = SetLit(
                tuple(
                    Int(value, collection.pos)
                    for value in range(collection.lo, collection.hi + 1)
                ),
                collection.pos,
            )
        return Member(self.term(term), collection, self.at(term))

    def true(self, children: list[Token]) -> BoolConst:
        return BoolConst(True, self.at(children[0]))

    def false(self, children: list[Token]) -> BoolConst:
        return BoolConst(False, self.at(children[0]))

    # ------------------------------------------------------------------ terms

    def var(self, children: list[Token]) -> Var:
        return Var(str(children[0]), self.at(children[0]))

    def s0(self, children: list[Token]) -> S0:
        return S0(self.at(children[0]))

    def arith(self, children: list[Any]) -> Arith:
        left, op, right = children
        return Arith(str(op), self.term(left), self.term(right), self.at(left))

    def do_one(self, children: list[Any]) -> Do:
        keyword, _lpar, action, sit = children
        return Do((self.term(action),), self._sit(sit), self.at(keyword))

    def do_list(self, children: list[Any]) -> Sit:
        keyword, _lpar, *actions, sit = children
        terms = tuple(self.term(action) for action in actions if action is not None)
        situation = self._sit(sit)
        if not terms:
            return situation
        return Do(terms, situation, self.at(keyword))

    def _sit(self, node: Any) -> Sit:
        term = self.term(node)
        if not isinstance(term, S0 | Do | Var):
            raise self.error(
                f"expected a situation (s0, do(A, S) or a variable), found {_describe(term)}",
                term.pos,
            )
        return term

    def app(self, children: list[Any]) -> App | _RawApp:
        name_token = children[0]
        args = [_bare(arg) for arg in children[2:]]
        pos = self.at(name_token)
        name = self.name(name_token)
        if all(isinstance(arg, _TERMS) for arg in args):
            return App(name, tuple(args), pos)
        return _RawApp(name, tuple(args), pos)


# --------------------------------------------------------------------------- errors

_STATEMENT_KEYWORDS = frozenset(
    "SORT FLUENT SHARED RIGID ACTION INCLUDE INITIALLY ALWAYS GOAL POSS".split()
)
_NAMED_TERMINALS = {
    "NAME": "a name",
    "VAR": "a variable",
    "INT": "an integer",
    "STRING": 'a file name in double quotes',
    "$END": "end of input",
}
_COMMENTS = re.compile(r'"[^"\n]*"|%[^\n]*|/\*[\s\S]*?\*/')
_MAX_EXPECTED = 4


def _terminal_text(name: str) -> str:
    if name in _NAMED_TERMINALS:
        return _NAMED_TERMINALS[name]
    for terminal in _parser().terminals:
        if terminal.name == name and terminal.pattern.type == "str":
            return f"'{terminal.pattern.value}'"
    return name.lower().lstrip("_")


def _token_text(token: Token) -> str:
    if token.type == "$END":
        return "end of input"
    if token.type == "STRING":
        return str(token)
    return f"'{token}'"


def _code_end_before(text: str, offset: int) -> int | None:
    """Offset just after the last character of code (not space, not comment) before
    `offset`, or None when there is none."""

    def blank(match: re.Match[str]) -> str:
        found = match.group()
        if found.startswith('"'):
            return found
        return re.sub(r"[^\n]", " ", found)

    code = _COMMENTS.sub(blank, text[:offset])
    stripped = code.rstrip()
    return len(stripped) if stripped else None


def _offset_pos(file: str, text: str, offset: int) -> Pos:
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return Pos(file, line, column)


def _syntax_error(exc: UnexpectedInput, file: str, text: str, start: str) -> ParseError:
    from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedToken

    lines = _lines(text)

    def make(message: str, pos: Pos) -> ParseError:
        line = lines[pos.line - 1].expandtabs(1) if 1 <= pos.line <= len(lines) else None
        return ParseError(message, pos, line)

    if isinstance(exc, UnexpectedCharacters):
        return make(_character_message(text, exc.pos_in_stream or 0),
                    Pos(file, exc.line, exc.column))

    if isinstance(exc, UnexpectedEOF):
        offset = len(text.rstrip())
        return make("unexpected end of input", _offset_pos(file, text, offset))

    assert isinstance(exc, UnexpectedToken)
    token: Token = exc.token
    expected = _expected(exc)
    at_end = token.type == "$END"
    if at_end:
        end = _code_end_before(text, len(text))
        token_pos = _offset_pos(file, text, end if end is not None else 0)
    else:
        token_pos = Pos(file, token.line or 1, token.column or 1)

    if "_DOT" in expected and start == "start" and _ends_statement(exc):
        return make(*_missing_dot(token, file, text, token_pos))
    misused = None if at_end or token.type in expected else _misused_message(token, expected)
    return make(misused or _unexpected_message(token, expected), token_pos)


def _character_message(text: str, offset: int) -> str:
    """What is wrong at a character no token starts with."""
    if text.startswith("/*", offset):
        return "unterminated comment: '/*' has no matching '*/'"
    if text.startswith('"', offset):
        return "unterminated string: a file name in double quotes must end on the same line"
    return f"unexpected character '{text[offset]}'"


def _missing_dot(token: Token, file: str, text: str, token_pos: Pos) -> tuple[str, Pos]:
    """The message and place for a statement the parser could have ended with '.' before
    `token`: at the end of the previous statement's code when `token` starts a new one."""
    at_end = token.type == "$END"
    start_offset = len(text) if at_end else (token.start_pos or 0)
    end = _code_end_before(text, start_offset)
    previous_line = text.count("\n", 0, end) + 1 if end is not None else 0
    if (
        at_end
        or token.type in _STATEMENT_KEYWORDS
        or (token.line is not None and token.line > previous_line)
    ):
        pos = _offset_pos(file, text, end) if end is not None else token_pos
        return "expected '.' at end of statement", pos
    return f"unexpected {_token_text(token)}, expected '.' at end of statement", token_pos


def _misused_message(token: Token, expected: set[str]) -> str | None:
    """A keyword, variable or name where the other kind of word was expected, or None."""
    value = str(token)
    if value in KEYWORDS and "NAME" in expected:
        return f"'{value}' is reserved and cannot be used as a name"
    if token.type == "VAR" and "NAME" in expected and "VAR" not in expected:
        return (f"expected a name starting with a lower-case letter, found '{value}' (a name "
                f"starting with an upper-case letter or '_' is a variable)")
    if token.type == "NAME" and "VAR" in expected and "NAME" not in expected:
        return f"expected a variable (starting with an upper-case letter or '_'), found '{value}'"
    return None


def _unexpected_message(token: Token, expected: set[str]) -> str:
    message = f"unexpected {_token_text(token)}"
    wanted = _expected_words(expected)
    if 0 < len(wanted) <= _MAX_EXPECTED:
        if len(wanted) == 1:
            message += f", expected {wanted[0]}"
        else:
            message += f", expected {', '.join(wanted[:-1])} or {wanted[-1]}"
    return message


_FORMULA_START = frozenset(
    "NAME VAR INT S0 DO TRUE FALSE LPAR NOT FORALL EXISTS".split()
)
_TERM_START = frozenset("NAME VAR INT S0 DO TRUE FALSE LPAR".split())


def _expected(exc: UnexpectedToken) -> set[str]:
    """The terminals the parser could have taken where it failed (keywords included, which
    the contextual lexer's own `expected` set leaves out)."""
    interactive = getattr(exc, "interactive_parser", None)
    if interactive is None:
        return set(exc.expected)
    return {name for name in interactive.choices() if name.isupper() and _takes(exc, name)}


def _takes(exc: UnexpectedToken, terminal: str) -> bool:
    """Does the parser, where it failed, take `terminal` (trying it on a copy)? The AST
    builder runs during reductions; an error it raises on the trial means 'no'."""
    from lark.exceptions import UnexpectedInput

    trial = exc.interactive_parser.copy()
    try:
        trial.feed_token(Token(terminal, ""))
    except (UnexpectedInput, SourceError):
        return False
    return True


def _expected_words(expected: set[str]) -> list[str]:
    rest = set(expected)
    words: list[str] = []
    if {"NAME", "VAR", "NOT"} <= rest:
        rest -= _FORMULA_START
        words.append("a formula")
    elif {"NAME", "VAR", "INT"} <= rest:
        rest -= _TERM_START
        words.append("a term")
    words.extend(sorted({_terminal_text(name) for name in rest}))
    return words


def _ends_statement(exc: UnexpectedToken) -> bool:
    """Would a '.' here complete a statement (rather than, say, a quantifier prefix)?"""
    from lark.exceptions import UnexpectedInput

    interactive = getattr(exc, "interactive_parser", None)
    if interactive is None:
        return True
    trial = interactive.copy()
    try:
        trial.feed_token(Token("_DOT", "."))
        trial.feed_token(Token("$END", ""))
    except UnexpectedInput:
        return False
    except SourceError:  # syntactically complete; the builder objects to its content
        return True
    return True


# --------------------------------------------------------------------------- parsing

def _parse(text: str, file: str, start: str) -> Any:
    table = _tables()
    builder = _builder()
    with _LOCK:
        builder.reset(file, text)
        try:
            if table is None:
                raise Unparsable("no tables")
            result = run(table, _lex(text, table.strings), start, builder)
        except (Unparsable, _BadCharacter):
            # lark's own loop on the same grammar: it raises the exception that
            # `_syntax_error` explains
            from lark.exceptions import UnexpectedInput

            try:
                result = _parser().parse(text, start=start)
            except UnexpectedInput as exc:
                try:
                    error = _syntax_error(exc, file, text, start)
                except RecursionError:  # explaining it copies the parser's (deep) stack
                    line, column = getattr(exc, "line", 1), getattr(exc, "column", 1)
                    error = ParseError("syntax error here, inside brackets or negations "
                                       "nested too deeply to say more",
                                       Pos(file, max(line, 1), max(column, 1)))
                raise error from None
    _check_depth(result, text)
    return result


# Formulas and terms nested deeper than this are refused: every later stage (checker,
# compiler, reference interpreter, solver) walks them recursively, and Python's recursion
# limit (1000 frames) must leave room for the callers. Chains of `&` and `|` are flattened
# by the parser and do not nest; `->`, `<->`, `~`, quantifiers, `+`/`-` and parentheses
# around other connectives do.
MAX_RANGE = 1_000_000  # values in one integer range: every value is a ground constant
# clingo's integers are 32-bit: every integer of a theory, written or computed, lies here
INT_MIN, INT_MAX = -(2**31), 2**31 - 1


def check_range_size(rng: RangeLit) -> None:
    """Refuse an integer range too large to ground (it would exhaust memory silently)."""
    size = rng.hi - rng.lo + 1
    if size > MAX_RANGE:
        raise ParseError(f"the range {rng.lo}..{rng.hi} has {size:,} values; at most "
                         f"{MAX_RANGE:,} are supported (every value is grounded)", rng.pos)


MAX_DEPTH = 100
# An Atom is counted by its App; situations `do(a, do(b, ...))` (query sequences) are lists.
_NESTING = tuple(cls for cls in (*_FORMULAS, *_TERMS) if cls not in (Atom, Do))


@functools.cache
def _child_fields(cls: type) -> tuple[tuple[str, ...], bool] | None:
    """The fields of a node class that can hold nodes, and whether it nests (`_NESTING`);
    None for a class that is not a node (a value, a position)."""
    if not is_dataclass(cls) or cls is Pos:
        return None
    return tuple(f.name for f in fields(cls) if f.name != "pos"), issubclass(cls, _NESTING)


def _check_depth(result: Any, text: str) -> None:
    """Refuse a formula or term nested more than `MAX_DEPTH` levels (iteratively: the
    check itself must not recurse), at the first node beyond the limit."""
    stack: list[tuple[Any, int]] = [(result, 0)]
    while stack:
        node, depth = stack.pop()
        if type(node) is tuple:
            stack.extend((item, depth) for item in node if type(item) not in LEAF_TYPES)
            continue
        cls: type = type(node)
        shape = _child_fields(cls)
        if shape is None:
            continue
        names, nests = shape
        if nests:
            depth += 1
            if depth > MAX_DEPTH:
                pos: Pos = node.pos
                lines = _lines(text)
                line = lines[pos.line - 1].expandtabs(1) if 1 <= pos.line <= len(lines) \
                    else None
                raise ParseError(
                    f"formula nested too deeply: more than {MAX_DEPTH} levels of connectives, "
                    f"quantifiers and terms inside each other; write it flatter (chains of "
                    f"'&' and '|' do not count)",
                    pos,
                    line,
                )
        for name in names:
            child = getattr(node, name)
            if type(child) not in LEAF_TYPES:
                stack.append((child, depth))


def _read(path: str) -> str:
    with open(path, encoding="utf-8-sig") as handle:
        return handle.read()


class _Loader:
    """Resolves includes: each file once, cycles reported at the include that closes them."""

    def __init__(self) -> None:
        self.sources: list[tuple[str, str]] = []
        self.seen: set[str] = set()

    def load(
        self, text: str, file: str, base_dir: str, chain: tuple[tuple[str, str], ...]
    ) -> list[Statement]:
        self.sources.append((file, text))
        statements: list[Statement] = []
        for statement in _parse(text, file, "start"):
            statements.append(statement)
            if isinstance(statement, Include):
                statements.extend(self._include(statement, text, base_dir, chain))
        return statements

    def _include(
        self,
        statement: Include,
        text: str,
        base_dir: str,
        chain: tuple[tuple[str, str], ...],
    ) -> list[Statement]:
        line = _lines(text)[statement.pos.line - 1].expandtabs(1)
        target = os.path.normpath(os.path.join(base_dir, statement.path))
        real = os.path.realpath(target)
        for index, (seen_real, _display) in enumerate(chain):
            if seen_real == real:
                names = [display for _real, display in chain[index:]] + [target]
                raise IncludeError(
                    "include cycle: " + " -> ".join(names), statement.pos, line
                )
        if real in self.seen:
            return []
        try:
            included = _read(target)
        except FileNotFoundError:
            raise IncludeError(
                f"included file '{statement.path}' not found (looked for {target})",
                statement.pos,
                line,
            ) from None
        except (OSError, UnicodeDecodeError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            raise IncludeError(
                f"cannot read included file '{statement.path}': {reason}", statement.pos, line
            ) from None
        self.seen.add(real)
        return self.load(
            included, target, os.path.dirname(target) or ".", chain + ((real, target),)
        )


def _theory(text: str, file: str, base_dir: str, real: str | None) -> TheoryFile:
    loader = _Loader()
    chain: tuple[tuple[str, str], ...] = ()
    if real is not None:
        loader.seen.add(real)
        chain = ((real, file),)
    statements = loader.load(text, file, base_dir, chain)
    return TheoryFile(file, tuple(statements), tuple(loader.sources))


def parse_file(path: str | Path) -> TheoryFile:
    """Parse a theory file and the files it includes (relative to the including file)."""
    file = str(path)
    try:
        text = _read(file)
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise SourceError(f"cannot read theory file '{file}': {reason}") from None
    return _theory(text, file, os.path.dirname(file) or ".", os.path.realpath(file))


def parse_text(text: str, file: str = "<string>", base_dir: str | None = None) -> TheoryFile:
    """Parse theory text; includes resolve relative to `base_dir` (default: the directory of
    `file` when it names a file, else the current directory)."""
    if base_dir is None:
        base_dir = "." if file.startswith("<") else (os.path.dirname(file) or ".")
    real = None if file.startswith("<") else os.path.realpath(file)
    return _theory(text, file, base_dir, real)


def parse_statements(text: str, file: str = "<input>") -> tuple[Statement, ...]:
    """Parse statements typed at a prompt; includes resolve relative to the current directory
    and are spliced in after their `Include`."""
    return _theory(text, file, ".", None).statements


def parse_formula(text: str, file: str = "<goal>") -> Formula:
    """Parse one formula (`--goal`), with an optional final '.'."""
    result: Formula = _parse(text, file, "formula_text")
    return result


def parse_query(text: str, file: str = "<query>") -> Query:
    """Parse `?- GOAL.`, `?- holds(PHI, do([...], s0)).` or `?- legal(do([...], s0)).`; the
    leading `?-` and the final '.' are optional."""
    result: Query = _parse(text, file, "query_text")
    return result


def parse_term(text: str, file: str = "<term>") -> Term:
    """Parse one term, for instance an action `push(key1)` (optional final '.')."""
    result: Term = _parse(text, file, "term_text")
    return result
