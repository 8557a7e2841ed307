"""Monolithic vs factored planning on the generated glasshouse family, side by side.

    python benchmarks/factored.py                       # chain and tree, k = 2..16
    python benchmarks/factored.py --k 2 4 8 --shape chain --depth 1 --timeout 60
    python benchmarks/factored.py --json > factored.jsonl
    python benchmarks/factored.py --ray [ADDRESS]        # every (shape, k) a Ray task

One row per (shape, k), printed as it is measured and written to
benchmarks/results/factored.json (factored-world.json with --world; results.py): the
monolithic solve (`sitcalc.solve`, shortest plan) and the factored
one (`sitcalc.factored.solve_factored`): seconds, ground size (rules; for factored the sum over
all nodes' clingo programs), plan length, the tree's width and node count. A time-out is a
row (status TIMEOUT), never hidden. Every factored plan is validated by `evaluate.execute`
inside `solve_factored`. At the end it prints the smallest k from which the factored planner
is faster at every larger k measured (or that there is none).

With a world (`--world`): the same family with `at(room)` a shared fluent and a generated
world per (shape, k) (`gen_glasshouse.world`: a hand on an x-y gantry starting in room r1,
the rooms an icicle plot of the room tree, every room's door a movable plate, walls between
rooms that are not parent and child). Each row runs the
monolithic `motion.planning.cpmp.plan` and the factored `motion.planning.factored.plan` on the same
problem (the roadmap is built once and cached: `--cache DIR`, default a directory under /tmp), then
decodes both plans into trajectories and validates them by replay (motion/validation/validate.py),
as `cpmp plan` and `cpmp plan --factored` do. Seconds are planning only (the roadmap and the
replay are not in them); `logic` is the factored planner's solve of BAT' alone; `rules` of
the factored planner sums the logic programs of its nodes (its realization by motion,
`motion.planning.factored.realize`, grounds no program). Roadmaps: max(--vertices, --per-room x k)
vertices asked.

    python benchmarks/factored.py --world --k 2 3 4 5 6 7 8 10 12 14 16 --timeout 120
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from gen_glasshouse import SHAPES, write, write_world  # noqa: E402
from results import record  # noqa: E402

import sitcalc  # noqa: E402
from sitcalc.factored import solve_factored  # noqa: E402
from sitcalc.tools.sweep import add_ray_options, run_cases  # noqa: E402


def measure(path: Path, depth: int, timeout: float, max_horizon: int) -> dict[str, Any]:
    theory = sitcalc.load(path)
    start = time.perf_counter()
    mono = sitcalc.solve(theory, timeout=timeout, max_horizon=max_horizon)
    mono_s = time.perf_counter() - start
    start = time.perf_counter()
    fact = solve_factored(theory, depth=depth, timeout=timeout, max_horizon=max_horizon)
    fact_s = time.perf_counter() - start
    extra = dict(fact.stats.extra)
    return {
        "mono_status": mono.status.value,
        "mono_seconds": round(mono_s, 3),
        "mono_rules": mono.stats.ground_rules,
        "mono_length": mono.horizon if mono.plan is not None else None,
        "fact_status": fact.status.value,
        "fact_seconds": round(fact_s, 3),
        "fact_rules": fact.stats.ground_rules,
        "fact_length": fact.horizon if fact.plan is not None else None,
        "treewidth": extra.get("treewidth"),
        "nodes": extra.get("nodes"),
        "max_behaviours": max((extra.get("behaviours") or {0: 0}).values()),
        "fact_reason": fact.reason if fact.status.value != "PLAN_FOUND" else "",
    }


def measure_world(theory_path: Path, world_path: Path, depth: int, timeout: float,
                  max_horizon: int) -> dict[str, Any]:
    """Monolithic vs factored with the world: plan, decode, validate (both)."""
    from motion.decoding.localplan import local_plan
    from motion.planning import factored as MF
    from motion.planning.cpmp import diagnose, load_problem
    from motion.planning.cpmp import plan as plan_mono
    from motion.validation.validate import validate

    t0 = time.perf_counter()
    problem = load_problem(theory_path, world_path)
    roadmap_s = time.perf_counter() - t0
    diag = diagnose(problem)
    stats = problem.roadmap_stats()
    row: dict[str, Any] = {"roadmap_seconds": round(roadmap_s, 3),
                           "roadmap_vertices": stats.get("vertices"),
                           "transitions": stats.get("transitions"),
                           "cache": stats.get("cache")}
    for tag, run in (("mono", lambda: plan_mono(problem, diagnostics=diag, timeout=timeout,
                                                   max_horizon=max_horizon)),
                     ("fact", lambda: MF.plan(problem, diagnostics=diag, depth=depth,
                                              timeout=timeout, max_horizon=max_horizon))):
        t0 = time.perf_counter()
        result = run()
        row[f"{tag}_seconds"] = round(time.perf_counter() - t0, 3)
        row[f"{tag}_status"] = result.status.value
        row[f"{tag}_rules"] = result.result.stats.ground_rules
        row[f"{tag}_length"] = None if result.plan is None else len(result.plan)
        row[f"{tag}_validated"] = None
        if tag == "fact":
            extra = dict(result.result.stats.extra)
            row["treewidth"] = extra.get("treewidth")
            row["nodes"] = extra.get("nodes")
            row["max_behaviours"] = max((extra.get("behaviours") or {0: 0}).values())
            row["fact_reason"] = result.result.reason if result.plan is None else ""
            steps = dict(result.seconds)
            row["fact_logic_seconds"] = round(steps.get("factored", 0.0), 3)
        if result.plan is not None:
            t0 = time.perf_counter()
            traj, _ = local_plan(problem, result, theory_path=str(theory_path),
                                 world_path=str(world_path))
            validate(traj, problem.theory, problem.world)  # raises ValidationError
            row[f"{tag}_validated"] = True
            row[f"{tag}_replay_seconds"] = round(time.perf_counter() - t0, 3)
    return row


def main_world(args: argparse.Namespace) -> int:
    import os

    if args.cache:
        os.environ["CPMP_CACHE_DIR"] = args.cache
    else:
        os.environ.setdefault("CPMP_CACHE_DIR", str(Path(tempfile.gettempdir())
                                                    / "cpmp-factored-bench"))
    head = (f"{'shape':5} {'k':>3} {'roadmap':>7} | {'mono s':>7} {'rules':>7} {'len':>4} | "
            f"{'fact s':>7} {'logic':>6} {'rules':>7} {'len':>4} {'tw':>3} {'nodes':>5} | "
            "valid | status")
    intro = (f"with a world: depth {args.depth}, max({args.vertices}, {args.per_room} k) "
             f"roadmap vertices asked, time limit {args.timeout:g} s a solve")

    def measure_row(shape: str, k: int, tmp: str) -> dict[str, Any]:
        theory, world = write_world(k, shape, tmp,
                                    vertices=max(args.vertices, args.per_room * k))
        return measure_world(theory, world, args.depth, args.timeout, args.max_horizon)

    def line(row: dict[str, Any]) -> str:
        valid = "/".join("yes" if row[f"{t}_validated"] else "-" for t in ("mono", "fact"))
        status = f"{row['mono_status']} / {row['fact_status']}"
        return (f"{row['shape']:5} {row['k']:>3} {row['roadmap_seconds']:>7.2f} | "
                f"{row['mono_seconds']:>7.2f} {row['mono_rules']:>7} "
                f"{_n(row['mono_length']):>4} | {row['fact_seconds']:>7.2f} "
                f"{row['fact_logic_seconds']:>6.2f} {row['fact_rules']:>7} "
                f"{_n(row['fact_length']):>4} {_n(row['treewidth']):>3} "
                f"{_n(row['nodes']):>5} | {valid:>7} | {status}")

    return run_rows(args, intro, head, measure_row, line)


def _n(x: Any) -> str:
    return "-" if x is None else str(x)


def run_rows(args: argparse.Namespace, intro: str, head: str,
             measure_row: Callable[[str, int, str], dict[str, Any]],
             line: Callable[[dict[str, Any]], str]) -> int:
    """One row per (shape, k) of `args`: measured, printed (a table line, or JSON with
    --json) as soon as it is done, then the crossover summary."""
    if not args.json:
        print(intro)
        print(head)
        print("-" * len(head))
    rows = []

    def case(shape_k: tuple[str, int]) -> dict[str, Any]:
        shape, k = shape_k
        with tempfile.TemporaryDirectory() as tmp:
            return {"shape": shape, "k": k, **measure_row(shape, k, tmp)}

    cases = [(shape, k) for shape in args.shape for k in args.k]
    # --ray: every (shape, k) a Ray task (sitcalc.tools.sweep), the rows in the same order
    for _, row in run_cases(case, cases, ray=args.ray, workers=args.ray_workers,
                            paths=[str(HERE)], label="factored",
                            describe=lambda c: f"{c[0]} k={c[1]}"):
        rows.append(row)
        print(json.dumps(row) if args.json else line(row), flush=True)
    settings = {k: v for k, v in vars(args).items() if k not in {"json", "cache"}}
    path = record("factored-world" if args.world else "factored", rows, settings)
    if not args.json:
        summary(rows, args.shape)
        print(f"written to {path}")
    return 0


def summary(rows: list[dict[str, Any]], shapes: list[str]) -> None:
    for shape in shapes:
        mine = [r for r in rows if r["shape"] == shape]
        wins = [r["fact_status"] == "PLAN_FOUND" and (
            r["mono_status"] != "PLAN_FOUND" or r["fact_seconds"] < r["mono_seconds"])
            for r in mine]
        first = None
        for i in range(len(mine)):
            if all(wins[i:]):
                first = mine[i]["k"]
                break
        if first is None:
            print(f"{shape}: the factored planner is not faster from any measured k on")
        else:
            print(f"{shape}: the factored planner is faster for every measured k >= {first}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--k", type=int, nargs="+", default=list(range(2, 17)))
    parser.add_argument("--shape", choices=SHAPES, nargs="+", default=list(SHAPES))
    parser.add_argument("--depth", type=int, default=1, help="FactoredPlan's depth")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per solve")
    parser.add_argument("--max-horizon", type=int, default=60)
    parser.add_argument("--closed", action="store_true", help="doors closed at the end")
    parser.add_argument("--sprinklers", action="store_true", help="sprinklers per goal room")
    parser.add_argument("--world", action="store_true",
                        help="with generated worlds: cpmp plan vs cpmp plan --factored")
    parser.add_argument("--vertices", type=int, default=600,
                        help="--world: roadmap vertices asked for (PRM may add more)")
    parser.add_argument("--per-room", type=int, default=60,
                        help="--world: at least this many roadmap vertices per room")
    parser.add_argument("--cache", help="--world: the roadmap cache directory")
    parser.add_argument("--json", action="store_true", help="one JSON object a row")
    add_ray_options(parser)
    args = parser.parse_args(argv)
    if args.world:
        return main_world(args)
    head = (f"{'shape':5} {'k':>3} | {'mono s':>8} {'rules':>7} {'len':>4} | "
            f"{'fact s':>8} {'rules':>7} {'len':>4} {'tw':>3} {'nodes':>5} {'beh':>4} | status")

    def measure_row(shape: str, k: int, tmp: str) -> dict[str, Any]:
        path = write(k, shape, tmp, closed=args.closed, sprinklers=args.sprinklers)
        return measure(path, args.depth, args.timeout, args.max_horizon)

    def line(row: dict[str, Any]) -> str:
        status = f"{row['mono_status']} / {row['fact_status']}"
        return (f"{row['shape']:5} {row['k']:>3} | {row['mono_seconds']:>8.2f} "
                f"{row['mono_rules']:>7} {_n(row['mono_length']):>4} | "
                f"{row['fact_seconds']:>8.2f} {row['fact_rules']:>7} "
                f"{_n(row['fact_length']):>4} {_n(row['treewidth']):>3} "
                f"{_n(row['nodes']):>5} {row['max_behaviours']:>4} | {status}")

    return run_rows(args, f"depth {args.depth}, time limit {args.timeout:g} s a solve", head,
                    measure_row, line)


if __name__ == "__main__":
    raise SystemExit(main())
