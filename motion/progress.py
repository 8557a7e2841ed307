"""Progress bars for the long motion stages, on stderr only.

A bar is shown when stderr is a terminal or when the caller asks for one (`enabled=True`);
otherwise every call is a no-op, so pipes, logs and tests stay clean. tqdm is used when it is
installed; without it the bar silently disappears.
"""

from __future__ import annotations

import sys
from types import TracebackType
from typing import Any


def wanted(enabled: bool | None) -> bool:
    """Resolve the caller's choice: None means "only when stderr is a terminal"."""
    if enabled is not None:
        return enabled
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


class Progress:
    """A context manager around a tqdm bar; `set(n)` jumps to an absolute count."""

    def __init__(self, total: int, desc: str, enabled: bool | None = None, unit: str = "it"):
        self._bar: Any = None
        self._n = 0
        if not wanted(enabled):
            return
        try:
            from tqdm import tqdm
        except ImportError:  # pragma: no cover - tqdm is a motion dependency
            return
        self._bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False,
                         dynamic_ncols=True, mininterval=0.2)

    @property
    def active(self) -> bool:
        return self._bar is not None

    def update(self, n: int = 1) -> None:
        if self._bar is not None:
            self._n += n
            self._bar.update(n)

    def set(self, n: int) -> None:
        if self._bar is not None and n > self._n:
            self._bar.update(n - self._n)
            self._n = n

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
