"""Pick and place (issue 29): the world format, poses, grasps, the layered facts, the solve,
decoding and the replay with held objects (motion/pickplace/world.py, picklayers.py, pick.py)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from motion.errors import ValidationError, WorldError
from sitcalc.errors import CpmpError

ROOT = Path(__file__).resolve().parent.parent
KITCHEN = ROOT / "examples" / "kitchen"
SMALL = ROOT / "tests" / "pick" / "kitchen_small.toml"

pytestmark = pytest.mark.usefixtures("cache_dir")


# --------------------------------------------------------------------------- the world format


def test_kitchen_poses_and_atoms() -> None:
    from motion.pickplace.world import load_pick_world

    pick = load_pick_world(KITCHEN / "world.toml")
    names = [p.name for p in pick.poses]
    assert names == ["a0", "table_1", "table_2", "table_3", "sink_1", "stove_1"]
    assert [p.sampled for p in pick.poses] == [False] + [True] * 5
    again = load_pick_world(KITCHEN / "world.toml")
    assert again.poses == pick.poses  # sampled deterministically
    for p in pick.poses:
        assert pick.surface(p.surface).contains(p.xy)
    table = [np.asarray(p.xy) for p in pick.poses if p.surface == "table"]
    radius = max(m.radius for m in pick.movables)
    for i in range(len(table)):
        for j in range(i + 1, len(table)):
            assert np.linalg.norm(table[i] - table[j]) >= 2 * radius
    assert "at(a,sink_1)" in pick.atoms() and "holding(b)" in pick.atoms()
    # an object at a pose stands on the surface, `clearance` above it
    a = pick.movable("a")
    z = pick.object_matrix(a, pick.pose("sink_1"))[2, 3]
    assert z == pytest.approx(pick.surface("sink").top + 0.03 + pick.gripper.clearance)
    obstacles = pick.pose_obstacles(exclude="a")
    assert {o.condition_text for o in obstacles} == {f"at(b,{n})" for n in names}


def test_sampled_poses_avoid_other_boxes() -> None:
    from motion.pickplace.world import load_pick_world

    pick = load_pick_world(KITCHEN / "world.toml")
    sink, stove = pick.surface("sink"), pick.surface("stove")
    for p in pick.poses:
        if p.surface == "table":
            assert not sink.contains(p.xy) and not stove.contains(p.xy)


def test_generated_grasps() -> None:
    from motion.pickplace.world import Gripper, generated_grasps
    from motion.world import Shape
    from motion.world.robot import transform

    grasps = generated_grasps(Shape("box", size=(0.04, 0.1, 0.06)), Gripper(max_width=0.07))
    # the fingers close along the hand's y: only sides up to 7 cm wide fit between them
    assert set(grasps) == {"top_x", "side_py", "side_ny"}
    for g in grasps.values():
        obj_in_hand = transform(g.xyz, g.rpy)
        # the grasp point (tcp, on the hand's z axis) is the object's centre
        assert np.allclose(obj_in_hand[:3, 3], (0.0, 0.0, 0.105))
    top = transform(grasps["top_x"].xyz, grasps["top_x"].rpy)
    assert np.allclose(top[:3, 2], (0.0, 0.0, -1.0))  # the object's up is the hand's -z


def _world(tmp_path: Path, body: str) -> Path:
    text = f'extends = "{KITCHEN / "world.toml"}"\n' + body
    path = tmp_path / "world.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("body", "line", "message"),
    [
        ('[[movable]]\nname = "c"\nshape = "box"\nsize = [0.04, 0.04, 0.06]\nat = "nowhere"\n',
         6, "'at' must name a pose"),
        ('[[movable]]\nname = "c"\nshape = "box"\nsize = [0.04, 0.04, 0.06]\nat = "sink_1"\n'
         'grasps = ["sideways"]\n', 7, "unknown grasp 'sideways'"),
        ('[[movable]]\nname = "c"\nshape = "box"\nsize = [0.04, 0.04, 0.06]\nat = "sink_1"\n'
         'colour = [1, 0, 0]\n', 7, "unknown key 'colour'"),
        ('[[surface]]\nname = "shelf"\nplacements = 1\n', 3, "no obstacle 'shelf'"),
        ('[[surface]]\nname = "bench"\nobstacle = "table"\nplacements = 400\n', 2,
         "placements fit"),
        ('[[pose]]\nname = "p9"\nsurface = "sink"\nxy = [2.0, 2.0]\n', 5,
         "is not on the surface 'sink'"),
        ('[[movable]]\nname = "c"\nshape = "box"\nsize = [0.2, 0.2, 0.06]\nat = "sink_1"\n', 4,
         "no grasp fits the gripper"),
        ('[gripper]\nfingers = { panda_finger_joint1 = 0.5 }\n', 3, "finger joint"),
    ],
)
def test_world_errors_are_located(tmp_path: Path, body: str, line: int, message: str) -> None:
    from motion.pickplace.world import load_pick_world

    path = _world(tmp_path, body)
    with pytest.raises(WorldError) as info:
        load_pick_world(path)
    assert message in str(info.value)
    pos = info.value.pos
    assert pos is not None and Path(pos.file) == path and pos.line == line


def test_theory_must_fit_the_world(tmp_path: Path) -> None:
    import sitcalc
    from motion.pickplace.pick import check_theory
    from motion.pickplace.world import load_pick_world

    pick = load_pick_world(KITCHEN / "world.toml")
    text = (KITCHEN / "kitchen.sc").read_text().replace("initially at(a, a0).",
                                                        "initially at(a, table_1).")
    theory_path = KITCHEN / "_wrong_start.sc"
    try:
        theory_path.write_text(text)
        with pytest.raises(WorldError, match="does not fit"):
            check_theory(sitcalc.load(theory_path), pick)
    finally:
        theory_path.unlink()


# --------------------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def small(cache_dir: Path):  # noqa: ANN201 - a PickProblem
    from motion.pickplace.pick import load_pick_problem

    return load_pick_problem(KITCHEN / "kitchen.sc", SMALL, progress=False)


def test_facts_of_the_layers(small) -> None:  # noqa: ANN001
    from motion.pickplace.pick import pick_facts
    from motion.pickplace.problem import combined_extraction

    facts = pick_facts(small)
    assert "labeled(holding(a))." in facts and "pose_of(b,stove_1)." in facts
    assert "obstacle_when(a_at_a0,\"at(a,a0)\")." in facts
    # clingo reads the compact abstraction of all layers (encodings/cpmp.lp's facts), the
    # grasps and releases tagged by object and pose
    a = small.abstraction
    assert f"start_class({a.start})." in facts and "region(" not in facts
    tags = {m.tag for m in a.moves if m.tag}
    assert {"grasp(a,a0,pick)", "grasp(b,stove_1,pick)", "grasp(a,sink_1,place)"} <= tags
    assert all(f"move_tag({m.id},{m.tag})." in facts for m in a.moves if m.tag)
    for m in a.moves:  # a tagged move picks up (or puts down) the object it names
        obj = m.tag[len("grasp("):].split(",")[0] if m.tag else None
        if m.tag.endswith(",pick)"):
            assert m.on == {f"holding({obj})"} and not m.off
        elif m.tag.endswith(",place)"):
            assert m.off == {f"holding({obj})"} and not m.on
        else:
            assert not m.on and not m.off  # no [[label]]s: only grasps change labels
    combined, _tags = combined_extraction(small.pick, small.layered, small.extractions)
    held = [r for r in combined.regions if r.id.startswith("h1_")]
    assert held and all("holding(a)" in r.label for r in held)
    # a held layer has no obstacles for its own object's poses
    assert not any(o.name.startswith("a_at_") for o in small.layered.layers[1].layer.world
                   .movable_obstacles)


def test_goal_one_planned_decoded_replayed(small) -> None:  # noqa: ANN001
    from motion.pickplace.pick import decode, plan, validate

    result = plan(small, max_horizon=10)
    assert result.plan is not None and len(result.plan) == 8
    assert result.plan[0] == "pick(b,stove_1)" and result.plan[-1] == "cook(a)"
    decoded = decode(small, result)
    holders = [small.layered.layers[i].layer.object for i in decoded.layers]
    assert holders == [None, "b", None, "a", None, None, "a", None, None]
    report = validate(small, decoded)
    assert report.grasps == 6 and report.max_grasp_error < 1e-3 and report.states > 0

    # the replay moves the block with the hand: a grasp where the block is not fails
    traj = decoded.trajectory
    _step, i, j = traj.transitions[0]
    waypoints = list(traj.waypoints)
    moved = tuple(q + (0.05 if k == 0 else 0.0) for k, q in enumerate(waypoints[i].q))
    waypoints[i] = dataclasses.replace(waypoints[i], q=moved)
    waypoints[j] = dataclasses.replace(waypoints[j], q=moved)
    bad = dataclasses.replace(decoded, trajectory=dataclasses.replace(
        traj, waypoints=tuple(waypoints)))
    with pytest.raises(ValidationError, match="away from its pose|meets"):
        validate(small, bad)
    # and a layer that holds what the theory does not
    wrong = dataclasses.replace(decoded, layers=(0,) * len(decoded.layers))
    with pytest.raises(ValidationError, match="the theory holds"):
        validate(small, wrong)


def test_decoder_checks_in_the_replay_scene(small) -> None:  # noqa: ANN001
    """The decoder fine-checks its segments with the replay's test (`PickScene.fault`), the
    held object included: a place the scene refuses only while block a is held makes the
    decoder route around it, and the replay in that scene accepts the new trajectory while it
    refuses the first one."""
    from motion.checkers.collision import interpolate
    from motion.pickplace.pick import decode, plan, validate
    from motion.pickplace.scene import PickScene

    result = plan(small, max_horizon=10)
    first = decode(small, result)
    traj = first.trajectory
    sits = traj.situations()
    ends = {k for _step, a, b in traj.transitions for k in (a, b)}
    # a segment in the hand holding a, off the approaches and retreats (a grasp's only way)
    held_a = [i for i in range(1, len(traj.waypoints))
              if small.layered.layers[first.layers[sits[i]]].layer.object == "a"
              and i not in ends and i - 1 not in ends]
    i = held_a[0]
    centre = (np.asarray(traj.waypoints[i - 1].q) + np.asarray(traj.waypoints[i].q)) / 2
    with PickScene(small) as scene:
        fault = scene.fault

        def blocked(q, present, grip):  # noqa: ANN001, ANN202
            if grip is not None and grip[0] == "a" and np.linalg.norm(q - centre) < 0.05:
                return "the test's forbidden place"
            return fault(q, present, grip)

        scene.fault = blocked  # type: ignore[method-assign]
        with pytest.raises(ValidationError, match="forbidden place"):
            validate(small, first, scene=scene)
        second = decode(small, result, scene=scene)
        assert second.trajectory.waypoints != traj.waypoints
        validate(small, second, scene=scene)
        qs = [np.asarray(w.q) for w in second.trajectory.waypoints]
        situation = second.trajectory.situations()
        held = [k for k in range(1, len(qs))
                if small.layered.layers[second.layers[situation[k]]].layer.object == "a"]
        assert held and all(np.linalg.norm(q - centre) >= 0.05 for k in held
                            for q in interpolate(qs[k - 1], qs[k], 0.01))


LABELS = ROOT / "tests" / "pick" / "kitchen_labels.toml"


def test_labels_beside_movable_objects(cache_dir: Path) -> None:
    """A [[label]] atom of a pick world (hand_in(back)) is a shared fluent like the
    non-pick worlds' ones: its label transitions are facts of every layer, the plan reaches
    and withdraws the hand, the decoder crosses the transitions, and the replay checks the
    labels in every state."""
    from motion.pickplace.pick import decode, load_pick_problem, pick_facts, plan, validate
    from motion.world.robot import Kinematics

    problem = load_pick_problem(ROOT / "tests" / "pick" / "wave.sc", LABELS, progress=False)
    facts = pick_facts(problem)
    assert "labeled(hand_in(back))." in facts
    back = frozenset({"hand_in(back)"})
    switches = [m for m in problem.abstraction.moves if back in (m.on, m.off)]
    # reached and left with the hand empty and holding each block (every layer's transitions)
    holding = {next((a for a in problem.abstraction.class_by_id(m.source).label
                     if a.startswith("holding(")), None) for m in switches}
    assert holding == {None, "holding(a)", "holding(b)"}
    result = plan(problem, max_horizon=8)
    assert result.plan is not None and len(result.plan) == 5
    assert {"reach(back)", "wave(back)", "withdraw(back)"} <= set(result.plan)
    decoded = decode(problem, result)
    report = validate(problem, decoded)
    assert report.grasps == 2
    traj = decoded.trajectory
    kin = Kinematics(problem.world.robot)
    behind = [bool(kin.hand_points(np.asarray([w.q]))[0][0] < -0.2) for w in traj.waypoints]
    sits = traj.situations()
    for i, (w, b) in enumerate(zip(traj.waypoints, behind, strict=True)):
        assert b == ("hand_in(back)" in result.valuations[sits[i]]), (i, w.step)
    steps = {k for k, _i, _j in traj.transitions}
    assert {result.plan.index("reach(back)") + 1, result.plan.index("withdraw(back)") + 1} <= steps

    # a trajectory whose hand does not get behind the robot fails the replay's label check
    k = result.plan.index("reach(back)") + 1
    _k, i, j = next(t for t in traj.transitions if t[0] == k)
    waypoints = list(traj.waypoints)
    stay = waypoints[i].q
    for m in range(j, len(waypoints)):
        if sits[m] == k:
            waypoints[m] = dataclasses.replace(waypoints[m], q=stay)
    bad = dataclasses.replace(decoded, trajectory=dataclasses.replace(
        traj, waypoints=tuple(waypoints)))
    with pytest.raises(ValidationError, match="labels"):
        validate(problem, bad)


def test_labels_must_fit_the_start(cache_dir: Path, tmp_path: Path) -> None:
    """s0 putting the hand behind the robot, where the world's start configuration is not:
    a located error before solving."""
    from motion.pickplace.pick import load_pick_problem

    theory = tmp_path / "wave.sc"
    text = (ROOT / "tests" / "pick" / "wave.sc").read_text()
    text = text.replace('include "../../examples', f'include "{ROOT}/examples')
    theory.write_text(text + "initially hand_in(back).\n")
    with pytest.raises(WorldError, match="start configuration the world labels"):
        load_pick_problem(theory, LABELS, progress=False)


@pytest.mark.parametrize(("where", "label", "fault"), [
    ("hand", True, None),
    ("hand", False, "the hand touches the object 'knob', which no hand_near label names"),
    ("link4", True, "touches the object 'knob', which no hand_near label names"),
])
def test_scene_lets_the_hand_touch_labelled_objects(tmp_path: Path, where: str, label: bool,
                                                    fault: str | None) -> None:
    """The scene's test (decoding and the replay) is the validator's: only the hand may
    touch an object ([[object]], a button), and only one a hand_near label names."""
    from types import SimpleNamespace

    from motion.pickplace.scene import PickScene
    from motion.pickplace.world import load_pick_world
    from motion.world.robot import Kinematics

    plain = load_pick_world(KITCHEN / "world.toml").world
    kin = Kinematics(plain.robot)
    start = np.asarray(plain.robot.start)
    frames = kin.link_transforms(start[None])[0]
    index = kin.hand_index if where == "hand" else kin.model.links.index("panda_link4")
    # in the hand: 5 cm out from its flange (the gripper's body), clear of the wrist
    x, y, z = (frames[index + 1] @ np.array([0.0, 0.0, 0.05 if where == "hand" else 0.0, 1.0]))[:3]
    body = (f'[[object]]\nname = "knob"\npos = [{x}, {y}, {z}]\nsize = [0.02, 0.02, 0.02]\n'
            'normal = [-1.0, 0.0, 0.0]\n')
    if label:
        body += '[[label]]\natom = "touching(knob)"\nkind = "hand_near"\nobject = "knob"\n'
    world = load_pick_world(_world(tmp_path, body)).world
    problem = SimpleNamespace(world=world, pick=SimpleNamespace(movables=()))
    with PickScene(problem) as scene:  # type: ignore[arg-type]
        found = scene.fault(start, frozenset(), None)
    if where == "hand":
        assert found == fault
    else:  # an arm link (link 4, or link 3 beside it) may not touch it even so
        assert found is not None and fault is not None and found.endswith(fault)
        assert found.startswith(("panda_link3", "panda_link4"))


def test_replay_broad_phase_finds_what_every_pair_finds(small) -> None:  # noqa: ANN001
    """The replay asks pybullet only about bodies whose bounding boxes overlap a link's; on
    random configurations (some in contact) it finds what asking about every pair finds."""
    from motion.pickplace.scene import PickScene

    replay = PickScene(small)
    try:
        rng = np.random.default_rng(7)
        robot = small.world.robot
        lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
        met = 0
        for q in lower + (upper - lower) * rng.random((120, len(lower))):
            replay.base.set(q)
            every = sorted((link, kind, name) for link, kind, name, _c in replay.base.meets())
            assert sorted(replay.meets()) == every
            met += bool(every)
        assert met >= 5  # the comparison saw contacts
    finally:
        replay.close()


@pytest.mark.slow
def test_objects_move_only_in_the_hand(cache_dir: Path) -> None:
    """teleport moves a block in the theory; no transition realizes it (encodings/pick.lp)."""
    from motion.pickplace.pick import load_pick_problem, plan

    problem = load_pick_problem(ROOT / "tests" / "pick" / "teleport.sc", SMALL, progress=False)
    result = plan(problem, max_horizon=4)
    assert result.plan == ("pick(a,a0)", "place(a,table_2)")
    # within one step only the theory has a plan: the diagnosis names the step motion refuses
    short = plan(problem, max_horizon=1)
    assert short.plan is None and short.diagnostics.logic_plan == ("teleport(a,a0,table_2)",)
    assert short.diagnostics.blocked_step == 1


@pytest.mark.slow
def test_cli_plan_json(small, tmp_path: Path) -> None:  # noqa: ANN001
    out = tmp_path / "traj.json"
    run = subprocess.run(
        [sys.executable, "-m", "sitcalc.tools.cli", "plan", str(KITCHEN / "kitchen.sc"), str(SMALL),
         "--json", "--out", str(out)],
        capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    assert data["status"] == "PLAN_FOUND" and len(data["plan"]) == 8
    assert data["validation"]["validated"] and data["validation"]["grasps"] == 6
    traj = json.loads(out.read_text())
    assert traj["plan"] == data["plan"] and len(traj["transitions"]) == 6


@pytest.mark.parametrize("option, why", [
    ("--factored", "several layers (one per held object and grasp)"),
    ("--gui", "cannot carry a held object in the hand"),
])
def test_plan_refuses_factored_and_gui_on_pick_worlds(option: str, why: str) -> None:
    """Refused before anything is built, with the reason, exit 2, no traceback."""
    run = subprocess.run(
        [sys.executable, "-m", "sitcalc.tools.cli", "plan", str(KITCHEN / "kitchen.sc"), str(SMALL),
         option], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert run.returncode == 2
    assert f"{option}: not available for worlds with movable objects" in run.stderr
    assert why in run.stderr and "Traceback" not in run.stderr
    assert run.stdout == ""


def test_given_grasps_and_other_shapes(tmp_path: Path) -> None:
    from motion.pickplace.world import load_pick_world

    path = _world(tmp_path, '''
[[movable]]
name = "can"
shape = "cylinder"
radius = 0.025
length = 0.1
at = "table_1"
grasps = ["top"]

[[movable]]
name = "cube"
shape = "mesh"
mesh = "cube.obj"
scale = 0.04
at = "table_2"
grasps = [{ name = "pinch", pos = [0.0, 0.0, 0.1], rpy = [3.141592653589793, 0.0, 0.0] }]
''')
    pick = load_pick_world(path)
    can, cube = pick.movable("can"), pick.movable("cube")
    assert [g.name for g in can.grasps] == ["top_x", "top_y"]
    assert can.below == pytest.approx(0.05) and can.radius == pytest.approx(0.025)
    assert [g.name for g in cube.grasps] == ["pinch"]
    assert cube.grasps[0].xyz == (0.0, 0.0, 0.1) and cube.grasps[0].approach == (0.0, 0.0, 1.0)
    assert cube.below == pytest.approx(0.02)  # pybullet_data's cube.obj spans -1 .. 1
    z = pick.object_matrix(cube, pick.pose("table_2"))[2, 3]
    assert z == pytest.approx(pick.surface("table").top + 0.02 + pick.gripper.clearance)


def test_objects_given_as_urdf_files(tmp_path: Path) -> None:
    """A movable given by a URDF file (pybullet_data's small objects): its one collision
    element is its shape, upright, with generated grasps as for a primitive."""
    from motion.pickplace.world import load_pick_world

    path = _world(tmp_path, '''
[[movable]]
name = "cube"
urdf = "cube_small.urdf"
at = "table_1"

[[movable]]
name = "brick"
urdf = "lego/lego.urdf"
at = "table_2"

[[movable]]
name = "ball"
urdf = "sphere_small.urdf"
at = "table_3"
grasps = [{ name = "pinch", pos = [0.0, 0.0, 0.105], rpy = [3.141592653589793, 0.0, 0.0] }]
''')
    pick = load_pick_world(path)
    cube, brick, ball = (pick.movable(n) for n in ("cube", "brick", "ball"))
    assert cube.shape.kind == "box" and cube.shape.size == pytest.approx((0.05, 0.05, 0.05))
    assert "top_x" in [g.name for g in cube.grasps] and cube.below == pytest.approx(0.025)
    # lego.urdf turns its 0.032 x 0.023 x 0.032 box a quarter turn about x: it lies flat
    assert brick.shape.size == pytest.approx((0.032, 0.032, 0.023), abs=1e-6)
    assert ball.shape.kind == "sphere" and ball.shape.radius == pytest.approx(0.03)


@pytest.mark.parametrize(("body", "message"), [
    ('urdf = "kuka_iiwa/model.urdf"\n', "collision elements; a movable's URDF has one link"),
    ('urdf = "cube_small.urdf"\nshape = "box"\nsize = [0.04, 0.04, 0.04]\n',
     "give 'shape' or 'urdf', not both"),
    ('urdf = "no_such_object.urdf"\n', "URDF file 'no_such_object.urdf' not found"),
])
def test_urdf_object_errors_are_located(tmp_path: Path, body: str, message: str) -> None:
    from motion.pickplace.world import load_pick_world

    path = _world(tmp_path, f'[[movable]]\nname = "c"\nat = "table_1"\n{body}')
    with pytest.raises(WorldError) as info:
        load_pick_world(path)
    assert message in str(info.value)
    pos = info.value.pos
    assert pos is not None and Path(pos.file) == path and pos.line == 5  # the urdf key


def test_urdf_object_picked_and_placed(cache_dir: Path) -> None:
    """pybullet_data's cube_small.urdf as a third object: picked from the table, put in the
    sink, the replay carrying it in the hand."""
    from motion.pickplace.pick import decode, load_pick_problem, plan, validate

    problem = load_pick_problem(ROOT / "tests" / "pick" / "urdf.sc",
                                ROOT / "tests" / "pick" / "kitchen_urdf.toml", progress=False)
    result = plan(problem, max_horizon=4)
    assert result.plan == ("pick(c,table_2)", "place(c,sink_1)")
    decoded = decode(problem, result)
    assert [h.object for h in decoded.trajectory.held if h is not None][:1] == ["c"]
    assert validate(problem, decoded).grasps == 2


# --------------------------------------------------------------------------- grasps by IK
# (after the end-to-end tests: the spheres of the held robots are fitted by then)


def test_grasp_configurations_hold_the_object_at_its_pose() -> None:
    from motion.checkers import make_checker
    from motion.pickplace.layers import grasp_configurations, make_layers
    from motion.pickplace.world import load_pick_world
    from motion.validation.validate import PybulletReplay

    pick = load_pick_world(KITCHEN / "world.toml")
    layers = make_layers(pick)
    assert [lay.label for lay in layers] == [None, "holding(a)", "holding(b)"]
    checkers = [make_checker(lay.world) for lay in layers]
    try:
        grasps, rejected = grasp_configurations(pick, layers, checkers, 0.05)
        assert len(grasps) == 12 and sum(rejected.values()) == 0
        g = next(g for g in grasps if g.object == "a" and g.pose == "sink_1")
        replay = PybulletReplay(layers[g.layer].world)
        try:
            replay.set(np.asarray(g.q))
            p = replay.p
            link = replay.link_names.index(layers[g.layer].held_link)
            state = p.getLinkState(replay.checker.body, link, computeForwardKinematics=True,
                                   physicsClientId=replay.checker.client)
            want = pick.object_matrix(pick.movable("a"), pick.pose("sink_1"))
            assert np.linalg.norm(np.asarray(state[4]) - want[:3, 3]) < 1e-3
            # the open fingers do not touch the block in the free layer
            assert not checkers[0].contact(np.asarray(g.q)).movable & {"a_at_sink_1"}
            assert np.max(np.abs(np.asarray(g.pre) - np.asarray(g.q))) <= 1.0
        finally:
            replay.close()
    finally:
        for c in checkers:
            c.close()


@pytest.mark.slow
def test_held_layer_checks_agree(cache_dir: Path) -> None:
    """The held object alone (against the scene and the arm) gives the layer the whole robot
    with the object gives."""
    from motion.pickplace.layers import build_layers
    from motion.pickplace.world import load_pick_world
    from motion.roadmaps.roadmap import Settings

    pick = load_pick_world(SMALL)
    settings = Settings.from_world(pick.world, vertices=40)
    full = build_layers(pick, settings, held_check="full", progress=False)
    attached = build_layers(pick, settings, held_check="attached", progress=False)
    for a, b in zip(full.layers, attached.layers, strict=True):
        assert a.roadmap.movable_names == b.roadmap.movable_names
        assert np.array_equal(a.base, b.base)
        assert np.array_equal(a.roadmap.edges, b.roadmap.edges)
        assert np.array_equal(a.roadmap.edge_movable, b.roadmap.edge_movable)
        assert np.array_equal(a.roadmap.vertex_movable, b.roadmap.vertex_movable)
    # the held layers do see the held object: it meets the other block's poses somewhere
    assert any(int(np.count_nonzero(lr.roadmap.edge_movable)) for lr in attached.layers[1:])


def test_trajectory_records_the_grasp_and_the_view_shows_the_objects(small) -> None:  # noqa: ANN001
    """The trajectory file says what the hand holds at every waypoint (and by which grasp);
    `cpmp view`'s model puts each object in the hand or at its pose from that alone."""
    from motion.decoding.trajectory import Trajectory, dumps
    from motion.pickplace.pick import decode, plan
    from motion.view.model import ViewModel

    decoded = decode(small, plan(small, max_horizon=10))
    traj = decoded.trajectory
    assert len(traj.held) == len(traj.waypoints)
    for _step, i, j in traj.transitions:  # every transition grasps or releases
        assert (traj.held[i] is None) != (traj.held[j] is None)
    holders = [h.object if h else None for h in traj.held]
    collapsed = [x for k, x in enumerate(holders) if k == 0 or x != holders[k - 1]]
    assert collapsed == [None, "b", None, "a", None, "a", None]
    again = Trajectory.from_json(json.loads(dumps(traj.to_json())))
    assert again.held == traj.held and again == traj

    pick = small.pick
    model = ViewModel(again, small.world, small.theory, pick)
    seen_moving = False
    for index, frame in enumerate(model.frames):
        poses = model.object_poses(index)
        assert set(poses) == {"a", "b"}, index  # every object somewhere in every frame
        if frame.waypoint is None:
            continue
        held = again.held[frame.waypoint]
        for name, mat in poses.items():
            movable = pick.movable(name)
            resting = [p for p in pick.poses_of(movable)
                       if np.allclose(mat[:3, 3], pick.object_matrix(movable, p)[:3, 3],
                                      atol=1e-3)]
            if held is None or held.object != name:
                assert resting, (index, name)  # not in the hand: at one of its poses
            else:
                seen_moving |= not resting
    assert seen_moving  # a held block travels between its poses
    # at every grasp and release the held block is exactly at the pose the action names
    for step, i, j in again.transitions:
        action = again.plan[step - 1]
        name, pose = action[action.index("(") + 1:-1].split(",")
        at = pick.object_matrix(pick.movable(name), pick.pose(pose))
        for w in (i, j):
            frame = next(k for k, f in enumerate(model.frames) if f.waypoint == w)
            assert np.allclose(model.object_poses(frame)[name][:3, 3], at[:3, 3], atol=1e-3)

    # a pick trajectory that does not record its grasps is refused, with the waypoint
    bare = dataclasses.replace(again, held=())
    with pytest.raises(CpmpError, match="does not record the grasp"):
        ViewModel(bare, small.world, small.theory, pick)



def test_the_viewer_puts_the_blocks_where_the_model_says(small) -> None:  # noqa: ANN001
    import socket

    from motion.pickplace.pick import decode, plan
    from motion.view.model import ViewModel
    from motion.view.viewer import Viewer

    traj = decode(small, plan(small, max_horizon=10)).trajectory
    model = ViewModel(traj, small.world, small.theory, small.pick)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    viewer = Viewer(model, port=port)
    try:
        assert set(viewer.movables) == {"a", "b"}
        for index in (0, len(model.frames) // 3, len(model.frames) // 2, len(model.frames) - 1):
            viewer.show(index)
            for name, mat in model.object_poses(index).items():
                handle = viewer.movables[name]
                assert handle.visible
                assert np.allclose(np.asarray(handle.position), mat[:3, 3], atol=1e-6)
    finally:
        viewer.stop()


def test_cpmp_roadmap_builds_the_layers_of_a_pick_world(small, tmp_path: Path) -> None:  # noqa: ANN001
    """`cpmp roadmap` on a world with movable objects: the layers `cpmp plan` uses (from the
    cache the fixture filled), and with --facts exactly the facts the plan hands clingo."""
    from motion.pickplace.pick import pick_facts

    facts = tmp_path / "layers.lp"
    run = subprocess.run(
        [sys.executable, "-m", "sitcalc.tools.cli", "roadmap", str(SMALL), "--json",
         "--theory", str(KITCHEN / "kitchen.sc"), "--facts", str(facts)],
        capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert run.returncode == 0, run.stderr
    report = json.loads(run.stdout)
    assert report["cache"] == "hit"
    assert [layer["object"] for layer in report["layers"]] == [
        lr.layer.object for lr in small.layered.layers]
    assert report["grasp_configurations"] == len(small.layered.grasps) > 0
    assert facts.read_text(encoding="utf-8") == pick_facts(small)

    refused = subprocess.run(
        [sys.executable, "-m", "sitcalc.tools.cli", "roadmap", str(SMALL), "--efspace", "0.1"],
        capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert refused.returncode == 2
    assert "--efspace: not available for worlds with movable objects" in refused.stderr
    assert "Traceback" not in refused.stderr
