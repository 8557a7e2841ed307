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
* `baseline`  the same incremental loop (`sitcalc.solver.solve_program`) on the hand-written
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
import time
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DEFAULT_SUITE = REPO.parent / "shared" / "benchmarks" / "ipc"
PLANNERS = ("cpmp", "cpmp-t2", "cpmp-lb", "cpmp-plain", "cpmp-norel", "cpmp-prev", "baseline",
            "fd", "pyperplan")
# on request: an ablation, and another checkout
DEFAULT_PLANNERS = tuple(p for p in PLANNERS if p not in ("cpmp-norel", "cpmp-prev"))

sys.path.insert(0, str(REPO))
sys.path.insert(0, str(HERE))

from sitcalc.sweep import add_ray_options, run_cases  # noqa: E402

# =========================================================================== instances


@dataclass(frozen=True)
class Instance:
    domain_name: str
    name: str
    domain: Path
    problem: Path
    optimal: int | None


def _domain_file(problem: Path) -> Path | None:
    stem = problem.stem
    for candidate in (f"{stem}-domain.pddl", f"domain-{stem}.pddl", f"domain_{stem}.pddl",
                      f"{stem}_domain.pddl", "domain.pddl"):
        path = problem.parent / candidate
        if path.is_file():
            return path
    return None


def find_instances(suite: Path, domains: Sequence[str] | None = None,
                   instances: Sequence[str] | None = None) -> list[Instance]:
    optimal: dict[tuple[str, str], int] = {}
    table = suite / "optimal.tsv"
    if table.is_file():
        for line in table.read_text().splitlines()[1:]:
            parts = line.split("\t")
            if len(parts) >= 3 and parts[2].strip().isdigit():
                optimal[(parts[0], parts[1])] = int(parts[2])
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
                                optimal.get((folder.name, problem.stem))))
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
    from sitcalc.program import Program
    from sitcalc.resources import split_parts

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
    from sitcalc.solver import solve, solve_program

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


def _run_process(cmd: Sequence[str], timeout: float, cwd: str | None = None,
                 env: dict[str, str] | None = None) -> tuple[int | None, str, str, float]:
    """Run `cmd` in its own process group; kill that group at the time limit."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=cwd, start_new_session=True, env=env)
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
        return proc.returncode, stdout, stderr, time.perf_counter() - start
    except subprocess.TimeoutExpired:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        stdout, stderr = proc.communicate()
        return None, stdout, stderr, time.perf_counter() - start


def fd_driver() -> Path | None:
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(list(spec.submodule_search_locations)[0]) / "downward" / "fast-downward.py"
    return path if path.is_file() else None


def run_fd(inst: Instance, timeout: float) -> Run:
    driver = fd_driver()
    if driver is None:
        return Run("fd", "n/a", 0.0, note="up-fast-downward not installed")
    with tempfile.TemporaryDirectory(prefix="ipc-fd-") as tmp:
        cmd = [sys.executable, str(driver), "--plan-file", "plan.txt", str(inst.domain),
               str(inst.problem), "--search", "astar(lmcut())"]
        code, out, err, seconds = _run_process(cmd, timeout, cwd=tmp)
        if code is None:
            return Run("fd", "timeout", seconds)
        plan_file = Path(tmp) / "plan.txt"
        if code != 0 or not plan_file.is_file():
            return Run("fd", "failed", seconds, note=f"exit {code}: {_last(err or out)}")
        plan = [line for line in plan_file.read_text().splitlines()
                if line.strip() and not line.startswith(";")]
    match = re.search(r"Translator operators: (\d+)", out)
    return Run("fd", "solved", seconds, size=f"{match.group(1)} ops" if match else "",
               detail={"plan": plan})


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
        code, out, err, seconds = _run_process(cmd, timeout, cwd=tmp)
        if code is None:
            return Run("pyperplan", "timeout", seconds)
        soln = Path(str(problem) + ".soln")
        if not soln.is_file():
            return Run("pyperplan", "failed", seconds, note=_last(err or out))
        plan = [line for line in soln.read_text().splitlines() if line.strip()]
    match = re.search(r"(\d+) Operators created", err + out)
    return Run("pyperplan", "solved", seconds, size=f"{match.group(1)} ops" if match else "",
               detail={"plan": plan})


def tree_env(tree: Path) -> dict[str, str]:
    """The environment that makes `python -m sitcalc`, run in the folder `tree`, import the
    checkout `tree`."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(tree), env.get("PYTHONPATH")) if p)
    return env


