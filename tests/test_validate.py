"""Validation by replay (motion/validation/validate.py): correct trajectories pass, every kind of
wrong one is rejected with the step, the action and the waypoint.

The world: a 3-joint arm (yaw, two pitches; links 0.3, 0.4, 0.3 m) at the origin. With yaw 0
and pitch 1.2 the hand is 1 cm in front of button b1 (east): `touching(b1)`. Yaw -pi/2 does the
same for b3 (south), but the door d1 stands in between while it is closed. Yaw pi runs into
the static pillar (west); yaw pi/2 puts link_2 through the unlabeled object b2 (north).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import sitcalc
from motion.decoding.trajectory import Trajectory, Waypoint
from motion.errors import ValidationError
from motion.validation.validate import PybulletReplay, ValidationReport, validate
from motion.world import World, load_world

WORLD = """
name = "validate_test"

[robot]
joints = 3
link_lengths = [0.3, 0.4, 0.3]
link_radius = 0.03
hand_radius = 0.03

[roadmap]
vertices = 300
seed = 1

[[obstacle]]
name = "pillar"
shape = "box"
size = [0.1, 0.3, 0.3]
pos = [-0.6, 0.0, 0.5]

[[obstacle]]
name = "d1"
shape = "box"
size = [0.3, 0.1, 0.3]
pos = [0.0, -0.5, 0.5]
present_while = "~door_open(d1)"

[[object]]
name = "b1"
pos = [0.702, 0.0, 0.554]
size = [0.02, 0.08, 0.08]
normal = [-1.0, 0.0, 0.0]

[[object]]
name = "b3"
pos = [0.0, -0.702, 0.554]
size = [0.08, 0.02, 0.08]
normal = [0.0, 1.0, 0.0]

[[object]]
name = "b2"
pos = [0.0, 0.186, 0.372]
size = [0.04, 0.04, 0.04]
normal = [0.0, -1.0, 0.0]

[[label]]
atom = "touching(b1)"
object = "b1"

