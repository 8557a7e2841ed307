"""Factored planning: the partition is a valid tree decomposition of the interaction graph,
factored plans execute (evaluate) and reach the goal, and are never shorter than the
monolithic optimum; `cpmp partition` prints the tree and fails cleanly."""

from __future__ import annotations

import argparse
import itertools
import json
import subprocess
import sys
from pathlib import Path

import pytest

import sitcalc
from sitcalc import factored as F
from sitcalc.errors import CpmpError
from sitcalc.progression.evaluate import execute, goal_holds
from sitcalc.solving.result import Status
from sitcalc.tools.cli import main
from sitcalc.tools.partition_cli import register, run_partition

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from gen_glasshouse import glasshouse  # noqa: E402

GLASSHOUSE = ROOT / "examples" / "glasshouse" / "glasshouse.sc"
PHONE = ROOT / "examples" / "phone" / "phone.sc"


def load_text(tmp_path: Path, text: str, name: str = "t.sc") -> sitcalc.Theory:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return sitcalc.load(path)


def tree_of(theory: sitcalc.Theory, heuristic: str = "min-fill",
            options: F.Options = F.DEFAULT) -> F.Tree:
    return F.decompose(F.ground_model(theory, None), heuristic, options=options)


def assert_tree_decomposition(tree: F.Tree) -> None:
    """Every interaction clique in one bag, every atom's bags connected, a tree."""
    n = len(tree.bags)
    edges = [(i, p) for i, p in enumerate(tree.parent) if p is not None]
    assert len(edges) == n - 1
    assert sum(1 for p in tree.parent if p is None) == 1
    model = tree.model
    cliques = [a.fluents for a in model.actions] + [F.g_atoms(c) for c in model.constraints]
    for clique in cliques:
        assert any(clique <= bag for bag in tree.bags), clique
        for x, y in itertools.combinations(clique, 2):
            assert any({x, y} <= bag for bag in tree.bags)
    for atom in model.atoms:
        holding = {i for i, bag in enumerate(tree.bags) if atom in bag}
        assert holding, atom
        # running intersection: the bags holding the atom form a connected subtree
        tops = [i for i in holding if tree.parent[i] not in holding]
        assert len(tops) == 1, (atom, holding)
    for i, p in enumerate(tree.parent):
        if p is not None:
            assert tree.shared[i] == tree.bags[i] & tree.bags[p]
    # every action is local to a node that holds all its fluents
    for i, actions in enumerate(tree.actions):
        for a in actions:
            assert a.fluents <= tree.bags[i]


def assert_valid_factored(theory: sitcalc.Theory, depth: int = 1, **options: object) -> int:
    result = F.solve_factored(theory, depth=depth, **options)
    assert result.status is Status.PLAN_FOUND, result.reason
    run = execute(theory, result.plan or ())
    assert run.ok, run.failure
    assert goal_holds(theory, run.final)
    mono = sitcalc.solve(theory)
    assert mono.status is Status.PLAN_FOUND
    assert result.horizon == len(result.plan or ())
    assert result.horizon is not None and mono.horizon is not None
    assert result.horizon >= mono.horizon
    extra = dict(result.stats.extra)
    assert extra["validated"] is True and extra["optimal"] is False
    assert extra["treewidth"] >= 0 and extra["nodes"] >= 1
    return result.horizon


# --------------------------------------------------------------------------- partition


def test_glasshouse_partition_matches_figure_2() -> None:
    part = F.partition(sitcalc.load(GLASSHOUSE))
    assert part.level == "ground"
    assert part.graph_fluents == 8 and part.graph_actions == 11
    assert len(part.nodes) >= 2
    # the light (bean room) and the shower (small room) are in different subtrees,
    # linked to the rest only through where the hand is
    light = next(n for n in part.nodes if "switch_on(light)" in n.actions)
    shower = next(n for n in part.nodes if "switch_on(shower)" in n.actions)
    assert light.index != shower.index
    assert "hand_in(bean)" in light.shared
    assert "on(shower)" not in light.fluents
    # the state constraint lives in a bag with the shower and the doors
    constrained = [n for n in part.nodes if n.constraints]
    assert constrained and all("on(shower)" in n.fluents for n in constrained)
    assert part.width == max(len(n.fluents) for n in part.nodes) - 1
    assert_tree_decomposition(tree_of(sitcalc.load(GLASSHOUSE)))


