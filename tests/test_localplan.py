"""LocalMotionPlan (motion/decoding/localplan.py) and the trajectory format
(motion/decoding/trajectory.py).

The decoded trajectories are checked here with the fast collision checker at a fine
resolution, independently of how the decoder searched: every segment between consecutive
waypoints is free in the state it belongs to and keeps that state's label, except the
transition arcs, where the label changes exactly once. (motion/validation/validate.py replays them
in pybullet as well; see tests/test_cpmp.py.)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sitcalc.errors import CpmpError
from sitcalc.solving.result import Status

ROOT = Path(__file__).resolve().parent.parent
PHONE = ROOT / "examples" / "phone"
GLASS = ROOT / "examples" / "glasshouse"
FINE = 0.005


pytestmark = pytest.mark.usefixtures("cache_dir")  # tests/conftest.py


def _solved(theory: Path, world: Path, vertices: int) -> tuple[Any, Any]:
    from motion.planning.cpmp import load_problem, plan

    problem = load_problem(theory, world, vertices=vertices)
    result = plan(problem)
    assert result.status is Status.PLAN_FOUND
    return problem, result


@pytest.fixture(scope="module")
def phone(cache_dir: Path) -> tuple[Any, Any]:
    return _solved(PHONE / "phone_motion.sc", PHONE / "world.toml", 3000)


@pytest.fixture(scope="module")
def glass(cache_dir: Path) -> tuple[Any, Any]:
    return _solved(GLASS / "glasshouse.sc", GLASS / "world.toml", 5000)


def _check_trajectory(problem: Any, result: Any, traj: Any) -> None:
    from motion.checkers import make_checker
    from motion.checkers.collision import interpolate

    checker = make_checker(problem.world, "fast")
    bit = {a: 1 << j for j, a in enumerate(checker.label_atoms)}
    mbit = {o: 1 << j for j, o in enumerate(checker.movable_names)}

    def mask(names: frozenset[str], bits: dict[str, int]) -> int:
        return sum(bits[n] for n in names)

    arcs = {(i, j): step for step, i, j in traj.transitions}
    assert np.allclose(traj.waypoints[0].q, problem.roadmap.vertices[0])
    assert traj.waypoints[0].step == 0 and traj.waypoints[0].action is None
    for i in range(len(traj.waypoints) - 1):
        a, b = traj.waypoints[i], traj.waypoints[i + 1]
        k = b.step
        assert k >= a.step and b.action == result.plan[k - 1]
        arrays = checker.contact_arrays(interpolate(a.q, b.q, FINE))
        labels = np.asarray(arrays.labels).tolist()
        assert not arrays.static.any(), (i, k)
        before = mask(result.valuations[k - 1], bit)
        if (i, i + 1) in arcs:
            assert arcs[(i, i + 1)] == k
            present = result.present[k - 1] | result.present[k]
            assert not (np.asarray(arrays.movable) & mask(present, mbit)).any()
            after = mask(result.valuations[k], bit)
            assert labels[0] == before and labels[-1] == after
            assert sum(x != y for x, y in zip(labels, labels[1:], strict=False)) == 1
        else:
            assert not (np.asarray(arrays.movable) & mask(result.present[k - 1], mbit)).any()
            assert all(x == before for x in labels), (i, k)
    # one arc per step that changes shared atoms, none for the others
    moved = [s.step for s in result.steps if s.transition is not None]
    assert [t[0] for t in traj.transitions] == moved
    stills = {s.step for s in result.steps if s.transition is None}
    assert not any(w.step in stills for w in traj.waypoints)
    checker.close()


def test_phone_trajectory_is_valid_and_labels_change_at_transitions(phone: Any) -> None:
    from motion.decoding.localplan import local_plan

    problem, result = phone
    traj, stats = local_plan(problem, result)
    _check_trajectory(problem, result, traj)
    assert len(traj.transitions) == 17
    assert traj.joint_names == ("joint_1", "joint_2", "joint_3", "joint_4", "joint_5")
    assert len(traj.labels) == len(traj.waypoints)
    assert stats.path_length <= stats.raw_length + 1e-9


def test_glasshouse_trajectory_keeps_still_for_actions_without_shared_effects(glass: Any
                                                                              ) -> None:
    from motion.decoding.localplan import local_plan

    problem, result = glass
    traj, _ = local_plan(problem, result)
    _check_trajectory(problem, result, traj)
    steps = {w.step for w in traj.waypoints}
    assert steps <= {0, 1, 4, 6}  # go(small), go(main), go(bean)
    assert [t[0] for t in traj.transitions] == [1, 4, 6]


def test_smoothing_shortens_without_leaving_validity(phone: Any) -> None:
    from motion.decoding.localplan import local_plan

    problem, result = phone
    raw, raw_stats = local_plan(problem, result, smooth=False)
    smooth, smooth_stats = local_plan(problem, result)
    _check_trajectory(problem, result, raw)
    assert len(smooth.waypoints) <= len(raw.waypoints)
    assert smooth_stats.path_length <= raw_stats.path_length + 1e-9
    # unsmoothed waypoints are roadmap vertices
    vertices = problem.roadmap.vertices
    for w in raw.waypoints:
        assert np.min(np.abs(vertices - np.asarray(w.q)).max(axis=1)) < 1e-12


def test_trajectory_round_trip_and_bad_files(phone: Any, tmp_path: Path) -> None:
    from motion.decoding.localplan import local_plan
    from motion.decoding.trajectory import read_trajectory, write_trajectory

    problem, result = phone
    traj, _ = local_plan(problem, result)
    path = tmp_path / "t.json"
    write_trajectory(path, traj)
    assert read_trajectory(path) == traj
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(CpmpError, match="invalid JSON"):
        read_trajectory(tmp_path / "bad.json")
    (tmp_path / "wrong.json").write_text('{"waypoints": 3}')
    with pytest.raises(CpmpError, match="not a valid trajectory"):
        read_trajectory(tmp_path / "wrong.json")


def test_no_plan_cannot_be_decoded(phone: Any) -> None:
    from dataclasses import replace

    from motion.decoding.localplan import local_plan

    problem, result = phone
    with pytest.raises(CpmpError, match="no plan"):
        local_plan(problem, replace(result, plan=None))
