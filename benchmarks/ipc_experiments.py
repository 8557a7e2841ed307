"""Where does cpmp's time go on the IPC suite, and what would make it faster?

    python benchmarks/ipc_experiments.py --instances probBLOCKS-7-1,prob02 \
        --variants default,noloop,noloop+trendy,noloop+lb,noloop+mutex,noloop+por

Each instance is translated as `load_pddl` does (invariants and symmetry breaking; `--plain`
for neither), parsed, checked and compiled once (the fixed costs are printed),
then solved in this process by `sitcalc.solving.solver.solve_program` once per variant. A variant is
`+`-joined tokens:

* `default`        the solver's defaults;
* `noloop`         `loop_check=False` (no loop-free probe after each refuted horizon);
* `trendy`, `crafty`, `jumpy`, `handy`, `tweety`, `frumpy`, `many`: `--configuration=...`;
* `t2`             `--parallel-mode=2` (two threads, clingo's portfolio);
* `lb`             skip ahead: `min_horizon` = LM-cut of the initial state (an admissible lower
                   bound on the plan length, from pyperplan's LM-cut on its own grounding; the
                   time to compute it is included);
* `mutex`          state invariants as redundant constraints: Fast Downward's translator's
                   mutex groups and finite-domain variables (at most one atom of a group true;
                   exactly one when the variable has no "none of those" value and all its
                   atoms are fluents of the theory); translator time included;
* `por`            partial-order reduction: two consecutive independent ground actions (neither
                   deletes or adds what the other needs, no add/delete conflict) must come in
                   a fixed order; independence from the STRIPS grounding in `ipc.py`;
* `heur`           `--heuristic=Domain` with `#heuristic holds(F,t-1) : holds(F,t). [t,true]`
                   (goal-directed sign heuristic).

Every plan is validated with `pddl_sim` and its length checked against `optimal.tsv`.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import ipc  # noqa: E402
import pddl_sim  # noqa: E402

CONFIGS = ("trendy", "crafty", "jumpy", "handy", "tweety", "frumpy", "many", "auto")


def lmcut_bound(domain: Path, problem: Path) -> int:
    from pyperplan.heuristics.lm_cut import LmCutHeuristic
    from pyperplan.planner import _ground, _parse
    from pyperplan.search.searchspace import make_root_node

    task = _ground(_parse(str(domain), str(problem)))
    value = LmCutHeuristic(task)(make_root_node(task.initial_state))
    return int(value) if value != float("inf") else 0


def _fd_atom(text: str) -> tuple[str, tuple[str, ...]] | None:
    match = re.fullmatch(r"Atom (\S+?)\((.*)\)", text.strip())
    if not match:
        return None
    args = tuple(a.strip() for a in match.group(2).split(",") if a.strip())
    return match.group(1), args


def fd_invariants(domain: Path, problem: Path) -> tuple[list[list[Any]], list[list[Any]]]:
    """(at-most-one groups, exactly-one groups) of PDDL atoms, from FD's translator."""
    with tempfile.TemporaryDirectory() as tmp:
        sas = Path(tmp) / "out.sas"
        subprocess.run([sys.executable, "-m", "fast_downward.translate", str(domain),
                        str(problem), "--sas-file", str(sas)], capture_output=True,
                       check=True, cwd=tmp)
        lines = sas.read_text().splitlines()
    variables: list[list[str]] = []
    groups: list[list[tuple[int, int]]] = []
    i = 0
    while i < len(lines):
        if lines[i] == "begin_variable":
            count = int(lines[i + 3])
            variables.append(lines[i + 4:i + 4 + count])
            i += 4 + count
        elif lines[i] == "begin_mutex_group":
            count = int(lines[i + 1])
            groups.append([tuple(map(int, lines[i + 2 + k].split())) for k in range(count)])
            i += 2 + count
        else:
            i += 1
    at_most: list[list[Any]] = []
    exactly: list[list[Any]] = []
    for values in variables:
        atoms = [_fd_atom(v) for v in values]
        positive = [a for a in atoms if a is not None]
        if len(positive) < 2:
            continue
        if len(positive) == len(values):
            exactly.append(positive)
        else:
            at_most.append(positive)
    for group in groups:
        atoms = [_fd_atom(variables[v][k]) for v, k in group]
        positive = [a for a in atoms if a is not None]
        if len(positive) >= 2:
            at_most.append(positive)
    return at_most, exactly


