"""The `.sc` lexer: text -> the tokens of grammar.lark (keywords, names, variables, integers,
strings, punctuation); `BadCharacter` at a character no token starts with.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import TYPE_CHECKING

from sitcalc.language.lalr import Token

if TYPE_CHECKING:
    pass





KEYWORDS = frozenset(
    "sort fluent action rigid shared poss do initially always goal causes if in forall exists "
    "true false include s0".split()
)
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


class BadCharacter(Exception):
    def __init__(self, pos: int, line: int, column: int) -> None:
        super().__init__(pos, line, column)
        self.pos, self.line, self.column = pos, line, column


def lex(data: str, strings: dict[str, str]) -> Iterator[Token]:
    """The tokens of `data` (`strings`: a string terminal's text -> its name);
    `BadCharacter` at a character no token starts with."""
    match = _SCAN.match
    pos, line, line_start, end = 0, 1, 0, len(data)
    previous = ""
    while pos < end:
        found = match(data, pos)
        if found is None:
            raise BadCharacter(pos, line, pos - line_start + 1)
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
                raise BadCharacter(pos, line, pos - line_start + 1)
        elif kind == "INT" and value[0] == "-" and previous in _ENDS_TERM:
            kind, value = "MINUS", "-"
        column = pos - line_start + 1
        length = len(value)
        yield Token(
            kind, value, pos, line, column, line, column + length, pos + length
        )
        previous = kind
        pos += length
