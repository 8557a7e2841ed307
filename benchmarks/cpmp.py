"""The CPMP benchmark: `cpmp plan` on the example worlds, as whole processes, stage by stage.

    python benchmarks/cpmp.py                          # every case, the worlds' sizes
    python benchmarks/cpmp.py --cases phone,j2 --repeat 5
    python benchmarks/cpmp.py --vertices 3000          # small roadmaps, a quick look
    python benchmarks/cpmp.py --prev ../main           # another checkout side by side
    python benchmarks/cpmp.py --cases readme           # the README's main command, cold

Cases (theory, world, what the outcome must be):

* `phone`        examples/phone: the 17-action plan (call #A, #B and #C with a 5-joint arm);
* `out_of_reach` the phone world with a ninth button beyond the arm's reach (the theory does
                 not know it): the same 17 actions;
* `j2`           the 2-joint arm, which cannot reach num_b and num_c: no plan, and the
                 actions it cannot realize named;
* `glasshouse`   examples/glasshouse: 7 actions through door d1 (the logic's 6-action plan
                 through d2 is refused by motion);
* `kitchen`      examples/kitchen (pick and place, docs/pick.md): block a cooked, block b in
                 the way on the stove, 8 actions; beside PDDLStream's kuka example (below);
* `kitchen_three` the kitchen with three blocks rearranged in a cycle: 8 actions;
* `readme`       the README's main command (phone with `--out` and `--render`) with an empty
                 roadmap cache: what a first-time user waits; not in the default set.

Each run is `python -m sitcalc plan THEORY WORLD --json` (the installed `cpmp` without its
wrapper), timed from start to exit (wall, and the process's CPU time, user + system: on a
machine shared with other work the wall time of the same run varies by a factor of several,
the CPU time much less). Before the timed runs every case runs once to fill the
roadmap cache (its wall time is reported as `cold s`, cache status `built`), except `readme`,
which always starts from an empty cache. The table keeps the median of `--repeat` runs: wall
time, the seconds after the roadmap is loaded (`after roadmap s`: extraction, abstraction,
compile, solve, decode, validate), each stage's seconds as `cpmp plan` reports them, and
the abstraction's size (regions and transitions extracted, exact quotient classes/moves,
what clingo reads: classes/moves).

With `--prev DIR` every case also runs in that checkout (`cpmp-prev`, imported through
`PYTHONPATH` from its own folder, on its own example files; refused, as by ipc.py, when a
child there would read `sitcalc` or the encodings from elsewhere: with this checkout
installed in editable mode, link them in the other, `ln -s encodings cpmp_encodings`; a
checkout of another package layout also needs its own `cpmp.commands` entry points: a
`cpmp-0.1.0.dist-info` folder in it with its pyproject's), with a cache folder of its own
(`$CPMP_CACHE_DIR/cpmp-prev`), in rounds with this one, and
the table gives the ratio of the medians (this/prev). Results go to
benchmarks/results/cpmp.json (`benchmarks/results.py`). Exit status: 1 when an outcome is
not the expected one.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sitcalc.compile.resources import cache_root

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

from ipc import check_tree, tree_env  # noqa: E402  (the same --prev rules as ipc.py)
from results import record  # noqa: E402


@dataclass(frozen=True)
class Case:
    name: str
    theory: str  # relative to the checkout
    world: str
    plan_length: int | None  # None: no plan expected
    extra: tuple[str, ...] = ()
    cold: bool = False  # always from an empty roadmap cache


CASES = (
    Case("phone", "examples/phone/phone_motion.sc", "examples/phone/world.toml", 17),
    Case("out_of_reach", "examples/phone/phone_motion.sc",
         "examples/phone/world_out_of_reach.toml", 17),
    Case("j2", "examples/phone/phone_motion.sc", "examples/phone/world_j2.toml", None),
    Case("glasshouse", "examples/glasshouse/glasshouse.sc", "examples/glasshouse/world.toml", 7),
    Case("kitchen", "examples/kitchen/kitchen.sc", "examples/kitchen/world.toml", 8),
    Case("kitchen_three", "examples/kitchen/kitchen_three.sc",
         "examples/kitchen/world_three.toml", 8),
    Case("readme", "examples/phone/phone_motion.sc", "examples/phone/world.toml", 17,
         extra=("--out", "{tmp}/phone.json", "--render", "{tmp}/phone.gif"), cold=True),
)
DEFAULT_CASES = tuple(c.name for c in CASES if c.name != "readme")
# PDDLStream's examples/pybullet/kuka (not on the package index: it needs a build of its own
# planner), measured on a machine like this one: the kitchen cases are printed beside it.
PDDLSTREAM = {"planning": 0.42, "wall": 1.9}  # median planning seconds, wall seconds in all


def anchor(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The kitchen rows against PDDLStream's kuka example (our median / theirs)."""
    out = []
    for r in rows:
        if not r["case"].startswith("kitchen") or r["checkout"] != "cpmp":
            continue
        if not out:
            out.append(f"PDDLStream kuka (anchor, measured elsewhere): planning "
                       f"{PDDLSTREAM['planning']:.2f} s median, wall {PDDLSTREAM['wall']:.1f} s")
        solve = r.get("solve")
        out.append(f"{r['case']}: wall {r['wall']:.2f} s ({r['wall'] / PDDLSTREAM['wall']:.2f}x), "
                   f"cpu {_cell(r.get('cpu'))} s, solve {_cell(solve)} s"
                   + (f" ({solve / PDDLSTREAM['planning']:.2f}x)" if solve else "")
                   + f", cold {_cell(r.get('cold_wall'))} s")
    return out