class Names:
    """PDDL names -> the theory's `.sc` terms."""

    def __init__(self, translation: Any, theory: Any) -> None:
        self.objects = {pddl: sc for sc, pddl in translation.names.objects}
        self.actions = {pddl: sc for sc, pddl in translation.names.actions}
        self.preds = dict(translation.predicates)
        self.theory = theory

    def obj(self, name: str) -> str:
        return self.objects.get(name, name)

    def fluent(self, pred: str, args: Sequence[str]) -> str | None:
        """The fluent term, or None when the theory has no such ground fluent."""
        sc = self.preds.get(pred)
        if sc is None:
            return None
        sig = self.theory.symbol_map.get(sc)
        if sig is None or sig.kind.value != "fluent":
            return None
        scargs = [self.obj(a) for a in args]
        if any(a not in dom for a, dom in zip(scargs, sig.args, strict=True)):
            return None
        return f"{sc}({','.join(scargs)})" if scargs else sc

    def action(self, name: str, args: Sequence[str]) -> str:
        sc = self.actions.get(name, name)
        return f"{sc}({','.join(self.obj(a) for a in args)})" if args else sc


def mutex_rules(inst: ipc.Instance, names: Names) -> str:
    at_most, exactly = fd_invariants(inst.domain, inst.problem)
    facts = []
    for kind, groups in (("amo", at_most), ("exo", exactly)):
        for number, group in enumerate(groups):
            terms = [names.fluent(p, a) for p, a in group]
            if kind == "exo" and any(t is None for t in terms):
                kind_here = "amo"
            else:
                kind_here = kind
            present = [t for t in terms if t is not None]
            if len(present) < 2 and kind_here == "amo":
                continue
            facts += [f"{kind_here}(({kind},{number}),{t})." for t in present]
    rules = [
        "#program base.", "\n".join(facts),
        "#program step(t).",
        ":- amo(G,_), #count{ F : amo(G,F), holds(F,t) } > 1.",
        ":- exo(G,_), #count{ F : exo(G,F), holds(F,t) } != 1.",
    ]
    return "\n".join(rules)


def por_rules(inst: ipc.Instance, names: Names) -> str | None:
    try:
        facts, _steps, _sizes = ipc.strips_facts(inst.domain, inst.problem)
    except ipc.NotStrips:
        return None
    # re-read the grounding from the facts (term text -> sets)
    pre: dict[str, set[str]] = {}
    add: dict[str, set[str]] = {}
    dele: dict[str, set[str]] = {}
    for match in re.finditer(r"^(action|pre|add|del)\((.*)\)\.$", facts, re.M):
        kind, body = match.groups()
        if kind == "action":
            for table in (pre, add, dele):
                table.setdefault(body, set())
            continue
        depth = 0
        for i, ch in enumerate(body):
            depth += ch == "("
            depth -= ch == ")"
            if ch == "," and depth == 0:
                a, f = body[:i], body[i + 1:]
                break
        {"pre": pre, "add": add, "del": dele}[kind].setdefault(a, set()).add(f)
    acts = sorted(pre)
    indep = []
    for i, a in enumerate(acts):
        for b in acts[i + 1:]:
            if (add[a] & pre[b] or add[b] & pre[a] or dele[a] & pre[b] or dele[b] & pre[a]
                    or add[a] & dele[b] or add[b] & dele[a]):
                continue
            indep.append((a, b))
    # baseline terms use the same spelling as the theory's for the IPC domains; map anyway
    lines = ["#program base."]
    lines += [f"indep({_to_sc(a, names)},{_to_sc(b, names)})." for a, b in indep]
    lines += ["#program step(t).",
              ":- occurs(A,t-1), occurs(B,t), indep(A,B), B < A.",
              ":- occurs(A,t-1), occurs(B,t), indep(B,A), B < A."]
    return "\n".join(lines)


def _to_sc(term: str, names: Names) -> str:
    match = re.fullmatch(r"([a-z0-9_]+)(?:\((.*)\))?", term)
    assert match
    name = match.group(1)
    args = match.group(2).split(",") if match.group(2) else []
    pddl_name = {ipc._asp_name(k): k for k in names.actions}.get(name, name)
    pddl_objs = {ipc._asp_name(k): k for k in names.objects}
    return names.action(pddl_name, [pddl_objs.get(a, a) for a in args])


