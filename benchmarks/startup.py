"""What a `cpmp solve DOMAIN PROBLEM` process spends before and around clingo.

    python benchmarks/startup.py                                # this checkout
    python benchmarks/startup.py --baseline ../old-checkout      # two trees side by side
    python benchmarks/startup.py --instances s1-0,probBLOCKS-9-0 --runs 30

On the small IPC instances a whole `cpmp solve` run is about 0.1 s, most of it fixed cost, and
`benchmarks/ipc.py` cannot resolve a change of a few milliseconds in it (this machine's speed
drifts by tens of percent within minutes). This script measures the fixed parts one by one,
each in fresh processes of this Python, `--runs` times, and reports the minimum and the
median:

* `python`       `python -c pass`: the interpreter and `site`;
* `clingo`       `python -c "import clingo"`;
* `imports`      the modules `cpmp solve` imports for a PDDL task (`sitcalc.tools.cli`, the
                 `sitcalc.pddl` package, `sitcalc.language.parse`, `.check`, `.compile`, `.solver`,
                 clingo among them), timed in the child;
* `dataclasses`  of that, the time Python spends creating dataclasses (the child times
                 `dataclasses._process_class`);
* per instance, the whole `python -m sitcalc solve D P --json --plan-format ipc` process
                 (wall time), and the stages before clingo (read, simplify, relaxed
                 grounding, write, parse, check, LM-cut, compile), each the best of three
                 calls in a child after a first call that is not counted.

With `--baseline DIR` (another checkout) every row shows this tree, the baseline and the
ratio this / baseline, and the runs of the two trees alternate, so a drift of the machine
affects both alike. Each tree's `sitcalc` is imported from the tree itself (`PYTHONPATH`);
the script stops if a child imported it from elsewhere.
"""

from __future__ import annotations

import argparse
import compileall
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DEFAULT_SUITE = ROOT.parent / "shared" / "benchmarks" / "ipc"
DEFAULT_INSTANCES = ("miconic/s1-0", "logistics00/probLOGISTICS-4-0", "blocks/probBLOCKS-9-0")
IMPORTS = ("sitcalc.tools.cli", "sitcalc.pddl", "sitcalc.language.parse", "sitcalc.check",
           "sitcalc.compile", "sitcalc.solving.solver")
# the same modules in a checkout from before the package layout (a --baseline may be one)
FLAT = {"sitcalc.tools.cli": "sitcalc.cli",  # flat layout
        "sitcalc.language.parse": "sitcalc.parse",  # flat layout
        "sitcalc.solving.solver": "sitcalc.solver"}  # flat layout
STAGES = ("read", "simplify", "relaxed", "write", "parse", "check", "lmcut", "compile")
STAGE_CALLS = 3  # calls of the stages in each child, after one not counted; the best is kept

# Run in the child: import what `cpmp solve` imports for a PDDL task, timing the dataclasses.
IMPORT_CHILD = """
import dataclasses, json, sys, time
spent = [0.0, 0]
create = dataclasses._process_class
def timed(*args, **kwargs):
    start = time.perf_counter()
    try:
        return create(*args, **kwargs)
    finally:
        spent[0] += time.perf_counter() - start
        spent[1] += 1
dataclasses._process_class = timed
start = time.perf_counter()
for name in MODULES:
    try:
        __import__(name)
    except ModuleNotFoundError:
        __import__(FLAT[name])
seconds = time.perf_counter() - start
import sitcalc
print(json.dumps({"imports": seconds, "dataclasses": spent[0], "classes": spent[1],
                  "file": sitcalc.__file__}))
"""

# Run in the child: the stages of `load_pddl` + `solve_pddl` before clingo, best of N.
STAGE_CHILD = """
import inspect, json, sys, time
import sitcalc
from sitcalc.check import check
from sitcalc.compile import compile_theory
try:
    from sitcalc.language.parse import parse_text
except ImportError:  # a checkout from before the package layout
    from sitcalc.parse import parse_text  # flat layout
try:  # the front end as a package (550fedd on)
    from sitcalc.pddl import lmcut, read, relaxed, write
    read_task, prepare = read.read_task, relaxed.prepare
    Writer, landmarks_of = write.Writer, lmcut.landmarks_of
except ImportError:  # one module before it
    import sitcalc.pddl as P
    read_task, prepare, Writer, landmarks_of = P.read_task, P.prepare, P.Writer, P.landmarks_of
# what load_pddl passes to check in this tree
SPARED = "constraints_in_s0" in inspect.signature(check).parameters
CHECK = {"constraints_in_s0": False} if SPARED else {}
domain, problem, runs = sys.argv[1], sys.argv[2], int(sys.argv[3])
best = {}
for run in range(runs + 1):
    marks = [time.perf_counter()]
    task = read_task(domain, problem); marks.append(time.perf_counter())
    prepared = prepare(task, True); marks.append(time.perf_counter())
    prepared.ground; marks.append(time.perf_counter())
    text, names = Writer(prepared, domain, problem, True, True, True).write()
    marks.append(time.perf_counter())
    tree = parse_text(text, problem + ".sc"); marks.append(time.perf_counter())
    theory = check(tree, **CHECK); marks.append(time.perf_counter())
    landmarks_of(prepared, None); marks.append(time.perf_counter())
    compile_theory(theory); marks.append(time.perf_counter())
    if run:  # the first call warms caches (lazily imported modules, compiled regexes)
        for stage, a, b in zip(STAGES, marks, marks[1:]):
            best[stage] = min(best.get(stage, 1e9), b - a)
print(json.dumps({"stages": best, "file": sitcalc.__file__}))
"""


def fail(message: str) -> None:
    """Stop with `message` on stderr and exit code 2 (as argparse does for bad arguments)."""
    sys.stderr.write(f"startup.py: {message}\n")
    raise SystemExit(2)