@pytest.mark.parametrize("heuristic", F.HEURISTICS)
def test_decompositions_are_valid(tmp_path: Path, heuristic: str) -> None:
    for shape in ("chain", "tree"):
        for k in (2, 5):
            theory = load_text(tmp_path, glasshouse(k, shape, sprinklers=True), f"{shape}{k}.sc")
            assert_tree_decomposition(tree_of(theory, heuristic))
    assert_tree_decomposition(tree_of(sitcalc.load(PHONE), heuristic))
    assert_tree_decomposition(tree_of(sitcalc.load(ROOT / "examples/blocks/blocks_ssa.sc"),
                                      heuristic))


def test_chain_width_stays_bounded(tmp_path: Path) -> None:
    widths = []
    for k in (2, 4, 8, 16):
        theory = load_text(tmp_path, glasshouse(k, "chain"), f"c{k}.sc")
        part = F.partition(theory)
        widths.append(part.width)
        assert len(part.nodes) >= k - 1
    assert max(widths) <= 4, widths
    tree16 = F.partition(load_text(tmp_path, glasshouse(16, "tree"), "t16.sc"))
    assert tree16.width <= 6


def test_rigid_facts_prune_the_interaction_graph(tmp_path: Path) -> None:
    theory = load_text(tmp_path, glasshouse(6, "chain"))
    model = F.ground_model(theory, None)
    go4 = next(a for a in model.actions if a.name == "go(r4)")
    assert {k for k in go4.fluents if k[0] == "at"} == {("at", ("r3",)), ("at", ("r4",)),
                                                        ("at", ("r5",))}
    assert {k for k in go4.fluents if k[0] == "door_open"} == {("door_open", ("d4",)),
                                                               ("door_open", ("d5",))}
    # the hand is in at most one room: found as an invariant
    assert any(("at", ("r1",)) in group for group in model.mutex)


# --------------------------------------------------------------------------- planning


def test_factored_glasshouse_example() -> None:
    theory = sitcalc.load(GLASSHOUSE)
    for depth in (1, 2):
        assert assert_valid_factored(theory, depth=depth) >= 6


def test_factored_phone_example() -> None:
    assert assert_valid_factored(sitcalc.load(PHONE)) == 9


def test_factored_generated_chain_and_tree(tmp_path: Path) -> None:
    for shape, k in (("chain", 2), ("chain", 3), ("tree", 3)):
        theory = load_text(tmp_path, glasshouse(k, shape), f"{shape}{k}.sc")
        assert_valid_factored(theory)


def test_factored_with_local_constraints(tmp_path: Path) -> None:
    theory = load_text(tmp_path, glasshouse(2, "chain", sprinklers=True))
    assert_valid_factored(theory)


def test_factored_goal_override_and_stats() -> None:
    theory = sitcalc.load(GLASSHOUSE)
    result = F.solve_factored(theory, "on(light)", depth=1)
    assert result.status is Status.PLAN_FOUND
    assert result.plan is not None and result.plan[-1] == "switch_on(light)"
    data = result.to_json()
    assert data["stats"]["factored"] is True
    assert set(data["stats"]["node_seconds"]) == set(range(data["stats"]["nodes"]))


