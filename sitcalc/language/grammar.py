"""The parsers of grammar.lark, built once a process: the LALR tables as plain data (`lalr`,
cached in `resources.cache_root()`), the AST builder they run, and lark's own parser (only
to build the tables and to explain a syntax error; importing lark is left to then).
"""

from __future__ import annotations

import os
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sitcalc.compile.resources import cache_root
from sitcalc.language.lalr import Tables, Unparsable, tables

if TYPE_CHECKING:
    from lark import Lark


from sitcalc.language.build import Builder

_STARTS = ("start", "formula_text", "term_text", "query_text")
GRAMMAR = Path(__file__).with_name("grammar.lark")
_PARSER: Lark | None = None
_TABLES: Tables | None = None
_NO_TABLES = False  # lark's internals differ from what `lalr.build` reads: lark parses
_BUILDER: Builder | None = None
LOCK = threading.Lock()


def grammar_tables() -> Tables | None:
    """The LALR tables of the grammar, as plain data (`lalr.tables`: cached in
    `resources.cache_root()`, built with lark when the cache is missing or stale); None when
    this lark's internals cannot be read (then lark's own parser parses everything)."""
    global _TABLES, _NO_TABLES
    if _TABLES is None and not _NO_TABLES:
        grammar = GRAMMAR.read_text(encoding="utf-8")
        try:
            _TABLES = tables(grammar, lark_parser, _cache_dir())
        except Unparsable:
            _NO_TABLES = True
    return _TABLES


def shared_builder() -> Builder:
    global _BUILDER
    if _BUILDER is None:
        _BUILDER = Builder()
    return _BUILDER


def lark_parser() -> Lark:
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
            "transformer": shared_builder(),
            "start": list(_STARTS),
        }
        grammar = GRAMMAR.read_text(encoding="utf-8")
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



def _lark_lexer() -> type:
    """The lexer above as a lark `Lexer` (`lark_lexer.py`; importing it imports lark)."""
    from sitcalc.language.lark_lexer import LarkLexer

    return LarkLexer
