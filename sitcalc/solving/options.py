"""The solver's arguments checked: horizons, models, time-outs and solver threads, each a
clear `SolveError` when out of range (clingo's integers are 32-bit)."""

from __future__ import annotations

from collections.abc import Sequence

from sitcalc.errors import SolveError

CLINGO_INT = 2**31 - 1  # clingo's integers (and so horizons) are 32-bit
MAX_HORIZON = CLINGO_INT


def validate_options(max_horizon: int, min_horizon: int, timeout: float | None,
                     models: int) -> None:
    validate_max_horizon(max_horizon)
    validate_min_horizon(min_horizon)
    if min_horizon > max_horizon:
        raise SolveError(f"min_horizon {min_horizon} is larger than max_horizon {max_horizon}")
    validate_timeout(timeout)
    validate_models(models)


MAX_THREADS = 64  # clingo's limit on solver threads


def with_threads(clingo_args: Sequence[str], threads: int) -> list[str]:
    """`clingo_args` with `--parallel-mode=threads` (none for one thread): clingo then runs
    a portfolio of `threads` solvers with different configurations, the first answer wins."""
    if not (isinstance(threads, int) and not isinstance(threads, bool)
            and 1 <= threads <= MAX_THREADS):
        raise SolveError(f"threads must be an integer from 1 to {MAX_THREADS}, "
                         f"not {threads!r}")
    if threads == 1:
        return list(clingo_args)
    if any(a.startswith(("--parallel-mode", "-t")) for a in clingo_args):
        raise SolveError(f"threads={threads} and a --parallel-mode (-t) in clingo_args "
                         f"{list(clingo_args)}: give one of them")
    return [*clingo_args, f"--parallel-mode={threads}"]


def is_count(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def validate_max_horizon(max_horizon: int) -> None:
    if not is_count(max_horizon):
        raise SolveError(f"max_horizon must be a non-negative integer, not {max_horizon!r}")


def validate_min_horizon(min_horizon: int) -> None:
    if not is_count(min_horizon):
        raise SolveError(f"min_horizon must be a non-negative integer, not {min_horizon!r}")
    if min_horizon > MAX_HORIZON:
        raise SolveError(f"min_horizon {min_horizon} is beyond clingo's integers "
                         f"(at most {MAX_HORIZON})")


def validate_timeout(timeout: float | None) -> None:
    if timeout is None:
        return
    if isinstance(timeout, bool) or not isinstance(timeout, int | float) or not timeout > 0:
        raise SolveError(f"timeout must be a positive number of seconds, not {timeout!r}")


def validate_models(models: int) -> None:
    if not is_count(models) or models < 1:
        raise SolveError(f"models must be a positive integer, not {models!r}")
    if models > CLINGO_INT:
        raise SolveError(f"models {models} is beyond clingo's integers (at most {CLINGO_INT})")
