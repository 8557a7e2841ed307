"""The `.sc` lexer (`lexer.lex`) as a lark `Lexer`, for lark's own parser of grammar.lark.

lark runs only to build the parse tables (`lalr.py`) and to report syntax errors; a parse
otherwise imports nothing of lark. The class is at module level because lark pickles it with
the parser it caches.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from lark.exceptions import UnexpectedCharacters
from lark.lexer import Lexer

from sitcalc.language.lalr import Token, string_terminals
from sitcalc.language.lexer import BadCharacter, lex


class LarkLexer(Lexer):
    def __init__(self, lexer_conf: Any) -> None:
        self.strings = string_terminals(lexer_conf.terminals)

    def lex(self, data: str) -> Iterator[Token]:  # type: ignore[override]
        try:
            yield from lex(data, self.strings)
        except BadCharacter as bad:
            raise UnexpectedCharacters(data, bad.pos, bad.line, bad.column) from None
