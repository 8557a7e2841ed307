"""Collision-check throughput, roadmap build + extraction time and memory, 2..9 joints.

    python benchmarks/roadmap.py [--vertices N] [--table-vertices N] [--skip-table]
                                 [--json OUT.json]
    python benchmarks/roadmap.py --world WORLD.toml [--vertices N] [--edge-vertices N]
    (either form) [--against CHECKOUT]

`--against CHECKOUT` (both modes): the collision-check rows are measured a second time, in
the same run, with the code of another checkout (say `/work/main`; its `motion` and
`sitcalc` first on the path, this script's measuring code), printed side by side with the
ratio of this checkout's rate to the other's.

`--world`: one world (URDF or generated), side by side in one run: a naive pybullet loop
(resetJointState per joint, getClosestPoints per scene body, one configuration at a time),
each backend's `contact_arrays` on random states, the roadmap's batched edge checks
(`check_edges` over the edges of a `--edge-vertices` roadmap, one process) and a fresh
build + extract at `--vertices` (default 2,000); states per second and the ratios against
the naive loop; written to benchmarks/results/roadmap_<world name>.json.

1. Collision checks per second on the phone world for each backend (`contact_arrays` on
   random configurations), for the roadmap's own path (`check_edges`: the interpolated states
   of many edges in one batch, as the builder runs it, serial and forked), and for a naive
   loop that sets every joint with pybullet's `resetJointState` and asks `getContactPoints`
   one configuration at a time. Ratios are against the naive loop (target: >= 10x).
2. Build + extract of the phone world at `--vertices` (default 80,000, the paper's), each in a
   fresh process, without the cache: seconds per stage and peak resident memory (the process
   and its forked edge-check workers, `getrusage`).
3. The table for the 2..9-joint variants (`examples/phone/world_j*.toml`): vertices, edges,
   regions, transitions, transition edges, seconds.

No assertions: numbers to read and compare between commits.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))
if os.environ.get("CPMP_BENCH_CODE"):  # --against: this run measures another checkout's code
    sys.path.insert(0, os.environ["CPMP_BENCH_CODE"])

import numpy as np  # noqa: E402

PHONE = ROOT / "examples" / "phone" / "world.toml"


# --------------------------------------------------------------------------- throughput


def _rate(fn: Any, count: int, budget: float = 3.0) -> float:
    """States per second of `fn(count)` repeated for about `budget` seconds."""
    done = 0
    t0 = time.perf_counter()
    while True:
        fn(count)
        done += count
        elapsed = time.perf_counter() - t0
        if elapsed >= budget:
            return done / elapsed


def naive_pybullet_rate(world: Any, qs: np.ndarray, budget: float = 3.0) -> float:
    """One configuration at a time: resetJointState per joint, then contact queries."""
    from motion.quiet import import_pybullet, silenced
    from motion.world.robot import Kinematics, matrix_quaternion, robot_urdf_path, rpy_matrix

    p = import_pybullet()
    with silenced((1, 2)):
        cid = p.connect(p.DIRECT)
        robot = p.loadURDF(str(robot_urdf_path(world.robot)), basePosition=world.robot.base.xyz,
                           useFixedBase=True, physicsClientId=cid)
    for thing in list(world.obstacles) + list(world.objects):
        shape = getattr(thing, "shape", None)
        half = [s / 2 for s in (shape.size if shape is not None else thing.size)]
        if shape is not None and shape.kind != "box":
            continue  # the phone world has boxes only
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        p.createMultiBody(0.0, col, basePosition=thing.pose.xyz,
                          baseOrientation=matrix_quaternion(rpy_matrix(thing.pose.rpy)),
                          physicsClientId=cid)
    joints = list(Kinematics(world.robot).model.movable)
    done = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < budget:
        for q in qs:
            for joint, value in zip(joints, q.tolist(), strict=True):
                p.resetJointState(robot, joint, value, physicsClientId=cid)
            p.performCollisionDetection(physicsClientId=cid)
            hit = bool(p.getContactPoints(bodyA=robot, physicsClientId=cid))
            del hit
            done += 1
            if done % 256 == 0 and time.perf_counter() - t0 >= budget:
                break
    elapsed = time.perf_counter() - t0
    p.disconnect(physicsClientId=cid)
    return done / elapsed


def _backend_rows(world: Any, rng: np.random.Generator) -> list[tuple[str, float]]:
    """States per second of each backend's `contact_arrays` on random states of `world`."""
    from motion.checkers import make_checker

    rows: list[tuple[str, float]] = []
    for backend in ("fast", "fcl", "pybullet"):
        checker = make_checker(world, backend)
        size = 4096 if backend == "fast" else 256
        qs = rng.uniform(checker.lower, checker.upper, (size, checker.dof))
        checker.contact_arrays(qs[:8])  # warm up
        rows.append((f"{backend} backend, contact_arrays on random states",
                     _rate(lambda n, c=checker, q=qs: c.contact_arrays(q[:n]), size)))
        checker.close()
    return rows