[[label]]
atom = "touching(b3)"
object = "b3"
"""

THEORY = """
sort button = {b1, b3}.
sort door = {d1}.
shared touching(button).
fluent door_open(door).
action press(button).
action release(button).
action open(door).
poss(press(B), S) <-> ~exists C: button. touching(C, S).
poss(release(B), S) <-> touching(B, S).
press(B) causes touching(B).
release(B) causes ~touching(B).
open(D) causes door_open(D).
"""

START = (0.0, 0.0, 0.0)
AT_B1 = (0.0, 1.2, 0.0)
AT_B3 = (-math.pi / 2, 1.2, 0.0)
WEST = (math.pi, 1.2, 0.0)  # into the pillar
NORTH = (math.pi / 2, 1.2, 0.0)  # link_2 through b2
HALFWAY = (0.0, 0.6, 0.0)


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> World:
    path = tmp_path_factory.mktemp("validate") / "world.toml"
    path.write_text(WORLD, encoding="utf-8")
    return load_world(path)


@pytest.fixture(scope="module")
def theory() -> sitcalc.Theory:
    return sitcalc.loads(THEORY, "validate_test.sc")


def trajectory(
    plan: list[str],
    points: list[tuple[tuple[float, ...], int]],
    transitions: list[tuple[int, int, int]],
) -> Trajectory:
    waypoints = tuple(
        Waypoint(q, step, plan[step - 1] if 1 <= step <= len(plan) else None) for q, step in points
    )
    return Trajectory(
        joint_names=("joint_1", "joint_2", "joint_3"),
        waypoints=waypoints,
        plan=tuple(plan),
        theory="validate_test.sc",
        world="world.toml",
        transitions=tuple(transitions),
    )


def rejected(traj: Trajectory, theory: sitcalc.Theory, world: World) -> str:
    with pytest.raises(ValidationError) as info:
        validate(traj, theory, world)
    return str(info.value)


def test_accepts_a_straight_move_into_contact(theory: sitcalc.Theory, world: World) -> None:
    traj = trajectory(["press(b1)"], [(START, 0), (AT_B1, 1)], [(1, 0, 1)])
    report = validate(traj, theory, world)
    assert isinstance(report, ValidationReport)
    assert report.label_changes == 1
    assert report.transitions == ((1, 0, 1),)
    assert report.segments == 1
    # 1.2 rad at 0.01 rad per state: 120 interpolated states plus the start
    assert report.states == 121
    assert report.seconds > 0


def test_accepts_press_and_release(theory: sitcalc.Theory, world: World) -> None:
    traj = trajectory(
        ["press(b1)", "release(b1)"],
        [(START, 0), (HALFWAY, 1), (AT_B1, 1), (HALFWAY, 2)],
        [(1, 1, 2), (2, 2, 3)],
    )
    report = validate(traj, theory, world)
    assert report.label_changes == 2
    assert report.steps == 2


def test_rejects_a_segment_through_a_static_obstacle(theory: sitcalc.Theory, world: World) -> None:
    traj = trajectory(["press(b1)"], [(START, 0), (WEST, 1), (AT_B1, 1)], [(1, 1, 2)])
    message = rejected(traj, theory, world)
    assert "plan step 1 (press(b1))" in message
    assert "waypoint 1" in message
    assert "'pillar'" in message
    assert "collision" in message


def test_rejects_a_door_while_closed_but_not_once_opened(
    theory: sitcalc.Theory, world: World
) -> None:
    closed = trajectory(["press(b3)"], [(START, 0), (AT_B3, 1)], [(1, 0, 1)])
    message = rejected(closed, theory, world)
    assert "plan step 1 (press(b3))" in message
    assert "'d1'" in message and "~door_open(d1)" in message
    assert "waypoint 1" in message
    opened = trajectory(["open(d1)", "press(b3)"], [(START, 0), (AT_B3, 2)], [(2, 0, 1)])
    report = validate(opened, theory, world)
    assert report.label_changes == 1


def test_rejects_a_label_change_the_plan_does_not_have(
    theory: sitcalc.Theory, world: World
) -> None:
    # open(d1) changes no shared fluent, yet the hand reaches b1 during it
    traj = trajectory(["open(d1)"], [(START, 0), (AT_B1, 1)], [])
    message = rejected(traj, theory, world)
    assert "plan step 1 (open(d1))" in message
    assert "label change where the plan has none" in message
    assert "touching(b1) true but expected false" in message
    # moving after the plan into a button is a label change without an action, too
    after = trajectory(["open(d1)"], [(START, 0), (AT_B1, 2)], [])
    assert "label change where the plan has none" in rejected(after, theory, world)


def test_rejects_a_missing_label_change(theory: sitcalc.Theory, world: World) -> None:
    traj = trajectory(["press(b1)"], [(START, 0), (HALFWAY, 1)], [])
    message = rejected(traj, theory, world)
    assert "plan step 1 (press(b1))" in message
    assert "missing label change" in message
    assert "touching(b1)" in message and "waypoint 1" in message
    nothing = trajectory(["press(b1)"], [(START, 0)], [])
    assert "the step has no waypoints" in rejected(nothing, theory, world)


def test_rejects_the_wrong_label(theory: sitcalc.Theory, world: World) -> None:
    # the plan presses b1 but the hand goes to b3 (through the open door)
    traj = trajectory(["open(d1)", "press(b1)"], [(START, 0), (AT_B3, 2)], [(2, 0, 1)])
    message = rejected(traj, theory, world)
    assert "plan step 2 (press(b1))" in message
    assert "label mismatch" in message
    assert "touching(b3) true but expected false" in message


def test_rejects_a_link_other_than_the_hand_touching_an_object(
    theory: sitcalc.Theory, world: World
) -> None:
    traj = trajectory(["press(b1)"], [(START, 0), (NORTH, 1), (AT_B1, 1)], [(1, 1, 2)])
    message = rejected(traj, theory, world)
    assert "plan step 1 (press(b1)), waypoint 1" in message
    assert "link_2 (not the hand) touches the object 'b2'" in message


def test_rejects_a_wrong_transition_table(theory: sitcalc.Theory, world: World) -> None:
    traj = trajectory(["press(b1)"], [(START, 0), (HALFWAY, 1), (AT_B1, 1)], [(1, 0, 1)])
    message = rejected(traj, theory, world)
    assert "transitions" in message and "(1, 1, 2)" in message


def test_rejects_structure_errors(theory: sitcalc.Theory, world: World) -> None:
    not_start = trajectory(["press(b1)"], [(HALFWAY, 0), (AT_B1, 1)], [(1, 0, 1)])
    assert "start configuration" in rejected(not_start, theory, world)
    bad_plan = trajectory(["release(b1)"], [(START, 0)], [])
    message = rejected(bad_plan, theory, world)
    assert "plan step 1 (release(b1))" in message and "not executable" in message
    wrong_tag = Trajectory(
        ("joint_1", "joint_2", "joint_3"),
        (Waypoint(START, 0, None), Waypoint(AT_B1, 1, "press(b3)")),
        ("press(b1)",),
        "",
        "",
        ((1, 0, 1),),
    )
    assert "tagged with action 'press(b3)'" in rejected(wrong_tag, theory, world)


def test_the_fast_backend_screens_and_still_names_the_obstacle(
    theory: sitcalc.Theory, world: World
) -> None:
    good = trajectory(["press(b1)"], [(START, 0), (AT_B1, 1)], [(1, 0, 1)])
    assert validate(good, theory, world, backend="fast").label_changes == 1
    bad = trajectory(["press(b1)"], [(START, 0), (WEST, 1), (AT_B1, 1)], [(1, 1, 2)])
    with pytest.raises(ValidationError, match="'pillar'"):
        validate(bad, theory, world, backend="fast")


def test_trajectory_files_round_trip_through_validation(
    theory: sitcalc.Theory, world: World, tmp_path: Path
) -> None:
    from motion.decoding.trajectory import read_trajectory, write_trajectory

    traj = trajectory(["press(b1)"], [(START, 0), (AT_B1, 1)], [(1, 0, 1)])
    write_trajectory(tmp_path / "t.json", traj)
    assert validate(read_trajectory(tmp_path / "t.json"), theory, world).label_changes == 1


# --------------------------------------------------------------------------- timing
# (motion/decoding/timing.py, validate.check_timing)


def timed_press_and_release(world: World, rate: float = 100.0) -> Trajectory:
    from motion.decoding.timing import limits_of, time_parameterize

    traj = trajectory(
        ["press(b1)", "release(b1)"],
        [(START, 0), (HALFWAY, 1), (AT_B1, 1), (HALFWAY, 2), (START, 2)],
        [(1, 1, 2), (2, 2, 3)],
    )
    return time_parameterize(traj, limits_of(world), rate=rate)


def test_a_timed_trajectory_validates_in_time(theory: sitcalc.Theory, world: World) -> None:
    timed = timed_press_and_release(world)
    report = validate(timed, theory, world)
    assert report.duration == timed.timing.duration > 0
    assert report.samples == len(timed.timing.samples) > 10


def test_rejects_a_trajectory_faster_than_the_limits(theory: sitcalc.Theory, world: World) -> None:
    from dataclasses import replace

    timed = timed_press_and_release(world, rate=0)
    hurried = replace(
        timed,
        timing=replace(
            timed.timing,
            times=tuple(t / 2 for t in timed.timing.times),
            duration=timed.timing.duration / 2,
        ),
    )
    message = rejected(hurried, theory, world)
    assert "plan step 1 (press(b1)), waypoint 1: timing" in message
    assert "the limits need at least" in message


def test_rejects_samples_off_the_path_or_beyond_the_limits(
    theory: sitcalc.Theory, world: World
) -> None:
    from dataclasses import replace

    timed = timed_press_and_release(world)
    samples = list(timed.timing.samples)
    k = len(samples) // 3
    s = samples[k]
    off = replace(s, q=(s.q[0] + 0.2, *s.q[1:]))
    fast = replace(s, qd=(s.qd[0], 50.0, s.qd[2]))
    for wrong, words in ((off, "off the path"), (fast, "velocity")):
        bad = replace(
            timed, timing=replace(timed.timing, samples=(*samples[:k], wrong, *samples[k + 1 :]))
        )
        message = rejected(bad, theory, world)
        assert f"timing: sample {k}" in message and words in message, message
    # a waypoint that is not a sample at rest: the corner would be cut
    missing = replace(
        timed,
        timing=replace(
            timed.timing,
            samples=tuple(x for x in samples if abs(x.t - timed.timing.times[2]) > 1e-9),
        ),
    )
    assert "no sample at rest" in rejected(missing, theory, world)


def test_rejects_a_trajectory_timed_with_looser_limits_than_the_world(
    theory: sitcalc.Theory, world: World
) -> None:
    from dataclasses import replace

    from motion.decoding.timing import limits_of, time_parameterize

    loose = limits_of(world)
    loose = replace(loose, velocity=tuple(v * 3 for v in loose.velocity))
    traj = timed_press_and_release(world)
    message = rejected(time_parameterize(replace(traj, timing=None), loose), theory, world)
    assert "timed with the velocity limits" in message


def _every_pair_meets(replay: PybulletReplay) -> list[tuple[str, str, str, str | None]]:
    """What the replay's `meets` names, asking pybullet about every body and every link pair
    (no broadphase)."""
    p, cid, robot = replay.p, replay.checker.client, replay.checker.body
    found: list[tuple[str, str, str, str | None]] = []
    seen: set[tuple[int, int]] = set()
    for body, kind, name, condition in replay.bodies:
        for point in p.getClosestPoints(robot, body, 0.0, physicsClientId=cid):
            if point[8] > 0.0 or (point[3], body) in seen:
                continue
            seen.add((point[3], body))
            found.append((replay.link_name(point[3]), kind, name, condition))
    for a, b in replay.checker.pairs:
        points = p.getClosestPoints(
            robot, robot, 0.0, linkIndexA=a, linkIndexB=b, physicsClientId=cid
        )
        if any(point[8] <= 0.0 for point in points):
            found.append((replay.link_name(a), "self", replay.link_name(b), None))
    return found


@pytest.mark.parametrize("example", [None, "phone/world.toml", "panda/world.toml"])
def test_the_replay_broadphase_names_the_same_contacts_as_every_pair(
    world: World, example: str | None
) -> None:
    # random configurations, many of them in collision: the broadphase must not lose one
    if example is not None:
        world = load_world(Path(__file__).resolve().parent.parent / "examples" / example)
    rng = np.random.default_rng(7)
    lower, upper = np.asarray(world.robot.lower), np.asarray(world.robot.upper)
    replay = PybulletReplay(world)
    try:
        kinds: set[str] = set()
        for q in rng.uniform(lower, upper, size=(300, len(lower))):
            replay.set(q)
            met = replay.meets()
            assert met == _every_pair_meets(replay)
            kinds.update(kind for _link, kind, _name, _condition in met)
        assert kinds  # some configurations do meet something
    finally:
        replay.close()


def _one_by_one(timed: Trajectory, world: World) -> str | None:
    """check_timing's verdict on the samples, checking them one at a time in order."""
    from motion.decoding.timing import limits_of
    from motion.validation.timing_check import _check_sample

    limits = limits_of(world)
    times = np.asarray(timed.timing.times)
    q = np.array([w.q for w in timed.waypoints])
    vmax, amax = np.asarray(limits.velocity), np.asarray(limits.acceleration)
    previous = None
    try:
        for n, sample in enumerate(timed.timing.samples):
            _check_sample(n, sample, previous, times, q, vmax, amax)
            previous = sample
    except ValidationError as error:
        return str(error)
    return None


