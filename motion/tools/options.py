"""What the motion commands (`cpmp roadmap`, `cpmp plan`, and both on pick-and-place worlds)
share: the `--theory` and `--facts` options of `cpmp roadmap`, `--ray`'s context, the plan
command's usage line."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from sitcalc.errors import CpmpError
from sitcalc.tools.cli import expect_file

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