def run_variant(variant: str, inst: ipc.Instance, program: Any, theory: Any, names: Names,
                timeout: float, sim_task: Any) -> dict[str, Any]:
    from sitcalc import pddl
    from sitcalc.compile.resources import split_parts
    from sitcalc.solving.solver import solve_program

    start = time.perf_counter()
    tokens = [t for t in variant.split("+") if t and t != "default"]
    clingo_args: list[str] = []
    loop_check = True
    min_horizon = 0
    extra = ""
    for token in tokens:
        if token == "noloop":
            loop_check = False
        elif token in CONFIGS:
            clingo_args.append(f"--configuration={token}")
        elif token == "t2":
            clingo_args.append("--parallel-mode=2")
        elif token == "lb":
            min_horizon = lmcut_bound(inst.domain, inst.problem)
        elif token == "mutex":
            extra += "\n" + mutex_rules(inst, names)
        elif token == "por":
            rules = por_rules(inst, names)
            if rules is None:
                return {"status": "n/a"}
            extra += "\n" + rules
        elif token == "heur":
            clingo_args.append("--heuristic=Domain")
            extra += "\n#program step(t).\n#heuristic holds(F,t-1) : holds(F,t). [t,true]"
        else:
            raise SystemExit(f"unknown variant token {token}")
    prog = program
    for part, body in split_parts(extra).items():
        prog = prog.add(part, body)
    prep = time.perf_counter() - start
    remaining = max(timeout - prep, 0.1)
    result = solve_program(prog, theory, clingo_args=clingo_args, loop_check=loop_check,
                           min_horizon=min_horizon, timeout=remaining, max_horizon=200)
    seconds = time.perf_counter() - start
    out: dict[str, Any] = {"status": result.status.value, "seconds": seconds, "prep": prep,
                           "lb": min_horizon, "ground": result.stats.ground_seconds,
                           "solve": result.stats.solve_seconds,
                           "rules": result.stats.ground_rules, "atoms": result.stats.atoms,
                           "extra": dict(result.stats.extra), "horizon": result.horizon,
                           "steps": [(s.horizon, round(s.solve_seconds, 3), s.result)
                                     for s in result.stats.steps]}
    if result.plan is not None:
        plan = pddl.plan_to_ipc(result.plan, theory)
        verdict = pddl_sim.validate(inst.domain, inst.problem, plan, task=sim_task)
        out["valid"] = verdict.valid
        out["optimal"] = inst.optimal is None or verdict.length == inst.optimal
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--suite", type=Path, default=ipc.DEFAULT_SUITE)
    parser.add_argument("--domains")
    parser.add_argument("--instances")
    parser.add_argument("--variants", default="default,noloop")
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--steps", action="store_true", help="print per-horizon solve times")
    parser.add_argument("--plain", action="store_true",
                        help="the plain translation (no invariants, no symmetry breaking)")
    args = parser.parse_args(argv)

    from sitcalc import pddl
    from sitcalc.check import check
    from sitcalc.compile import compile_theory
    from sitcalc.language.parse import parse_text

    instances = ipc.find_instances(args.suite,
                                   args.domains.split(",") if args.domains else None,
                                   args.instances.split(",") if args.instances else None)
    variants = args.variants.split(",")
    totals = {v: 0.0 for v in variants}
    for inst in instances:
        t0 = time.perf_counter()
        # as load_pddl (what `cpmp solve D P` runs): invariants and symmetry breaking on,
        # unless --plain
        translation = pddl.translate_full(inst.domain, inst.problem, warn=lambda _line: None,
                                          invariants=not args.plain, symmetry=not args.plain)
        t1 = time.perf_counter()
        tf = parse_text(translation.text, pddl.sc_file_name(inst.problem))
        t2 = time.perf_counter()
        theory = check(tf)
        t3 = time.perf_counter()
        program = compile_theory(theory)
        t4 = time.perf_counter()
        names = Names(translation, theory)
        sim_task = pddl_sim.Task(inst.domain, inst.problem)
        print(f"{inst.domain_name}/{inst.name} (opt {inst.optimal}): translate {t1 - t0:.3f}"
              f" parse {t2 - t1:.3f} check {t3 - t2:.3f} compile {t4 - t3:.3f}", flush=True)
        for variant in variants:
            r = run_variant(variant, inst, program, theory, names, args.timeout, sim_task)
            if r["status"] == "n/a":
                print(f"  {variant:28s} n/a")
                continue
            charged = r["seconds"] if r["status"] == "PLAN_FOUND" else args.timeout
            totals[variant] += charged
            flags = "" if r.get("valid", True) and r.get("optimal", True) else "  WRONG PLAN"
            print(f"  {variant:28s} {r['status']:14s} {r['seconds']:7.2f}s  h={r['horizon']} "
                  f"lb={r['lb']} prep={r['prep']:.2f} ground={r['ground']:.2f} "
                  f"solve={r['solve']:.2f} loopfree={r['extra'].get('loopfree_seconds', 0):.2f}"
                  f" rules={r['rules']} atoms={r['atoms']}{flags}", flush=True)
            if args.steps:
                print("    " + " ".join(f"{h}:{s}{res[0]}" for h, s, res in r["steps"]))
    print()
    for variant, total in totals.items():
        print(f"total {variant:28s} {total:8.2f} s (failures charged {args.timeout:g} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
