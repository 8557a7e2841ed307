"""Syntax errors in a theory author's words: lark's `UnexpectedInput` -> a `ParseError` at
`file:line:column` that names what was expected (a missing period, a misused keyword, an
unknown character).
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from sitcalc.errors import ParseError, SourceError
from sitcalc.language.ast import Pos
from sitcalc.language.lalr import Token

if TYPE_CHECKING:
    from lark.exceptions import UnexpectedInput, UnexpectedToken


from sitcalc.language.build import source_lines
from sitcalc.language.grammar import lark_parser
from sitcalc.language.lexer import KEYWORDS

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
    for terminal in lark_parser().terminals:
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


def syntax_error(exc: UnexpectedInput, file: str, text: str, start: str) -> ParseError:
    from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedToken

    lines = source_lines(text)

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
