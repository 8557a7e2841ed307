"""The LALR tables of `grammar.lark` as plain data, and the loop that runs them.

lark builds the tables (`build`) and its parse-tree builder decides, for every rule, which
children a callback gets: tokens filtered out (`_DOT`), `_rule`s and lark's helper rules
inlined, `None` for an absent `[optional]`, a `?rule` with one child replaced by it. `build`
reads all of that out of lark once into tuples, dicts, strings and integers, which `tables`
caches with `marshal` next to the parse tables lark would cache (`resources.cache_root()`,
checked against the grammar text itself). `run` is lark's LALR loop over those tables, calling
the AST builder's methods as lark's callbacks would.

So a parse imports nothing of lark: importing lark and building its parser from its cache cost
more of every `cpmp` run than the rest of parsing (`benchmarks/startup.py`). lark is still
what builds the tables (when the cache is missing or stale) and what reports syntax errors
(`parse._parse` runs lark's own parser on any input `run` cannot take, for its exceptions).
"""

from __future__ import annotations

import marshal
import os
import sys
import zlib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from sitcalc.frozen import frozen

FORMAT = 1  # of the cached tables; a file of another format is rebuilt

# a rule's child filter (lark's ChildFilterLALR and ChildFilterLALR_NoPlaceholders)
NO_FILTER, FILTER, FILTER_NO_PLACEHOLDERS = 0, 1, 2


class Token(str):
    """A token of grammar.lark: its text, terminal name (`type`) and position. It has the
    attributes lark's parser and exceptions read, so lark's own parser takes it too."""

    type: str
    value: str
    start_pos: int | None
    line: int | None
    column: int | None
    end_line: int | None
    end_column: int | None
    end_pos: int | None

    def __new__(cls, type_: str, value: str, start_pos: int | None = None,
                line: int | None = None, column: int | None = None,
                end_line: int | None = None, end_column: int | None = None,
                end_pos: int | None = None) -> Token:
        token = super().__new__(cls, value)
        token.type = type_
        token.value = value
        token.start_pos = start_pos
        token.line = line
        token.column = column
        token.end_line = end_line
        token.end_column = end_column
        token.end_pos = end_pos
        return token

    def __repr__(self) -> str:
        return f"Token({self.type!r}, {self.value!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (Token, (self.type, self.value, self.start_pos, self.line, self.column,
                        self.end_line, self.end_column, self.end_pos))


class Tree:
    """What a rule without a builder method makes (lark's helper rules for `*`, `+` and
    `( ... )`): only ever inlined into its parent."""

    __slots__ = ("data", "children")

    def __init__(self, data: str, children: list[Any]) -> None:
        self.data = data
        self.children = children


@frozen
class Rule:
    """A grammar rule as the LALR driver reduces it: the callback and how children become a node."""

    name: str  # the callback: the alias, else the rule's name
    origin: str  # the nonterminal it reduces to
    size: int  # symbols on its right-hand side
    expand1: bool  # `?rule` without alias: one child stands for the node
    filter: int  # NO_FILTER, FILTER or FILTER_NO_PLACEHOLDERS
    include: tuple[tuple[int, bool, int], ...]  # (child index, inline it, Nones before it)
    append_none: int  # Nones after the last child


@frozen
class Tables:
    """The LALR(1) parse tables of the grammar (built from `grammar.lark`, cached on disk)."""

    states: dict[int, dict[str, tuple[bool, int]]]  # symbol -> (shift?, state or rule)
    rules: tuple[Rule, ...]
    start_states: dict[str, int]
    end_states: dict[str, int]
    strings: dict[str, str]  # a string terminal's text -> its name (`sort` -> SORT)

    def to_data(self) -> tuple[Any, ...]:
        rules = tuple((r.name, r.origin, r.size, r.expand1, r.filter, r.include, r.append_none)
                      for r in self.rules)
        return (self.states, rules, self.start_states, self.end_states, self.strings)

    @staticmethod
    def from_data(data: tuple[Any, ...]) -> Tables:
        states, rules, start_states, end_states, strings = data
        return Tables(states, tuple(Rule(*r) for r in rules), start_states, end_states, strings)


class Unparsable(Exception):
    """The input is not in the language (or the tables cannot run it): lark's own parser
    says why."""


def string_terminals(terminals: Iterable[Any]) -> dict[str, str]:
    """A string terminal's text -> its name (`sort` -> SORT), of lark's terminal definitions
    (what the lexer needs of them)."""
    return {str(t.pattern.value): str(t.name) for t in terminals if t.pattern.type == "str"}


