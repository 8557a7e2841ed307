"""How cpmp scales with the number of objects: reversing a tower of n blocks.

    python benchmarks/blocks_tower.py                  # n = 10, 20, 30, 40
    python benchmarks/blocks_tower.py --sizes 25,40 --timeout 300

The task is the IPC 4-operator blocks world (the domain of `../shared/benchmarks/ipc/blocks`,
written out below, so the script needs no suite): a tower b1 on b2 on ... on bn on the table
is to be turned upside down. The optimal plan has 2n steps (unstack n-1 blocks, put one down,
stack n-1); LM-cut gives 2n-1, so one horizon is refuted.

Each size is solved by `cpmp solve D P` twice, side by side, in fresh processes:

* `count`     the program as compiled: an at-most-one invariant over more than
              `sitcalc.compile.AMO_PAIRWISE_MAX` values (`always on(C, X) & on(D, X) -> C = D`,
              written by the translation) is one `2 #count{C : ...}` constraint for each X;
* `pairwise`  the same with `AMO_PAIRWISE_MAX` raised so that every such invariant stays a
              constraint for each pair (C, D): O(n^3) ground rules a step.

It prints wall seconds, clingo's grounding and solving seconds, ground rules and the peak
memory of each process, and the ratios count / pairwise. Plan lengths are checked (2n).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

DOMAIN = """(define (domain BLOCKS)
  (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action pick-up :parameters (?x)
    :precondition (and (clear ?x) (ontable ?x) (handempty))
    :effect (and (not (ontable ?x)) (not (clear ?x)) (not (handempty)) (holding ?x)))
  (:action put-down :parameters (?x)
    :precondition (holding ?x)
    :effect (and (not (holding ?x)) (clear ?x) (handempty) (ontable ?x)))
  (:action stack :parameters (?x ?y)
    :precondition (and (holding ?x) (clear ?y))
    :effect (and (not (holding ?x)) (not (clear ?y)) (clear ?x) (handempty) (on ?x ?y)))
  (:action unstack :parameters (?x ?y)
    :precondition (and (on ?x ?y) (clear ?x) (handempty))
    :effect (and (holding ?x) (clear ?y) (not (clear ?x)) (not (handempty))
                 (not (on ?x ?y)))))
"""

# run in a child process: solve, print one JSON line (the limit comes first on argv)
CHILD = """
import json, resource, sys, time
started = time.perf_counter()
import sitcalc.compile
sitcalc.compile.AMO_PAIRWISE_MAX = int(sys.argv[1])
from sitcalc.pddl import solve_pddl
result = solve_pddl(sys.argv[2], sys.argv[3], timeout=float(sys.argv[4]))
stats = result.stats
print(json.dumps({"status": result.status.name, "length": result.horizon,
                  "rules": stats.ground_rules, "ground": stats.ground_seconds,
                  "solve": stats.solve_seconds, "wall": time.perf_counter() - started,
                  "mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""

VARIANTS = {"count": None, "pairwise": 10**9}


def tower_problem(n: int) -> str:
    blocks = [f"b{i}" for i in range(1, n + 1)]
    init = [f"(on {a} {b})" for a, b in zip(blocks, blocks[1:], strict=False)]
    init += [f"(ontable {blocks[-1]})", f"(clear {blocks[0]})", "(handempty)"]
    goal = [f"(on {b} {a})" for a, b in zip(blocks, blocks[1:], strict=False)]
    goal.append(f"(ontable {blocks[0]})")
    return (f"(define (problem tower-{n}) (:domain BLOCKS) (:objects {' '.join(blocks)})\n"
            f"  (:init {' '.join(init)})\n  (:goal (and {' '.join(goal)})))\n")


def run(limit: int, domain: Path, problem: Path, timeout: float) -> dict[str, object]:
    command = [sys.executable, "-c", CHILD, str(limit), str(domain), str(problem),
               str(timeout)]
    try:
        done = subprocess.run(command, capture_output=True, text=True, cwd=ROOT,
                              timeout=timeout + 60)
    except subprocess.TimeoutExpired:
        return {"status": "KILLED"}
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    if done.returncode != 0 or not lines:
        return {"status": f"exit {done.returncode}: {done.stderr.strip()[-200:]}"}
    return json.loads(lines[-1])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", default="10,20,30,40", help="comma-separated n")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds a solve")
    args = parser.parse_args(argv)
    from sitcalc.compile import AMO_PAIRWISE_MAX

    VARIANTS["count"] = AMO_PAIRWISE_MAX
    failures = 0
    header = "  ".join(f"{v + ' wall/ground/solve s, rules, MB':>44}" for v in VARIANTS)
    print(f"{'n':>3}  {header}  {'wall ratio':>10}  {'MB ratio':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        domain = Path(tmp) / "domain.pddl"
        domain.write_text(DOMAIN)
        for n in (int(x) for x in args.sizes.split(",")):
            problem = Path(tmp) / f"tower-{n}.pddl"
            problem.write_text(tower_problem(n))
            rows = {}
            for name, limit in VARIANTS.items():
                rows[name] = row = run(int(limit or 0), domain, problem, args.timeout)
                if row.get("status") != "PLAN_FOUND" or row.get("length") != 2 * n:
                    failures += 1
            cells = []
            for row in rows.values():
                if row.get("status") == "PLAN_FOUND":
                    cells.append(f"{row['wall']:6.2f} {row['ground']:6.2f} {row['solve']:6.2f}"
                                 f" {row['rules']:>10} {row['mb']:7.0f}")
                else:
                    cells.append(f"{str(row.get('status'))[:44]:>44}")
            a, b = rows["count"], rows["pairwise"]
            ratios = ""
            if a.get("status") == b.get("status") == "PLAN_FOUND":
                ratios = (f"{float(a['wall']) / float(b['wall']):10.2f}  "  # type: ignore[arg-type]
                          f"{float(a['mb']) / float(b['mb']):8.2f}")  # type: ignore[arg-type]
            print(f"{n:>3}  {'  '.join(f'{c:>44}' for c in cells)}  {ratios}", flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
