"""The IPC benchmark: cpmp against Fast Downward, pyperplan and a hand-written ASP baseline.

    python benchmarks/ipc.py                               # the whole suite, 120 s a run
    python benchmarks/ipc.py --domains blocks,gripper --timeout 60
    python benchmarks/ipc.py --instances probBLOCKS-4-0,s2-0 --planners cpmp,fd
    python benchmarks/ipc.py --clingo-arg=--configuration=trendy --json out.json
    python benchmarks/ipc.py --planners cpmp,fd --repeat 3   # median of three runs each
    python benchmarks/ipc.py --ray [ADDRESS]               # every instance a Ray task

For every instance of the suite (default `../shared/benchmarks/ipc` relative to the repo;
`--suite DIR`; a domain is a folder with `domain.pddl`, or with `<problem>-domain.pddl` /
`domain_<problem>.pddl` files) it runs, one after the other on the same machine:

* `cpmp`      `cpmp solve D P --json --plan-format ipc` itself (`python -m sitcalc`; with
              `--clingo-arg` or `--no-loop-check`, the worker below calling
              `sitcalc.pddl.solve_pddl`): translate -> parse -> check -> compile -> LM-cut
              landmark constraints -> clingo's incremental loop from the LM-cut value, plans
              of at most t steps (`idle_end`) and horizons skipped ahead;
* `cpmp-t2`   the same with `--threads 2`: clingo's portfolio of two solver configurations
              in parallel, the first answer wins (two cores for cpmp, one for the others:
              the CPU-time column says what that costs);
* `cpmp-lb`   the same without the landmark constraints (only `min_horizon` from LM-cut);
* `cpmp-plain` the literal translation: no state invariants, no symmetry breaking, no
              guards against no-op or irrelevant instances (the fair comparison with the
              baseline for the compile overhead);
* `cpmp-norel` cpmp with the irrelevant action instances kept (`load_pddl(...,
              relevance=False)`, docs/pddl.md "Irrelevant instances"): what leaving them
              out buys, side by side (ratio cpmp/norel); not in the default set;
* `cpmp-prev` `cpmp solve` of another checkout (`--prev DIR`, imported from DIR through
              `PYTHONPATH`), side by side with `cpmp` (ratio cpmp/prev): what a change
              buys, under the same noise (a separate run of each drifts by tens of
              percent); not in the default set;
* `baseline`  the same incremental loop (`sitcalc.solving.solver.solve_program`) on the hand-written
              plasp-style STRIPS encoding `benchmarks/strips_baseline.lp`, with instance facts
              from a relaxed-reachability grounding in this file (STRIPS instances only);
* `fd`        Fast Downward, `astar(lmcut())` (the driver shipped in `up-fast-downward`);
* `pyperplan` pyperplan, A* with hmax (`--pyperplan-heuristic` to change).

Every run is a separate process, timed by wall clock from start to exit (so translation,
grounding and interpreter start-up count for everyone; its CPU time, user and system, of the
process and the processes it waited for, is recorded too), and killed at `--timeout`: a
time-out is a failure and counts as the time limit in the totals. Every plan is validated by
`benchmarks/pddl_sim.py` (a plain simulation of the PDDL semantics over the `pddl` package's
reading of the files, not the compiled ASP) and its length compared with `optimal.tsv`.
With `--repeat N` every planner runs N times on each instance, in rounds (all planners,
then all again), and the table keeps the median wall time of each (a failed repetition, if
any, instead: none is hidden); every repetition's plan is validated. On this shared machine
the same run can take 20-70 % longer minutes later, so one round is a noisy measure.

The table gives, per instance: wall time, plan length and ground size of each planner (cpmp
and baseline: ground rules/atoms reported by clingo; fd and pyperplan: ground operators), and
the ratios cpmp/fd, cpmp/pyperplan and cpmp/baseline; then the suite's totals and geometric
means. A worker mode (`--worker KIND DOMAIN PROBLEM`) is what the runs other than `cpmp`,
`fd` and `pyperplan` execute.
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import json
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
PLANNERS = ("cpmp", "cpmp-t2", "cpmp-lb", "cpmp-plain", "cpmp-norel", "cpmp-prev", "baseline",
            "fd", "pyperplan")
# on request: an ablation, and another checkout
DEFAULT_PLANNERS = tuple(p for p in PLANNERS if p not in ("cpmp-norel", "cpmp-prev"))

sys.path.insert(0, str(REPO))
sys.path.insert(0, str(HERE))

from sitcalc.tools.sweep import add_ray_options, run_cases  # noqa: E402

# =========================================================================== instances


@dataclass(frozen=True)
class Instance:
    domain_name: str
    name: str
    domain: Path
    problem: Path
    optimal: int | None
    suite: str = ""  # the suite folder's name (`ipc`, `ipc-real`)


def resolve_suite(name: str, cwd: Path | None = None) -> Path | None:
    """A suite folder: `name` itself when it is a folder (relative to `cwd`), else
    `shared/benchmarks/<name>` in the nearest folder above this checkout that has one (a
    clone next to `shared/` and a worktree one level deeper both find it)."""
    path = Path(name)
    path = path if path.is_absolute() else (cwd or Path.cwd()) / path
    if path.is_dir():
        return path.resolve()
    if len(Path(name).parts) > 1 and not name.startswith(("shared/", "../")):
        return None  # a path that is not there
    for parent in REPO.parents:
        candidate = parent / "shared" / "benchmarks" / Path(name).name
        if candidate.is_dir():
            return candidate
    return None


# the shipped suite (a Path, for the scripts that import it)
DEFAULT_SUITE = resolve_suite("ipc") or REPO.parent / "shared" / "benchmarks" / "ipc"


def _domain_file(problem: Path) -> Path | None:
    stem = problem.stem
    for candidate in (f"{stem}-domain.pddl", f"domain-{stem}.pddl", f"domain_{stem}.pddl",
                      f"{stem}_domain.pddl", "domain.pddl"):
        path = problem.parent / candidate
        if path.is_file():
            return path
    return None


def optimal_table(suite: Path) -> Path | None:
    """The optimal lengths of a suite: its own `optimal.tsv`, else the one this repository
    keeps for it (`benchmarks/<suite name>/optimal.tsv`: the shared folders are read-only,
    and `ipc-real` comes without optima)."""
    for table in (suite / "optimal.tsv", HERE / suite.name / "optimal.tsv"):
        if table.is_file():
            return table
    return None


def read_optimal(table: Path | None) -> dict[tuple[str, str], int]:
    """(domain, problem) -> optimal length; rows whose length is not a number (`unknown`:
    no optimal planner proved one in its time limit) are left out."""
    optimal: dict[tuple[str, str], int] = {}
    if table is not None:
        for line in table.read_text().splitlines()[1:]:
            parts = line.split("\t")
            if len(parts) >= 3 and parts[2].strip().isdigit():
                optimal[(parts[0], parts[1])] = int(parts[2])
    return optimal


def find_instances(suite: Path, domains: Sequence[str] | None = None,
                   instances: Sequence[str] | None = None) -> list[Instance]:
    optimal = read_optimal(optimal_table(suite))
    out = []
    for folder in sorted(p for p in suite.iterdir() if p.is_dir()):
        if domains and folder.name not in domains:
            continue
        for problem in sorted(folder.glob("*.pddl")):
            if "domain" in problem.stem.lower():
                continue
            if instances and problem.stem not in instances:
                continue
            domain = _domain_file(problem)
            if domain is None:
                continue
            out.append(Instance(folder.name, problem.stem, domain, problem,
                                optimal.get((folder.name, problem.stem)), suite.name))
    return out


# =========================================================================== baseline grounding


def _asp_name(name: str) -> str:
    text = re.sub(r"[^a-z0-9_]", "_", name.lower())
    if not text or not text[0].isalpha():
        text = "n" + text
    return text + "_" if text == "not" else text


def _asp_term(name: str, args: Sequence[str]) -> str:
    if not args:
        return _asp_name(name)
    return f"{_asp_name(name)}(" + ",".join(_asp_name(a) for a in args) + ")"


class NotStrips(Exception):
    """The instance is outside the STRIPS fragment the baseline encoding covers."""


def strips_facts(domain: Path, problem: Path) -> tuple[str, dict[str, str], dict[str, int]]:
    """Instance facts for strips_baseline.lp, the map from action terms to IPC plan steps,
    and sizes. Grounds by relaxed reachability (a fixpoint of the delete relaxation), like
    the Fast Downward and plasp-style grounders; static preconditions are evaluated away."""
    from sitcalc import pddl as P
    from sitcalc.pddl.model import conjuncts

    task = P.read_task(domain, problem)
    changed = {lit.pred for a in task.actions for e in a.effects for lit in e.literals}
    static = {p for p in task.predicates if p not in changed}
    facts: dict[str, set[tuple[str, ...]]] = {p: set() for p in task.predicates}
    for pred, args in task.init:
        facts[pred].add(args)
    schemas = []
    for action in task.actions:
        pos: list[P.FAtom] = []
        neg: list[P.FAtom] = []
        eqs: list[tuple[bool, P.FEq]] = []
        for c in conjuncts(action.pre):
            if isinstance(c, P.FAtom):
                pos.append(c)
            elif isinstance(c, P.FNot) and isinstance(c.body, P.FAtom) and c.body.pred in static:
                neg.append(c.body)
            elif isinstance(c, P.FEq):
                eqs.append((True, c))
            elif isinstance(c, P.FNot) and isinstance(c.body, P.FEq):
                eqs.append((False, c.body))
            else:
                raise NotStrips(f"{action.name}: precondition is not a conjunction of atoms")
        for e in action.effects:
            if e.vars or not isinstance(e.cond, P.FTrue):
                raise NotStrips(f"{action.name}: conditional or universal effect")
        schemas.append((action, pos, neg, eqs))
    goal: list[tuple[str, tuple[str, ...]]] = []
    for c in conjuncts(task.goal):
        if not (isinstance(c, P.FAtom) and all(a[0] == "c" for a in c.args)):
            raise NotStrips("the goal is not a conjunction of ground atoms")
        goal.append((c.pred, tuple(a[1] for a in c.args)))

    def value(term: P.Term, env: dict[str, str]) -> str:
        return env[term[1]] if term[0] == "?" else term[1]

    def bindings(action: P.ActionDef, pos: list[P.FAtom]) -> Iterator[dict[str, str]]:
        domains = dict(action.params)
        order = sorted(pos, key=lambda a: (a.pred not in static, -len(a.args)))

        def extend(i: int, env: dict[str, str]) -> Iterator[dict[str, str]]:
            if i == len(order):
                rest = [p for p, _ in action.params if p not in env]
                for values in itertools.product(*(sorted(domains[p]) for p in rest)):
                    yield {**env, **dict(zip(rest, values, strict=True))}
                return
            atom = order[i]
            for fact in list(facts[atom.pred]):
                new = dict(env)
                ok = True
                for (kind, name), v in zip(atom.args, fact, strict=True):
                    if kind == "c":
                        ok = name == v
                    elif name in new:
                        ok = new[name] == v
                    else:
                        ok = v in domains[name]
                        new[name] = v
                    if not ok:
                        break
                if ok:
                    yield from extend(i + 1, new)

        yield from extend(0, {})

    ground: dict[tuple[str, tuple[str, ...]], tuple[list, list, list]] = {}
    changed_any = True
    while changed_any:
        changed_any = False
        for action, pos, neg, eqs in schemas:
            for env in bindings(action, pos):
                key = (action.name, tuple(env[p] for p, _ in action.params))
                if key in ground:
                    continue
                if any((value(e.left, env) == value(e.right, env)) != want for want, e in eqs):
                    continue
                if any(tuple(value(t, env) for t in a.args) in facts[a.pred] for a in neg):
                    continue
                pre = [(a.pred, tuple(value(t, env) for t in a.args)) for a in pos
                       if a.pred not in static]
                adds, dels = [], []
                for e in action.effects:
                    for lit in e.literals:
                        atom = (lit.pred, tuple(value(t, env) for t in lit.args))
                        (adds if lit.positive else dels).append(atom)
                ground[key] = (pre, adds, dels)
                for pred, args in adds:
                    if args not in facts[pred]:
                        facts[pred].add(args)
                        changed_any = True
    lines: list[str] = []
    steps: dict[str, str] = {}
    for pred, args in sorted(task.init):
        if pred not in static:
            lines.append(f"init({_asp_term(pred, args)}).")
    for pred, args in goal:
        lines.append(f"goal({_asp_term(pred, args)}).")
    for (name, args), (pre, adds, dels) in sorted(ground.items()):
        term = _asp_term(name, args)
        steps[term] = "(" + " ".join([name, *args]) + ")"
        lines.append(f"action({term}).")
        lines.extend(f"pre({term},{_asp_term(p, a)})." for p, a in pre)
        lines.extend(f"add({term},{_asp_term(p, a)})." for p, a in adds)
        lines.extend(f"del({term},{_asp_term(p, a)})." for p, a in dels)
    return "\n".join(lines) + "\n", steps, {"actions": len(ground)}


def baseline_program(facts: str) -> Any:
    from sitcalc.compile.program import Program
    from sitcalc.compile.resources import split_parts

    program = Program()
    for part, body in split_parts((HERE / "strips_baseline.lp").read_text()).items():
        program = program.add(part, body)
    return program.add("base", facts)


# =========================================================================== workers


def worker(kind: str, domain: str, problem: str, timeout: float, clingo_args: list[str],
           loop_check: bool, max_horizon: int) -> dict[str, Any]:
    start = time.perf_counter()
    out: dict[str, Any] = {"status": "ERROR"}
    from sitcalc.errors import CpmpError
    from sitcalc.solving.solver import solve, solve_program

    try:
        if kind in ("cpmp", "cpmp-t2", "cpmp-lb", "cpmp-plain", "cpmp-norel"):
            from sitcalc import pddl

            plain = kind == "cpmp-plain"
            theory = pddl.load_pddl(domain, problem, invariants=not plain, symmetry=not plain,
                                    noops=not plain,
                                    relevance=not plain and kind != "cpmp-norel")
            out["translate_seconds"] = time.perf_counter() - start
            if plain:
                out["min_horizon"] = 0
                remaining = max(timeout - (time.perf_counter() - start), 0.1)
                result = solve(theory, timeout=remaining, clingo_args=clingo_args,
                               loop_check=loop_check, max_horizon=max_horizon)
            else:
                # the timeout counts from the worker's start, translation included
                result = pddl.solve_pddl(domain, problem, theory=theory,
                                         use_landmarks=kind != "cpmp-lb", timeout=timeout,
                                         threads=2 if kind == "cpmp-t2" else 1,
                                         clingo_args=clingo_args, loop_check=loop_check,
                                         max_horizon=max_horizon, started=start)
                extra = dict(result.stats.extra)
                out["min_horizon"] = extra.get("lower_bound", 0)
                out["landmarks"] = extra.get("landmarks", 0)
            plan = pddl.plan_to_ipc(result.plan or (), theory)
        elif kind == "baseline":
            try:
                facts, steps, sizes = strips_facts(Path(domain), Path(problem))
            except NotStrips as error:
                return {"status": "N/A", "reason": str(error)}
            out["translate_seconds"] = time.perf_counter() - start
            out["ground_actions"] = sizes["actions"]
            remaining = max(timeout - (time.perf_counter() - start), 0.1)
            result = solve_program(baseline_program(facts), timeout=remaining,
                                   clingo_args=clingo_args, loop_check=loop_check,
                                   max_horizon=max_horizon)
            plan = [steps[s.replace(" ", "")] for s in (result.plan or ())]
        else:
            raise ValueError(kind)
    except CpmpError as error:
        return {"status": "ERROR", "reason": error.render()}
    stats = result.stats
    out.update(
        status=result.status.value,
        reason=result.reason,
        plan=plan if result.plan is not None else None,
        horizon=result.horizon,
        ground_rules=stats.ground_rules,
        atoms=stats.atoms,
        ground_seconds=stats.ground_seconds,
        solve_seconds=stats.solve_seconds,
        conflicts=stats.conflicts,
        steps=[[s.horizon, round(s.ground_seconds, 4), round(s.solve_seconds, 4), s.result,
                s.conflicts] for s in stats.steps],
        extra={k: v for k, v in stats.extra},
        seconds=time.perf_counter() - start,
    )
    return out


# =========================================================================== runs


@dataclass
class Run:
    planner: str
    status: str  # "solved" | "timeout" | "failed" | "n/a"
    seconds: float
    length: int | None = None
    valid: bool | None = None
    optimal: bool | None = None
    size: str = ""
    note: str = ""
    detail: dict[str, Any] = field(default_factory=dict)
    cpu: float = 0.0  # user + system seconds of the run's processes
    max_rss_mb: float = 0.0  # peak resident memory of the run's largest process (MiB)
    repeats: list[float] = field(default_factory=list)  # every run's wall time (--repeat)


def median_run(runs: Sequence[Run]) -> Run:
    """One record for the repetitions of a run: a failed or timed-out repetition if there is
    one (so no failure is hidden), else the solved run of median wall time (the lower middle
    of an even number), with every repetition's wall time in `repeats`."""
    bad = [r for r in runs if r.status != "solved"]
    chosen = bad[0] if bad else sorted(runs, key=lambda r: r.seconds)[(len(runs) - 1) // 2]
    chosen.repeats = [r.seconds for r in runs]
    return chosen


def _children_cpu() -> float:
    """User + system seconds of every child process waited for so far (runs are one at a
    time, so the difference around a run is that run's)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


@dataclass(frozen=True)
class Proc:
    """What a finished (or killed) process left: exit code (None when killed at the time
    limit), its output, wall seconds, and the peak resident memory of it and the processes it
    waited for (MiB, from `wait4`: FD's translator and search are children of its driver)."""

    code: int | None
    out: str
    err: str
    seconds: float
    max_rss_mb: float


def _run_process(cmd: Sequence[str], timeout: float, cwd: str | None = None,
                 env: dict[str, str] | None = None) -> Proc:
    """Run `cmd` in its own process group; kill that group at the time limit."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=cwd, start_new_session=True, env=env)
    chunks: dict[str, str] = {}

    def drain(name: str, stream: Any) -> None:
        chunks[name] = stream.read()

    readers = [threading.Thread(target=drain, args=(n, s), daemon=True)
               for n, s in (("out", proc.stdout), ("err", proc.stderr))]
    for reader in readers:
        reader.start()
    killed = threading.Event()

    def kill() -> None:
        killed.set()
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    timer = threading.Timer(timeout, kill)
    timer.start()
    try:
        # wait4, not communicate: the child's own peak memory (ru_maxrss, KiB on Linux)
        _pid, status, usage = os.wait4(proc.pid, 0)
    finally:
        timer.cancel()
    seconds = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    if killed.is_set():  # its children may hold the pipes open: end them too
        kill()
    for reader in readers:
        reader.join()
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()
    code = None if killed.is_set() else proc.returncode
    return Proc(code, chunks.get("out", ""), chunks.get("err", ""), seconds,
                usage.ru_maxrss / 1024)


def fd_driver() -> Path | None:
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(list(spec.submodule_search_locations)[0]) / "downward" / "fast-downward.py"
    return path if path.is_file() else None


FD_SEARCH = "astar(lmcut())"
# Fast Downward's LM-cut refuses conditional effects (exit 34, "unsupported"); its h_max,
# also admissible, takes them: the optimal configuration for those tasks
FD_FALLBACK = "astar(hmax())"
FD_UNSUPPORTED = 34


def run_fd(inst: Instance, timeout: float, search: str | None = None,
           memory_limit: str | None = None, cpu_limit: float | None = None) -> Run:
    """Fast Downward's driver on `inst`: `search` if given, else `astar(lmcut())` and, where
    LM-cut refuses the task, `astar(hmax())` (the time of the run that answered; `detail`
    says which configuration). `detail["translate_seconds"]` is the translator's wall time
    as it reports it. `memory_limit` and `cpu_limit` (seconds of CPU) are the driver's own
    limits (`--overall-memory-limit`, `--overall-time-limit`); `timeout` is wall clock."""
    driver = fd_driver()
    if driver is None:
        return Run("fd", "n/a", 0.0, note="up-fast-downward not installed")
    run = _run_fd_once(driver, inst, timeout, search or FD_SEARCH, memory_limit, cpu_limit)
    if search is None and run.detail.get("exit") == FD_UNSUPPORTED:
        run = _run_fd_once(driver, inst, timeout, FD_FALLBACK, memory_limit, cpu_limit)
    return run


def _run_fd_once(driver: Path, inst: Instance, timeout: float, search: str,
                 memory_limit: str | None, cpu_limit: float | None) -> Run:
    with tempfile.TemporaryDirectory(prefix="ipc-fd-") as tmp:
        cmd = [sys.executable, str(driver), "--plan-file", "plan.txt"]
        if memory_limit:
            cmd += ["--overall-memory-limit", memory_limit]
        if cpu_limit:
            cmd += ["--overall-time-limit", f"{cpu_limit:g}s"]
        cmd += [str(inst.domain), str(inst.problem), "--search", search]
        proc = _run_process(cmd, timeout, cwd=tmp)
        detail: dict[str, Any] = {"search": search, "exit": proc.code}
        done = re.search(r"Done! \[[\d.]+s CPU, ([\d.]+)s wall-clock\]", proc.out)
        if done:
            detail["translate_seconds"] = float(done.group(1))
        if proc.code is None:
            return Run("fd", "timeout", proc.seconds, detail=detail,
                       max_rss_mb=proc.max_rss_mb)
        plan_file = Path(tmp) / "plan.txt"
        if proc.code != 0 or not plan_file.is_file():
            return Run("fd", "failed", proc.seconds, detail=detail, max_rss_mb=proc.max_rss_mb,
                       note=f"exit {proc.code} ({search}): {_last(proc.err or proc.out)}")
        detail["plan"] = [line for line in plan_file.read_text().splitlines()
                          if line.strip() and not line.startswith(";")]
    match = re.search(r"Translator operators: (\d+)", proc.out)
    return Run("fd", "solved", proc.seconds, size=f"{match.group(1)} ops" if match else "",
               detail=detail, max_rss_mb=proc.max_rss_mb)


def run_pyperplan(inst: Instance, timeout: float, heuristic: str) -> Run:
    exe = shutil.which("pyperplan")
    if exe is None:
        return Run("pyperplan", "n/a", 0.0, note="pyperplan not installed")
    with tempfile.TemporaryDirectory(prefix="ipc-pyperplan-") as tmp:
        domain = Path(tmp) / "domain.pddl"
        problem = Path(tmp) / inst.problem.name
        shutil.copy(inst.domain, domain)
        shutil.copy(inst.problem, problem)
        cmd = [exe, "-H", heuristic, "-s", "astar", str(domain), str(problem)]
        proc = _run_process(cmd, timeout, cwd=tmp)
        if proc.code is None:
            return Run("pyperplan", "timeout", proc.seconds, max_rss_mb=proc.max_rss_mb)
        soln = Path(str(problem) + ".soln")
        if not soln.is_file():
            return Run("pyperplan", "failed", proc.seconds, note=_last(proc.err or proc.out),
                       max_rss_mb=proc.max_rss_mb)
        plan = [line for line in soln.read_text().splitlines() if line.strip()]
    match = re.search(r"(\d+) Operators created", proc.err + proc.out)
    return Run("pyperplan", "solved", proc.seconds,
               size=f"{match.group(1)} ops" if match else "", detail={"plan": plan},
               max_rss_mb=proc.max_rss_mb)


def tree_env(tree: Path) -> dict[str, str]:
    """The environment that makes `python -m sitcalc`, run in the folder `tree`, import the
    checkout `tree`."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(tree), env.get("PYTHONPATH")) if p)
    return env


# Run in a child: where `sitcalc` and the encodings it reads come from (as
# `sitcalc.compile.resources` finds them: the package `cpmp_encodings`, else the source tree's).
_PROBE = """
import importlib.util, sitcalc
try:
    from sitcalc.compile import resources
except ImportError:  # a checkout from before the package layout
    from sitcalc import resources
spec = importlib.util.find_spec("cpmp_encodings")
places = list(spec.submodule_search_locations or []) if spec else []
print(sitcalc.__file__)
print(places[0] if places else resources._SOURCE_TREE)
"""


def check_tree(tree: Path) -> str | None:
    """Why `tree` cannot stand for `cpmp-prev` (its `sitcalc` not what a child imports with
    `tree_env`), or None; compiles its bytecode, as for this checkout."""
    if not (tree / "sitcalc" / "__init__.py").is_file():
        return f"{tree}: no sitcalc package in it"
    probe = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                           env=tree_env(tree), cwd=tree)
    lines = probe.stdout.splitlines()
    if len(lines) != 2:
        return f"{tree}: its sitcalc does not import: {_last(probe.stderr)}"
    for what, where in zip(("sitcalc", "the encodings"), lines, strict=True):
        found = Path(where).resolve()
        if not found.is_relative_to(tree.resolve()):
            hint = " (link them: ln -s encodings cpmp_encodings)" if what != "sitcalc" else ""
            return f"{tree}: a child reads {what} from {found} instead{hint}"
    import compileall

    compileall.compile_dir(tree / "sitcalc", quiet=1)
    return None


def cpmp_command() -> list[str]:
    """The `cpmp` a user runs: the console script installed next to this interpreter (pip's
    entry point; `python -m sitcalc` only where there is none)."""
    script = Path(sys.executable).parent / "cpmp"
    return [str(script)] if script.is_file() else [sys.executable, "-m", "sitcalc"]


def run_cli(inst: Instance, timeout: float, max_horizon: int, threads: int = 1,
            tree: Path | None = None) -> Run:
    """`cpmp solve DOMAIN PROBLEM` itself, as a user runs it (the installed `cpmp` script,
    `cpmp_command`), with `--json` for the statistics; with `tree`, the same script
    importing that checkout (`cpmp-prev`, through `PYTHONPATH`)."""
    name = "cpmp-prev" if tree is not None else "cpmp" if threads == 1 else f"cpmp-t{threads}"
    cmd = [*cpmp_command(), "solve", str(inst.domain), str(inst.problem),
           "--json", "--plan-format", "ipc", "--timeout", f"{timeout:g}",
           "--max-horizon", str(max_horizon)]
    if threads > 1:
        cmd += ["--threads", str(threads)]
    proc = _run_process(cmd, timeout + 5, cwd=None if tree is None else str(tree),
                        env=None if tree is None else tree_env(tree))
    rss = proc.max_rss_mb
    if proc.code is None:
        return Run(name, "timeout", proc.seconds, note="killed", max_rss_mb=rss)
    try:
        data = json.loads(proc.out)
    except json.JSONDecodeError:
        return Run(name, "failed", proc.seconds, note=_last(proc.err or proc.out),
                   max_rss_mb=rss)
    stats = data.get("stats", {})
    detail = {"status": data.get("status"), "plan": data.get("plan"),
              "horizon": data.get("horizon"), "reason": data.get("reason", ""),
              "ground_rules": stats.get("ground_rules", 0), "atoms": stats.get("atoms", 0),
              "ground_seconds": stats.get("ground_seconds", 0.0),
              "solve_seconds": stats.get("solve_seconds", 0.0),
              "min_horizon": stats.get("lower_bound", 0),
              "landmarks": stats.get("landmarks", 0),
              "conflicts": stats.get("conflicts", 0),
              "steps": [[s["horizon"], s["ground_seconds"], s["solve_seconds"], s["result"],
                         s.get("conflicts", 0)]
                        for s in stats.get("steps", [])]}
    size = f"{detail['ground_rules']}r/{detail['atoms']}a"
    if detail["status"] == "PLAN_FOUND":
        return Run(name, "solved", proc.seconds, size=size, detail=detail, max_rss_mb=rss)
    if detail["status"] == "TIMEOUT" or proc.seconds >= timeout:
        return Run(name, "timeout", proc.seconds, size=size, detail=detail, max_rss_mb=rss)
    return Run(name, "failed", proc.seconds, size=size, max_rss_mb=rss,
               note=detail["reason"] or _last(proc.err) or str(detail["status"]),
               detail=detail)


def run_worker(kind: str, inst: Instance, timeout: float, clingo_args: Sequence[str],
               loop_check: bool, max_horizon: int) -> Run:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", kind, str(inst.domain),
           str(inst.problem), "--timeout", str(timeout), "--max-horizon", str(max_horizon)]
    cmd += [f"--clingo-arg={a}" for a in clingo_args]
    if not loop_check:
        cmd.append("--no-loop-check")
    # the worker gets a little longer than its own deadline to report a TIMEOUT itself
    proc = _run_process(cmd, timeout + 5)
    seconds, rss = proc.seconds, proc.max_rss_mb
    if proc.code is None:
        return Run(kind, "timeout", seconds, note="killed", max_rss_mb=rss)
    try:
        data = json.loads(proc.out.strip().splitlines()[-1])
    except (json.JSONDecodeError, IndexError):
        return Run(kind, "failed", seconds, note=_last(proc.err or proc.out), max_rss_mb=rss)
    status = data.get("status")
    size = f"{data.get('ground_rules', 0)}r/{data.get('atoms', 0)}a" if "atoms" in data else ""
    if status == "N/A":
        return Run(kind, "n/a", seconds, note=data.get("reason", ""))
    if status == "PLAN_FOUND":
        return Run(kind, "solved", seconds, size=size, detail=data, max_rss_mb=rss)
    if status == "TIMEOUT" or seconds >= timeout:
        return Run(kind, "timeout", seconds, size=size, detail=data, max_rss_mb=rss)
    return Run(kind, "failed", seconds, size=size, note=data.get("reason", status or ""),
               detail=data, max_rss_mb=rss)


