"""Factored planning with a world (motion/planning/factored.py): BAT' (motion guards), the world's
partition, FactoredPlan checked against the motion encoding, decoded, validated by replay,
and `cpmp plan --factored` / `cpmp partition THEORY WORLD`.

Roadmaps are small (3000-5000 vertices) and cached under pytest's base temporary directory,
shared with tests/test_cpmp.py."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import pytest

from sitcalc.errors import SolveError
from sitcalc.progression.evaluate import execute
from sitcalc.solving.result import Status

ROOT = Path(__file__).resolve().parent.parent
PHONE = ROOT / "examples" / "phone"
GLASS = ROOT / "examples" / "glasshouse"


pytestmark = pytest.mark.usefixtures("cache_dir")  # tests/conftest.py


@pytest.fixture(scope="module")
def glass(cache_dir: Path) -> Any:
    from motion.planning.cpmp import load_problem

    return load_problem(GLASS / "glasshouse.sc", GLASS / "world.toml", vertices=5000)


@pytest.fixture(scope="module")
def phone(cache_dir: Path) -> Any:
    from motion.planning.cpmp import load_problem

    return load_problem(PHONE / "phone_motion.sc", PHONE / "world.toml", vertices=3000)


@pytest.fixture(scope="module")
def glass_world(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The glasshouse world with the tests' roadmap size (for the CLI, which has no
    --vertices for partition)."""
    path = tmp_path_factory.mktemp("gw") / "glasshouse_5000.toml"
    path.write_text(f'extends = "{GLASS / "world.toml"}"\n[roadmap]\nvertices = 5000\n')
    return path


def _validate(problem: Any, result: Any) -> Any:
    from motion.decoding.localplan import local_plan
    from motion.validation.validate import validate

    traj, _ = local_plan(problem, result)
    return validate(traj, problem.theory, problem.world)


# --------------------------------------------------------------------------- BAT'


def test_glasshouse_guards_follow_the_transitions(glass: Any) -> None:
    from motion.planning.factored import guarded_precondition, motion_guards

    guards = {g.action: g for g in motion_guards(glass)}
    assert set(guards) == {"go(bean)", "go(main)", "go(small)"}
    # the bean room is entered only from the main room, through d1
    assert guards["go(bean)"].sources == ("{hand_in(main)}",)
    pre = guarded_precondition(glass, guards["go(bean)"])
    assert "door_open(d1)" in pre and "d2" not in pre and "hand_in(main))" in pre
    # the other rooms are false by the at-most-one invariant of hand_in: not mentioned
    assert "small" not in pre and "bean" not in pre
    assert set(guards["go(main)"].sources) == {"{hand_in(bean)}", "{hand_in(small)}"}
    assert not any(g.invalidated for g in guards.values())


def test_bat_prime_refuses_the_logic_plan_through_d2(glass: Any) -> None:
    import sitcalc
    from motion.planning.factored import motion_theory

    logic = sitcalc.solve(glass.theory)
    assert logic.status is Status.PLAN_FOUND and "open(d2)" in logic.plan
    derived = motion_theory(glass)
    run = execute(derived, logic.plan)
    assert not run.ok  # go(bean) from the small room is not possible in BAT'
    assert "go(bean)" in str(run.failure)
    # the theory on disk and the loaded one are unchanged
    assert execute(glass.theory, logic.plan).ok
    mono = sitcalc.solve(derived)
    assert mono.status is Status.PLAN_FOUND and len(mono.plan) == 7


def test_out_of_reach_actions_only_run_without_motion(cache_dir: Path, tmp_path: Path) -> None:
    from motion.planning.cpmp import diagnose, load_problem
    from motion.planning.factored import motion_guards, plan

    theory = tmp_path / "oor.sc"
    theory.write_text("sort button = {key1, out_of_reach}.\nshared touching(button).\n"
                      "fluent pressed(button).\naction push(button).\naction release(button).\n"
                      "poss(release(B), S) <-> touching(B, S).\n"
                      "push(B) causes touching(B) & pressed(B).\n"
                      "release(B) causes ~touching(B).\ngoal pressed(out_of_reach).\n")
    problem = load_problem(theory, PHONE / "world_out_of_reach.toml", vertices=3000)
    guards = {g.action: g for g in motion_guards(problem)}
    invalid = {a.action for a in diagnose(problem).invalidated}
    assert invalid == {a for a, g in guards.items() if g.invalidated}
    assert "push(out_of_reach)" in invalid
    r = plan(problem, max_horizon=4)
    assert r.status is Status.NO_PLAN_WITHIN_HORIZON and r.plan is None
    assert "push(out_of_reach)" in dict(r.result.stats.extra)["motion_invalidated"]


