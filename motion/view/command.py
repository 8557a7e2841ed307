"""The `cpmp view` command: its options and `run_view`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from sitcalc.errors import CpmpError
from sitcalc.tools.cli_options import seconds_argument, whole_number


def register(subparsers: Any) -> None:
    """Add the `view` subcommand (entry point of the group `cpmp.commands`)."""
    from sitcalc.tools.cli import HELP_FORMAT, examples

    p = subparsers.add_parser(
        "view",
        help="look at a trajectory in 3D in the browser",
        description="Serve an interactive 3D view of a trajectory (viser): the robot, the "
        "obstacles and objects, movable obstacles appearing and vanishing with the state, a "
        "timeline over the frames and the plan's steps, and the current step's caption. Open "
        "the address it prints in a browser; Ctrl-C stops it.",
        formatter_class=HELP_FORMAT,
        epilog=examples(
            "cpmp view out/phone.json", "cpmp view out/glasshouse.json --step 3 --port 8081"
        ),
    )
    p.add_argument("trajectory", metavar="TRAJ.json", help="a trajectory (cpmp plan --out)")
    p.add_argument(
        "--world", metavar="WORLD.toml", help="the world (default: the one the trajectory names)"
    )
    p.add_argument(
        "--theory", metavar="THEORY.sc", help="the theory (default: the one the trajectory names)"
    )
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="the address to serve on (default 127.0.0.1, this machine only)",
    )
    p.add_argument(
        "--port",
        type=whole_number(1, 65535, "a port number"),
        default=8080,
        help="the port to serve on (default 8080; the next free one if taken)",
    )
    p.add_argument(
        "--step",
        type=whole_number(0, what="a step number"),
        default=0,
        metavar="K",
        help="show plan step K first (default 0, the start)",
    )
    p.add_argument(
        "--seconds",
        type=seconds_argument,
        default=None,
        metavar="S",
        help="stop after S seconds (default: serve until Ctrl-C)",
    )
    p.add_argument(
        "--open", action="store_true", help="open the address in the default web browser"
    )
    p.set_defaults(run=run_view)


def run_view(args: argparse.Namespace) -> int:
    from sitcalc.tools.cli import expect_file

    if not Path(args.trajectory).is_file():
        raise CpmpError(f"{args.trajectory}: no such file")
    usage = "cpmp view TRAJ.json [--world WORLD.toml] [--theory THEORY.sc]"
    expect_file(args.trajectory, "trajectory", usage)
    if args.world:
        expect_file(args.world, "world", usage)
    if args.theory:
        expect_file(args.theory, "theory", usage)
    try:
        import viser  # noqa: F401
    except ImportError:
        raise CpmpError(
            "cpmp view needs viser: pip install viser (or the project's 'view' extra)"
        ) from None
    from motion.view.model import load_model
    from motion.view.viewer import Viewer

    model = load_model(args.trajectory, args.world, args.theory)
    if args.step > model.n:
        raise CpmpError(f"--step {args.step}: the plan has {model.n} steps")
    viewer = Viewer(model, args.host, args.port)
    try:
        viewer.show(model.first_frame[args.step])
        sys.stdout.write(
            f"cpmp view: {viewer.url}  ({len(model.frames)} frames, "
            f"{model.n} steps; Ctrl-C stops)\n"
        )
        sys.stdout.flush()
        if args.open:
            import webbrowser

            webbrowser.open(viewer.url)
        viewer.run(args.seconds)
    finally:
        viewer.stop()
    return 0
