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
* A file included a second time (not in a cycle) is not spliced again: include-on"""

from __future__ import annotations

import functools
import os
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sitcalc.errors import IncludeError, ParseError, SourceError
from sitcalc.language.ast import (
    LEAF_TYPES,
    Atom,
    Do,
    Formula,
    Include,
    Pos,
    Query,
    Statement,
    Term,
    TheoryFile,
)
from sitcalc.language.lalr import Unparsable, run

if TYPE_CHECKING:
    pass


from sitcalc.language.build import (
    FORMULA_TYPES,
    INT_MAX,
    INT_MIN,
    MAX_RANGE,
    TERM_TYPES,
    check_range_size,
    source_lines,
)
from sitcalc.language.grammar import LOCK, grammar_tables, lark_parser, shared_builder
from sitcalc.language.lexer import KEYWORDS, BadCharacter, lex
from sitcalc.language.syntax_errors import syntax_error

__all__ = [
    "INT_MAX",
    "INT_MIN",
    "KEYWORDS",
    "MAX_DEPTH",
    "MAX_RANGE",
    "check_range_size",
    "parse_file",
    "parse_formula",
    "parse_query",
    "parse_statements",
    "parse_term",
    "parse_text",
]


# --------------------------------------------------------------------------- parsing

def _parse(text: str, file: str, start: str) -> Any:
    table = grammar_tables()
    builder = shared_builder()
    with LOCK:
        builder.reset(file, text)
        try:
            if table is None:
                raise Unparsable("no tables")
            result = run(table, lex(text, table.strings), start, builder)
        except (Unparsable, BadCharacter):
            # lark's own loop on the same grammar: it raises the exception that
            # `syntax_error` explains
            from lark.exceptions import UnexpectedInput

            try:
                result = lark_parser().parse(text, start=start)
            except UnexpectedInput as exc:
                try:
                    error = syntax_error(exc, file, text, start)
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


MAX_DEPTH = 100
# An Atom is counted by its App; situations `do(a, do(b, ...))` (query sequences) are lists.
_NESTING = tuple(cls for cls in (*FORMULA_TYPES, *TERM_TYPES) if cls not in (Atom, Do))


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
                lines = source_lines(text)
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
        line = source_lines(text)[statement.pos.line - 1].expandtabs(1)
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
