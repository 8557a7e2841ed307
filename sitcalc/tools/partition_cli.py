"""`cpmp partition THEORY.sc [WORLD.toml] [--json] [--heuristic min-fill|min-degree]`.

Prints PartitionKBtoTree's tree (the paper's figure 2): every node's fluents and local
actions, the fluents shared on every edge, and the width. Registered through the entry-point
group `cpmp.commands` (`partition = "sitcalc.tools.partition_cli:register"`).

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

from sitcalc.errors import CpmpError
from sitcalc.factored import HEURISTICS, partition
from sitcalc.tools import progress
from sitcalc.tools.cli import HELP_FORMAT, examples, expect_file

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
    from sitcalc import load

    for path in [args.theory] + ([args.world] if args.world else []):
        if not Path(path).is_file():
            raise PartitionUsageError(f"{path}: no such file")
    usage = "cpmp partition THEORY.sc [WORLD.toml]"
    expect_file(args.theory, "theory", usage)
    if args.world:
        expect_file(args.world, "world", usage)
    partition_world = _world_partitioner() if args.world else None
    reporter = progress.current()
    note = reporter.stage if reporter is not None else (lambda text: None)
    note(f"reading and checking {args.theory}")
    theory = load(args.theory)
    if partition_world is not None:
        note(f"the motion facts of {args.world} (building or loading its roadmap)")
        part = partition_world(theory, args.world, heuristic=args.heuristic, goal=args.goal)
    else:
        note(f"tree decomposition ({args.heuristic})")
        part = partition(theory, heuristic=args.heuristic, goal=args.goal)
    if args.json:
        sys.stdout.write(json.dumps(part.to_json()) + "\n")
    else:
        sys.stdout.write(part.render() + "\n")
    return EXIT_OK


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("partition",
                              help="partition a theory into a tree (PartitionKBtoTree)",
                              description="Partition a theory into a tree of sub-theories "
                              "(PartitionKBtoTree, docs/factored.md): each node's fluents and "
                              "local actions, the fluents shared on each edge, the width.",
                              formatter_class=HELP_FORMAT,
                              epilog=examples("cpmp partition examples/glasshouse/glasshouse.sc",
                                              "cpmp partition examples/glasshouse/glasshouse.sc "
                                              "examples/glasshouse/world.toml --json"))
    p.add_argument("theory", metavar="THEORY.sc", help="the theory file")
    p.add_argument("world", nargs="?", metavar="WORLD.toml", default=None,
                   help="a world: partition BAT' with its regions and transitions")
    p.add_argument("--heuristic", choices=HEURISTICS, default="min-fill",
                   help="tree decomposition heuristic (default min-fill)")
    p.add_argument("--goal", metavar="FORMULA", help="replace the file's goals")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    progress.add_progress_options(p)
    p.set_defaults(run=run_partition)
