"""The kitchen (pick and place, issue 29) as a user runs it, beside PDDLStream's anchor.

    python benchmarks/kitchen.py [--repeats N] [--skip-empty] [--goals 1,2]
    python benchmarks/kitchen.py --layers [--vertices N]

For each kitchen goal, the installed `cpmp plan THEORY WORLD --json` as a whole process:
once with an empty roadmap cache (a fresh `CPMP_CACHE_DIR`), then `--repeats` times with the
cache filled (median). Printed: wall seconds, the stages the command reports (roadmap, solve,
decode, validate), the plan length, and the ratios against PDDLStream's kuka example, which is
not on the package index (it needs a build of its own planner): measured on a machine like
this one at 0.42 s median planning and about 1.9 s wall in all. Results go to
benchmarks/results/kitchen.json.

`--layers`: how a held layer is checked (docs/pick.md), the choice measured: the kitchen's
layers built without the cache once with each `held_check` of `motion.picklayers.build_layers`
("full": the robot with the object attached; "attached": the attached object alone, the
robot's contacts from the free layer), in this process: seconds of the held layers, CPU
seconds in all, and the edges each keeps (what "attached" misses: the held object meeting the
arm). Results go to benchmarks/results/kitchen_layers.json. No assertions: numbers to read.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from results import record  # noqa: E402

KITCHEN = ROOT / "examples" / "kitchen"
GOALS = {
    "1": ("goal 1: a cooked, b in the way", KITCHEN / "kitchen.sc", KITCHEN / "world.toml"),
    "2": ("goal 2: three blocks rearranged", KITCHEN / "kitchen_three.sc",
          KITCHEN / "world_three.toml"),
}
PDDLSTREAM = {"planning": 0.42, "wall": 1.9}  # kuka example, median planning / wall (s)


def _cpmp() -> list[str]:
    found = Path(sys.executable).with_name("cpmp")
    if found.is_file():
        return [str(found)]
    which = shutil.which("cpmp")
    return [which] if which else [sys.executable, "-m", "sitcalc.cli"]


def _run(theory: Path, world: Path, cache: Path) -> dict[str, Any]:
    env = dict(os.environ, CPMP_CACHE_DIR=str(cache))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    run = subprocess.run([*_cpmp(), "plan", str(theory), str(world), "--json", "-q"],
                         capture_output=True, text=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if run.returncode != 0:
        raise SystemExit(f"cpmp plan {theory.name} failed ({run.returncode}): {run.stderr}")
    data = json.loads(run.stdout)
    return {"wall": wall, "cpu": cpu, "seconds": data["seconds"], "plan": data["plan"],
            "validated": bool(data["validation"] and data["validation"]["validated"]),
            "layers": data["roadmap"]["layers"]}


def layers(vertices: int | None) -> int:
    sys.path.insert(0, str(ROOT))
    from motion.picklayers import HELD_CHECKS, build_layers
    from motion.pickworld import load_pick_world
    from motion.roadmap import Settings

    pick = load_pick_world(KITCHEN / "world.toml")
    settings = Settings.from_world(pick.world, vertices=vertices)
    rows = []
    for mode in HELD_CHECKS:
        with tempfile.TemporaryDirectory(prefix="cpmp-layers-") as tmp:
            os.environ["CPMP_CACHE_DIR"] = tmp
            t0, c0 = time.perf_counter(), time.process_time()
            built = build_layers(pick, settings, use_cache=False, progress=False,
                                 held_check=mode)
            rows.append({"held_check": mode, "wall": round(time.perf_counter() - t0, 2),
                         "cpu": round(time.process_time() - c0, 2),
                         "held_layers_s": round(dict(built.seconds)["held_roadmaps"], 2),
                         "edges": [lr.roadmap.num_edges for lr in built.layers]})
    print(f"{'held_check':10} {'held layers s':>13} {'wall s':>7} {'cpu s':>6}  edges per layer")
    for r in rows:
        print(f"{r['held_check']:10} {r['held_layers_s']:>13.2f} {r['wall']:>7.2f} "
              f"{r['cpu']:>6.2f}  {r['edges']}")
    path = record("kitchen_layers", rows, settings={"vertices": settings.vertices})
    print(f"written {path.relative_to(ROOT)}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layers", action="store_true",
                        help="measure the held layers' two checks instead")
    parser.add_argument("--vertices", type=int, default=None)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--skip-empty", action="store_true",
                        help="only the cached runs (the cache of the default directory)")
    parser.add_argument("--goals", default="1,2")
    args = parser.parse_args(argv)
    if args.layers:
        return layers(args.vertices)
    subprocess.run([sys.executable, "-m", "compileall", "-q", "sitcalc", "motion"], cwd=ROOT,
                   check=False)
    rows = []
    for key in args.goals.split(","):
        title, theory, world = GOALS[key]
        with tempfile.TemporaryDirectory(prefix="cpmp-kitchen-") as tmp:
            cache = Path(tmp) if not args.skip_empty else Path(
                os.environ.get("CPMP_CACHE_DIR", Path.home() / ".cache" / "cpmp"))
            empty = None if args.skip_empty else _run(theory, world, cache)
            cached = [_run(theory, world, cache) for _ in range(args.repeats)]
        walls = [c["wall"] for c in cached]
        solve = statistics.median(c["seconds"].get("solve", 0.0) for c in cached)
        row = {
            "goal": title,
            "actions": len(cached[0]["plan"]),
            "validated": all(c["validated"] for c in cached),
            "empty_cache_wall": None if empty is None else round(empty["wall"], 2),
            "empty_cache_cpu": None if empty is None else round(empty["cpu"], 2),
            "empty_cache_roadmap": None if empty is None else empty["seconds"].get("roadmap"),
            "cached_cpu_median": round(statistics.median(c["cpu"] for c in cached), 3),
            "cached_wall_median": round(statistics.median(walls), 3),
            "cached_wall_min": round(min(walls), 3),
            "solve_median": round(solve, 3),
            "stages_median": {k: round(statistics.median(c["seconds"].get(k, 0.0)
                                                        for c in cached), 3)
                              for k in cached[0]["seconds"]},
            "layers": [(lay["layer"], lay["vertices"], lay["regions"])
                       for lay in cached[0]["layers"]],
            "vs_pddlstream_wall": round(statistics.median(walls) / PDDLSTREAM["wall"], 2),
            "vs_pddlstream_planning": round(solve / PDDLSTREAM["planning"], 2),
        }
        rows.append(row)
    print(f"{'case':36} {'actions':>7} {'empty s':>8} {'(cpu)':>6} {'cached s':>9} "
          f"{'(cpu)':>6} {'solve s':>8} {'x wall':>7} {'x plan':>7}")
    print(f"{'PDDLStream kuka (anchor, elsewhere)':36} {'':>7} {'':>8} {'':>6} "
          f"{PDDLSTREAM['wall']:>9.2f} {'':>6} {PDDLSTREAM['planning']:>8.2f} {1:>7.2f} "
          f"{1:>7.2f}")
    for r in rows:
        empty = "-" if r["empty_cache_wall"] is None else f"{r['empty_cache_wall']:.1f}"
        ecpu = "-" if r["empty_cache_cpu"] is None else f"{r['empty_cache_cpu']:.1f}"
        print(f"{r['goal']:36} {r['actions']:>7} {empty:>8} {ecpu:>6} "
              f"{r['cached_wall_median']:>9.2f} {r['cached_cpu_median']:>6.2f} "
              f"{r['solve_median']:>8.2f} {r['vs_pddlstream_wall']:>7.2f} "
              f"{r['vs_pddlstream_planning']:>7.2f}")
    for r in rows:
        print(f"{r['goal']}: stages (cached, median) {r['stages_median']}")
    path = record("kitchen", rows, settings={"repeats": args.repeats,
                                              "pddlstream_anchor": PDDLSTREAM})
    print(f"written {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