def throughput() -> list[tuple[str, float]]:
    from motion.checkers import make_checker
    from motion.roadmaps.roadmap import Settings, build_roadmap, check_edges
    from motion.world import load_world

    world = load_world(PHONE)
    rng = np.random.default_rng(0)
    rows = _backend_rows(world, rng)
    checker = make_checker(world, "fast")
    roadmap = build_roadmap(world, checker, Settings.from_world(world, vertices=4000),
                            progress=False, split=False)
    edges = roadmap.edges
    for workers in (1, 2):
        t0 = time.perf_counter()
        *_, states = check_edges(checker, roadmap.vertices, edges, roadmap.vertex_labels,
                                 roadmap.vertex_movable, roadmap.settings.resolution,
                                 workers=workers)
        rows.append((f"roadmap edge checks (fast, batched over edges, {workers} process"
                     f"{'es' if workers > 1 else ''})", states / (time.perf_counter() - t0)))
    qs = rng.uniform(checker.lower, checker.upper, (512, checker.dof))
    rows.append(("naive pybullet loop (resetJointState + getContactPoints)",
                 naive_pybullet_rate(world, qs)))
    return rows


def naive_world_rate(world: Any, qs: np.ndarray, budget: float = 3.0) -> float:
    """The loop a user writes for any world: the scene loaded once (as the pybullet
    backend loads it), then per configuration resetJointState for every joint and
    getClosestPoints(robot, body, 0) for every scene body."""
    from motion.checkers.pybullet_backend import PybulletChecker

    checker = PybulletChecker(world)
    p, cid, robot = checker.p, checker.client, checker.body
    bodies = [body for body, _owner in checker.scene]
    joints = list(checker.joint_ids)
    done = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < budget:
        for q in qs:
            for joint, value in zip(joints, q.tolist(), strict=True):
                p.resetJointState(robot, joint, value, physicsClientId=cid)
            hit = any(p.getClosestPoints(robot, body, 0.0, physicsClientId=cid)
                      for body in bodies)
            del hit
            done += 1
            if done % 256 == 0 and time.perf_counter() - t0 >= budget:
                break
    elapsed = time.perf_counter() - t0
    checker.close()
    return done / elapsed


def world_throughput(path: Path, edge_vertices: int) -> list[tuple[str, float]]:
    from motion.checkers import make_checker
    from motion.roadmaps.roadmap import Settings, build_roadmap, check_edges
    from motion.world import load_world

    world = load_world(path)
    rng = np.random.default_rng(0)
    rows = _backend_rows(world, rng)
    checker = make_checker(world, "fast")
    roadmap = build_roadmap(world, checker, Settings.from_world(world, vertices=edge_vertices),
                            progress=False, split=False)
    t0 = time.perf_counter()
    *_, states = check_edges(checker, roadmap.vertices, roadmap.edges, roadmap.vertex_labels,
                             roadmap.vertex_movable, roadmap.settings.resolution, workers=1)
    rows.append(("roadmap edge checks (fast, batched over edges, 1 process)",
                 states / (time.perf_counter() - t0)))
    qs = rng.uniform(checker.lower, checker.upper, (512, checker.dof))
    rows.append(("naive pybullet loop (resetJointState + getClosestPoints per body)",
                 naive_world_rate(world, qs)))
    return rows