def build(parser: Any) -> Tables:
    """The tables of a lark LALR parser built with `maybe_placeholders=True` (read from
    lark's internals; a lark whose internals differ raises `Unparsable`)."""
    from functools import partial

    from lark.parse_tree_builder import (
        ChildFilterLALR,
        ChildFilterLALR_NoPlaceholders,
        ExpandSingleChild,
    )
    from lark.parsers.lalr_analysis import Shift

    try:
        table = parser.parser.parser.parser.parse_table
        builders = parser._parse_tree_builder.rule_builders
        terminals = parser.lexer_conf.terminals
    except AttributeError as error:
        raise Unparsable(f"lark's internals differ: {error}") from None
    index: dict[Any, int] = {}
    rules: list[Rule] = []
    for rule, chain in builders:
        expand1, kind, append_none = False, NO_FILTER, 0
        include: tuple[tuple[int, bool, int], ...] = ()
        for wrapper in chain:
            if wrapper is ExpandSingleChild:
                expand1 = True
            elif isinstance(wrapper, partial) and wrapper.func is ChildFilterLALR:
                kind = FILTER
                include = tuple((int(i), bool(x), int(n)) for i, x, n in wrapper.args[0])
                append_none = int(wrapper.args[1])
            elif isinstance(wrapper, partial) and wrapper.func is ChildFilterLALR_NoPlaceholders:
                kind = FILTER_NO_PLACEHOLDERS
                include = tuple((int(i), bool(x), 0) for i, x in wrapper.args[0])
            else:
                raise Unparsable(f"lark's parse-tree builder uses {wrapper!r}")
        name = rule.alias or rule.options.template_source or rule.origin.name
        index[rule] = len(rules)
        rules.append(Rule(str(name), str(rule.origin.name), len(rule.expansion), expand1, kind,
                          include, append_none))
    states = {
        int(state): {str(symbol): (True, int(arg)) if action is Shift else (False, index[arg])
                     for symbol, (action, arg) in actions.items()}
        for state, actions in table.states.items()
    }
    return Tables(states, tuple(rules), dict(table.start_states), dict(table.end_states),
                  string_terminals(terminals))


def tables(grammar: str, make_parser: Callable[[], Any], cache_dir: Path | None) -> Tables:
    """The tables of `grammar`: from the cache in `cache_dir` when it holds them for this very
    grammar text, else built from `make_parser()` (a lark parser) and cached. A cache that
    cannot be read or written is rebuilt or skipped, never an error."""
    path = None
    if cache_dir is not None:
        key = zlib.crc32(grammar.encode("utf-8"))
        python = f"py{sys.version_info[0]}{sys.version_info[1]}"
        path = cache_dir / f"sc-tables-{FORMAT}-{key:08x}-{python}.marshal"
        try:
            data = marshal.loads(path.read_bytes())
            if data[0] == FORMAT and data[1] == grammar:
                return Tables.from_data(data[2])
        except (OSError, EOFError, ValueError, TypeError, IndexError):
            pass
    built = build(make_parser())
    if path is not None:
        try:
            temporary = path.with_name(f"{path.name}.{os.getpid()}.tmp")
            temporary.write_bytes(marshal.dumps((FORMAT, grammar, built.to_data())))
            os.replace(temporary, path)
        except (OSError, ValueError):
            pass
    return built


def run(tables: Tables, tokens: Iterable[Token], start: str, builder: object) -> Any:
    """Parse the tokens from `start` (a start symbol of the grammar), calling `builder`'s
    method for each rule with the children lark's callbacks would pass; what the start rule
    returns. `Unparsable` on a token the tables do not take."""
    states = tables.states
    rules = tables.rules
    methods: dict[str, Callable[[list[Any]], Any] | None] = {}
    state_stack = [tables.start_states[start]]
    end_state = tables.end_states[start]
    value_stack: list[Any] = []

    def reduce(rule: Rule, children: list[Any]) -> Any:
        if rule.filter != NO_FILTER:
            filtered: list[Any] = []
            for i, inline, nones in rule.include:
                if nones:
                    filtered += [None] * nones
                if inline:
                    if filtered:
                        filtered += children[i].children
                    else:
                        filtered = children[i].children
                else:
                    filtered.append(children[i])
            if rule.append_none:
                filtered += [None] * rule.append_none
            children = filtered
        if rule.expand1 and len(children) == 1:
            return children[0]
        if rule.name not in methods:
            methods[rule.name] = getattr(builder, rule.name, None)
        method = methods[rule.name]
        return Tree(rule.name, children) if method is None else method(children)

    # the rules whose one child stands for the node (a `?rule` of one symbol, no filter):
    # reducing one only moves the state, the value stays on the stack (most reductions of a
    # theory's text are such chains, `formula` down to `atom`)
    chains = frozenset(i for i, rule in enumerate(rules)
                       if rule.size == 1 and rule.expand1 and rule.filter == NO_FILTER)

    def feed(kind: str, token: Any) -> Any:
        while True:
            try:
                shift, arg = states[state_stack[-1]][kind]
            except KeyError:
                raise Unparsable(kind) from None
            if shift:
                state_stack.append(arg)
                value_stack.append(token)
                return None
            rule = rules[arg]
            if arg in chains:
                state_stack[-1] = states[state_stack[-2]][rule.origin][1]
            else:
                size = rule.size
                if size:
                    children = value_stack[-size:]
                    del state_stack[-size:]
                    del value_stack[-size:]
                else:
                    children = []
                value = reduce(rule, children)
                state_stack.append(states[state_stack[-1]][rule.origin][1])
                value_stack.append(value)
            if kind == "$END" and state_stack[-1] == end_state:
                return value_stack[-1]

    for token in tokens:
        feed(token.type, token)
    return feed("$END", None)
