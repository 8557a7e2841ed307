"""One timing helper for the stages' `seconds` tables (Fast Downward's `timers.timing` is the
model): `with timing("label", seconds): ...` stores the block's wall-clock seconds under
"label". A block that raises records nothing, as the hand-written pairs it replaces did."""

from __future__ import annotations

import time
from collections.abc import Iterator, MutableMapping
from contextlib import contextmanager

__all__ = ["timing"]


@contextmanager
def timing(name: str, seconds: MutableMapping[str, float]) -> Iterator[None]:
    """Store the seconds the `with` block takes in `seconds[name]` (replacing a value there)."""
    start = time.perf_counter()
    yield
    seconds[name] = time.perf_counter() - start