class Tree:
    """A source tree to measure: its `sitcalc` is imported from it."""

    def __init__(self, path: Path) -> None:
        self.path = path.resolve()
        if not (self.path / "sitcalc" / "__init__.py").is_file():
            fail(f"{path}: no sitcalc/ package in this folder")
        self.env = dict(os.environ, PYTHONPATH=str(self.path))
        # byte-compiled once, as an installed package is (the environment may forbid writing
        # .pyc files, which would make every import compile the sources again)
        compileall.compile_dir(self.path / "sitcalc", quiet=1)

    def python(self, args: Sequence[str]) -> tuple[float, str]:
        """Run this Python with `args` in the tree; wall seconds and stdout."""
        start = time.perf_counter()
        done = subprocess.run([sys.executable, *args], cwd=self.path, env=self.env,
                              capture_output=True, text=True, check=False)
        seconds = time.perf_counter() - start
        if done.returncode not in (0, 1):
            fail(f"{self.path}: {' '.join(args[:3])} failed (exit {done.returncode}):\n"
                 f"{done.stderr[-2000:]}")
        return seconds, done.stdout

    def child(self, code: str, args: Sequence[str] = ()) -> dict[str, object]:
        _seconds, out = self.python(["-c", code, *args])
        data = json.loads(out.strip().splitlines()[-1])
        where = Path(str(data.get("file", ""))).resolve()
        if self.path not in where.parents:
            fail(f"a child imported sitcalc from {where}, not from {self.path} (is another "
                 "copy installed ahead of PYTHONPATH?)")
        return data


def measure(trees: Sequence[Tree], instances: Sequence[tuple[str, Path, Path]],
            runs: int) -> dict[str, list[list[float]]]:
    """Seconds of every row for every tree: `rows[name][tree index]` is a list of runs."""
    rows: dict[str, list[list[float]]] = {}

    def add(name: str, index: int, value: float) -> None:
        rows.setdefault(name, [[] for _ in trees])[index].append(value)

    # the children's code reads these constants, set in front of it
    imports_code = f"MODULES = {IMPORTS!r}\nFLAT = {FLAT!r}\n" + IMPORT_CHILD
    stage_code = f"STAGES = {STAGES!r}\n" + STAGE_CHILD
    for run in range(runs):
        order = list(enumerate(trees))
        if run % 2:
            order.reverse()
        for index, tree in order:
            add("python", index, tree.python(["-c", "pass"])[0])
            add("clingo", index, tree.python(["-c", "import clingo"])[0])
            data = tree.child(imports_code)
            add("imports", index, float(data["imports"]))  # type: ignore[arg-type]
            add("dataclasses", index, float(data["dataclasses"]))  # type: ignore[arg-type]
            for name, domain, problem in instances:
                seconds, _out = tree.python(["-m", "sitcalc", "solve", str(domain),
                                             str(problem), "--json", "--plan-format", "ipc"])
                add(f"{name}: cpmp solve", index, seconds)
                data = tree.child(stage_code, [str(domain), str(problem), str(STAGE_CALLS)])
                stages = data["stages"]
                assert isinstance(stages, dict)
                for stage in STAGES:
                    add(f"{name}: {stage}", index, float(stages[stage]))
    return rows


def report(rows: dict[str, list[list[float]]], labels: Sequence[str]) -> str:
    width = max([len("ms (min / median)"), *map(len, rows)])
    header = f"{'ms (min / median)':>{width}}" + "".join(f"  {label:>17}" for label in labels)
    if len(labels) == 2:
        header += f"  {'ratio (min)':>11}"
    lines = [header, "-" * len(header)]
    for name, per_tree in rows.items():
        cells = []
        for values in per_tree:
            cells.append(f"{min(values) * 1000:.1f} / {statistics.median(values) * 1000:.1f}")
        line = f"{name:>{width}}" + "".join(f"  {cell:>17}" for cell in cells)
        if len(per_tree) == 2 and min(per_tree[1]) > 0:
            line += f"  {min(per_tree[0]) / min(per_tree[1]):11.3f}"
        lines.append(line)
    return "\n".join(lines)


def find(suite: Path, names: Sequence[str]) -> list[tuple[str, Path, Path]]:
    out = []
    for name in names:
        matches = [p for p in sorted(suite.glob("*/*.pddl"))
                   if p.name != "domain.pddl" and (name == f"{p.parent.name}/{p.stem}"
                                                   or name == p.stem)]
        if not matches:
            fail(f"no instance {name!r} in {suite}")
        problem = matches[0]
        out.append((f"{problem.parent.name}/{problem.stem}", problem.parent / "domain.pddl",
                    problem))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", type=Path, help="another checkout to compare with")
    parser.add_argument("--suite", type=Path, default=DEFAULT_SUITE)
    parser.add_argument("--instances", default=",".join(DEFAULT_INSTANCES),
                        help="comma-separated DOMAIN/PROBLEM or PROBLEM names")
    parser.add_argument("--runs", type=int, default=15, help="fresh processes a row")
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    if not args.suite.is_dir():
        parser.error(f"{args.suite}: no such folder")
    trees = [Tree(ROOT)] + ([Tree(args.baseline)] if args.baseline else [])
    instances = find(args.suite, [n for n in args.instances.split(",") if n])
    rows = measure(trees, instances, args.runs)
    labels = ["this tree"] + (["baseline"] if args.baseline else [])
    print(f"# {sys.executable} ({sys.version.split()[0]}), {args.runs} runs a row; "
          f"this tree {trees[0].path}" + (f", baseline {trees[1].path}" if args.baseline
                                          else ""))
    print(report(rows, labels))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
