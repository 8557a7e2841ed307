"""Factored planning and state constraints higher up the tree, the env steps (the parent's
interference) and the explicit search that ends each node's signature enumeration.

The alarm theories: the glasshouse chain plus an alarm at the hand's start room, armed
initially, and `always ~(armed & door_open(dX))`. The partition puts the alarm and the
constraint into the root, while door dX is opened and closed by a child (d2) or a grandchild
(d3) inside one of its segments, invisible at the root's level except through the segment's
trace. Without the trace check the root's shortest plan skips `disarm` and is wrong."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import sitcalc
from sitcalc import factored as F
from sitcalc.errors import SolveError
from sitcalc.factored import explicit
from sitcalc.factored.explicit import Explicit
from sitcalc.factored.node import ENVC, LAST
from sitcalc.factored.search import Planner
from sitcalc.progression.evaluate import execute, goal_holds
from sitcalc.solving.result import Status

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from gen_glasshouse import glasshouse  # noqa: E402


def alarm_theory(tmp_path: Path, k: int, door: str) -> sitcalc.Theory:
    text = glasshouse(k, "chain", closed=True)
    extra = ("fluent armed.\naction disarm.\nposs(disarm, S) <-> armed & at(r1).\n"
             f"disarm causes ~armed.\nalways ~(armed & door_open({door})).\n")
    text = text.replace("initially at(r1).", extra + "initially at(r1) & armed.")
    path = tmp_path / f"alarm_{k}_{door}.sc"
    path.write_text(text, encoding="utf-8")
    return sitcalc.load(path)


def node_of(tree: F.Tree, action: str) -> int:
    return next(i for i, acts in enumerate(tree.actions) if any(a.name == action for a in acts))


def ancestors(tree: F.Tree, n: int) -> list[int]:
    out = []
    while tree.parent[n] is not None:
        n = tree.parent[n]  # type: ignore[assignment]
        out.append(n)
    return out


@pytest.mark.parametrize(("door", "levels"), [("d2", 1), ("d3", 2)])
def test_constraint_above_a_segment_is_respected(tmp_path: Path, door: str,
                                                 levels: int) -> None:
    theory = alarm_theory(tmp_path, 4, door)
    tree = F.decompose(F.ground_model(theory, None), "min-fill")
    # the shape this test is about: the constraint sits at the root, `levels` levels above
    # the node that opens the door
    constraint_node = next(i for i, cs in enumerate(tree.constraints) if cs)
    assert constraint_node == tree.root
    opener = node_of(tree, f"open({door})")
    assert len(ancestors(tree, opener)) == levels
    result = F.solve_factored(theory, depth=1, timeout=30)
    assert result.status is Status.PLAN_FOUND, result.reason
    plan = list(result.plan or ())
    run = execute(theory, plan)
    assert run.ok, run.failure
    assert goal_holds(theory, run.final)
    assert plan.index("disarm") < plan.index(f"open({door})")


@pytest.mark.parametrize("door", ["d2", "d3"])
def test_without_the_trace_check_the_plan_is_wrong(tmp_path: Path, door: str) -> None:
    # the same theories with the parent's check of its children's segment traces switched
    # off: the root takes the segment that opens and closes the door while the alarm is
    # armed, and the validation of the expanded plan refuses it
    theory = alarm_theory(tmp_path, 4, door)
    with pytest.raises(SolveError, match="failed validation"):
        F.solve_factored(theory, depth=1, timeout=30,
                         options=F.Options(check_transients=False))


def solved_planner(theory: sitcalc.Theory, depth: int = 1,
                   options: F.Options = F.DEFAULT) -> Planner:
    tree = F.decompose(F.ground_model(theory, None), "min-fill", options=options)
    planner = Planner(theory, tree, depth, 40, None, (), options)
    for n in tree.order:
        if n != tree.root:
            planner.results[n] = planner.solve_node(n)
    return planner


def test_env_steps_only_change_what_outside_actions_write(tmp_path: Path) -> None:
    path = tmp_path / "tree7.sc"
    path.write_text(glasshouse(7, "tree"), encoding="utf-8")
    theory = sitcalc.load(path)
    planner = solved_planner(theory)
    tree = planner.tree
    checked = 0
    for n in tree.order:
        if n == tree.root:
            continue
        inside = tree.subtree(n)
        outside_writes = set()
        for m, acts in enumerate(tree.actions):
            if m not in inside:
                for a in acts:
                    outside_writes |= a.writes
        nm = planner.node_theory(n)
        for name, tok in nm.tokens.items():
            if tok[0] != "env":
                continue
            act = next(a for a in nm.acts if a.name == name)
            target = nm.vals[tok[1]]
            # an env step never sets an atom only the node's own subtree writes to a value
            # it cannot already have
            for key, value in target.items():
                if key not in outside_writes:
                    assert F.g_atoms(act.poss) >= {key}
                    assert F.g_subst(act.poss, {key: not value}) == F.FALSE, (n, name, key)
                    checked += 1
    assert checked > 0


def test_explicit_search_agrees_with_clingo_and_bounds_the_horizon(tmp_path: Path) -> None:
    path = tmp_path / "tree6.sc"
    path.write_text(glasshouse(6, "tree"), encoding="utf-8")
    theory = sitcalc.load(path)
    planner = solved_planner(theory)
    for n, res in planner.results.items():
        nm = planner.node_theory(n)
        found = Explicit(nm).explore(None, 100_000)
        assert found is not None
        # one behaviour per signature, each found at its shortest length
        assert len(found) == len(res.behaviours)
        assert res.horizon == max(found.values(), default=0)
        assert not res.truncated


def test_binary_tree_family_solves_and_validates(tmp_path: Path) -> None:
    # k = 7 timed out (30 s) before the env steps were restricted to the outside actions
    # and the explicit search bounded the enumeration
    path = tmp_path / "tree7.sc"
    path.write_text(glasshouse(7, "tree"), encoding="utf-8")
    theory = sitcalc.load(path)
    result = F.solve_factored(theory, depth=1, timeout=30)
    assert result.status is Status.PLAN_FOUND, result.reason
    run = execute(theory, result.plan or ())
    assert run.ok and goal_holds(theory, run.final)
    mono = sitcalc.solve(theory)
    assert result.horizon is not None and mono.horizon is not None
    assert result.horizon >= mono.horizon
    extra = dict(result.stats.extra)
    assert extra["treewidth"] == 6 and not extra["truncated_nodes"]


def test_state_limit_falls_back_to_the_loop_free_test(tmp_path: Path) -> None:
    # with the explicit search refused (limit 0), the loop-free test ends the enumeration:
    # same behaviours on a small chain
    path = tmp_path / "chain3.sc"
    path.write_text(glasshouse(3, "chain"), encoding="utf-8")
    theory = sitcalc.load(path)
    bounded = F.solve_factored(theory, depth=1, timeout=30)
    unbounded = F.solve_factored(theory, depth=1, timeout=30, options=F.Options(state_limit=0))
    assert bounded.status is unbounded.status is Status.PLAN_FOUND
    assert dict(bounded.stats.extra)["behaviours"] == dict(unbounded.stats.extra)["behaviours"]


def test_pauses_keep_clingo_and_the_explicit_search_in_step(tmp_path: Path) -> None:
    # an env step that leaves the shared fluents as they are (all false, the hand far
    # away) must still count in clingo's signature, or the two enumerations differ
    options = F.Options(pauses=True)
    path = tmp_path / "tree4.sc"
    path.write_text(glasshouse(4, "tree"), encoding="utf-8")
    theory = sitcalc.load(path)
    result = F.solve_factored(theory, depth=1, timeout=30, options=options)
    assert result.status is Status.PLAN_FOUND
    assert execute(theory, result.plan or ()).ok
    planner = solved_planner(theory, options=options)
    pauses = 0
    for n in planner.results:
        nm = planner.node_theory(n)
        for name, tok in nm.tokens.items():
            if tok[0] == "env":
                act = next(a for a in nm.acts if a.name == name)
                # the env step to valuation k is possible from valuation k itself
                if F.g_subst(act.poss, {**nm.vals[tok[1]], LAST: False, ENVC: 0}) == F.TRUE:
                    pauses += 1
    assert pauses > 0


def test_formulas_too_deep_for_python_fall_back_to_clingo(tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch
                                                          ) -> None:
    path = tmp_path / "chain3.sc"
    path.write_text(glasshouse(3, "chain"), encoding="utf-8")
    theory = sitcalc.load(path)

    def too_deep(nm: object) -> None:
        raise RecursionError("maximum recursion depth exceeded")

    monkeypatch.setattr(explicit, "Explicit", too_deep)
    result = F.solve_factored(theory, depth=1, timeout=30)
    assert result.status is Status.PLAN_FOUND
    assert execute(theory, result.plan or ()).ok
    assert dict(result.stats.extra)["root_plan"] == "shortest"
