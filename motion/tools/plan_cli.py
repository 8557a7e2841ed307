"""`cpmp plan THEORY.sc WORLD.toml`: plan with motion, decode, validate, show.

    cpmp plan THEORY.sc WORLD.toml [--goal F] [--max-horizon N] [--min-horizon N]
              [--timeout S] [--models N] [--json] [--out TRAJ.json] [--rate HZ]
              [--render OUT.gif] [--gui] [--plan-file F] [--backend fast|pybullet|fcl]
              [--no-cache] [--vertices N] [--factored [--depth N]] [--ray [ADDRESS]]
              [--progress | -q]

Stages: load the theory and the world, build (or load from the cache) the roadmap, extract
the motion facts, diagnose (invalidated actions, before solving), solve the combination
T(ATM, BAT) (motion/planning/cpmp.py), decode the plan into a trajectory
(motion/decoding/localplan.py), time
it under the robot's limits (motion/decoding/timing.py), validate it by replay
(motion/validation/validate.py),
write it (`--out`), render it (`--render`, `--gui`). A plan is reported as found only after
it validated. Each stage is announced on stderr (`sitcalc.tools.progress`).

Registered through the entry-point group `cpmp.commands`
(`plan = "motion.tools.plan_cli:register"`).
Exit codes as for `cpmp solve`: 0 plan found (and validated), 1 no plan / time-out, 2 any
error (a failed validation included), message on stderr without traceback.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
import time
from pathlib import Path
from typing import Any

from motion.errors import WorldError
from motion.tools.options import USAGE, finish_plan, ray_context
from sitcalc.errors import CpmpError
from sitcalc.solving.result import Status
from sitcalc.timers import timing
from sitcalc.tools import progress
from sitcalc.tools.cli import (
    HELP_FORMAT,
    UsageError,
    add_solve_options,
    clingo_options,
    count_argument,
    examples,
    expect_file,
    solver_models,
)
from sitcalc.tools.cli_options import number_argument
from sitcalc.tools.sweep import add_ray_options

BACKENDS = ("fast", "pybullet", "fcl")


def register(subparsers: Any) -> None:
    """Add the `plan` subcommand (entry point of the group `cpmp.commands`)."""
    from motion.decoding.timing import DEFAULT_RATE

    p = subparsers.add_parser(
        "plan",
        help="plan with motion: a validated joint trajectory that achieves the goal",
        description="Combine a theory with a world's roadmap (CPMP), find a shortest plan the "
        "robot can realize, decode it into a joint trajectory, time it under the robot's "
        "velocity and acceleration limits and validate it by replay.",
        formatter_class=HELP_FORMAT,
        epilog=examples(
            "cpmp plan examples/phone/phone_motion.sc examples/phone/world.toml "
            "--out out/phone.json --render out/phone.gif",
            "cpmp view out/phone.json",
        ),
    )
    p.add_argument("theory", metavar="THEORY.sc", help="the theory (its shared fluents are "
                   "the world's labels)")
    p.add_argument("world", metavar="WORLD.toml", help="the world (docs/world.md)")
    add_solve_options(p)
    p.add_argument("--out", metavar="TRAJ.json",
                   help="write the timed trajectory (JSON, docs/cpmp.md 'Trajectory file'); "
                   "the folder is made if needed")
    p.add_argument("--rate", type=number_argument("a rate in Hz", zero=True),
                   default=DEFAULT_RATE, metavar="HZ",
                   help=f"samples a second written with the trajectory (default "
                   f"{DEFAULT_RATE:g}; 0: waypoint times only)")
    p.add_argument("--render", metavar="OUT.gif", help="render the trajectory to a GIF")
    p.add_argument("--gui", action="store_true", help="play the trajectory in pybullet's window")
    p.add_argument("--backend", choices=BACKENDS, default="fast",
                   help="collision backend of the roadmap and the decoder (default: fast)")
    p.add_argument("--no-cache", action="store_true",
                   help="always build the roadmap; do not read or write the cache")
    p.add_argument("--vertices", type=count_argument, metavar="N",
                   help="override [roadmap] vertices")
    p.add_argument("--no-smooth", action="store_true", help="keep the roadmap path as it is")
    p.add_argument("--no-loop-check", action="store_true",
                   help="skip the solver's loop-free termination test (faster on big roadmaps; "
                   "no UNSOLVABLE then, only NO_PLAN_WITHIN_HORIZON)")
    p.add_argument("--factored", action="store_true",
                   help="FactoredPlan over a tree decomposition (plans may be longer)")
    p.add_argument("--depth", type=count_argument, default=2, metavar="N",
                   help="with --factored: at most N interactions per node; depths 1..N are "
                   "tried in turn (default 2)")
    add_ray_options(p, "the roadmap's collision checks as Ray tasks, docs/ray.md")
    p.set_defaults(run=run_plan)


def _note(text: str) -> None:
    """A stage line on stderr (`sitcalc.tools.progress`: live, plain or none)."""
    reporter = progress.current()
    if reporter is not None:
        reporter.stage(text)


def _parent(path: str) -> None:
    """Make the folder an output file goes to (`--out out/phone.json` on a fresh clone)."""
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise CpmpError(f"{path}: cannot make its folder: {error.strerror or error}") from None


def _factored_module() -> Any:
    """The factored planner with motion: `motion.planning.factored.plan(problem, goal, **options)`
    returning a `CpmpResult`. (`sitcalc.factored` plans the logic only.)"""
    if importlib.util.find_spec("motion.planning.factored") is None:
        return None
    module = importlib.import_module("motion.planning.factored")
    return module if hasattr(module, "plan") else None


def run_plan(args: argparse.Namespace) -> int:
    from motion.pickplace.world import has_movables

    if Path(args.world).is_file() and has_movables(args.world):
        # pick and place: the layered roadmap of motion/pickplace/pick.py (motion/tools/pick_cli.py)
        from motion.tools.pick_cli import run_pick_plan

        return run_pick_plan(args)
    from motion.decoding.timing import limits_of, time_parameterize
    from motion.planning.cpmp import diagnose, load_problem, plan
    from motion.render import render_gif, show_gui
    from motion.tools.outputs import write_plan_outputs
    from motion.validation.validate import validate

    if args.min_horizon > args.max_horizon:
        raise UsageError(
            f"--min-horizon {args.min_horizon} is larger than --max-horizon {args.max_horizon}"
        )
    factored = None
    if args.factored:
        factored = _factored_module()
        if factored is None:
            logic = importlib.util.find_spec("sitcalc.factored") is not None
            raise UsageError("--factored: factored planning with motion is not available yet"
                             + (" (sitcalc.factored plans the logic only)" if logic else ""))
    if not Path(args.theory).is_file():
        raise CpmpError(f"{args.theory}: no such file")
    if not Path(args.world).is_file():
        raise WorldError(f"no world file {args.world!r}")
    expect_file(args.theory, "theory", USAGE)
    expect_file(args.world, "world", USAGE)
    clingo_args = clingo_options(args)
    try:
        from motion.quiet import silence_at_exit

        silence_at_exit()
    except ImportError:  # pragma: no cover
        pass

    t_start = time.perf_counter()
    _note("loading the theory and the world, building or loading the roadmap")
    with ray_context(args):
        problem = load_problem(args.theory, args.world, backend=args.backend,
                               use_cache=not args.no_cache, vertices=args.vertices)
    seconds: dict[str, float] = dict(problem.seconds)
    stats = problem.roadmap_stats()
    _note(f"roadmap: {stats['vertices']} vertices, {stats['regions']} regions, "
          f"{stats['transitions']} transitions (cache {stats['cache']}); solving")
    with timing("diagnose", seconds):
        diagnostics = diagnose(problem)
    if diagnostics.invalidated and not args.json:
        names = ", ".join(a.action for a in diagnostics.invalidated)
        sys.stderr.write(f"cpmp plan: note: no transition of the roadmap can realize {names}\n")

    def on_step(step: Any) -> None:
        reporter = progress.current()
        if reporter is not None:
            reporter.horizon(step)

    options = {"max_horizon": args.max_horizon, "min_horizon": args.min_horizon,
               "timeout": args.timeout, "models": solver_models(args.models),
               "on_step": on_step, "loop_check": not args.no_loop_check,
               "threads": args.threads}
    if clingo_args:
        options["clingo_args"] = clingo_args
    if factored is not None:
        result = factored.plan(problem, args.goal, diagnostics=diagnostics, depth=args.depth,
                               **options)
    else:
        result = plan(problem, args.goal, diagnostics=diagnostics, **options)
    seconds.update(dict(result.seconds))

    extra: dict[str, Any] = {
        "trajectory": None,
        "roadmap": problem.roadmap_stats(),
        "diagnostics": result.diagnostics.to_json(),
        "motion": {"start_region": result.start_region,
                   "steps": [s.to_json() for s in result.steps]},
    }
    validation: dict[str, Any] | None = None
    traj = None
    if result.status is Status.PLAN_FOUND:
        from motion.decoding.localplan import local_plan

        _note("decoding the plan into a trajectory")
        with timing("decode", seconds):
            traj, lp_stats = local_plan(problem, result, smooth=not args.no_smooth,
                                        theory_path=args.theory, world_path=args.world)
        extra["localplan"] = lp_stats.to_json()
        _note("timing the trajectory under the robot's limits")
        with timing("timing", seconds):
            traj = time_parameterize(traj, limits_of(problem.world), rate=args.rate)
        _note("validating the trajectory by replay")
        with timing("validate", seconds):
            report = validate(traj, problem.theory, problem.world)  # raises ValidationError
        validation = {"validated": True, "states": report.states,
                      "label_changes": report.label_changes,
                      "resolution": report.resolution, "backend": report.backend,
                      "duration": report.duration, "samples": report.samples}
        write_plan_outputs(args, result.result.plan, traj, extra)
        if args.render:
            _note(f"rendering {args.render}")
            _parent(args.render)
            with timing("render", seconds):
                render_gif(traj, problem.world, args.render, theory=problem.theory)
            extra["render"] = args.render
        if args.gui:
            show_gui(traj, problem.world, theory=problem.theory)
    extra["validation"] = validation
    code = finish_plan(result, args, extra, seconds, t_start)
    if not args.json:
        _print_text(result, extra)
    return code


def _print_text(result: Any, extra: dict[str, Any]) -> None:
    out = sys.stdout
    diag = extra["diagnostics"]
    if diag.get("invalidated_actions"):
        out.write("invalidated actions (no transition realizes them): "
                  + ", ".join(a["action"] for a in diag["invalidated_actions"]) + "\n")
    if diag.get("message"):
        out.write(f"diagnosis: {diag['message']}\n")
    if extra.get("validation") is not None:
        v = extra["validation"]
        out.write("validated: " + ("yes" if v.get("validated") else f"no ({v.get('reason')})")
                  + "\n")
        if v.get("duration") is not None:
            out.write(f"duration: {v['duration']:.2f} s (timed under the robot's limits, at "
                      "rest at each waypoint)\n")
    if extra.get("trajectory"):
        out.write(f"trajectory: {extra['trajectory']}\n")
    if extra.get("render"):
        out.write(f"render: {extra['render']}\n")
    r = extra["roadmap"]
    out.write(f"roadmap: {r['vertices']} vertices, {r['edges']} edges, {r['regions']} regions, "
              f"{r['transitions']} transitions (cache {r['cache']})\n")
    out.write("seconds: " + ", ".join(f"{k} {v:.2f}" for k, v in extra["seconds"].items())
              + "\n")
    out.flush()
