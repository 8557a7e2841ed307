"""The exceptions module of sitcalc: every error a user can cause is a `CpmpError` (the motion
layer's own, `WorldError`, `MotionError` and `ValidationError`, live in `motion/errors.py` and
subclass these).

Errors about a theory carry a position and render as

    file:line:column: error: message
        the offending source line
              ^
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass

from sitcalc.language.ast import Pos


class CpmpError(Exception):
    """Base of every error the command line reports (exit 2) instead of a traceback."""

    def render(self) -> str:
        return f"error: {self}"


@dataclass
class SourceError(CpmpError):
    """An error located in a source text (theory file, query string, world file)."""

    message: str
    pos: Pos | None = None
    line_text: str | None = None

    def __post_init__(self) -> None:
        super().__init__(self.message)

    def __str__(self) -> str:
        return self.render()

    def render(self) -> str:
        if self.pos is None:
            return f"error: {self.message}"
        head = f"{self.pos}: error: {self.message}"
        text = self.line_text
        if text is None:
            text = _read_line(self.pos)
        if text is None:
            return head
        shown, column = _excerpt(text.rstrip(), self.pos.column)
        caret = " " * max(column - 1, 0) + "^"
        return f"{head}\n    {shown}\n    {caret}"


_EXCERPT = 120  # the longest source excerpt shown; a longer line is cut around the column


def _excerpt(text: str, column: int) -> tuple[str, int]:
    """The part of the source line `text` shown under an error at `column` (from 1), and the
    caret's column in it: a generated file may hold a whole problem on one line."""
    if len(text) <= _EXCERPT:
        return text, column
    start = max(0, min(column - 1 - _EXCERPT // 2, len(text) - _EXCERPT))
    prefix = "..." if start > 0 else ""
    suffix = "..." if start + _EXCERPT < len(text) else ""
    return prefix + text[start:start + _EXCERPT] + suffix, column - start + len(prefix)


def _read_line(pos: Pos) -> str | None:
    try:
        with open(pos.file, encoding="utf-8") as handle:
            for number, line in enumerate(handle, start=1):
                if number == pos.line:
                    return line.rstrip("\n").expandtabs(1)
    except OSError:
        return None
    return None


def decode_utf8(data: bytes, file: str, what: str = "theory files",
                cls: type[SourceError] | None = None) -> str:
    """`data` (the bytes of `file`) as text, or a located error (`cls`, default
    `SourceError`) at the first byte that is not UTF-8: line, column and the line shown with
    the undecodable bytes replaced. `what` names the files that must be UTF-8."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        start = data.rfind(b"\n", 0, error.start) + 1
        end = data.find(b"\n", error.start)
        text = data[start:end if end >= 0 else len(data)]
        column = len(data[start:error.start].decode("utf-8", "replace")) + 1
        shown = "".join("?" if ch < " " and ch not in "\t" or ch == "\x7f" else ch
                        for ch in text.decode("utf-8", "replace")).expandtabs(1)
        raise (cls or SourceError)(
            f"not UTF-8 text: byte 0x{data[error.start]:02x} cannot be read ({what} are "
            "UTF-8)", Pos(file, line, column), shown) from None


class ParseError(SourceError):
    """The text is not in the `.sc` grammar (or a query is malformed)."""


class IncludeError(SourceError):
    """An `include` names a missing file or closes a cycle."""


class CheckError(SourceError):
    """A semantic error: unknown symbol, arity, sort, variable, situation, axiom form."""


@dataclass
class CheckErrors(CpmpError):
    """Several semantic errors found in one pass (rendered one after the other)."""

    errors: tuple[SourceError, ...]

    def __post_init__(self) -> None:
        super().__init__(self.render())

    def __str__(self) -> str:
        return self.render()

    def render(self) -> str:
        return "\n".join(error.render() for error in self.errors)


class TranslationError(CpmpError):
    """The theory translated from PDDL does not parse or check: a bug of the translation
    (`cause` says where in the translated text, which `cpmp translate` writes out)."""

    def __init__(self, domain: str, problem: str, cause: CpmpError):
        self.domain, self.problem, self.cause = domain, problem, cause
        super().__init__(self.render())

    def __str__(self) -> str:
        return self.render()

    def render(self) -> str:
        return (f"error: internal error: cpmp translated {self.domain} and {self.problem} into "
                "a theory that its own checker refuses (a bug of the translation; please "
                "report it with both files). `cpmp translate "
                f"{self.domain} {self.problem} -o {self.problem}.sc` writes the theory that "
                "these positions refer to:\n" + self.cause.render())


class QueryError(SourceError):
    """A query names unknown symbols or is not ground where it must be."""


class SolveError(CpmpError):
    """The solver was asked something it cannot do (bad option, bad program)."""


class FactoredRefusal(SolveError):
    """The factored search refuses a theory it cannot decompose (too many ground atoms,
    too many valuations of a node's shared fluents): not a search result, an error."""


def check_readable(path: str | os.PathLike[str], what: str = "theory file") -> None:
    """Raise a `SourceError` naming `path` unless it is a regular file this process can read.

    A directory, a FIFO or a device is refused before it is opened (reading a FIFO without a
    writer would block for good)."""
    name = os.fspath(path)
    if "\0" in name:
        raise SourceError(f"{name!r}: not a file name: it holds a NUL byte")
    try:
        info = os.stat(name)
    except FileNotFoundError:
        raise SourceError(f"{name}: no such file") from None
    except OSError as error:
        raise SourceError(f"{name}: cannot read the {what}: "
                          f"{error.strerror or error}") from None
    if stat.S_ISDIR(info.st_mode):
        raise SourceError(f"{name}: is a directory, not a {what}")
    if not stat.S_ISREG(info.st_mode):
        raise SourceError(f"{name}: not a regular file (a pipe or device), so not a {what}")
    if not os.access(name, os.R_OK):
        raise SourceError(f"{name}: cannot read the {what}: permission denied")
