"""Sweeps of independent cases, one after the other or as Ray tasks (`--ray [ADDRESS]`).

    from sitcalc.tools.sweep import run_cases
    for case, row in run_cases(measure, cases, ray="", label="factored"):
        print(row)

`run_cases(fn, cases)` calls `fn(case)` for every case and yields `(case, fn(case))` in the
order of `cases`. With `ray=None` it runs them here, one after the other. With `ray` a string
every case is a Ray task (one CPU each): `""` starts a local Ray instance on this machine (or
joins `$RAY_ADDRESS` when it is set), an address (`HOST:PORT`, `auto`) joins that cluster.

* Progress is aggregated here, on the driver: one stderr line per finished case
  (`label: 3/8 cases done ...`).
* A case whose task fails (its worker process died, its node was lost, or `fn` raised) is
  reported on stderr with the reason and submitted again, up to `retries` more times; a case
  that fails every time raises `SweepError` naming the case and the last reason. No case is
  lost silently: the sweep yields every case or stops with an error.
* `fn` and the cases are sent to the workers with cloudpickle (a function of a script is sent
  by value; the modules it imports must be importable there: `paths` are put on the
  workers' `sys.path` first, e.g. the script's folder).

Ray is optional (`pip install 'cpmp[ray]'`); it is imported only when `ray` is given, by
`connect`. Nothing else in `sitcalc` or `motion` imports it.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any, TypeVar

from sitcalc.errors import CpmpError
from sitcalc.tools.cli import count_argument

C = TypeVar("C")
R = TypeVar("R")

RETRIES = 2  # a failed case is submitted again this many times


class SweepError(CpmpError):
    """A case failed on every attempt, or Ray is missing or unreachable."""


def ray_module() -> Any:
    """The `ray` package, or a `SweepError` that says how to install it."""
    try:
        import ray
    except ImportError:
        raise SweepError(
            "--ray needs Ray: install it with pip install 'cpmp[ray]' (or pip install ray)"
        ) from None
    return ray


def connect(address: str = "", workers: int | None = None) -> Any:
    """Join the Ray cluster at `address`, or start a local instance when it is empty and
    `$RAY_ADDRESS` is not set (`workers`: its CPUs, default all of this machine's). Returns
    the `ray` module. Already connected: nothing to do."""
    ray = ray_module()
    if ray.is_initialized():
        return ray
    joining = bool(address) or bool(os.environ.get("RAY_ADDRESS", "").strip())
    options: dict[str, Any] = {
        "logging_level": "ERROR",
        "log_to_driver": False,
        "configure_logging": True,
    }
    if joining:
        if address:
            options["address"] = address
    else:  # "local": a new instance even when `ray start` runs on this machine
        options["address"] = "local"
        options["include_dashboard"] = False
        if workers is not None:
            options["num_cpus"] = int(workers)
    for attempt in (1, 2):
        try:
            ray.init(**options)
            return ray
        except Exception as error:  # noqa: BLE001 - Ray raises plain Exceptions too
            if not joining and attempt == 1 and "timed out during startup" in str(error):
                # Ray gives its node 30 s to start; a loaded machine can need more, and a
                # second start (its programs now in the page cache) is faster
                ray.shutdown()
                continue
            where = address or os.environ.get("RAY_ADDRESS", "") or "a local Ray instance"
            hint = "" if joining else (" (start one with `ray start --head` and pass its "
                                       "address: --ray HOST:PORT)")
            raise SweepError(f"cannot {'join the Ray cluster at ' if joining else 'start '}"
                             f"{where}: {str(error).strip().splitlines()[0]}{hint}") from None
    raise AssertionError("unreachable")  # pragma: no cover


def add_ray_options(parser: Any, what: str = "every case a Ray task") -> None:
    """`--ray [ADDRESS]` and `--ray-workers N` (argparse), the same for every command."""
    parser.add_argument(
        "--ray", nargs="?", const="", default=None, metavar="ADDRESS",
        help=f"run on Ray ({what}): without ADDRESS a local Ray instance (or the cluster "
        "of $RAY_ADDRESS), with one (HOST:PORT, auto) that cluster; pip install 'cpmp[ray]'")
    parser.add_argument(
        "--ray-workers", type=count_argument, default=None, metavar="N",
        help="--ray without a cluster: the local instance's CPUs, i.e. worker processes "
        "(default: all of this machine's)")


def connected_cpus() -> int | None:
    """The CPUs of the Ray cluster this process is connected to, None when it is not (Ray
    is not imported to find out)."""
    ray = sys.modules.get("ray")
    if ray is None or not ray.is_initialized():
        return None
    return cluster_cpus(ray)


def cluster_cpus(ray: Any) -> int:
    """The CPUs of the cluster Ray is connected to (at least 1)."""
    return max(1, int(ray.cluster_resources().get("CPU", 1)))


def _note(label: str, text: str) -> None:
    try:
        sys.stderr.write(f"{label}: {text}\n")
        sys.stderr.flush()
    except (OSError, ValueError):
        pass


def _reason(error: BaseException) -> str:
    """One line saying why a task failed (the case's own exception for an error in `fn`)."""
    cause = getattr(error, "cause", None)
    if isinstance(cause, BaseException):
        error = cause
    text = str(error).strip().splitlines()
    name = type(error).__name__
    return f"{name}: {text[0]}" if text else name


def _run_remote(paths: Sequence[str], fn_blob: bytes, case_blob: bytes) -> Any:
    """The task: put `paths` on sys.path, then run the pickled function on the pickled case."""
    from ray import cloudpickle

    for path in reversed(paths):
        if path not in sys.path:
            sys.path.insert(0, path)
    return cloudpickle.loads(fn_blob)(cloudpickle.loads(case_blob))


def run_cases(
    fn: Callable[[C], R],
    cases: Iterable[C],
    *,
    ray: str | None = None,
    workers: int | None = None,
    retries: int = RETRIES,
    paths: Sequence[str | os.PathLike[str]] = (),
    label: str = "sweep",
    describe: Callable[[C], str] = str,
    quiet: bool = False,
) -> Iterator[tuple[C, R]]:
    """Yield `(case, fn(case))` for every case, in order (see the module docstring)."""
    items = list(cases)
    if ray is None:
        for case in items:
            yield case, fn(case)
        return
    yield from _run_ray(fn, items, ray, workers, retries, [str(p) for p in paths], label,
                        describe, quiet)


def _run_ray(fn: Callable[[C], R], items: list[C], address: str, workers: int | None,
             retries: int, paths: list[str], label: str, describe: Callable[[C], str],
             quiet: bool) -> Iterator[tuple[C, R]]:
    ray = connect(address, workers)
    from ray import cloudpickle

    task = ray.remote(num_cpus=1, max_retries=0)(_run_remote)
    fn_ref = ray.put(cloudpickle.dumps(fn))
    blobs = [cloudpickle.dumps(case) for case in items]
    attempts = [0] * len(items)
    pending: dict[Any, int] = {}

    def submit(index: int) -> None:
        attempts[index] += 1
        pending[task.remote(paths, fn_ref, blobs[index])] = index

    for index in range(len(items)):
        submit(index)
    t0 = time.perf_counter()
    if not quiet:
        _note(label, f"{len(items)} cases as Ray tasks on {cluster_cpus(ray)} CPUs")
    done: dict[int, R] = {}
    retried = finished = 0
    emitted = 0
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        ref = ready[0]
        index = pending.pop(ref)
        try:
            done[index] = ray.get(ref)
        except ray.exceptions.RayError as error:
            reason = _reason(error)
            if attempts[index] > retries:
                for other in pending:
                    ray.cancel(other, force=True)
                raise SweepError(f"{label}: case {describe(items[index])} failed "
                                 f"{attempts[index]} times; last: {reason}") from None
            retried += 1
            _note(label, f"case {describe(items[index])} failed ({reason}); retrying it "
                  f"(attempt {attempts[index] + 1} of {retries + 1})")
            submit(index)
            continue
        finished += 1
        if not quiet:
            _note(label, f"{finished}/{len(items)} cases done ({describe(items[index])}, "
                  f"{time.perf_counter() - t0:.1f} s"
                  + (f", {retried} retried" if retried else "") + ")")
        while emitted in done:  # in order, as soon as every earlier case is in
            yield items[emitted], done.pop(emitted)
            emitted += 1