def other_rows(checkout: Path, world: Path | None, edge_vertices: int) -> dict[str, float]:
    """The collision-check rows measured with another checkout's code (a subprocess)."""
    command = [sys.executable, str(Path(__file__).resolve()), "--rows-only",
               "--edge-vertices", str(edge_vertices)]
    if world is not None:
        command += ["--world", str(world)]
    env = {**os.environ, "CPMP_BENCH_CODE": str(checkout.resolve())}
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    return dict(json.loads(done.stdout.strip().splitlines()[-1]))


def print_rows(rows: list[tuple[str, float]], other: dict[str, float] | None,
               checkout: Path | None) -> None:
    naive = rows[-1][1]
    head = f"{'collision checks':<72} {'states/s':>10} {'x naive':>8}"
    if other is not None:
        head += f" {'other':>10} {'x naive':>8} {'x other':>8}"
        print(f"other: {checkout}")
    print(head)
    for label, rate in rows:
        line = f"{label:<72} {rate:>10.0f} {rate / naive:>8.1f}"
        if other is not None and label in other:
            theirs = other[label]
            their_naive = list(other.values())[-1]
            line += f" {theirs:>10.0f} {theirs / their_naive:>8.1f} {rate / theirs:>8.2f}"
        print(line)


def world_main(path: Path, vertices: int | None, edge_vertices: int,
               against: Path | None = None) -> int:
    from results import record

    from motion.world import load_world

    name = load_world(path).name
    rows = world_throughput(path, edge_vertices)
    naive = rows[-1][1]
    other = other_rows(against, path, edge_vertices) if against is not None else None
    print(f"world {name} ({path})")
    print_rows(rows, other, against)
    build = fresh(path, vertices if vertices is not None else 2000)
    s = build["seconds"]
    print(f"build+extract, {build['vertices']} vertices, {build['edges']} edges: "
          f"{s['build+extract']:.1f} s (sample {s['sample']:.1f}, edges {s['edges']:.1f}, "
          f"split {s.get('split', 0):.1f}, extract {s['extract']:.2f}; "
          f"{build['cpu_seconds']:.1f} s CPU, load average {build['load_average']:.1f}); "
          f"peak RSS {build['peak_rss_mib']:.0f} MiB")
    table = [{"case": label, "states_per_s": rate, "x_naive": rate / naive,
              **({"other_states_per_s": other.get(label)} if other else {})}
             for label, rate in rows]
    table.append({"case": "build+extract", **build})
    out = record(f"roadmap_{name}", table,
                 settings={"world": str(path), "vertices": build["vertices"],
                           "edge_vertices": edge_vertices,
                           "against": str(against) if against else None})
    print(f"written {out}")
    return 0


# --------------------------------------------------------------------------- one build


def one_build(world_path: str, vertices: int | None) -> dict[str, Any]:
    """Build (no cache) and extract in this process; report seconds and peak memory."""
    from motion.checkers import make_checker
    from motion.extraction.extract import extract
    from motion.roadmaps.roadmap import Settings, build_roadmap
    from motion.world import load_world

    t0 = time.perf_counter()
    world = load_world(world_path)
    checker = make_checker(world, "fast")
    settings = Settings.from_world(world, vertices=vertices)
    t1 = time.perf_counter()
    roadmap = build_roadmap(world, checker, settings, progress=False)
    t2 = time.perf_counter()
    ex = extract(roadmap.graph(), [(o.name, o.condition_text or "") for o in
                                   world.movable_obstacles], world.label_atoms)
    t3 = time.perf_counter()
    text = ex.text()
    t4 = time.perf_counter()
    me = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    own, kids = me.ru_maxrss / 1024, children.ru_maxrss / 1024
    cpu = me.ru_utime + me.ru_stime + children.ru_utime + children.ru_stime
    return {
        "world": world_path,
        "joints": roadmap.dof,
        "vertices": roadmap.num_vertices,
        "edges": roadmap.num_edges,
        "regions": ex.stats.regions,
        "links": ex.stats.links,
        "transitions": ex.stats.transitions,
        "transition_edges": ex.stats.transition_edges,
        "atoms_reached": sum(1 for _, n in ex.stats.per_atom if n > 0),
        "atoms": len(ex.stats.per_atom),
        "facts_bytes": len(text),
        "seconds": {
            "setup": t1 - t0,
            **dict(roadmap.stats.seconds),
            "extract": t3 - t2,
            "emit": t4 - t3,
            "build+extract": t4 - t1,
        },
        "cpu_seconds": cpu,  # whole process incl. imports and workers: for a loaded machine
        "load_average": os.getloadavg()[0],
        "peak_rss_mib": own,
        "peak_rss_workers_mib": kids,
    }


