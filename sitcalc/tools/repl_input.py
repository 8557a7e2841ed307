"""The REPL's line reading: plain lines from a pipe or file (undecodable bytes reported with
their line), or prompt_toolkit on a terminal (line editing, history, tab completion); and
the loop that collects lines into complete inputs and hands them to the session.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, TextIO

from sitcalc.errors import SourceError
from sitcalc.language.ast import Pos
from sitcalc.tools.repl_text import is_complete, scan

if TYPE_CHECKING:
    from sitcalc.tools.repl import Repl


INPUT = "<input>"  # the file name of text typed in the session
EXIT_OK = 0
EXIT_ERROR = 2
PROMPT = "cpmp> "
CONTINUATION = "  ... "
# --------------------------------------------------------------------------- line reading


class Reader(Protocol):
    def read(self, continuation: bool) -> str: ...


class PlainReader:
    """Lines of a stream (a script piped in): no prompt, no escape codes."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        # Bytes that are not UTF-8 must not end the session (a strict text layer raises
        # UnicodeDecodeError): read the bytes and keep bad ones as surrogates, which the
        # loop reports as an error of that line.
        buffer = getattr(stream, "buffer", None)
        self.buffer = buffer if buffer is not None and hasattr(buffer, "readline") else None

    def read(self, continuation: bool) -> str:
        if self.buffer is not None:
            data = self.buffer.readline()
            if not data:
                raise EOFError
            line = data.decode("utf-8", "surrogateescape")
        else:
            line = self.stream.readline()
            if not line:
                raise EOFError
        return line.rstrip("\r\n")


_UNDECODED = re.compile("[\udc80-\udcff]")


def undecoded_error(line: str, number: int) -> SourceError | None:
    """The error for a line with bytes that are not UTF-8 (read as surrogates), if any."""
    match = _UNDECODED.search(line)
    if match is None:
        return None
    byte = ord(match.group()) - 0xDC00
    shown = _UNDECODED.sub("?", line).expandtabs(1)
    return SourceError(f"this line is not UTF-8 text: byte 0x{byte:02x} cannot be read",
                       Pos(INPUT, number, match.start() + 1), shown)


def starts_input(line: str) -> bool:
    """Whether a line begins a command or a query (which no statement line can)."""
    stripped = line.lstrip()
    return stripped.startswith((":", "?-"))


def history_path() -> Path:
    """Where the history is kept between sessions: `$CPMP_HISTORY` or the cache directory."""
    env = os.environ.get("CPMP_HISTORY")
    if env:
        return Path(env).expanduser()
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "cpmp" / "repl_history"


class TerminalReader:
    """prompt_toolkit: line editing, persistent history, completion."""

    def __init__(self, repl: Repl) -> None:
        from prompt_toolkit import PromptSession
        from prompt_toolkit.completion import Completer, Completion
        from prompt_toolkit.document import Document
        from prompt_toolkit.history import FileHistory, History, InMemoryHistory

        class _Completer(Completer):
            def get_completions(self, document: Document, complete_event: Any
                                ) -> Iterator[Completion]:
                text = document.text_before_cursor
                words = text.split()
                if (text.lstrip().startswith((":load", ":world")) and len(words) >= 1
                        and (len(words) > 1 or text.endswith(" "))):
                    arg = text.split(None, 1)[1] if len(words) > 1 else ""
                    for path in repl.path_completions(arg):
                        shown = os.path.basename(path.rstrip("/")) + path[len(path.rstrip("/")):]
                        yield Completion(path, start_position=-len(arg), display=shown)
                    return
                match = re.search(r":?[A-Za-z0-9_]*$", text)
                word = match.group() if match else ""
                if ":" in word and not text.lstrip().startswith(":"):
                    word = word.split(":")[-1]
                for option in repl.completions(text):
                    yield Completion(option, start_position=-len(word))

        history: History
        try:
            path = history_path()
            path.parent.mkdir(parents=True, exist_ok=True)
            path.touch(exist_ok=True)
            history = FileHistory(str(path))
        except OSError:
            history = InMemoryHistory()
        self.session: Any = PromptSession(history=history, completer=_Completer(),
                                          complete_while_typing=False)

    def read(self, continuation: bool) -> str:
        line: str = self.session.prompt(CONTINUATION if continuation else PROMPT)
        return line


def read_loop(repl: Repl, reader: Reader, strict: bool, interactive: bool) -> int:
    pending: list[str] = []
    first = 0
    failed = False
    while not repl.quit:
        try:
            line = reader.read(bool(pending))
        except KeyboardInterrupt:  # Ctrl-C at the prompt: drop the unfinished input
            pending = []
            continue
        except EOFError:
            if pending:
                failed |= not repl.execute("\n".join(pending), first)
            if interactive:
                repl.say("")
            break
        try:  # a Ctrl-C between two inputs must not end the session either
            number = repl.read_line(line)
            undecoded = undecoded_error(line, number)
            if undecoded is not None:  # the line and the input it belongs to are dropped
                pending = []
                repl.complain(undecoded.render())
                failed = True
                if strict:
                    return EXIT_ERROR
                continue
            if pending and starts_input(line) and not scan("\n".join(pending))[1]:
                # an unfinished input (no final '.') followed by a command or a query: the
                # unfinished one is handled on its own, so the new line is not swallowed
                text, pending = "\n".join(pending), []
                if not repl.execute(text, first):
                    failed = True
                    if strict:
                        return EXIT_ERROR
            if not pending:
                first = number
            pending.append(line)
            text = "\n".join(pending)
            if not is_complete(text):
                continue
            pending = []
            if not repl.execute(text, first):
                failed = True
                if strict:
                    return EXIT_ERROR
        except KeyboardInterrupt:
            pending = []
            repl.say("interrupted")
    return EXIT_ERROR if failed and strict else EXIT_OK
