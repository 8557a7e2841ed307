"""The checker's words: reserved names, values and ground atoms as text, and the located
errors it collects (each once, with the offending source line).
"""

from __future__ import annotations

import functools
from collections.abc import Iterable

from sitcalc.check.theory import GroundAtom, value_key
from sitcalc.errors import CheckError, CheckErrors
from sitcalc.language.ast import (
    NOPOS,
    App,
    Int,
    Pos,
    SetLit,
    SortRef,
    SymbolKind,
    Term,
    Value,
)
from sitcalc.language.unparse import show_sort

K = SymbolKind
RESERVED = frozenset({"s0", "do", "poss"})
# Names the contract allows but the compiled program cannot carry: `not` is a keyword of
# clingo's input language even as a term (`p(not)` is a syntax error there).
ASP_RESERVED = frozenset({"not"})


def asp_reserved(name: str) -> str:
    return (f"'{name}' cannot be used as a name: it is a keyword of clingo, the ASP solver "
            f"theories are compiled for; rename it (for instance {name}_)")
EVERYTHING = 1 << 62  # statement index from which every declaration is visible
MAX_LISTED = 8  # ground atoms named in one message

KIND_WORD = {
    K.FLUENT: "fluent",
    K.FUNCTIONAL: "functional fluent",
    K.RIGID: "rigid",
    K.ACTION: "action",
    K.CONSTANT: "constant",
}

Domain = frozenset[Value]


# --------------------------------------------------------------------------- helpers


def sorted_values(values: Iterable[Value]) -> tuple[Value, ...]:
    return _sorted_set(values if isinstance(values, frozenset) else frozenset(values))


@functools.lru_cache(maxsize=4096)
def _sorted_set(values: frozenset[Value]) -> tuple[Value, ...]:
    # the same domains recur in every statement of a theory: sort each one once
    return tuple(sorted(values, key=value_key))


def atom_text(atom: GroundAtom) -> str:
    name, args = atom
    return f"{name}({', '.join(str(a) for a in args)})" if args else name


def an(word: str) -> str:
    """`word` with its indefinite article: "an action", "a fluent"."""
    return f"an {word}" if word[:1] in "aeiou" else f"a {word}"


def plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def sort_text(ref: SortRef) -> str:
    """How a sort was written, every item of a set: `button`, `{a, b}`, `0..3`,
    `button + level`."""
    return show_sort(ref, whole=True)


def _value_text(values: Iterable[Value]) -> str:
    items = sorted_values(values)
    if len(items) > MAX_LISTED:
        return "{" + ", ".join(str(v) for v in items[:MAX_LISTED]) + ", ...}"
    return "{" + ", ".join(str(v) for v in items) + "}"


def suggest(name: str, candidates: Iterable[str]) -> str:
    import difflib  # only an error needs it

    close = difflib.get_close_matches(name, sorted(set(candidates)), n=1, cutoff=0.6)
    return f"; did you mean {close[0]}?" if close else ""


def set_of(values: Iterable[Value], pos: Pos) -> SetLit:
    """A checked `SetLit` of sorted values; its items carry no position of their own."""
    return SetLit(_set_items(sorted_values(values)), pos)


@functools.lru_cache(maxsize=4096)
def _set_items(values: tuple[Value, ...]) -> tuple[Term, ...]:
    return tuple(Int(v) if isinstance(v, int) else App(v, (), NOPOS, None, K.CONSTANT)
                 for v in values)


def _source_lines(text: str) -> list[str]:
    """The lines of a source as the parser counts them: split at '\n' only (not at the form
    feeds, vertical tabs or Unicode separators `str.splitlines` also splits at, which may
    stand in comments), a CRLF's '\r' dropped."""
    return [line.removesuffix("\r") for line in text.split("\n")]


class Errors:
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


class OutOfRange(Exception):
    """An arithmetic term may leave clingo's integers (reported; its statement's check of
    the bounds stops)."""
