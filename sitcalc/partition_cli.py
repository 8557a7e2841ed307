"""`cpmp partition THEORY.sc [WORLD.toml] [--json] [--heuristic min-fill|min-degree]`.

Prints PartitionKBtoTree's tree (the paper's figure 2): every node's fluents and local
actions, the fluents shared on every edge, and the width. Registered through the entry-point
group `cpmp.commands` (`partition = "sitcalc.partition_cli:register"`).

With a world, the partition is the motion layer's (`sitcalc` never imports `motion`): it is
found through the entry-point group `cpmp.partition_world` (entry point `world`, a function
`partition_world(theory, world_path, *, heuristic, goal) -> Partition`: the theory restricted
to the actions the world's roadmap can realize, plus the world's regions and transitions as
extra cliques). Without it a world is an error (exit 2).
"""

from __future__ import annotations

import argparse
import json
import sys
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from .errors import CpmpError
from .factored import HEURISTICS, partition

EXIT_OK = 0


class PartitionUsageError(CpmpError):
    """A usage error of `cpmp partition` (missing file, world without motion hook)."""


def _world_partitioner() -> Any:
    for entry in entry_points(group="cpmp.partition_world", name="world"):
        return entry.load()
    raise PartitionUsageError("partitions with a world need the motion layer (the entry point "
                              "cpmp.partition_world is not installed); run cpmp partition "
                              "THEORY.sc without the world")


def run_partition(args: argparse.Namespace) -> int:
    from . import load

    for path in [args.theory] + ([args.world] if args.world else []):
        if not Path(path).is_file():
            raise PartitionUsageError(f"{path}: no such file")
    partition_world = _world_partitioner() if args.world else None
    theory = load(args.theory)
    if partition_world is not None:
        part = partition_world(theory, args.world, heuristic=args.heuristic, goal=args.goal)
    else:
        part = partition(theory, heuristic=args.heuristic, goal=args.goal)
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
                   help="a world: partition BAT' with its regions and transitions")
    p.add_argument("--heuristic", choices=HEURISTICS, default="min-fill",
                   help="tree decomposition heuristic (default min-fill)")
    p.add_argument("--goal", metavar="FORMULA", help="replace the file's goals")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run_partition)
