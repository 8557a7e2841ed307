"""One timing helper for the stages' `seconds` tables (Fast Downward's `timers.timing` is the
model): `with timing("label", seconds): ...` stores the block's wall-clock seconds under
"label" (a dict) or appends ("label", seconds) (a list, where a stage may run more than once
and the order of the stages is kept). A block that raises records nothing, as the
hand-written pairs it replaces did."""

from __future__ import annotations

import time
from collections.abc import Iterator, MutableMapping
from contextlib import contextmanager

__all__ = ["timing"]


@contextmanager
def timing(name: str,
           seconds: MutableMapping[str, float] | list[tuple[str, float]]) -> Iterator[None]:
    """Store the seconds the `with` block takes in `seconds[name]` (replacing a value there),
    or append `(name, seconds)` to a list."""
    start = time.perf_counter()
    yield
    spent = time.perf_counter() - start
    if isinstance(seconds, list):
        seconds.append((name, spent))
    else:
        seconds[name] = spent