def test_wide_interface_is_a_refusal_not_a_search_result() -> None:
    """Too many shared valuations answered NO_PLAN_WITHIN_HORIZON, and the CLI advised
    raising the horizon; it is a refusal (an error, exit 2) whose advice can help."""
    from sitcalc.errors import FactoredRefusal

    theory = sitcalc.load(ROOT / "examples/blocks/blocks_ssa.sc")
    with pytest.raises(FactoredRefusal, match="valuations.*without --factored"):
        F.solve_factored(theory)
    proc = subprocess.run([sys.executable, "-m", "sitcalc", "solve", "--factored",
                           str(ROOT / "examples/blocks/blocks_ssa.sc")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stdout
    assert "without --factored" in proc.stderr and "horizon" not in proc.stdout
    fallback = F.solve_factored(theory, fallback=True)
    assert fallback.status is Status.PLAN_FOUND and fallback.horizon == 5
    assert "factored_fallback" in dict(fallback.stats.extra)


def test_depth_zero_can_fail_honestly(tmp_path: Path) -> None:
    # with no interaction allowed a child cannot wait for the hand: no plan, but not
    # "unsolvable" (the monolithic planner finds one)
    theory = load_text(tmp_path, glasshouse(3, "chain"))
    result = F.solve_factored(theory, depth=0)
    if result.status is Status.PLAN_FOUND:
        assert execute(theory, result.plan or ()).ok
    else:
        assert result.status is Status.NO_PLAN_WITHIN_HORIZON
        assert result.reason


def test_static_false_goal_is_unsolvable(tmp_path: Path) -> None:
    text = glasshouse(2, "chain").replace("goal ", "goal switch_in(s1, r2) & ")
    result = F.solve_factored(load_text(tmp_path, text))
    assert result.status is Status.UNSOLVABLE


def test_bad_options_are_errors() -> None:
    theory = sitcalc.load(GLASSHOUSE)
    with pytest.raises(CpmpError):
        F.solve_factored(theory, depth=-1)
    with pytest.raises(CpmpError):
        F.partition(theory, heuristic="best")


# --------------------------------------------------------------------------- cpmp partition


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    register(sub)
    args = parser.parse_args(argv)
    return int(args.run(args))


def test_cpmp_partition_text(capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(["partition", str(GLASSHOUSE)]) == 0
    out = capsys.readouterr().out
    assert "width" in out and "node 0" in out
    assert "--[hand_in(bean)]--" in out


def test_cpmp_partition_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(["partition", str(GLASSHOUSE), "--json", "--heuristic", "min-degree"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["heuristic"] == "min-degree"
    assert len(data["edges"]) == len(data["nodes"]) - 1
    assert all("shared" in e for e in data["edges"])


def test_cpmp_partition_errors_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    # through the cli's error handling: no traceback, exit 2
    import sitcalc.tools.cli as cli

    def fake_entry_points(group: str) -> list[object]:
        class Entry:
            name = "partition"

            def load(self) -> object:
                return register

        return [Entry()] if group == "cpmp.commands" else []

    monkeypatch.setattr(cli, "entry_points", fake_entry_points)
    assert main(["partition", str(tmp_path / "missing.sc")]) == 2
    err = capsys.readouterr().err
    assert "no such file" in err and "Traceback" not in err
    world = tmp_path / "world.toml"
    world.write_text("", encoding="utf-8")
    code = main(["partition", str(GLASSHOUSE), str(world)])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err  # an empty world is an error, located
    bad = tmp_path / "bad.sc"
    bad.write_text("fluent f(.", encoding="utf-8")
    assert main(["partition", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "error" in err and "Traceback" not in err


def test_run_partition_directly(capsys: pytest.CaptureFixture[str]) -> None:
    ns = argparse.Namespace(theory=str(PHONE), world=None, heuristic="min-fill", goal=None,
                            json=True)
    assert run_partition(ns) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["graph"]["actions"] == 8


def test_sunk_switches_give_the_optimal_chain_plan(tmp_path: Path) -> None:
    # a room's switch hangs below the node that walks the hand on from that room, which
    # switches it on the way: the optimum (26); hung where min-fill put it, the walk is one
    # segment of a sibling and the hand comes back for the switch (27)
    theory = load_text(tmp_path, glasshouse(11, "chain"))
    tree = tree_of(theory)
    assert_tree_decomposition(tree)
    assert assert_valid_factored(theory) == 26  # == the monolithic optimum, asserted >=
    unsunk_options = F.Options(sink_bags=False)
    assert_tree_decomposition(tree_of(theory, options=unsunk_options))
    unsunk = F.solve_factored(theory, depth=1, options=unsunk_options)
    assert unsunk.status is Status.PLAN_FOUND and unsunk.horizon == 27
    assert execute(theory, unsunk.plan or ()).ok
