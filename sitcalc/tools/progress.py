"""What a command is doing, on stderr: stage lines, solved horizons, progress bars.

Every command that can run long (`solve`, `plan`, `roadmap`, `partition`) takes the same two
options (`add_progress_options`):

* neither: on a terminal, live progress (stage lines and redrawn bars); otherwise (stderr
  redirected to a file or a pipe) plain lines: the same stage lines, and a bar as a line at
  every tenth of its way, so a log shows what a long run did and is doing;
* `--progress`: the terminal's live display even when stderr is not a terminal;
* `-q` / `--quiet`: nothing (errors and warnings still go to stderr).

stdout is never touched: it holds the command's result only.

The command line makes one `Reporter` per command and makes it current (`activate`); the
stages of a library that want to show progress (`motion.progress.Progress`) ask `current()`.
Outside a command there is none, and a library stage shows a bar only on a terminal.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Iterator
from typing import Any, TextIO

MODES = ("auto", "live", "plain", "none")
PLAIN_STEPS = 10  # a plain bar prints a line at every tenth of its total


def is_terminal(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class Reporter:
    """Progress of the command `command` (`cpmp COMMAND: ...` lines) in `mode`: "live",
    "plain" or "none"; "auto" is "live" on a terminal, else "plain"."""

    def __init__(self, command: str, mode: str = "auto", stream: TextIO | None = None) -> None:
        if mode not in MODES:
            raise ValueError(f"unknown progress mode {mode!r}")
        self.stream = stream if stream is not None else sys.stderr
        if mode == "auto":
            mode = "live" if is_terminal(self.stream) else "plain"
        self.mode = mode
        self.command = command

    @property
    def enabled(self) -> bool:
        return self.mode != "none"

    def line(self, text: str) -> None:
        """One line of progress (nothing when quiet)."""
        if self.mode == "none":
            return
        try:
            self.stream.write(f"cpmp {self.command}: {text}\n")
            self.stream.flush()
        except (OSError, ValueError):  # a closed stderr must not stop the command
            pass

    stage = line

    def horizon(self, step: Any) -> None:
        """A horizon the solver tried (`sitcalc.solving.result.StepStats`)."""
        seconds = float(step.ground_seconds) + float(step.solve_seconds)
        self.line(f"horizon {step.horizon}: {step.result} ({seconds:.2f} s)")

    def bar(self, total: int, desc: str, unit: str = "it") -> Bar:
        """A progress bar of `total` units: redrawn live, as lines, or not at all."""
        if self.mode == "plain":
            return PlainBar(self, total, desc, unit)
        if self.mode == "live":
            return LiveBar(self.stream, total, desc, unit)
        return Bar()


class Bar:
    """A bar that shows nothing (also the base of the others); `set(n)` jumps to a count."""

    def __init__(self) -> None:
        self.n = 0

    @property
    def active(self) -> bool:
        return False

    def update(self, n: int = 1) -> None:
        self.set(self.n + n)

    def set(self, n: int) -> None:
        self.n = max(self.n, n)

    def close(self) -> None:
        pass

    def __enter__(self) -> Bar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class PlainBar(Bar):
    """A bar as plain lines: `cpmp plan: roadmap: sampling: 8000/80000 vertices (10%)` at
    every tenth of the way (by count, not by time: the same lines in every run)."""

    def __init__(self, reporter: Reporter, total: int, desc: str, unit: str) -> None:
        super().__init__()
        self.reporter = reporter
        self.total = max(int(total), 0)
        self.desc = desc
        self.unit = unit
        self.shown = 0  # tenths shown

    @property
    def active(self) -> bool:
        return True

    def set(self, n: int) -> None:
        super().set(n)
        if self.total <= 0:
            return
        tenth = min(self.n * PLAIN_STEPS // self.total, PLAIN_STEPS)
        if tenth > self.shown:
            self.shown = tenth
            percent = tenth * 100 // PLAIN_STEPS
            self.reporter.line(
                f"{self.desc}: {min(self.n, self.total)}/{self.total} "
                f"{plural(self.unit, self.total)} ({percent}%)"
            )


class LiveBar(Bar):
    """A tqdm bar on the stream (none when tqdm is not installed)."""

    def __init__(self, stream: TextIO, total: int, desc: str, unit: str) -> None:
        super().__init__()
        self._bar: Any = None
        try:
            from tqdm import tqdm
        except ImportError:  # pragma: no cover - tqdm is a motion dependency
            return
        self._bar = tqdm(
            total=total,
            desc=desc,
            unit=unit,
            file=stream,
            leave=False,
            dynamic_ncols=True,
            mininterval=0.2,
        )

    @property
    def active(self) -> bool:
        return self._bar is not None

    def set(self, n: int) -> None:
        if self._bar is not None and n > self.n:
            self._bar.update(n - self.n)
        super().set(n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def plural(unit: str, count: int) -> str:
    if count == 1:
        return unit
    return unit[:-1] + "ices" if unit.endswith("ex") else unit + "s"


# --------------------------------------------------------------------------- the current one

_current: list[Reporter] = []


def current() -> Reporter | None:
    """The reporter of the running command, or None outside a command."""
    return _current[-1] if _current else None


@contextlib.contextmanager
def activate(reporter: Reporter) -> Iterator[Reporter]:
    _current.append(reporter)
    try:
        yield reporter
    finally:
        _current.remove(reporter)


# --------------------------------------------------------------------------- options


def add_progress_options(parser: argparse.ArgumentParser) -> None:
    """`--progress` and `-q/--quiet` (the module docstring)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--progress",
        action="store_true",
        default=None,
        help="live progress on stderr even when it is not a terminal "
        "(default: live on a terminal, plain lines otherwise)",
    )
    group.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress on stderr (errors and warnings still)",
    )


def mode_of(args: argparse.Namespace) -> str:
    """The progress mode the options of `args` ask for ("none" for a command without them)."""
    if not hasattr(args, "quiet"):
        return "none"
    if args.quiet:
        return "none"
    if getattr(args, "progress", None):
        return "live"
    return "auto"
