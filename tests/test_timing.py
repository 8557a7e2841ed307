"""Time parameterization (motion/decoding/timing.py) and the trajectory file's versions
(motion/decoding/trajectory.py): limits from the world, the URDF or the defaults; rest-to-rest
profiles that keep to each segment within the limits; samples for a controller; version 2
written with keyed records, version 1 still read, later versions refused."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from motion.decoding.timing import (
    DEFAULT_ACCELERATION,
    DEFAULT_VELOCITY,
    Limits,
    limits_of,
    minimum_duration,
    time_parameterize,
)
from motion.decoding.trajectory import Trajectory, Waypoint, read_trajectory, write_trajectory
from motion.errors import WorldError
from motion.world import load_world
from sitcalc.errors import CpmpError

ROOT = Path(__file__).resolve().parent.parent
PHONE_WORLD = ROOT / "examples" / "phone" / "world.toml"

ARM = """
name = "timing_test"
[robot]
joints = 3
link_lengths = [0.3, 0.4, 0.3]
link_radius = 0.03
hand_radius = 0.03
"""


def world_with(tmp_path: Path, extra: str = "", body: str = ARM) -> object:
    path = tmp_path / "world.toml"
    path.write_text(body + extra, encoding="utf-8")
    return load_world(path)


def path_trajectory(points: list[tuple[float, ...]]) -> Trajectory:
    steps = [0] + [1] * (len(points) - 1)
    return Trajectory(
        joint_names=("joint_1", "joint_2", "joint_3"),
        waypoints=tuple(
            Waypoint(q, s, "go" if s else None) for q, s in zip(points, steps, strict=True)
        ),
        plan=("go",),
        theory="t.sc",
        world="w.toml",
        transitions=((1, len(points) - 2, len(points) - 1),),
        labels=tuple(() for _ in points),
    )


def test_limits_come_from_the_world_else_the_defaults(tmp_path: Path) -> None:
    plain = limits_of(world_with(tmp_path))
    assert plain.velocity == (DEFAULT_VELOCITY,) * 3
    assert plain.acceleration == (DEFAULT_ACCELERATION,) * 3
    assert plain.jerk is None and dict(plain.source)["velocity"].startswith("default")
    given = limits_of(
        world_with(
            tmp_path, "[limits]\nvelocity = [1.0, 0.5, 2.0]\nacceleration = 4.0\njerk = 30\n"
        )
    )
    assert given.velocity == (1.0, 0.5, 2.0)
    assert given.acceleration == (4.0, 4.0, 4.0) and given.jerk == (30.0,) * 3
    assert dict(given.source) == {
        "velocity": "world [limits]",
        "acceleration": "world [limits]",
        "jerk": "world [limits]",
    }


@pytest.mark.parametrize(
    "extra, words",
    [
        ("[limits]\nvelocity = [1.0, 2.0]\n", "'velocity' must have 3 entries"),
        ("[limits]\nacceleration = -1\n", "must be positive"),
        ("[limits]\nspeed = 1\n", "unknown key 'speed'"),
    ],
)
def test_bad_limits_are_located_world_errors(tmp_path: Path, extra: str, words: str) -> None:
    with pytest.raises(WorldError) as info:
        world_with(tmp_path, extra)
    assert words in str(info.value)
    assert info.value.pos is not None and info.value.pos.line > 5


def test_urdf_velocity_limits_are_read(tmp_path: Path) -> None:
    urdf = tmp_path / "two.urdf"
    urdf.write_text("""<robot name="two">
  <link name="base"/><link name="a"><collision><geometry><sphere radius="0.05"/></geometry>
  </collision></link><link name="b"><collision><geometry><sphere radius="0.05"/></geometry>
  </collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="0.7" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1"/></joint>