# --------------------------------------------------------------------------- partition


def test_world_partition_reflects_the_rooms(glass: Any) -> None:
    from motion.planning.factored import partition_problem, world_cliques

    cliques = world_cliques(glass)
    d2 = ("door_open", ("d2",))
    assert cliques and not any(d2 in c for c in cliques)  # no transition needs d2
    assert any(("door_open", ("d1",)) in c and ("hand_in", ("bean",)) in c for c in cliques)
    part = partition_problem(glass)
    root = part.nodes[part.root]
    assert "door_open(d2)" not in root.fluents and "door_open(d1)" in root.fluents
    assert set(root.actions) >= {"go(bean)", "go(main)", "go(small)", "open(d1)"}
    assert "open(d2)" not in root.actions
    light = next(n for n in part.nodes if "switch_on(light)" in n.actions)
    assert light.shared == ("hand_in(bean)",)
    assert part.width == 3 and len(part.nodes) == 5
    from sitcalc.factored import partition

    logic = partition(glass.theory)
    assert "door_open(d2)" in logic.nodes[logic.root].fluents  # the logic alone joins d2


def test_cpmp_partition_with_a_world(capsys: pytest.CaptureFixture[str],
                                     glass_world: Path) -> None:
    """`cpmp partition THEORY WORLD` prints the partition FactoredPlan uses with the world
    (found through the entry point cpmp.partition_world): door d2, which no transition
    needs, leaves the root."""
    from sitcalc.tools.partition_cli import run_partition

    args = argparse.Namespace(theory=str(GLASS / "glasshouse.sc"), world=str(glass_world),
                              heuristic="min-fill", goal=None, json=True)
    assert run_partition(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["width"] == 3 and len(data["nodes"]) == 5
    args.json = False
    assert run_partition(args) == 0
    out = capsys.readouterr().out
    assert "tree: 5 nodes, width 3" in out and "--[hand_in(bean)]-- node" in out


# --------------------------------------------------------------------------- FactoredPlan


def test_glasshouse_factored_plan_goes_through_d1_and_validates(glass: Any) -> None:
    from motion.planning.cpmp import plan as mono_plan
    from motion.planning.factored import plan

    mono = mono_plan(glass)
    r = plan(glass)
    assert r.status is Status.PLAN_FOUND and r.plan is not None
    assert "open(d1)" in r.plan and "go(bean)" in r.plan and "open(d2)" not in r.plan
    assert len(r.plan) >= len(mono.plan) == 7
    extra = dict(r.result.stats.extra)
    assert extra["factored"] is True and extra["motion_checked"] is True
    assert extra["nodes"] == 5 and extra["treewidth"] == 3
    moved = {s.action for s in r.steps if s.transition is not None}
    assert "go(bean)" in moved
    assert len(r.present) == len(r.valuations) == len(r.plan) + 1
    report = _validate(glass, r)
    assert report.goal_reached and report.label_changes == len(moved)


def test_phone_factored_plan_validates(phone: Any) -> None:
    from motion.planning.cpmp import plan as mono_plan
    from motion.planning.factored import plan

    mono = mono_plan(phone)
    r = plan(phone)
    assert r.status is Status.PLAN_FOUND and r.plan is not None
    assert len(r.plan) >= len(mono.plan) == 17
    assert sum(a.startswith("push") for a in r.plan) >= 9
    assert all(s.transition is not None for s in r.steps)
    report = _validate(phone, r)
    assert report.goal_reached and report.label_changes == len(r.plan)


def test_unrealizable_factored_plan_is_reported_or_falls_back(
        glass: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    """When the motion check refuses the factored plan, the result names the step; with
    fallback=True the monolithic plan is returned and the fallback recorded."""
    import motion.planning.factored as MF

    monkeypatch.setattr(MF, "realize", lambda problem, actions: (2, []))
    r = MF.plan(glass)
    assert r.status is Status.NO_PLAN_WITHIN_HORIZON and r.plan is None
    assert "step 2" in r.result.reason and "cannot be realized by motion" in r.result.reason
    assert dict(r.result.stats.extra)["motion_blocked_step"] == 2
    fb = MF.plan(glass, fallback=True)
    assert fb.status is Status.PLAN_FOUND and len(fb.plan) == 7
    assert "step 2" in dict(fb.result.stats.extra)["factored_fallback"]
    assert "monolithic" in fb.result.reason


def test_cli_plan_factored(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                           tmp_path: Path, glass: Any) -> None:
    from motion.tools import plan_cli
    from sitcalc.tools import cli

    class EntryPoint:
        name = "plan"

        def load(self) -> Any:
            return plan_cli.register

    monkeypatch.setattr(cli, "entry_points",
                        lambda group: [EntryPoint()] if group == "cpmp.commands" else [])
    out_file = tmp_path / "traj.json"
    code = cli.main(["plan", str(GLASS / "glasshouse.sc"), str(GLASS / "world.toml"),
                     "--vertices", "5000", "--factored", "--json", "--out", str(out_file)])
    out, err = capsys.readouterr()
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] == "PLAN_FOUND" and len(data["plan"]) >= 7
    assert "open(d1)" in data["plan"] and "open(d2)" not in data["plan"]
    assert data["validation"]["validated"] is True
    assert data["stats"]["factored"] is True and data["stats"]["motion_checked"] is True
    assert out_file.is_file()
    assert data["stats"]["depths_tried"] == [1, 2]  # --depth 2 by default, deepening
    # --depth 1: one interaction per node is too few for the glasshouse with its world
    code = cli.main(["plan", str(GLASS / "glasshouse.sc"), str(GLASS / "world.toml"),
                     "--vertices", "5000", "--factored", "--depth", "1", "--json"])
    out, err = capsys.readouterr()
    data = json.loads(out)
    assert code == 1 and data["status"] == "NO_PLAN_WITHIN_HORIZON", err
    assert data["stats"]["depths_tried"] == [1]


def _clingo_realization(problem: Any, actions: tuple[str, ...]) -> tuple[int | None, Any]:
    """check_plan and the decoding solve of motion.planning.cpmp (the clingo way)."""
    import sitcalc
    from motion.planning import cpmp as C
    from sitcalc.solving.solver import goal_formula

    program = C.motion_program(problem)
    blocked = C.check_plan(problem, actions, program)
    if blocked is not None:
        return blocked, None
    n = len(actions)
    decoded = sitcalc.solve_program(C.fix_plan(program, actions), theory=problem.theory,
                                    goal=goal_formula(problem.theory),
                                    keep_atoms=("at", "use", "present", "sval"),
                                    min_horizon=n, max_horizon=n, loop_check=False)
    return None, decoded


@pytest.mark.parametrize("which", ["glass", "phone"])
def test_direct_realizer_agrees_with_the_motion_program(which: str, request: Any) -> None:
    import sitcalc
    from motion.planning import cpmp as C
    from motion.planning.factored import realize

    problem = request.getfixturevalue(which)
    mono = C.plan(problem)
    logic = sitcalc.solve(problem.theory)
    assert mono.plan is not None and logic.plan is not None
    # a realizable plan: the same regions' labels and obstacles as the clingo decoding,
    # and a trajectory that validates by replay
    blocked, atoms = realize(problem, mono.plan)
    assert blocked is None
    expected, decoded = _clingo_realization(problem, mono.plan)
    assert expected is None and decoded.atoms
    # (the direct realizer reads the exact quotient's classes, clingo the compact one's)
    steps, present, valuations = C.decode_motion(atoms, mono.plan, problem.analysis.exact.start)
    _, present2, valuations2 = C.decode_motion(decoded.atoms[0], mono.plan,
                                               problem.analysis.compact.start)
    assert present == present2 and valuations == valuations2
    # the same plan gives the same steps, whichever model it came from
    assert C.realize(problem, mono.plan, valuations2, present2) == (None, mono.steps)
    assert [(s.transition, s.region) for s in steps] == [
        (s.transition, s.region) for s in mono.steps]
    assert [s.transition is None for s in steps] == [
        v == valuations[i] for i, v in enumerate(valuations[1:])]
    # the logic-only plan (through d2 in the glasshouse; pushes without releases on the
    # phone) is refused at the same step
    blocked, atoms = realize(problem, logic.plan)
    expected, _ = _clingo_realization(problem, logic.plan)
    assert blocked == expected is not None and atoms == []


def test_direct_realization_validates_by_replay(glass: Any) -> None:
    from motion.planning.factored import plan

    for realizer in ("direct", "clingo"):
        r = plan(glass, realizer=realizer)
        assert r.status is Status.PLAN_FOUND and r.plan is not None
        assert _validate(glass, r).goal_reached
    with pytest.raises(SolveError, match="realizer"):
        plan(glass, realizer="nope")


def test_depths_are_tried_in_turn(glass: Any) -> None:
    from motion.planning.factored import plan

    r = plan(glass, depth=2)
    assert r.status is Status.PLAN_FOUND
    assert dict(r.result.stats.extra)["depths_tried"] == [1, 2]  # depth 1: no plan here
    assert dict(r.result.stats.extra)["depth"] == 2
    exact = plan(glass, depth=2, deepen=False)
    assert dict(exact.result.stats.extra)["depths_tried"] == [2]
    assert exact.plan == r.plan