def _last(text: str) -> str:
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1][:160] if lines else ""


def validate_run(run: Run, inst: Instance, sim_task: Any) -> None:
    import pddl_sim

    if run.status != "solved":
        return
    plan = run.detail.get("plan") or []
    verdict = pddl_sim.validate(inst.domain, inst.problem, plan, task=sim_task)
    run.length = verdict.length
    run.valid = verdict.valid
    run.optimal = None if inst.optimal is None else verdict.length == inst.optimal
    if not verdict.valid:
        run.note = f"INVALID: {verdict.message}"
        run.status = "failed"
    elif run.optimal is False:
        run.note = f"length {verdict.length} != optimal {inst.optimal}"
        run.status = "failed"


def check_against_fd(inst: Instance, runs: dict[str, Run]) -> None:
    """Where the suite gives no optimum (`unknown` in optimal.tsv), Fast Downward's optimal
    plan of the same run is the reference: a longer cpmp plan is marked not optimal."""
    fd = runs.get("fd")
    if inst.optimal is not None or fd is None or fd.status != "solved":
        return
    for name, run in runs.items():
        if name.startswith("cpmp") and run.status == "solved" and run.length is not None:
            run.optimal = run.length == fd.length
            if not run.optimal:
                run.note = f"length {run.length} != Fast Downward's optimal {fd.length}"
                run.status = "failed"