# the stages before the roadmap is in memory
BEFORE_ROADMAP = ("load_theory", "load_world", "roadmap")


@dataclass
class Run:
    checkout: str  # "cpmp" or "cpmp-prev"
    case: str
    wall: float
    code: int | None
    cpu: float | None = None  # user + system seconds of the process (load-independent)
    status: str = ""
    plan_length: int | None = None
    seconds: dict[str, float] = field(default_factory=dict)
    cache: str | None = None
    size: dict[str, Any] = field(default_factory=dict)
    message: str = ""

    @property
    def after_roadmap(self) -> float | None:
        if "total" not in self.seconds:
            return None
        return self.seconds["total"] - sum(self.seconds.get(s, 0.0) for s in BEFORE_ROADMAP)


def _env(tree: Path | None, cache: Path | None) -> dict[str, str]:
    """The child's environment: `cache` as its cache, else this checkout's; `cpmp-prev` has
    a cache of its own (a subfolder), since cached files (pickled fits, layers) name the
    modules of the code that wrote them, which another checkout may not have."""
    env = dict(os.environ) if tree is None else tree_env(tree)
    if cache is not None:
        env["CPMP_CACHE_DIR"] = str(cache)
    elif tree is not None:
        env["CPMP_CACHE_DIR"] = str(cache_root() / "cpmp-prev")
    return env


