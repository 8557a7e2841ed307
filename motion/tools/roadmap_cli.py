"""`cpmp roadmap WORLD.toml`: build or load the roadmap, extract the CPMP facts, print statistics.

    cpmp roadmap WORLD.toml [--theory THEORY.sc] [--json] [--backend fast|pybullet|fcl]
                 [--no-cache] [--efspace CELL] [--facts OUT.lp]
                 [--vertices N] [--seed N] [--planner prm|prmstar|lazyprm] [--no-split]
                 [--ray [ADDRESS] [--ray-workers N]] [--progress | -q]

Each stage is announced on stderr, and the roadmap's build shows bars (`sitcalc.tools.progress`).

Registered through the entry-point group `cpmp.commands`
(`roadmap = "motion.tools.roadmap_cli:register"`).
Errors are `CpmpError`s (`WorldError`, `MotionError`); the `cpmp` driver prints them and
exits 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from motion.errors import MotionError, WorldError
from motion.tools.options import ray_context, theory_option, write_facts
from sitcalc.timers import timing
from sitcalc.tools import progress
from sitcalc.tools.cli import HELP_FORMAT, count_argument, examples, expect_file
from sitcalc.tools.cli_options import number_argument, whole_number
from sitcalc.tools.sweep import add_ray_options, connected_cpus

BACKENDS = ("fast", "pybullet", "fcl")


def register(subparsers: Any) -> None:
    """Add the `roadmap` subcommand (entry point of the group `cpmp.commands`)."""
    p = subparsers.add_parser(
        "roadmap",
        help="build or load a world's roadmap and extract its motion facts",
        description="Build (or load from the cache) the roadmap of a world, extract regions, "
        "links and transitions (docs/motion-facts.md) and print their statistics.",
        formatter_class=HELP_FORMAT,
        epilog=examples(
            "cpmp roadmap examples/phone/world.toml --theory examples/phone/phone_motion.sc",
            "cpmp roadmap examples/glasshouse/world.toml --json --facts out/glasshouse.lp",
        ),
    )
    p.add_argument("world", metavar="WORLD.toml", help="the world (docs/world.md)")
    p.add_argument("--theory", metavar="THEORY.sc",
                   help="check that the world labels every ground atom of the theory's shared "
                   "fluents")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--backend", choices=BACKENDS, default="fast",
                   help="collision backend (default: fast)")
    p.add_argument("--no-cache", action="store_true", help="always build; do not read or "
                   "write the roadmap cache")
    p.add_argument("--efspace", type=number_argument("a cell size in metres"), metavar="CELL",
                   help="also project to EF-Space with cubic hand cells of CELL metres")
    p.add_argument("--facts", metavar="OUT.lp", help="write the extracted facts to a file")
    p.add_argument("--vertices", type=count_argument, metavar="N",
                   help="override [roadmap] vertices")
    p.add_argument("--seed", type=whole_number(), metavar="N", help="override [roadmap] seed")
    p.add_argument("--planner", choices=("prm", "prmstar", "lazyprm"),
                   help="override [roadmap] planner")
    p.add_argument("--no-split", action="store_true",
                   help="keep edges whose label changes twice (extraction drops them) instead of "
                   "splitting them at the label runs")
    add_ray_options(p, "the roadmap's collision checks as Ray tasks, docs/ray.md")
    progress.add_progress_options(p)
    p.set_defaults(run=run_roadmap)


def _note(text: str) -> None:
    reporter = progress.current()
    if reporter is not None:
        reporter.stage(text)


def run_roadmap(args: argparse.Namespace) -> int:
    from motion.checkers import make_checker
    from motion.extraction.extract import extract
    from motion.extraction.shared import check_coverage
    from motion.pickplace.world import has_movables
    from motion.roadmaps.cache import load_or_build
    from motion.roadmaps.efspace import hand_positions, project
    from motion.roadmaps.roadmap import Settings
    from motion.tools.pick_cli import run_pick_roadmap
    from motion.world import load_world
    from sitcalc.compile.program import Program

    t_total = time.perf_counter()
    try:  # OMPL objects are released by the builder; this only guards the user's terminal
        from motion.quiet import silence_at_exit

        silence_at_exit()
    except ImportError:  # pragma: no cover - motion A's helper
        pass
    if not Path(args.world).is_file():
        raise WorldError(f"no world file {args.world!r}")
    expect_file(args.world, "world", "cpmp roadmap WORLD.toml [--theory THEORY.sc]")
    if has_movables(args.world):
        return run_pick_roadmap(args)
    _note(f"loading {args.world}")
    world = load_world(args.world)
    theory = theory_option(args)
    coverage = None if theory is None else check_coverage(theory, world)
    settings = Settings.from_world(
        world, vertices=args.vertices, seed=args.seed, planner=args.planner,
        split=False if args.no_split else None,
    )
    _note(f"roadmap: {settings.vertices} vertices, from the cache or built"
          + ("" if args.ray is None else " (checks on Ray)"))
    with ray_context(args):
        roadmap, info = load_or_build(
            world,
            lambda: make_checker(world, args.backend),
            settings,
            backend=args.backend,
            use_cache=not args.no_cache,
        )
    _note(f"roadmap: {roadmap.num_vertices} vertices, {roadmap.num_edges} edges "
          f"(cache {info.status}); extracting the motion facts")
    seconds: dict[str, float] = {}
    if info.hit:
        seconds["load"] = info.seconds
    else:
        seconds["build"] = info.seconds
        seconds.update({f"build.{k}": v for k, v in roadmap.stats.seconds})
    obstacles = [(o.name, o.condition_text or "") for o in world.movable_obstacles]
    graph = roadmap.graph()
    extraction = extract(graph, obstacles, world.label_atoms)
    ex_seconds = dict(extraction.stats.seconds)
    seconds["label"] = ex_seconds.get("label", 0.0)
    seconds["contract"] = ex_seconds.get("contract", 0.0)

    ef_data: dict[str, Any] | None = None
    cell = args.efspace if args.efspace is not None else world.roadmap.efspace
    if cell is not None:
        _note(f"projecting to EF-Space (cell {cell:g} m)")
        with timing("efspace", seconds):
            ef = project(graph, hand_positions(world, roadmap.vertices), cell)
            ef_extraction = extract(ef.graph, obstacles, world.label_atoms)
            if ef_extraction.facts() != extraction.facts():  # pragma: no cover - a bug
                raise MotionError("internal error: EF-Space changed the extracted facts")
        ef_data = {
            **ef.stats.to_json(),
            "regions_before": extraction.stats.regions,
            "regions_after": ef_extraction.stats.regions,
            "transition_edges_before": _direct_transition_edges(extraction),
            "transition_edges_after": ef_extraction.stats.transition_edges,
        }

    with timing("emit", seconds):
        program = extraction.add_to(Program())
        facts_text = program.part_text("base")
    if args.facts:
        write_facts(args.facts, facts_text + "\n")
    seconds["total"] = time.perf_counter() - t_total
    report = _report(args, world, roadmap, info, extraction, coverage, ef_data, seconds)
    if args.json:
        sys.stdout.write(json.dumps(report) + "\n")
    else:
        sys.stdout.write(_text(report))
    sys.stdout.flush()
    return 0


def _ray_report(args: argparse.Namespace) -> dict[str, Any] | None:
    """The shard times of a build made with --ray (None without --ray or on a cache hit)."""
    if getattr(args, "ray", None) is None:
        return None
    from motion.roadmaps.distributed import last_report

    return last_report()


def _direct_transition_edges(extraction: Any) -> int:
    return len({e for ids in extraction.map.transition_edges.values() for e in ids})


def _report(args: argparse.Namespace, world: Any, roadmap: Any, info: Any, extraction: Any,
            coverage: dict[str, Any] | None, ef_data: dict[str, Any] | None,
            seconds: dict[str, float]) -> dict[str, Any]:
    stats = extraction.stats
    switched = {atom: n for atom, n in stats.per_atom}
    return {
        "world": world.file,
        "name": world.name,
        "backend": args.backend,
        "settings": roadmap.settings.to_json(),
        "cache": {"status": info.status, "path": info.path},
        "vertices": roadmap.num_vertices,
        "edges": roadmap.num_edges,
        "regions": stats.regions,
        "links": stats.links,
        "transitions": stats.transitions,
        "transition_edges": _direct_transition_edges(extraction),
        "transitions_per_atom": switched,
        "never_switched": [a for a, n in switched.items() if n == 0],
        "ambiguous_edges": stats.ambiguous_edges,
        "pruned_regions": stats.pruned_regions,
        "start_region": extraction.start_region,
        "facts": len(extraction.facts()),
        "build": roadmap.stats.to_json(),
        "ray_cpus": connected_cpus(),
        "ray": _ray_report(args),
        "efspace": ef_data,
        "theory": coverage,
        "seconds": {k: round(v, 4) for k, v in seconds.items()},
    }


def _text(r: dict[str, Any]) -> str:
    s = r["settings"]
    lines = [
        f"world: {r['world']} ({r['name']})",
        f"roadmap: {s['planner']}, {s['vertices']} vertices, seed {s['seed']}, resolution "
        f"{s['resolution']:g}, {s['neighbours']} neighbours, backend {r['backend']}"
        + ("" if s["split"] else ", edges not split"),
        f"cache: {r['cache']['status']}" + (f" {r['cache']['path']}" if r["cache"]["path"] else ""),
        f"vertices: {r['vertices']}",
        f"edges: {r['edges']}",
        f"regions: {r['regions']} (start {r['start_region']}, {r['pruned_regions']} unreachable "
        "pruned)",
        f"links: {r['links']}",
        f"transitions: {r['transitions']} ({r['transition_edges']} roadmap edges; "
        f"{r['ambiguous_edges']} edges with several label changes dropped)",
        "transitions per shared atom (roadmap edges switching it):",
    ]
    for atom, n in r["transitions_per_atom"].items():
        lines.append(f"  {atom}: {n}" + ("  (never reached)" if n == 0 else ""))
    if r["efspace"] is not None:
        e = r["efspace"]
        lines.append(
            f"efspace (cell {e['cell']:g} m): vertices {e['vertices']} -> {e['nodes']} "
            f"({e['cells']} cells), edges {e['edges']} -> {e['node_edges']}, regions "
            f"{e['regions_before']} -> {e['regions_after']}, transition edges "
            f"{e['transition_edges_before']} -> {e['transition_edges_after']}"
        )
    if r["theory"] is not None:
        t = r["theory"]
        line = f"theory: {t['theory']}: all {len(t['shared_atoms'])} shared atoms are labeled"
        if t["unshared_labels"]:
            line += f"; labels not shared by the theory: {', '.join(t['unshared_labels'])}"
        lines.append(line)
    lines.append(f"facts: {r['facts']}")
    lines.append("seconds: " + ", ".join(f"{k} {v:.3f}" for k, v in r["seconds"].items()))
    return "\n".join(lines) + "\n"
