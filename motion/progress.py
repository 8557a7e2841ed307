"""Progress bars for the long motion stages, on stderr only.

`enabled=None` (the default) follows the running command's progress options
(`sitcalc.tools.progress`: a live bar on a terminal, plain lines at every tenth otherwise, nothing
with `--quiet`); outside a command, a bar is shown only when stderr is a terminal, so library
calls, pipes and tests stay clean. `enabled=True` asks for a live bar anyway, `False` for none.
tqdm draws the live bars; without it they silently disappear.
"""

from __future__ import annotations

import sys
from types import TracebackType

from sitcalc.tools import progress as _progress


def wanted(enabled: bool | None) -> bool:
    """Resolve the caller's choice: None means "as the command says, else only when stderr
    is a terminal"."""
    if enabled is not None:
        return enabled
    reporter = _progress.current()
    if reporter is not None:
        return reporter.enabled
    return _progress.is_terminal(sys.stderr)


class Progress:
    """A context manager around a bar (`sitcalc.tools.progress.Bar`); `set(n)` jumps to an
    absolute count."""

    def __init__(self, total: int, desc: str, enabled: bool | None = None, unit: str = "it"):
        reporter = _progress.current()
        if enabled is None and reporter is not None:
            self._bar = reporter.bar(total, desc, unit)
        elif wanted(enabled):
            self._bar = _progress.LiveBar(sys.stderr, total, desc, unit)
        else:
            self._bar = _progress.Bar()

    @property
    def active(self) -> bool:
        return self._bar.active

    def update(self, n: int = 1) -> None:
        self._bar.update(n)

    def set(self, n: int) -> None:
        self._bar.set(n)

    def close(self) -> None:
        self._bar.close()

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
