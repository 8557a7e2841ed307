"""Monolithic vs factored planning on the generated glasshouse family, side by side.

    python benchmarks/factored.py                       # chain and tree, k = 2..16
    python benchmarks/factored.py --k 2 4 8 --shape chain --depth 1 --timeout 60
    python benchmarks/factored.py --json > factored.jsonl

One row per (shape, k): the monolithic solve (`sitcalc.solve`, shortest plan) and the factored
one (`sitcalc.factored.solve_factored`): seconds, ground size (rules; for factored the sum over
all nodes' clingo programs), plan length, the tree's width and node count. A time-out is a
row (status TIMEOUT), never hidden. Every factored plan is validated by `evaluate.execute`
inside `solve_factored`. At the end it prints the smallest k from which the factored planner
is faster at every larger k measured (or that there is none).

"With a world" arrives with the CPMP layer (`--world` is reserved for it).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from gen_glasshouse import SHAPES, write  # noqa: E402

import sitcalc  # noqa: E402
from sitcalc.factored import solve_factored  # noqa: E402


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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--k", type=int, nargs="+", default=list(range(2, 17)))
    parser.add_argument("--shape", choices=SHAPES, nargs="+", default=list(SHAPES))
    parser.add_argument("--depth", type=int, default=1, help="FactoredPlan's depth")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per solve")
    parser.add_argument("--max-horizon", type=int, default=60)
    parser.add_argument("--closed", action="store_true", help="doors closed at the end")
    parser.add_argument("--sprinklers", action="store_true", help="sprinklers per goal room")
    parser.add_argument("--world", help="reserved: with a world (arrives with the CPMP layer)")
    parser.add_argument("--json", action="store_true", help="one JSON object a row")
    args = parser.parse_args(argv)
    if args.world:
        parser.error("--world: benchmarks with a world arrive with the CPMP layer")
    head = (f"{'shape':5} {'k':>3} | {'mono s':>8} {'rules':>7} {'len':>4} | "
            f"{'fact s':>8} {'rules':>7} {'len':>4} {'tw':>3} {'nodes':>5} {'beh':>4} | status")
    if not args.json:
        print(f"depth {args.depth}, time limit {args.timeout:g} s a solve")
        print(head)
        print("-" * len(head))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for shape in args.shape:
            for k in args.k:
                path = write(k, shape, tmp, closed=args.closed, sprinklers=args.sprinklers)
                row = {"shape": shape, "k": k, **measure(path, args.depth, args.timeout,
                                                         args.max_horizon)}
                rows.append(row)
                if args.json:
                    print(json.dumps(row), flush=True)
                    continue

                def n(x: Any) -> str:
                    return "-" if x is None else str(x)

                status = f"{row['mono_status']} / {row['fact_status']}"
                print(f"{shape:5} {k:>3} | {row['mono_seconds']:>8.2f} {row['mono_rules']:>7} "
                      f"{n(row['mono_length']):>4} | {row['fact_seconds']:>8.2f} "
                      f"{row['fact_rules']:>7} {n(row['fact_length']):>4} "
                      f"{n(row['treewidth']):>3} {n(row['nodes']):>5} "
                      f"{row['max_behaviours']:>4} | {status}", flush=True)
    if not args.json:
        for shape in args.shape:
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