def run_case(case: Case, *, tree: Path | None, vertices: int | None, timeout: float,
             max_horizon: int) -> Run:
    """One `cpmp plan` process (this checkout when `tree` is None)."""
    root = tree or REPO
    name = "cpmp" if tree is None else "cpmp-prev"
    with tempfile.TemporaryDirectory(prefix="cpmp-bench-") as tmp:
        cache = Path(tmp) / "cache" if case.cold else None
        cmd = [sys.executable, "-m", "sitcalc", "plan", str(root / case.theory),
               str(root / case.world), "--json", "--max-horizon", str(max_horizon),
               *(x.format(tmp=tmp) for x in case.extra)]
        if vertices is not None:
            cmd += ["--vertices", str(vertices)]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                                  cwd=root, env=_env(tree, cache))
        except subprocess.TimeoutExpired:
            return Run(name, case.name, time.perf_counter() - start, None, status="killed")
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    try:
        data = json.loads(proc.stdout)
    except json.JSONDecodeError:
        last = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or [""]
        return Run(name, case.name, wall, proc.returncode, cpu, "failed", message=last[0])
    roadmap = data.get("roadmap") or {}
    abstraction = roadmap.get("abstraction") or {}
    size = {"regions": roadmap.get("regions"), "transitions": roadmap.get("transitions"),
            "exact": [abstraction.get("exact_classes"), abstraction.get("exact_moves")],
            "clingo": [abstraction.get("classes"), abstraction.get("moves")]}
    if not abstraction:  # a checkout without the abstraction: clingo reads the extraction
        size["clingo"] = [roadmap.get("regions"), roadmap.get("transitions")]
        size["exact"] = [None, None]
    diagnostics = data.get("diagnostics") or {}
    message = diagnostics.get("message") or data.get("reason") or ""
    plan = data.get("plan")
    return Run(name, case.name, wall, proc.returncode, cpu, str(data.get("status")),
               None if plan is None else len(plan),
               {k: float(v) for k, v in (data.get("seconds") or {}).items()},
               roadmap.get("cache"), size, message)


def expected(case: Case, run: Run) -> bool:
    if case.plan_length is None:
        return run.status in ("UNSOLVABLE", "NO_PLAN_WITHIN_HORIZON") and run.code == 1
    return run.status == "PLAN_FOUND" and run.plan_length == case.plan_length


def _median(values: Sequence[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return statistics.median(vals) if vals else None


def summarize(case: Case, runs: Sequence[Run], cold: Run | None) -> dict[str, Any]:
    stages: dict[str, float] = {}
    names = dict.fromkeys(k for r in runs for k in r.seconds)
    for stage in names:
        value = _median([r.seconds.get(stage) for r in runs])
        if value is not None:
            stages[stage] = round(value, 3)
    last = runs[-1]
    return {
        "case": case.name,
        "checkout": last.checkout,
        "ok": all(expected(case, r) for r in runs),
        "status": last.status,
        "plan_length": last.plan_length,
        "wall": round(_median([r.wall for r in runs]) or 0.0, 3),
        "cpu": _r(_median([r.cpu for r in runs])),
        "after_roadmap": _r(_median([r.after_roadmap for r in runs])),
        "solve": stages.get("solve"),
        "cold_wall": None if cold is None else round(cold.wall, 3),
        "cold_cache": None if cold is None else cold.cache,
        "cache": last.cache,
        "size": last.size,
        "stages": stages,
        "runs": len(runs),
        "message": last.message[:300],
    }


def _r(x: float | None) -> float | None:
    return None if x is None else round(x, 3)


def _cell(x: Any, digits: int = 2) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}f}"
    return str(x)


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    head = ("case", "checkout", "outcome", "wall s", "cpu s", "after roadmap s", "solve s",
            "cold s", "regions/transitions", "exact", "clingo reads", "stages")
    lines = [head]
    for r in rows:
        s = r["size"]
        stages = " ".join(f"{k}={v:.2f}" for k, v in r["stages"].items()
                          if k not in ("total",) and v >= 0.01)
        outcome = f"{r['status']} {_cell(r['plan_length'])}" + ("" if r["ok"] else " UNEXPECTED")
        lines.append((r["case"], r["checkout"], outcome, _cell(r["wall"]), _cell(r["cpu"]),
                      _cell(r["after_roadmap"]), _cell(r["solve"]), _cell(r["cold_wall"]),
                      f"{_cell(s.get('regions'))}/{_cell(s.get('transitions'))}",
                      "/".join(_cell(x) for x in s.get("exact", [])),
                      "/".join(_cell(x) for x in s.get("clingo", [])), stages))
    widths = [max(len(str(line[i])) for line in lines) for i in range(len(head) - 1)]
    out = []
    for line in lines:
        cells = [str(c).ljust(w) for c, w in zip(line, widths, strict=False)]
        out.append("  ".join([*cells, str(line[-1])]).rstrip())
    return "\n".join(out)