def test_the_timing_check_of_all_samples_at_once_finds_the_first_bad_sample(
    world: World,
) -> None:
    # random small and large disturbances of random samples: check_timing fails exactly
    # when the one-by-one check does, at the same sample, with the same words
    from dataclasses import replace

    from motion.decoding.timing import limits_of
    from motion.validation.validate import check_timing

    timed = timed_press_and_release(world)
    samples = list(timed.timing.samples)
    rng = np.random.default_rng(3)
    verdicts: set[bool] = set()
    for _ in range(200):
        changed = list(samples)
        for n in rng.choice(len(samples), size=rng.integers(1, 4), replace=False).tolist():
            s = changed[n]
            scale = float(rng.choice([1e-7, 1e-5, 1e-3, 0.1, 10.0]))
            field = str(rng.choice(["t", "q", "qd", "qdd"]))
            if field == "t":
                changed[n] = replace(s, t=s.t + scale * float(rng.normal()))
            else:
                value = np.asarray(getattr(s, field)) + scale * rng.normal(size=len(s.q))
                changed[n] = replace(s, **{field: tuple(value.tolist())})
        bad = replace(timed, timing=replace(timed.timing, samples=tuple(changed)))
        expected = _one_by_one(bad, world)
        try:
            check_timing(bad, limits_of(world))
            got = None
        except ValidationError as error:
            got = str(error)
        if expected is not None or got is None or "timing: sample" in got:
            assert got == expected
        verdicts.add(got is None)
    assert verdicts == {True, False}