def fresh(world: Path, vertices: int | None) -> dict[str, Any]:
    args = [sys.executable, str(Path(__file__).resolve()), "--one", str(world)]
    if vertices is not None:
        args += ["--vertices", str(vertices)]
    done = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        raise SystemExit(f"build of {world} failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--vertices", type=int, default=None,
                        help="phone-world roadmap size (default: the world's, 80000)")
    parser.add_argument("--table-vertices", type=int, default=None,
                        help="roadmap size for the 2..9-joint table (default: the worlds')")
    parser.add_argument("--skip-table", action="store_true")
    parser.add_argument("--skip-throughput", action="store_true")
    parser.add_argument("--json", metavar="OUT.json")
    parser.add_argument("--world", metavar="WORLD.toml", type=Path,
                        help="benchmark this world side by side (see above)")
    parser.add_argument("--edge-vertices", type=int, default=1000,
                        help="roadmap size whose edges --world checks (default 1000)")
    parser.add_argument("--against", metavar="CHECKOUT", type=Path,
                        help="measure the collision-check rows with this checkout's code too")
    parser.add_argument("--one", metavar="WORLD", help=argparse.SUPPRESS)
    parser.add_argument("--rows-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one_build(args.one, args.vertices)))
        return 0
    if args.rows_only:
        rows = (world_throughput(args.world.resolve(), args.edge_vertices)
                if args.world is not None else throughput())
        print(json.dumps(rows))
        return 0
    if args.world is not None:
        return world_main(args.world.resolve(), args.vertices, args.edge_vertices, args.against)
    out: dict[str, Any] = {"cpus": len(os.sched_getaffinity(0))}
    if not args.skip_throughput:
        rows = throughput()
        other = other_rows(args.against, None, 0) if args.against is not None else None
        print_rows(rows, other, args.against)
        out["throughput"] = {name: rate for name, rate in rows}
        if other is not None:
            out["throughput_other"] = other
        print()
    phone = fresh(PHONE, args.vertices)
    out["phone"] = phone
    s = phone["seconds"]
    print(f"phone world, {phone['vertices']} vertices, {phone['edges']} edges: build+extract "
          f"{s['build+extract']:.1f} s (sample {s['sample']:.1f}, label {s['label']:.1f}, edges "
          f"{s['edges']:.1f}, split {s.get('split', 0):.1f}, extract {s['extract']:.2f}, emit "
          f"{s['emit']:.2f}; {phone['cpu_seconds']:.1f} s CPU in all, load average "
          f"{phone['load_average']:.1f}); peak RSS {phone['peak_rss_mib']:.0f} MiB (edge workers "
          f"{phone['peak_rss_workers_mib']:.0f} MiB each at most); {phone['regions']} regions, "
          f"{phone['transitions']} transitions over {phone['transition_edges']} edges, "
          f"{phone['atoms_reached']}/{phone['atoms']} buttons reached")
    if not args.skip_table:
        print()
        print(f"{'joints':>6} {'vertices':>9} {'edges':>9} {'regions':>8} {'trans':>6} "
              f"{'t.edges':>8} {'buttons':>8} {'seconds':>8} {'MiB':>6}")
        table = []
        for k in range(2, 10):
            path = ROOT / "examples" / "phone" / f"world_j{k}.toml"
            if not path.is_file():
                continue
            row = fresh(path, args.table_vertices)
            table.append(row)
            print(f"{row['joints']:>6} {row['vertices']:>9} {row['edges']:>9} "
                  f"{row['regions']:>8} {row['transitions']:>6} {row['transition_edges']:>8} "
                  f"{row['atoms_reached']:>5}/{row['atoms']:<2} "
                  f"{row['seconds']['build+extract']:>8.1f} {row['peak_rss_mib']:>6.0f}")
        out["table"] = table
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