</robot>""")
    body = f'name = "u"\n[robot]\nurdf = "{urdf}"\nhand = "b"\n'
    limits = limits_of(world_with(tmp_path, body=body))
    assert limits.velocity == (0.7, DEFAULT_VELOCITY)
    assert "URDF" in dict(limits.source)["velocity"]
    over = limits_of(world_with(tmp_path, "[limits]\nvelocity = 0.2\n", body=body))
    assert over.velocity == (0.2, 0.2)  # the world's table wins


def test_each_segment_is_a_rest_to_rest_move_within_the_limits() -> None:
    limits = Limits((1.0, 0.5, 2.0), (2.0, 1.0, 4.0))
    points = [(0.0, 0.0, 0.0), (1.0, 0.2, -0.4), (1.0, 0.2, -0.4), (0.2, 1.0, 0.3)]
    timed = time_parameterize(path_trajectory(points), limits, rate=200)
    timing = timed.timing
    q = np.array(points)
    times = np.array(timing.times)
    assert times[0] == 0 and timing.duration == times[-1]
    assert times[2] == times[1]  # a repeated waypoint takes no time
    for k in range(len(points) - 1):
        assert times[k + 1] - times[k] >= minimum_duration(q[k + 1] - q[k], limits) - 1e-9
    # time-optimal for the slowest joint: no slower than its own bound plus a hair
    first = minimum_duration(q[1] - q[0], limits)
    assert times[1] - times[0] == pytest.approx(first, rel=1e-6)
    v, a = np.array(limits.velocity), np.array(limits.acceleration)
    for s in timing.samples:
        assert np.all(np.abs(s.qd) <= v + 1e-6) and np.all(np.abs(s.qdd) <= a + 1e-6)
        k = min(int(np.searchsorted(times, s.t, side="right")) - 1, len(points) - 2)
        d = q[k + 1] - q[k]
        if d @ d == 0:
            continue
        u = float((np.asarray(s.q) - q[k]) @ d / (d @ d))
        assert np.allclose(q[k] + u * d, s.q, atol=1e-5), (s, k)  # on the straight segment
    at_waypoints = [s for s in timing.samples if np.any(np.isclose(s.t, times))]
    assert all(not any(s.qd) for s in at_waypoints)  # at rest at every corner


def test_a_jerk_limit_takes_longer_and_rate_0_writes_no_samples() -> None:
    points = [(0.0, 0.0, 0.0), (1.0, 0.5, 0.0)]
    fast = time_parameterize(path_trajectory(points), Limits((1.0,) * 3, (2.0,) * 3), rate=0)
    smooth = time_parameterize(
        path_trajectory(points), Limits((1.0,) * 3, (2.0,) * 3, (5.0,) * 3), rate=0
    )
    assert smooth.timing.duration > fast.timing.duration
    assert fast.timing.samples == () and fast.timing.rate == 0
    assert fast.timing.duration == pytest.approx(1.0 / 1.0 + 1.0 / 2.0)  # d/v + v/a


def test_version_2_is_keyed_and_round_trips(tmp_path: Path) -> None:
    points = [(0.0, 0.0, 0.0), (0.5, 0.1, 0.0), (0.5, 0.4, 0.2)]
    timed = time_parameterize(path_trajectory(points), Limits((1.0,) * 3, (2.0,) * 3), rate=50)
    path = tmp_path / "new" / "t.json"  # the folder is made
    write_trajectory(path, timed)
    data = json.loads(path.read_text())
    assert data["version"] == 2
    assert data["transitions"] == [{"step": 1, "from": 1, "to": 2}]
    assert set(data["waypoints"][0]) == {"q", "step", "action", "labels", "t"}
    assert data["timing"]["method"] == "ruckig" and data["timing"]["rest_at_waypoints"]
    assert set(data["samples"][0]) == {"t", "q", "qd", "qdd"}
    assert data["timing"]["limits"]["velocity"] == [1.0, 1.0, 1.0]
    back = read_trajectory(path)
    assert back == timed
    assert back.transitions == ((1, 1, 2),) and back.labels == ((), (), ())
    assert back.times == timed.timing.times
    # one record a line: the file reads (and diffs) line by line
    lines = path.read_text().splitlines()
    assert sum(1 for line in lines if line.lstrip().startswith('{"t": ')) == len(data["samples"])


def test_version_1_files_are_still_read(tmp_path: Path) -> None:
    old = {
        "format": "cpmp-trajectory",
        "version": 1,
        "theory": "t.sc",
        "world": "w.toml",
        "joint_names": ["j1"],
        "plan": ["go"],
        "waypoints": [
            {"q": [0.0], "step": 0, "action": None},
            {"q": [1.0], "step": 1, "action": "go"},
        ],
        "transitions": [[1, 0, 1]],
        "labels": [[], ["at(b)"]],
    }
    path = tmp_path / "old.json"
    path.write_text(json.dumps(old))
    traj = read_trajectory(path)
    assert traj.transitions == ((1, 0, 1),)
    assert traj.labels == ((), ("at(b)",))
    assert traj.timing is None and traj.times == ()
    assert traj.situations() == (0, 1)


def test_later_versions_and_broken_records_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "t.json"
    path.write_text(json.dumps({"format": "cpmp-trajectory", "version": 3, "waypoints": []}))
    with pytest.raises(CpmpError, match="version 3 was written by a newer cpmp"):
        read_trajectory(path)
    path.write_text(
        json.dumps(
            {
                "format": "cpmp-trajectory",
                "version": 2,
                "theory": "",
                "world": "",
                "joint_names": [],
                "plan": [],
                "waypoints": [{"q": [0], "step": 0}],
                "transitions": [{"step": 1, "to": 1}],
            }
        )
    )
    with pytest.raises(CpmpError, match="not a valid trajectory file: missing key 'from'"):
        read_trajectory(path)


def test_phone_world_defaults_give_finite_times() -> None:
    world = load_world(PHONE_WORLD)
    limits = limits_of(world)
    timed = time_parameterize(
        path_trajectory([(0.0,) * 3, (0.3, 0.2, 0.1)]),
        replace(limits, velocity=limits.velocity[:3], acceleration=limits.acceleration[:3]),
    )
    assert math.isfinite(timed.timing.duration) and timed.timing.duration > 0