def targets(results: list[tuple[Instance, dict[str, Run]]], timeout: float) -> str:
    """The issue-27 targets for cpmp against Fast Downward, as measured in this run."""
    both = [(i, r["cpmp"], r["fd"]) for i, r in results if "cpmp" in r and "fd" in r]
    if not both:
        return ""
    lines = ["", "targets (cpmp against fd):"]
    slow = [f"{i.domain_name}/{i.name}" for i, c, f in both
            if f.status == "solved" and f.seconds < 1 and _charged(c, timeout) > 10]
    lines.append(f"  fd < 1 s and cpmp > 10 s: {len(slow)} {' '.join(slow)}")
    big = [f"{i.domain_name}/{i.name} ({c.max_rss_mb:.0f} MiB)" for i, c, f in both
           if f.detail.get("translate_seconds", 99) < 1 and c.max_rss_mb > 2048]
    lines.append(f"  cpmp above 2 GiB where fd translates in < 1 s: {len(big)} {' '.join(big)}")
    wrong = [f"{i.domain_name}/{i.name}" for i, c, _ in both
             if c.valid is False or c.optimal is False]
    lines.append(f"  cpmp plans invalid or not optimal: {len(wrong)} {' '.join(wrong)}")
    peak = max((c.max_rss_mb for _, c, _ in both), default=0.0)
    lines.append(f"  cpmp peak memory over all runs: {peak:.0f} MiB")
    return "\n".join(lines)


