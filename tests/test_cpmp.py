"""CPMP: the combination T(ATM, BAT) (encodings/cpmp.lp, motion/planning/cpmp.py) and `cpmp plan`.

Roadmaps are small (3000-5000 vertices) and cached for the session under pytest's base
temporary directory, shared with tests/test_localplan.py.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from plan_command import run_plan_command

import sitcalc
from motion.errors import WorldError
from sitcalc.solving.result import Status

ROOT = Path(__file__).resolve().parent.parent
PHONE = ROOT / "examples" / "phone"
GLASS = ROOT / "examples" / "glasshouse"


pytestmark = pytest.mark.usefixtures("cache_dir")  # tests/conftest.py


@pytest.fixture(scope="module")
def phone(cache_dir: Path) -> Any:
    from motion.planning.cpmp import load_problem

    return load_problem(PHONE / "phone_motion.sc", PHONE / "world.toml", vertices=3000)


@pytest.fixture(scope="module")
def phone_result(phone: Any) -> Any:
    from motion.planning.cpmp import plan

    return plan(phone)


@pytest.fixture(scope="module")
def glass(cache_dir: Path) -> Any:
    from motion.planning.cpmp import load_problem

    return load_problem(GLASS / "glasshouse.sc", GLASS / "world.toml", vertices=5000)


OUT_OF_REACH_THEORY = """
sort button = {key1, out_of_reach}.
shared touching(button).
fluent pressed(button).
action push(button).
action release(button).
poss(release(B), S) <-> touching(B, S).
push(B) causes touching(B) & pressed(B).
release(B) causes ~touching(B).
goal pressed(out_of_reach).
"""


@pytest.fixture(scope="module")
def out_of_reach(cache_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Any:
    from motion.planning.cpmp import load_problem

    theory = tmp_path_factory.mktemp("oor") / "oor.sc"
    theory.write_text(OUT_OF_REACH_THEORY)
    return load_problem(theory, PHONE / "world_out_of_reach.toml", vertices=3000)


# --------------------------------------------------------------------------- the phone


def test_phone_logic_alone_needs_no_release() -> None:
    result = sitcalc.solve(sitcalc.load(PHONE / "phone_motion.sc"))
    assert result.status is Status.PLAN_FOUND
    assert len(result.plan) == 9
    assert not any(a.startswith("release") for a in result.plan)


def test_phone_with_motion_realizes_every_push(phone: Any, phone_result: Any) -> None:
    r = phone_result
    assert r.status is Status.PLAN_FOUND
    assert len(r.plan) == 17  # 9 pushes, 8 releases: the hand touches one button at a time
    assert [a for a in r.plan if a.startswith("push")].__len__() == 9
    exact = phone.analysis.exact
    by_id = {m.id: m for m in exact.moves}
    for step in r.steps:
        button = step.action[step.action.index("(") + 1:-1]
        assert step.transition is not None, step
        m = by_id[step.transition]
        if step.action.startswith("push"):
            assert m.on == {f"touching({button})"} and not m.off
        else:
            assert m.off == {f"touching({button})"} and not m.on
        assert step.source == m.source and step.region == m.target
        # every region of the target class is entered by a roadmap transition that switches
        # the same atoms
        switched = {(x.on, x.off) for x in exact.transitions_into(phone.extraction, m.target)}
        assert (m.on, m.off) in switched
    # the chain of classes is connected: each step starts where the last ended
    region = r.start_region
    assert region == exact.start == exact.region_class[phone.extraction.start_region]
    for step in r.steps:
        assert step.source == region
        region = step.region
    # the states' valuations follow the plan
    assert r.valuations[0] == frozenset()
    assert all(len(v) <= 1 for v in r.valuations)


def test_phone_plan_validates_by_replay(phone: Any, phone_result: Any) -> None:
    from motion.decoding.localplan import local_plan
    from motion.validation import validate

    traj, _ = local_plan(phone, phone_result)
    report = validate.validate(traj, phone.theory, phone.world)
    assert report.label_changes == 17
    assert report.goal_reached


def test_present_rules_come_from_present_while(glass: Any) -> None:
    from motion.planning.cpmp import motion_program

    program = motion_program(glass)
    base, step = program.part_text("base"), program.part_text("step")
    assert "present(d1,0) :- not holds(door_open(d1),0)." in base
    assert "present(d1,t) :- not holds(door_open(d1),t)." in step
    assert "present(d2,t) :- not holds(door_open(d2),t)." in step


# --------------------------------------------------------------------------- the glasshouse


def test_glasshouse_goes_through_the_reachable_door(glass: Any) -> None:
    from motion.planning.cpmp import plan

    r = plan(glass)
    assert r.status is Status.PLAN_FOUND
    assert len(r.plan) == 7
    assert "open(d1)" in r.plan and "go(bean)" in r.plan
    assert "open(d2)" not in r.plan
    moved = {s.action for s in r.steps if s.transition is not None}
    assert moved == {"go(small)", "go(main)", "go(bean)"}
    # d1 is absent in the state in which go(bean) is done, and after it
    k = r.plan.index("go(bean)") + 1
    assert "d1" not in r.present[k - 1] and "d1" not in r.present[k]
    assert r.present[0] == {"d1", "d2"}


def test_glasshouse_logic_plan_has_no_downward_solution(glass: Any) -> None:
    """The paper's missing downward solution: the logic-only plan goes through d2, which the
    arm cannot reach; fixing that plan in the motion encoding is unsatisfiable."""
    from motion.planning.cpmp import check_plan

    logic = sitcalc.solve(glass.theory)
    assert logic.status is Status.PLAN_FOUND and len(logic.plan) == 6
    assert "open(d2)" in logic.plan
    blocked = check_plan(glass, logic.plan)
    assert blocked is not None
    assert logic.plan[blocked - 1] == "go(bean)"
    # and the motion plan itself passes the same check
    from motion.planning.cpmp import plan

    assert check_plan(glass, plan(glass).plan) is None


# --------------------------------------------------------------------------- diagnostics


def test_out_of_reach_button_is_an_invalidated_action(out_of_reach: Any) -> None:
    from motion.planning.cpmp import diagnose, plan

    diag = diagnose(out_of_reach)
    names = [a.action for a in diag.invalidated]
    assert "push(out_of_reach)" in names and "release(out_of_reach)" in names
    assert "push(key1)" not in names
    assert "touching(out_of_reach)" in diag.never_switched
    r = plan(out_of_reach, diagnostics=diag, max_horizon=4)
    assert r.status is not Status.PLAN_FOUND
    d = r.diagnostics
    assert d.logic_status == "PLAN_FOUND"
    assert d.logic_plan == ("push(out_of_reach)",)
    assert d.blocked_step == 1 and d.blocked_action == "push(out_of_reach)"
    assert "motion side blocks it" in d.message


def test_out_of_reach_goal_is_unsolvable_before_the_combined_search(out_of_reach: Any
                                                                    ) -> None:
    """push(out_of_reach) switches on an atom no transition switches on: it is left out of
    the theory clingo compiles, and relaxed reachability answers before any horizon."""
    from motion.planning.cpmp import plan

    assert [a.action for a in out_of_reach.analysis.impossible] == ["push(out_of_reach)"]
    r = plan(out_of_reach)
    assert r.status is Status.UNSOLVABLE
    assert r.result.stats.steps == ()  # not one horizon searched
    assert "push(out_of_reach)" in (r.result.reason or "")
    assert r.diagnostics.blocked_action == "push(out_of_reach)"


def test_no_plan_names_the_step_no_transition_realizes(tmp_path: Path, out_of_reach: Any
                                                       ) -> None:
    """The logic plan presses key1 and key2 without releasing them (the hand cannot touch
    two buttons at once) before out_of_reach: the step to blame is push(out_of_reach), not
    the second push, where the robot is stuck first in that plan."""
    from motion.planning.cpmp import make_problem, plan

    theory_path = tmp_path / "three.sc"
    theory_path.write_text(
        "sort button = {key1, key2, out_of_reach}.\nshared touching(button).\n"
        "fluent pressed(button).\naction push(button).\naction release(button).\n"
        "poss(release(B), S) <-> touching(B, S).\n"
        "poss(push(B), S) <-> B != out_of_reach | pressed(key1) & pressed(key2).\n"
        "push(B) causes touching(B) & pressed(B).\nrelease(B) causes ~touching(B).\n"
        "goal pressed(key1) & pressed(key2) & pressed(out_of_reach).\n")
    problem = make_problem(sitcalc.load(theory_path), out_of_reach.world, vertices=3000)
    r = plan(problem)
    assert r.status is Status.UNSOLVABLE
    d = r.diagnostics
    assert d.logic_plan is not None and len(d.logic_plan) == 3
    assert d.blocked_step == 3 and d.blocked_action == "push(out_of_reach)"
    assert "touching(out_of_reach) on" in (d.blocked_reason or "")
    assert "step 3, push(out_of_reach)" in d.message


@pytest.mark.parametrize(("theory", "world", "vertices"), [
    ("phone/phone_motion.sc", "phone/world.toml", 3000),
    ("phone/phone_motion.sc", "phone/world_out_of_reach.toml", 3000),
    ("phone/phone_motion.sc", "phone/world_j2.toml", 3000),
    ("phone/phone_motion.sc", "phone/world_j3.toml", 1500),
    ("glasshouse/glasshouse.sc", "glasshouse/world.toml", 5000),
])
def test_the_quotient_keeps_the_plans_of_the_example_worlds(theory: str, world: str,
                                                            vertices: int) -> None:
    """With and without the quotient (every entry region a class of its own): the same
    status, the same plan length, and each plan realized by the other abstraction too."""
    from motion.planning.cpmp import check_plan, load_problem, plan, realize, reanalyse

    examples = ROOT / "examples"
    compact = load_problem(examples / theory, examples / world, vertices=vertices)
    plain = reanalyse(compact, quotient=False)
    assert plain.analysis.compact.stats.classes == compact.analysis.exact.stats.entry_regions
    assert compact.analysis.compact.stats.classes <= compact.analysis.exact.stats.classes
    one = plan(compact, max_horizon=20)
    two = plan(plain, max_horizon=20)
    assert one.status is two.status
    assert (one.plan is None) == (two.plan is None)
    if one.plan is not None and two.plan is not None:
        assert len(one.plan) == len(two.plan)
        for problem, found in ((compact, two.plan), (plain, one.plan)):
            assert realize(problem, found)[0] is None
            assert check_plan(problem, found) is None


def test_unlabeled_shared_atom_is_an_error_naming_it(tmp_path: Path) -> None:
    from motion.planning.cpmp import make_problem
    from motion.world import load_world

    theory = sitcalc.loads("sort button = {key1, nowhere}.\nshared touching(button).\n"
                           "action push(button).\npush(B) causes touching(B).\n")
    with pytest.raises(WorldError, match=r"touching\(nowhere\)"):
        make_problem(theory, load_world(PHONE / "world.toml"), vertices=50)


def test_phone_sc_without_shared_fluents_plans_without_motion_steps(phone: Any) -> None:
    """A theory that shares nothing: every action leaves the robot where it is."""
    from motion.planning.cpmp import make_problem, plan

    problem = make_problem(sitcalc.load(PHONE / "phone.sc"), phone.world, vertices=3000)
    r = plan(problem)
    assert r.status is Status.PLAN_FOUND and len(r.plan) == 9
    assert all(s.transition is None for s in r.steps)


# --------------------------------------------------------------------------- cpmp plan


_cpmp = run_plan_command


def test_cli_json_shape(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                        tmp_path: Path, glass: Any) -> None:
    out_file = tmp_path / "traj.json"
    code, out, err = _cpmp(monkeypatch, capsys, "plan", str(GLASS / "glasshouse.sc"),
                           str(GLASS / "world.toml"), "--vertices", "5000", "--json",
                           "--out", str(out_file))
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] == "PLAN_FOUND"
    assert len(data["plan"]) == 7
    assert data["trajectory"] == str(out_file) and out_file.is_file()
    assert data["roadmap"]["vertices"] >= 5000 and data["roadmap"]["transitions"] > 0
    assert data["diagnostics"]["invalidated_actions"] == []
    for stage in ("roadmap", "extract", "solve", "decode", "total"):
        assert stage in data["seconds"]
    if "validate" in data["seconds"]:
        assert data["validation"]["validated"] is True
    from motion.decoding.trajectory import read_trajectory

    traj = read_trajectory(out_file)
    assert traj.plan == tuple(data["plan"])
    assert [t[0] for t in traj.transitions] == [1, 4, 6]


def test_cli_threads_reach_the_solver(monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str], glass: Any) -> None:
    code, out, err = _cpmp(monkeypatch, capsys, "plan", str(GLASS / "glasshouse.sc"),
                           str(GLASS / "world.toml"), "--vertices", "5000", "--json",
                           "--threads", "2")
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] == "PLAN_FOUND" and len(data["plan"]) == 7
    assert data["stats"]["threads"] == 2


def test_cli_no_plan_exits_1(monkeypatch: pytest.MonkeyPatch,
                             capsys: pytest.CaptureFixture[str], out_of_reach: Any) -> None:
    code, out, err = _cpmp(monkeypatch, capsys, "plan", out_of_reach.theory.path,
                           str(PHONE / "world_out_of_reach.toml"), "--vertices", "3000",
                           "--max-horizon", "3", "--json")
    assert code == 1, err
    data = json.loads(out)
    assert data["status"] != "PLAN_FOUND"
    assert data["diagnostics"]["logic_only"]["blocked_action"] == "push(out_of_reach)"
    names = [a["action"] for a in data["diagnostics"]["invalidated_actions"]]
    assert "push(out_of_reach)" in names


def test_cli_errors_exit_2_without_traceback(monkeypatch: pytest.MonkeyPatch,
                                             capsys: pytest.CaptureFixture[str],
                                             tmp_path: Path) -> None:
    bad_world = tmp_path / "bad.toml"
    bad_world.write_text("[robot]\njoints = 12\nlink_lengths = [1]\n")
    code, out, err = _cpmp(monkeypatch, capsys, "plan", str(PHONE / "phone_motion.sc"),
                           str(bad_world))
    assert code == 2 and "Traceback" not in err and "bad.toml" in err
    theory = tmp_path / "unlabeled.sc"
    theory.write_text("sort button = {key1, nowhere}.\nshared touching(button).\n"
                      "action push(button).\npush(B) causes touching(B).\n")
    code, out, err = _cpmp(monkeypatch, capsys, "plan", str(theory), str(PHONE / "world.toml"),
                           "--vertices", "50", "--json")
    assert code == 2 and "Traceback" not in err and "touching(nowhere)" in err
    assert json.loads(out)["status"] == "ERROR"
    code, out, err = _cpmp(monkeypatch, capsys, "plan", str(PHONE / "phone_motion.sc"),
                           str(tmp_path / "missing.toml"))
    assert code == 2 and "missing.toml" in err


def test_repl_world_plugin(phone: Any, tmp_path: Path) -> None:
    from motion.tools.repl_world import open_world
    from sitcalc.solving.solver import parse_goal

    world_file = tmp_path / "small.toml"  # the phone world with the test's roadmap size
    world_file.write_text(f'extends = "{PHONE / "world.toml"}"\n[roadmap]\nvertices = 3000\n')
    world = open_world(phone.theory, str(world_file))
    assert "regions" in world.describe()
    result = world.plan(parse_goal(phone.theory, "called(num_a)"), max_horizon=20, models=1,
                        unknown_option=True)
    assert result.status is Status.PLAN_FOUND
    assert any(a.startswith("release(") for a in result.plan)


def test_the_same_inputs_give_the_same_waypoints(tmp_path: Path) -> None:
    """Whole `cpmp plan` processes with the same inputs and seed, under other hash seeds
    (set iteration order), the first building the roadmap and its extraction, the second
    reading both from the cache, the third with the cache off: the same plan, the same steps
    and the same waypoints, to the last digit."""
    import os
    import subprocess
    import sys

    outs = []
    for k, hash_seed in enumerate(("1", "2", "3")):
        env = dict(os.environ, CPMP_CACHE_DIR=str(tmp_path / "cache"), PYTHONHASHSEED=hash_seed)
        out = tmp_path / f"traj{k}.json"
        proc = subprocess.run(
            [sys.executable, "-m", "sitcalc", "plan", str(PHONE / "phone_motion.sc"),
             str(PHONE / "world.toml"), "--vertices", "3000", "--json", "--out", str(out),
             *(["--no-cache"] if k == 2 else [])],
            capture_output=True, text=True, timeout=600, env=env, cwd=ROOT)
        assert proc.returncode == 0, proc.stderr
        data = json.loads(proc.stdout)
        status = ("built", "hit", "off")[k]
        assert data["roadmap"]["cache"] == status, data["roadmap"]["cache"]
        assert data["roadmap"]["extraction_cache"] == status
        outs.append((data["plan"], data["motion"], json.loads(out.read_text())["waypoints"]))
    assert outs[0][2] and outs[0] == outs[1] == outs[2]


def test_effects_of_a_narrower_variable_speak_only_of_its_sort() -> None:
    """`push(K) causes lit(K)` with K a key says nothing of push(other): the effect analysis
    matches action arguments with the variable's range, as the evaluator does."""
    from motion.planning.effects import shared_effects, unconditional_effects

    theory = sitcalc.loads(
        "sort button = {k1, k2, b3}.\n"
        "sort key = {k1, k2}.\n"
        "shared lit(key).\n"
        "action push(button).\n"
        "push(K) causes lit(K).  % K fills a button and a key: it ranges over the keys\n"
        "initially forall K: key. ~lit(K).\n"
        "goal lit(k1).\n")
    for effects in (unconditional_effects(theory), shared_effects(theory)):
        assert effects["push(k1)"] == (frozenset({"lit(k1)"}), frozenset())
        assert "push(b3)" not in effects
