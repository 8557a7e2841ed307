"""The files a `cpmp plan` run writes besides its report: the plan file and the trajectory.

Shared by the plan command (`motion/tools/plan_cli.py`) and its pick-and-place branch
(`motion/tools/pick_cli.py`), so both write, name and report them the same way.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from motion.decoding.trajectory import Trajectory, write_trajectory
from sitcalc.errors import CpmpError
from sitcalc.tools import progress
from sitcalc.tools.cli import write_plan_files


def write_plan_outputs(args: argparse.Namespace, plan: Sequence[str] | None, traj: Trajectory,
                       extra: dict[str, Any]) -> None:
    """`--plan-file` and `--out`: write what was asked for and record it in `extra`."""
    if args.plan_file:
        extra["plan_file"] = write_plan_files(args.plan_file, [list(plan or ())], ipc=False)[0]
    if args.out:
        reporter = progress.current()
        if reporter is not None:
            reporter.stage(f"writing {args.out}")
        try:
            write_trajectory(args.out, traj)
        except OSError as error:
            raise CpmpError(f"{args.out}: cannot write: {error.strerror or error}") from None
        extra["trajectory"] = args.out