def result_rows(results: list[tuple[Instance, dict[str, Run]]]) -> list[dict[str, Any]]:
    """One row per instance and planner, for `results.record`."""
    rows = []
    for inst, runs in results:
        for name, run in runs.items():
            rows.append({"suite": inst.suite, "domain": inst.domain_name,
                         "instance": inst.name, "optimal": inst.optimal, "planner": name,
                         "status": run.status, "seconds": round(run.seconds, 3),
                         "cpu": round(run.cpu, 3), "max_rss_mb": round(run.max_rss_mb, 1),
                         "length": run.length, "valid": run.valid, "is_optimal": run.optimal,
                         "conflicts": (run.detail or {}).get("conflicts"),
                         "size": run.size, "note": run.note})
    return rows


# =========================================================================== report


def _fmt_time(run: Run | None, timeout: float) -> str:
    if run is None:
        return "-"
    if run.status == "solved":
        return f"{run.seconds:.2f}"
    if run.status == "timeout":
        return f">{timeout:g}"
    return run.status


def _charged(run: Run, timeout: float) -> float:
    return run.seconds if run.status == "solved" else timeout


def _ratio(a: Run | None, b: Run | None, timeout: float) -> str:
    if a is None or b is None or "n/a" in (a.status, b.status):
        return "-"
    if a.status != "solved" and b.status != "solved":
        return "both fail"
    text = f"{_charged(a, timeout) / max(_charged(b, timeout), 1e-9):.2f}"
    if a.status != "solved":
        return ">" + text
    if b.status != "solved":
        return "<" + text
    return text


