"""`cpmp plan THEORY.sc WORLD.toml` for a world with movable objects (docs/pick.md).

`motion.tools.plan_cli.run_plan` hands a world with `[[movable]]` objects to `run_pick_plan`: the
same options, stages and output (`--json`, `--out`, `--render`, `--plan-file`), with the
layered roadmap of `motion.pickplace.pick` in place of the single roadmap. `--factored` and `--gui`
(which need the single roadmap) are refused with a message saying why (exit 2).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from motion.tools.options import USAGE, finish_plan, ray_context, theory_option, write_facts
from sitcalc.errors import CpmpError
from sitcalc.solving.result import Status
from sitcalc.timers import timing
from sitcalc.tools import progress
from sitcalc.tools.cli import (
    UsageError,
    clingo_options,
    expect_file,
    solver_models,
)


def _note(text: str) -> None:
    reporter = progress.current()
    if reporter is not None:
        reporter.stage(text)


def run_pick_plan(args: argparse.Namespace) -> int:
    from motion.decoding.timing import limits_of, time_parameterize
    from motion.pickplace.pick import decode, load_pick_problem, plan, render_gif, validate
    from motion.pickplace.scene import PickScene
    from motion.quiet import silence_at_exit
    from motion.tools.outputs import write_plan_outputs

    if args.min_horizon > args.max_horizon:
        raise UsageError(
            f"--min-horizon {args.min_horizon} is larger than --max-horizon {args.max_horizon}"
        )
    if not Path(args.theory).is_file():
        raise CpmpError(f"{args.theory}: no such file")
    expect_file(args.theory, "theory", USAGE)
    expect_file(args.world, "world", USAGE)
    clingo_args = clingo_options(args)
    silence_at_exit()
    if args.factored:
        raise UsageError("--factored: not available for worlds with movable objects: factored "
                         "planning splits the theory over the facts of one roadmap, and pick "
                         "and place plans over several layers (one per held object and grasp) "
                         "joined by grasps; plan without --factored")
    if args.gui:
        raise UsageError("--gui: not available for worlds with movable objects: the GUI "
                         "replays one roadmap's world and cannot carry a held object in the "
                         "hand; use --render GIF, or --out TRAJ.json and `cpmp view TRAJ.json`")
    t_start = time.perf_counter()
    _note("loading the theory and the pick world, building or loading the layers")
    with ray_context(args):  # --ray: the free roadmap's checks as Ray tasks (docs/ray.md)
        problem = load_pick_problem(args.theory, args.world, backend=args.backend,
                                    use_cache=not args.no_cache, vertices=args.vertices)
    seconds: dict[str, float] = dict(problem.seconds)
    stats = problem.stats()

    def on_step(step: Any) -> None:
        reporter = progress.current()
        if reporter is not None:
            reporter.horizon(step)

    options: dict[str, Any] = {"max_horizon": args.max_horizon,
                               "min_horizon": args.min_horizon, "timeout": args.timeout,
                               "models": solver_models(args.models), "on_step": on_step,
                               "loop_check": not args.no_loop_check, "threads": args.threads}
    if clingo_args:
        options["clingo_args"] = clingo_args
    _note(f"layers: {len(stats['layers'])}, grasp configurations: "
          f"{stats['grasp_configurations']} (cache {stats['cache']}); solving")
    result = plan(problem, args.goal, **options)
    seconds.update(dict(result.seconds))
    extra: dict[str, Any] = {
        "trajectory": None,
        "roadmap": stats,
        "diagnostics": result.diagnostics.to_json(),
        "motion": {"start_region": result.start_region,
                   "steps": [s.to_json() for s in result.steps]},
    }
    validation: dict[str, Any] | None = None
    if result.status is Status.PLAN_FOUND:
        _note("decoding the plan into a trajectory")
        t0 = time.perf_counter()
        with PickScene(problem) as scene:  # the decoder checks in the scene the replay uses
            decoded = decode(problem, result, smooth=not args.no_smooth,
                             theory_path=args.theory, world_path=args.world, scene=scene)
            seconds["decode"] = time.perf_counter() - t0
            extra["localplan"] = {"waypoints": len(decoded.trajectory.waypoints),
                                  "roadmap_waypoints": decoded.raw_waypoints,
                                  "removed_edges": decoded.removed_edges,
                                  "layers": list(decoded.layers)}
            _note("validating the trajectory by replay")
            with timing("validate", seconds):
                report = validate(problem, decoded, scene=scene)  # raises ValidationError
        with timing("timing", seconds):
            traj = time_parameterize(decoded.trajectory, limits_of(problem.world), rate=args.rate)
        validation = {"validated": True, "states": report.states, "grasps": report.grasps,
                      "max_grasp_error": report.max_grasp_error,
                      "duration": traj.timing.duration if traj.timing else None}
        write_plan_outputs(args, result.result.plan, traj, extra)
        if args.render:
            _note(f"rendering {args.render}")
            with timing("render", seconds):
                render_gif(problem, decoded, args.render)
            extra["render"] = args.render
    extra["validation"] = validation
    code = finish_plan(result, args, extra, seconds, t_start)
    if not args.json:
        out = sys.stdout
        if result.diagnostics.message:
            out.write(f"diagnosis: {result.diagnostics.message}\n")
        if validation is not None:
            out.write(f"validated: yes ({validation['grasps']} grasps and releases, the held "
                      f"object within {validation['max_grasp_error'] * 1000:.2f} mm)\n")
        for key in ("trajectory", "render"):
            if extra.get(key):
                out.write(f"{key}: {extra[key]}\n")
        layers = ", ".join(f"{lay['layer']} {lay['vertices']}v/{lay['regions']}r"
                           for lay in stats["layers"])
        out.write(f"layers: {layers}; grasp configurations {stats['grasp_configurations']} "
                  f"(cache {stats['cache']})\n")
        out.write("seconds: " + ", ".join(f"{k} {v:.2f}" for k, v in extra["seconds"].items())
                  + "\n")
        out.flush()
    return code


def run_pick_roadmap(args: argparse.Namespace) -> int:
    """`cpmp roadmap WORLD.toml` for a world with movable objects: build (or load) the
    layered roadmap (the free layer and one per held object and grasp, the grasp
    configurations) and print each layer's size; `--theory` checks the theory against the
    world, `--facts` writes the layers' motion facts (what `cpmp plan` hands clingo beside
    encodings/pick.lp)."""
    import json

    from motion.pickplace.pick import (
        build_pick_layers,
        check_theory,
        layer_facts,
        layer_stats,
        read_pick_world,
    )
    from motion.pickplace.problem import pick_abstraction

    for given, option in ((args.efspace, "--efspace"), (args.no_split or None, "--no-split")):
        if given is not None:
            raise UsageError(f"{option}: not available for worlds with movable objects")
    t_start = time.perf_counter()
    _note(f"loading {args.world}")
    pick = read_pick_world(args.world)
    coverage: dict[str, Any] | None = None
    theory = theory_option(args)
    if theory is not None:
        check_theory(theory, pick)
        coverage = {"theory": str(theory.path), "shared_atoms": sorted(pick.atoms())}
    _note("the layers: from the cache or built")
    seconds: list[tuple[str, float]] = []
    with ray_context(args):
        layered, extractions = build_pick_layers(
            pick, backend=args.backend, use_cache=not args.no_cache, vertices=args.vertices,
            seed=args.seed, planner=args.planner, seconds=seconds)
    abstraction = pick_abstraction(pick, layered, extractions, theory)
    if args.facts:
        write_facts(args.facts, layer_facts(pick, abstraction))
    report = {"world": pick.world.file, "name": pick.world.name,
              "movables": [m.name for m in pick.movables],
              **layer_stats(pick, layered, extractions),
              "abstraction": abstraction.stats.to_json(),
              "coverage": coverage, "facts": args.facts,
              "stage_seconds": {k: round(v, 4) for k, v in seconds},
              "total_seconds": round(time.perf_counter() - t_start, 4)}
    if args.json:
        sys.stdout.write(json.dumps(report) + "\n")
    else:
        sys.stdout.write(_roadmap_text(report))
    sys.stdout.flush()
    return 0


def _roadmap_text(report: dict[str, Any]) -> str:
    lines = [f"world: {report['world']} ({report['name']}): movable objects "
             f"{', '.join(report['movables'])}; poses {', '.join(report['poses'])}"]
    for layer in report["layers"]:
        holds = ("holds nothing" if layer["object"] is None
                 else f"holds {layer['object']} by {layer['grasp']}")
        lines.append(f"layer {layer['layer']}: {holds}; vertices {layer['vertices']}, "
                     f"edges {layer['edges']}, regions {layer['regions']}, "
                     f"links {layer['links']}")
    rejected = {why: n for why, n in report["rejected_grasps"].items() if n}
    lines.append(f"grasp configurations: {report['grasp_configurations']} (cache "
                 f"{report['cache']})" + (f"; rejected {rejected}" if rejected else ""))
    if report["coverage"]:
        lines.append(f"theory {report['coverage']['theory']}: fits the world")
    if report["facts"]:
        lines.append(f"facts: {report['facts']}")
    lines.append(f"seconds: total {report['total_seconds']:.2f}")
    return "\n".join(lines) + "\n"
