"""`cpmp partition THEORY.sc [WORLD.toml] [--json] [--heuristic min-fill|min-degree]`.

Prints PartitionKBtoTree's tree (the paper's figure 2): every node's fluents and local
actions, the fluents shared on every edge, and the width. Registered through the entry-point
group `cpmp.commands` (`partition = "sitcalc.partition_cli:register"`).

A world file is accepted only when a motion hook is installed (the CPMP layer provides
`motion.cpmp.partition_hook(theory, world_path)`, returning extra cliques of ground fluent
atoms for regions and transitions); until then it is an error (exit 2).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from .errors import CpmpError
from .factored import HEURISTICS, MotionHook, partition

EXIT_OK = 0


class PartitionUsageError(CpmpError):
    """A usage error of `cpmp partition` (missing file, world without motion hook)."""


def _motion_hook(world: str) -> MotionHook:
    try:
        from motion import cpmp as motion_cpmp  # type: ignore[attr-defined]
    except Exception:  # noqa: BLE001 - the CPMP layer is optional and may be missing
        motion_cpmp = None
    hook = getattr(motion_cpmp, "partition_hook", None) if motion_cpmp is not None else None
    if hook is None:
        raise PartitionUsageError(
            f"{world}: world partitions arrive with the CPMP layer (motion.cpmp.partition_hook "
            "is not available yet); run cpmp partition THEORY.sc without the world")

    def run(theory: Any) -> Any:
        return hook(theory, world)

    return run


def run_partition(args: argparse.Namespace) -> int:
    from . import load

    for path in [args.theory] + ([args.world] if args.world else []):
        if not Path(path).is_file():
            raise PartitionUsageError(f"{path}: no such file")
    hook = _motion_hook(args.world) if args.world else None
    theory = load(args.theory)
    part = partition(theory, heuristic=args.heuristic, goal=args.goal, motion_hook=hook)
    if args.json:
        sys.stdout.write(json.dumps(part.to_json()) + "\n")
    else:
        sys.stdout.write(part.render() + "\n")
    return EXIT_OK


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("partition",
                              help="partition a theory into a tree (PartitionKBtoTree)")
    p.add_argument("theory", metavar="THEORY.sc")
    p.add_argument("world", nargs="?", metavar="WORLD.toml", default=None,
                   help="a world (needs the CPMP layer's motion hook)")
    p.add_argument("--heuristic", choices=HEURISTICS, default="min-fill",
                   help="tree decomposition heuristic (default min-fill)")
    p.add_argument("--goal", metavar="FORMULA", help="replace the file's goals")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run_partition)