def _geomean(values: Sequence[float]) -> float:
    return math.exp(sum(math.log(max(v, 1e-9)) for v in values) / len(values)) if values else 0


SHORT = {"cpmp": "cpmp", "cpmp-t2": "t2", "cpmp-lb": "lb", "cpmp-plain": "plain",
         "cpmp-norel": "norel", "cpmp-prev": "prev", "baseline": "base", "fd": "fd",
         "pyperplan": "pyp"}


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows, strict=True)]
    lines = ["  ".join(str(x).rjust(w) for x, w in zip(head, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(str(x).rjust(w) for x, w in zip(row, widths, strict=True))
              for row in rows]
    return lines


def report(results: list[tuple[Instance, dict[str, Run]]], planners: Sequence[str],
           timeout: float) -> str:
    """Wall times (s; '>T' a time-out, 'failed'/'wrong' otherwise), ratios, sizes, totals."""
    pairs = [(a, b) for a, b in (("cpmp", "fd"), ("cpmp", "pyperplan"), ("cpmp-t2", "fd"),
                                 ("cpmp-t2", "pyperplan"), ("cpmp-lb", "fd"),
                                 ("cpmp-lb", "pyperplan"), ("cpmp-plain", "baseline"),
                                 ("cpmp", "baseline"), ("cpmp", "cpmp-norel"),
                                 ("cpmp", "cpmp-prev"), ("cpmp-prev", "fd"))
             if a in planners and b in planners]
    head = ["instance", "opt"] + [SHORT[p] for p in planners]
    head += [f"{SHORT[a]}/{SHORT[b]}" for a, b in pairs]
    rows, size_rows, notes = [], [], []
    for inst, runs in results:
        row = [f"{inst.domain_name}/{inst.name}", str(inst.optimal or "?")]
        sizes = [f"{inst.domain_name}/{inst.name}"]
        for p in planners:
            run = runs.get(p)
            cell = _fmt_time(run, timeout)
            if run is not None and run.valid is False or run is not None and run.optimal is False:
                cell = "wrong"
            row.append(cell)
            sizes.append(run.size if run and run.size else "-")
            if run and run.note and run.status != "n/a":
                notes.append(f"{inst.domain_name}/{inst.name} {p}: {run.note}")
        row += [_ratio(runs.get(a), runs.get(b), timeout) for a, b in pairs]
        rows.append(row)
        size_rows.append(sizes)
    summary = []
    for p in planners:
        runs = [r[p] for _, r in results if p in r and r[p].status != "n/a"]
        solved = [r for r in runs if r.status == "solved"]
        total = sum(_charged(r, timeout) for r in runs)
        cpu = sum(r.cpu for r in runs)
        wrong = sum(1 for r in runs if r.valid is False or r.optimal is False)
        summary.append(f"{p:10s} solved {len(solved):2d}/{len(runs)}  total {total:8.2f} s"
                       f"  cpu {cpu:8.2f} s  (time-outs and failures charged {timeout:g} s; "
                       f"invalid or non-optimal plans: {wrong})")
        # clasp's conflicts: the search's work, the same in every run with one thread
        counted = [r.detail["conflicts"] for r in runs if "conflicts" in (r.detail or {})]
        if counted:
            summary.append(f"{'':10s} conflicts {sum(counted)} over the {len(counted)} runs "
                           "that report them")
    for a, b in pairs:
        both = [(r[a], r[b]) for _, r in results if a in r and b in r
                and "n/a" not in (r[a].status, r[b].status)]
        if not both:
            continue
        ratios = [_charged(x, timeout) / max(_charged(y, timeout), 1e-9) for x, y in both]
        ta = sum(_charged(x, timeout) for x, _ in both)
        tb = sum(_charged(y, timeout) for _, y in both)
        summary.append(f"{a + '/' + b:21s} geometric mean {_geomean(ratios):7.3f}   total "
                       f"{ta:8.2f} / {tb:8.2f} = {ta / max(tb, 1e-9):7.3f}   over {len(both)} "
                       "instances")
    for a, b in (("cpmp-plain", "baseline"), ("cpmp", "baseline")):
        if a not in planners or b not in planners:
            continue
        both = [(r[a], r[b]) for _, r in results if a in r and b in r
                and r[a].status == r[b].status == "solved"]
        if both:
            ta = sum(x.detail["ground_seconds"] + x.detail["solve_seconds"] for x, _ in both)
            tb = sum(y.detail["ground_seconds"] + y.detail["solve_seconds"] for _, y in both)
            summary.append(f"{a + '/' + b:21s} clingo ground+solve only: {ta:8.2f} / "
                           f"{tb:8.2f} = {ta / max(tb, 1e-9):7.3f}   over the {len(both)} "
                           "instances both solved")
    lines = ["wall time (s) per run, process start to exit:"]
    lines += _table(head, rows)
    lines += ["", "ground size (cpmp*, base: clingo rules r / atoms a at the last horizon; "
              "fd, pyp: ground operators):"]
    lines += _table(["instance"] + [SHORT[p] for p in planners], size_rows)
    lines.append("")
    lines += summary
    if notes:
        lines.append("")
        lines += notes
    return "\n".join(lines)


# =========================================================================== optima


OPTIMAL_HEAD = ("domain", "problem", "optimal_length", "planner", "seconds", "cpu_seconds",
                "note")


def compute_optimal(instances: Sequence[Instance], out: Path, timeout: float,
                    memory_limit: str) -> None:
    """Optimal lengths by Fast Downward into `out` (a TSV with `OPTIMAL_HEAD`): A* with
    LM-cut, or with h_max where LM-cut refuses the task (conditional effects); each plan is
    replayed by `pddl_sim` before its length is written. An instance not solved within
    `timeout` seconds of CPU (or `memory_limit`) is written `unknown`, with the reason.
    Rows of `out` for other instances are kept, so that hard instances can be run again
    alone."""
    import pddl_sim

    rows: dict[tuple[str, str], list[str]] = {}
    if out.is_file():
        for line in out.read_text().splitlines()[1:]:
            parts = line.split("\t")
            if len(parts) >= 3:
                rows[(parts[0], parts[1])] = parts
    for inst in instances:
        cpu = _children_cpu()
        # the limit is Fast Downward's own, in CPU seconds (its driver's RLIMIT_CPU), so that
        # what is `unknown` does not depend on what else runs on the machine
        run = run_fd(inst, 4 * timeout + 30, memory_limit=memory_limit, cpu_limit=timeout)
        cpu = _children_cpu() - cpu
        search = str(run.detail.get("search", FD_SEARCH))
        length, note = "unknown", run.note or run.status
        if run.status == "solved":
            verdict = pddl_sim.validate(inst.domain, inst.problem, run.detail["plan"])
            if verdict.valid:
                length, note = str(verdict.length), ""
            else:
                note = f"plan rejected by pddl_sim: {verdict.message}"
        elif run.detail.get("exit") in (21, 23, 24):
            note = f"not solved in {timeout:g} s of CPU"
        elif run.status == "timeout":
            note = f"killed after {run.seconds:.0f} s of wall time"
        elif run.detail.get("exit") in (20, 22):
            note = f"not solved in {memory_limit} of memory"
        rows[(inst.domain_name, inst.name)] = [
            inst.domain_name, inst.name, length, f"fd {search}", f"{run.seconds:.2f}",
            f"{cpu:.2f}", note.replace("\t", " ")[:200]]
        print("\t".join(rows[(inst.domain_name, inst.name)]), flush=True)
        lines = ["\t".join(OPTIMAL_HEAD)] + ["\t".join(r) for _, r in sorted(rows.items())]
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text("\n".join(lines) + "\n")  # after every instance: a long run keeps


# =========================================================================== main


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--suite", default="ipc",
                        help="comma-separated suite folders, or names under "
                             "../shared/benchmarks (default ipc; ipc-real: the real files "
                             "of 20 domains, optima in benchmarks/ipc-real/optimal.tsv)")
    parser.add_argument("--domains", help="comma-separated domain folders")
    parser.add_argument("--instances", help="comma-separated problem names (file stems)")
    parser.add_argument("--planners", default=",".join(DEFAULT_PLANNERS),
                        help=f"comma-separated, from {','.join(PLANNERS)}")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds a run")
    parser.add_argument("--repeat", type=int, default=1, metavar="N",
                        help="run every planner N times on each instance, one round after "
                             "the other, and keep the median wall time (default 1)")
    parser.add_argument("--max-horizon", type=int, default=200)
    parser.add_argument("--clingo-arg", action="append", default=[], metavar="ARG",
                        help="passed to clingo for cpmp and baseline (repeatable)")
    parser.add_argument("--no-loop-check", action="store_true",
                        help="solve without the loop-free termination test (cpmp, baseline)")
    parser.add_argument("--pyperplan-heuristic", default="hmax")
    parser.add_argument("--prev", type=Path, metavar="DIR",
                        help="another checkout, run as the planner cpmp-prev")
    parser.add_argument("--json", type=Path, help="write every run's record here")
    parser.add_argument("--results", type=Path, metavar="DIR",
                        help="where results.record writes (default benchmarks/results)")
    parser.add_argument("--write-optimal", type=Path, metavar="TSV",
                        help="compute the optimal lengths with Fast Downward into TSV "
                             "(A* with LM-cut, h_max where LM-cut refuses the task; "
                             "--timeout a run, --fd-memory) instead of benchmarking")
    parser.add_argument("--fd-memory", default="8G",
                        help="Fast Downward's memory limit for --write-optimal (8G)")
    add_ray_options(parser, "every instance a Ray task; runs in parallel share the CPUs")
    parser.add_argument("--worker", nargs=3, metavar=("KIND", "DOMAIN", "PROBLEM"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)

    if args.worker:
        kind, domain, problem = args.worker
        data = worker(kind, domain, problem, args.timeout, args.clingo_arg,
                      not args.no_loop_check, args.max_horizon)
        sys.stdout.write(json.dumps(data) + "\n")
        return 0

    import pddl_sim

    planners = [p for p in args.planners.split(",") if p]
    for p in planners:
        if p not in PLANNERS:
            parser.error(f"unknown planner {p}; choose from {', '.join(PLANNERS)}")
    suites = []
    for name in args.suite.split(","):
        found = resolve_suite(name)
        if found is None:
            parser.error(f"{name}: no such folder, nor shared/benchmarks/{name} above "
                         f"{REPO} (give the suite with --suite DIR)")
        suites.append(found)
    suite = ", ".join(str(s) for s in suites)
    instances = [i for found in suites
                 for i in find_instances(found, args.domains.split(",") if args.domains
                                         else None,
                                         args.instances.split(",") if args.instances else None)]
    if not instances:
        parser.error(f"no instances found under {suite}")
    if args.write_optimal is not None:
        compute_optimal(instances, args.write_optimal, args.timeout, args.fd_memory)
        return 0
    if args.repeat < 1:
        parser.error(f"--repeat {args.repeat}: give at least 1")
    if ("cpmp-prev" in planners) != (args.prev is not None):
        parser.error("the planner cpmp-prev and --prev DIR go together")
    if args.prev is not None:
        args.prev = args.prev.resolve()
        problem = check_tree(args.prev)
        if problem:
            parser.error(problem)
    # An installed cpmp has its bytecode compiled (pip does it); a source checkout run with
    # PYTHONDONTWRITEBYTECODE=1 would compile every module again in every run.
    import compileall

    import sitcalc

    compileall.compile_dir(Path(sitcalc.__file__).parent, quiet=1)
    print(f"# {len(instances)} instances from {suite}; time limit {args.timeout:g} s; "
          f"clingo args {args.clingo_arg or 'default'}; loop check "
          f"{'off' if args.no_loop_check else 'on'}"
          + (f"; median of {args.repeat} runs" if args.repeat > 1 else ""), flush=True)
    results: list[tuple[Instance, dict[str, Run]]] = []

    def measure(inst: Instance) -> dict[str, Run]:  # one case: every planner on one instance
        sim_task = pddl_sim.Task(inst.domain, inst.problem)
        rounds: dict[str, list[Run]] = {p: [] for p in planners}
        for _ in range(args.repeat):  # round after round: every planner sees the same noise
            for p in planners:
                cpu = _children_cpu()
                if p == "fd":
                    run = run_fd(inst, args.timeout)
                elif p == "pyperplan":
                    run = run_pyperplan(inst, args.timeout, args.pyperplan_heuristic)
                elif p == "cpmp-prev":
                    run = run_cli(inst, args.timeout, args.max_horizon, tree=args.prev)
                elif (p in ("cpmp", "cpmp-t2") and not args.clingo_arg
                      and not args.no_loop_check):
                    run = run_cli(inst, args.timeout, args.max_horizon,
                                  threads=2 if p == "cpmp-t2" else 1)
                else:
                    run = run_worker(p, inst, args.timeout, args.clingo_arg,
                                     not args.no_loop_check, args.max_horizon)
                run.cpu = _children_cpu() - cpu  # 0 for a run that started no process (n/a)
                validate_run(run, inst, sim_task)
                rounds[p].append(run)
        runs = {p: median_run(rounds[p]) for p in planners}
        check_against_fd(inst, runs)
        return runs

    # --ray: every instance a Ray task (sitcalc.tools.sweep), the results in the suite's order
    for inst, runs in run_cases(measure, instances, ray=args.ray, workers=args.ray_workers,
                                paths=[str(HERE)], label="ipc",
                                describe=lambda i: f"{i.domain_name}/{i.name}"):
        results.append((inst, runs))
        cells = "  ".join(f"{p}={_fmt_time(r, args.timeout)}" for p, r in runs.items())
        print(f"{inst.domain_name}/{inst.name}: {cells}", flush=True)
    print()
    print(report(results, planners, args.timeout))
    print(targets(results, args.timeout))
    from results import record

    path = record("ipc-" + "+".join(found.name for found in suites), result_rows(results),
                  settings={"timeout": args.timeout, "planners": list(planners),
                            "repeat": args.repeat, "clingo_args": args.clingo_arg,
                            "suites": [str(found) for found in suites]},
                  directory=args.results)
    print(f"results: {path}")
    if args.json:
        records = [{"domain": i.domain_name, "instance": i.name, "optimal": i.optimal,
                    "runs": {p: asdict(r) for p, r in runs.items()}} for i, runs in results]
        args.json.write_text(json.dumps(records, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
