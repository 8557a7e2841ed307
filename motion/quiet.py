"""Keep the C libraries' chatter off the user's terminal.

* pybullet prints a build banner (`pybullet build time: ...`) on import and, when loading
  URDFs, warnings through C `printf`; Python's `sys.stdout` redirection cannot catch them, so
  `silenced()` redirects the process's file descriptors 1 and 2 with `os.dup2`.
  `import_pybullet()` imports it that way.
* OMPL's nanobind bindings print `nanobind: leaked N instances!` on stderr at interpreter
  shutdown, after the `atexit` handlers, when OMPL objects are still alive. Release them
  (delete the planner, space information and state space and call `gc.collect()`) when you
  can; `silence_at_exit()` additionally points fd 2 at /dev/null from an `atexit` handler, so
  whatever remains is not shown. Tracebacks of uncaught exceptions are printed before the
  `atexit` handlers run and are not affected. Set `CPMP_VERBOSE_EXIT=1` to keep fd 2 open
  (to debug leaks).
"""

from __future__ import annotations

import atexit
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr, sys.__stdout__, sys.__stderr__):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):
            pass


@contextmanager
def silenced(fds: tuple[int, ...] = (1, 2)) -> Iterator[None]:
    """Send the process's file descriptors `fds` to /dev/null inside the block (C code
    included). Restores them afterwards, even on error."""
    _flush()
    saved: list[tuple[int, int]] = []
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in fds:
            try:
                saved.append((fd, os.dup(fd)))
            except OSError:
                continue  # fd not open: nothing to silence
            os.dup2(devnull, fd)
        yield
    finally:
        _flush()
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def import_pybullet() -> ModuleType:
    """`import pybullet` without its build banner."""
    module = sys.modules.get("pybullet")
    if module is not None:
        return module
    with silenced((1, 2)):
        import pybullet
    return pybullet


_EXIT_REGISTERED = False


def _silence_now() -> None:
    if os.environ.get("CPMP_VERBOSE_EXIT"):
        return
    _flush()
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
    except OSError:
        pass


def silence_at_exit() -> None:
    """From interpreter exit on, discard what C code writes to fd 2 (OMPL's nanobind leak
    report). Idempotent; call it when OMPL is first used."""
    global _EXIT_REGISTERED
    if not _EXIT_REGISTERED:
        atexit.register(_silence_now)
        _EXIT_REGISTERED = True
