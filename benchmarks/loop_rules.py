"""What grounding the loop-freedom rules lazily saves: clingo's time on the IPC suite.

    python benchmarks/loop_rules.py                 # every instance, two runs of each variant
    python benchmarks/loop_rules.py --runs 3 --instances prob04,probLOGISTICS-6-0

Each instance is loaded, given its LM-cut bound and landmark constraints and compiled as
`cpmp solve D P` does (`sitcalc.pddl`), once; then it is solved in this process by
`sitcalc.solving.solver.solve_program` with plans of at most t steps, the variants interleaved:

* `lazy`   the program as compiled: `loop(t)` is its own part, ground only when a termination
           test runs (docs/asp.md);
* `eager`  the same rules moved into `step(t)`, so they are ground with every step (the
           program before the part existed).

It prints clingo's grounding and solving seconds, wall seconds of the call and the ground
rules of each, the totals and the ratio lazy / eager. Every plan's length is checked against
`optimal.tsv`.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from collections.abc import Sequence
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import ipc  # noqa: E402

VARIANTS = ("lazy", "eager")


def main(argv: Sequence[str] | None = None) -> int:
    from sitcalc import pddl
    from sitcalc.compile import compile_theory
    from sitcalc.compile.program import Program
    from sitcalc.solving.solver import goal_formula, solve_program

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--suite", type=Path, default=ipc.DEFAULT_SUITE)
    parser.add_argument("--instances", help="comma-separated names (substrings)")
    parser.add_argument("--runs", type=int, default=2, help="runs of each variant")
    parser.add_argument("--timeout", type=float, default=120.0)
    args = parser.parse_args(argv)

    instances = ipc.find_instances(args.suite)
    if args.instances:
        wanted = args.instances.split(",")
        instances = [i for i in instances if any(w in i.name for w in wanted)]
    totals = {v: [0.0, 0.0, 0.0] for v in VARIANTS}
    print(f"{'instance':>18}  opt  " + "  ".join(
        f"{v + ' ground/solve/wall':>26}  {'rules':>7}" for v in VARIANTS))
    for inst in instances:
        theory = pddl.load_pddl(inst.domain, inst.problem)
        marks = pddl.landmarks(inst.domain, inst.problem)
        lazy = pddl.landmark_program(compile_theory(theory), marks, theory)
        eager = dataclasses.replace(lazy, step=lazy.step + lazy.loop, loop=())
        programs: dict[str, Program] = {"lazy": lazy, "eager": eager}
        seen: dict[str, list[tuple[float, float, float, int]]] = {v: [] for v in VARIANTS}
        for _ in range(args.runs):
            for variant in VARIANTS:
                start = time.perf_counter()
                result = solve_program(programs[variant], theory, goal=goal_formula(theory),
                                       min_horizon=marks.value, idle_end=True,
                                       max_horizon=pddl.MAX_HORIZON, timeout=args.timeout)
                wall = time.perf_counter() - start
                if result.plan is None or (inst.optimal is not None
                                           and len(result.plan) != inst.optimal):
                    raise SystemExit(f"{inst.name} ({variant}): {result.status.value} "
                                     f"{result.reason}")
                stats = result.stats
                seen[variant].append((stats.ground_seconds, stats.solve_seconds, wall,
                                      stats.ground_rules))
        cells = []
        for variant in VARIANTS:
            runs = seen[variant]
            ground, solve, wall = (sum(r[k] for r in runs) / len(runs) for k in range(3))
            totals[variant][0] += ground
            totals[variant][1] += solve
            totals[variant][2] += wall
            cells.append(f"{ground:8.2f}/{solve:6.2f}/{wall:6.2f} s  {runs[0][3]:>9}")
        print(f"{inst.name:>18}  {inst.optimal or '?':>3}  " + "  ".join(cells), flush=True)
    for variant in VARIANTS:
        ground, solve, wall = totals[variant]
        print(f"total {variant:5}: ground {ground:.2f} s, solve {solve:.2f} s, wall {wall:.2f} s "
              f"(mean of {args.runs} runs each)")
    lazy_clingo = totals["lazy"][0] + totals["lazy"][1]
    eager_clingo = totals["eager"][0] + totals["eager"][1]
    print(f"lazy / eager: clingo ground+solve {lazy_clingo:.2f} / {eager_clingo:.2f} = "
          f"{lazy_clingo / eager_clingo:.3f}; wall {totals['lazy'][2] / totals['eager'][2]:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
