"""What the motion commands (`cpmp roadmap`, `cpmp plan`, and both on pick-and-place worlds)
share: the `--theory` and `--facts` options of `cpmp roadmap`, `--ray`'s context, the plan
command's usage line and the end of its run."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from sitcalc.errors import CpmpError
from sitcalc.solving.result import Status
from sitcalc.tools.cli import all_models_result, expect_file, print_result, remove_stale_plan_file

USAGE = "cpmp plan THEORY.sc WORLD.toml"


def theory_option(args: argparse.Namespace) -> Any:
    """The checked theory of `cpmp roadmap --theory THEORY.sc`, or None without one."""
    if not args.theory:
        return None
    if not Path(args.theory).is_file():
        raise CpmpError(f"{args.theory}: no such file")
    expect_file(args.theory, "theory", "cpmp roadmap WORLD.toml --theory THEORY.sc")
    import sitcalc

    return sitcalc.load(args.theory)


def write_facts(path: str, text: str) -> None:
    """`cpmp roadmap --facts OUT.lp`: the facts written, the folder made if needed."""
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(text, encoding="utf-8")
    except OSError as error:
        raise CpmpError(f"{path}: cannot write: {error.strerror or error}") from None


def ray_context(args: argparse.Namespace) -> Any:
    """`motion.roadmaps.distributed.ray_roadmaps` for `--ray [ADDRESS]`, else a block that does
    nothing (Ray is imported only when asked for)."""
    import contextlib

    if getattr(args, "ray", None) is None:
        return contextlib.nullcontext()
    from motion.roadmaps.distributed import ray_roadmaps

    return ray_roadmaps(args.ray, getattr(args, "ray_workers", None))


def finish_plan(result: Any, args: argparse.Namespace, extra: dict[str, Any],
                seconds: dict[str, float], started: float) -> int:
    """The end of a `cpmp plan` run, on any world: without a plan, a plan file of an earlier
    run removed; the stages' seconds and the total (since `started`) in the report; the
    result printed (`--json`: the whole report). Returns the exit code."""
    if result.status is not Status.PLAN_FOUND and args.plan_file:
        remove_stale_plan_file(args.plan_file)
    seconds["total"] = time.perf_counter() - started
    extra["seconds"] = {k: round(v, 4) for k, v in seconds.items()}
    return print_result(all_models_result(result.result, args.models), args, extra)