def ratios(rows: Sequence[dict[str, Any]]) -> list[str]:
    out = []
    by = {(r["case"], r["checkout"]): r for r in rows}
    for (case, checkout), r in by.items():
        prev = by.get((case, "cpmp-prev"))
        if checkout != "cpmp" or prev is None:
            continue
        parts = []
        for key in ("wall", "cpu", "after_roadmap", "solve"):
            if r.get(key) and prev.get(key):
                parts.append(f"{key} {r[key] / prev[key]:.3f}x")
        out.append(f"{case}: this/prev " + ", ".join(parts))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="benchmarks/cpmp.py", description=__doc__.split("\n")[0])
    parser.add_argument("--cases", default=",".join(DEFAULT_CASES),
                        help=f"comma-separated, of {', '.join(c.name for c in CASES)}")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs per case (median)")
    parser.add_argument("--vertices", type=int, default=None,
                        help="roadmap vertices (default: each world's)")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per process")
    parser.add_argument("--max-horizon", type=int, default=20)
    parser.add_argument("--prev", type=Path, metavar="DIR",
                        help="another checkout, run side by side as cpmp-prev")
    parser.add_argument("--no-record", action="store_true",
                        help="do not write benchmarks/results/cpmp.json")
    parser.add_argument("--record", default="cpmp", metavar="NAME",
                        help="write benchmarks/results/NAME.json (default cpmp; the kitchen's "
                        "rows: cpmp_kitchen)")
    args = parser.parse_args(argv)
    known = {c.name: c for c in CASES}
    names = [n.strip() for n in args.cases.split(",") if n.strip()]
    bad = [n for n in names if n not in known]
    if bad or not names:
        parser.error(f"unknown case(s) {', '.join(bad) or '(none)'}; known: {', '.join(known)}")
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    trees: list[Path | None] = [None]
    if args.prev is not None:
        prev = args.prev.resolve()
        problem = check_tree(prev)  # its sitcalc and encodings, not this checkout's
        if problem is not None:
            parser.error(f"--prev: {problem}")
        trees.append(prev)
    for tree in trees:  # as a user runs it (this machine sets PYTHONDONTWRITEBYTECODE=1)
        subprocess.run([sys.executable, "-m", "compileall", "-q", "sitcalc", "motion"],
                       cwd=tree or REPO, check=False)
    rows = []
    for name in names:
        case = known[name]
        colds: dict[Path | None, Run | None] = {}
        runs: dict[Path | None, list[Run]] = {t: [] for t in trees}
        for tree in trees:
            colds[tree] = None
            if not case.cold:  # fill the cache (and say how long that took when it was empty)
                run = run_case(case, tree=tree, vertices=args.vertices, timeout=args.timeout,
                               max_horizon=args.max_horizon)
                colds[tree] = run if run.cache in ("built", "rebuilt") else None
        for _ in range(args.repeat):  # rounds: this checkout, then the other
            for tree in trees:
                runs[tree].append(run_case(case, tree=tree, vertices=args.vertices,
                                           timeout=args.timeout,
                                           max_horizon=args.max_horizon))
        for tree in trees:
            rows.append(summarize(case, runs[tree], colds[tree]))
            print(f"{case.name} ({rows[-1]['checkout']}): {rows[-1]['wall']:.2f} s",
                  file=sys.stderr, flush=True)
    print(format_table(rows))
    for line in ratios(rows) + anchor(rows):
        print(line)
    if not args.no_record:
        path = record(args.record, rows, settings={
            "cases": names, "repeat": args.repeat, "vertices": args.vertices,
            "max_horizon": args.max_horizon, "pddlstream_anchor": PDDLSTREAM,
            "prev": None if args.prev is None else str(args.prev)})
        print(f"results: {path.relative_to(REPO)}")
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