# Run in a child: where `sitcalc` and the encodings it reads come from (as
# `sitcalc.resources` finds them: the package `cpmp_encodings`, else the source tree's).
_PROBE = """
import importlib.util, sitcalc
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


def run_cli(inst: Instance, timeout: float, max_horizon: int, threads: int = 1,
            tree: Path | None = None) -> Run:
    """`cpmp solve DOMAIN PROBLEM` itself, as a user runs it (`python -m sitcalc`: the
    `cpmp` script without its wrapper), with `--json` for the statistics; with `tree`,
    that checkout's (`cpmp-prev`)."""
    name = "cpmp-prev" if tree is not None else "cpmp" if threads == 1 else f"cpmp-t{threads}"
    cmd = [sys.executable, "-m", "sitcalc", "solve", str(inst.domain), str(inst.problem),
           "--json", "--plan-format", "ipc", "--timeout", f"{timeout:g}",
           "--max-horizon", str(max_horizon)]
    if threads > 1:
        cmd += ["--threads", str(threads)]
    # from the tree's own folder: `python -m` puts the working directory first on sys.path
    code, out, err, seconds = _run_process(
        cmd, timeout + 5, cwd=None if tree is None else str(tree),
        env=None if tree is None else tree_env(tree))
    if code is None:
        return Run(name, "timeout", seconds, note="killed")
    try:
        data = json.loads(out)
    except json.JSONDecodeError:
        return Run(name, "failed", seconds, note=_last(err or out))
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
        return Run(name, "solved", seconds, size=size, detail=detail)
    if detail["status"] == "TIMEOUT" or seconds >= timeout:
        return Run(name, "timeout", seconds, size=size, detail=detail)
    return Run(name, "failed", seconds, size=size,
               note=detail["reason"] or _last(err) or str(detail["status"]), detail=detail)


def run_worker(kind: str, inst: Instance, timeout: float, clingo_args: Sequence[str],
               loop_check: bool, max_horizon: int) -> Run:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", kind, str(inst.domain),
           str(inst.problem), "--timeout", str(timeout), "--max-horizon", str(max_horizon)]
    cmd += [f"--clingo-arg={a}" for a in clingo_args]
    if not loop_check:
        cmd.append("--no-loop-check")
    # the worker gets a little longer than its own deadline to report a TIMEOUT itself
    code, out, err, seconds = _run_process(cmd, timeout + 5)
    if code is None:
        return Run(kind, "timeout", seconds, note="killed")
    try:
        data = json.loads(out.strip().splitlines()[-1])
    except (json.JSONDecodeError, IndexError):
        return Run(kind, "failed", seconds, note=_last(err or out))
    status = data.get("status")
    size = f"{data.get('ground_rules', 0)}r/{data.get('atoms', 0)}a" if "atoms" in data else ""
    if status == "N/A":
        return Run(kind, "n/a", seconds, note=data.get("reason", ""))
    if status == "PLAN_FOUND":
        return Run(kind, "solved", seconds, size=size, detail=data)
    if status == "TIMEOUT" or seconds >= timeout:
        return Run(kind, "timeout", seconds, size=size, detail=data)
    return Run(kind, "failed", seconds, size=size, note=data.get("reason", status or ""),
               detail=data)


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


# =========================================================================== main


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--suite", type=Path, default=DEFAULT_SUITE)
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
    suite = args.suite if args.suite.is_absolute() else Path.cwd() / args.suite
    if not suite.is_dir():
        parser.error(f"{suite}: no such folder (give the suite with --suite DIR)")
    instances = find_instances(suite, args.domains.split(",") if args.domains else None,
                               args.instances.split(",") if args.instances else None)
    if not instances:
        parser.error(f"no instances found under {suite}")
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
        return {p: median_run(rounds[p]) for p in planners}

    # --ray: every instance a Ray task (sitcalc.sweep), the results in the suite's order
    for inst, runs in run_cases(measure, instances, ray=args.ray, workers=args.ray_workers,
                                paths=[str(HERE)], label="ipc",
                                describe=lambda i: f"{i.domain_name}/{i.name}"):
        results.append((inst, runs))
        cells = "  ".join(f"{p}={_fmt_time(r, args.timeout)}" for p, r in runs.items())
        print(f"{inst.domain_name}/{inst.name}: {cells}", flush=True)
    print()
    print(report(results, planners, args.timeout))
    if args.json:
        records = [{"domain": i.domain_name, "instance": i.name, "optimal": i.optimal,
                    "runs": {p: asdict(r) for p, r in runs.items()}} for i, runs in results]
        args.json.write_text(json.dumps(records, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
