"""Which frames a plan gets (`frame_plan`), their captions, and the obstacles present in
each situation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from motion.decoding.trajectory import Trajectory
from motion.errors import MotionError
from motion.render.style import END_HOLD, FRAME_STEP, HOLD, MAX_FRAMES, START_HOLD
from motion.world import World
from sitcalc.check.theory import Theory
from sitcalc.errors import CpmpError
from sitcalc.frozen import frozen


@frozen
class FramePlan:
    """The distinct frames of an animation: frame `f` shows configuration `qs[f]`, on segment
    `segment[f]` (waypoint `segment[f]` to `segment[f] + 1`; -1 for the start) at fraction
    `t[f]`, in situation `situation[f]`, during plan step `step[f]` (0 before the first
    action, `len(plan) + 1` after the last), and lasts `hold[f]` frames of the animation."""

    qs: np.ndarray
    segment: np.ndarray
    t: np.ndarray
    situation: np.ndarray
    step: np.ndarray
    hold: np.ndarray

    def __len__(self) -> int:
        return len(self.qs)

    @property
    def frames(self) -> int:
        """Frames of the animation (held frames counted as often as they show)."""
        return int(self.hold.sum())


def waypoint_situations(traj: Trajectory) -> list[int]:
    """The situation index of each waypoint: step 0 in s0; a waypoint of step k in s(k-1) up
    to the step's transition and in s(k) after it (motion/decoding/trajectory.py)."""
    after = {step: j for step, _i, j in traj.transitions}
    n = len(traj.plan)
    out = []
    for index, w in enumerate(traj.waypoints):
        if w.step <= 0:
            out.append(0)
        elif w.step > n:
            out.append(n)
        elif w.step in after and index >= after[w.step]:
            out.append(w.step)
        else:
            out.append(w.step - 1)
    return out


def _segment_counts(lengths: np.ndarray, moving: list[int], size: float) -> list[int]:
    return [max(1, math.ceil(float(lengths[i]) / size - 1e-9)) for i in moving]


def frame_plan(
    traj: Trajectory,
    max_frames: int = MAX_FRAMES,
    *,
    frame_step: float = FRAME_STEP,
    hold: int = HOLD,
    start_hold: int = START_HOLD,
    end_hold: int = END_HOLD,
) -> FramePlan:
    """The frames of the trajectory (module docstring). At most `max_frames` distinct frames,
    except that the start, every segment that moves and every step get one each."""
    if max_frames < 1:
        raise MotionError(f"max_frames must be at least 1, not {max_frames}")
    if frame_step <= 0:
        raise MotionError(f"frame_step must be positive, not {frame_step}")
    if min(hold, start_hold, end_hold) < 1:
        raise MotionError("hold counts must be at least 1")
    if not traj.waypoints:
        raise MotionError("the trajectory has no waypoints to render")
    waypoints = traj.waypoints
    q = np.array([w.q for w in waypoints], dtype=float)
    n = len(traj.plan)
    sits = waypoint_situations(traj)
    transition_of_segment = {i: step for step, i, _j in traj.transitions}
    arrivals = {j for _step, _i, j in traj.transitions}
    with_transition = {step for step, _i, _j in traj.transitions}
    last_of_step: dict[int, int] = {}
    for index, w in enumerate(waypoints):
        last_of_step[w.step] = index

    def held_at(j: int) -> bool:
        """Whether the frame at waypoint j is held: a label change, or the end of a step
        that changes no label."""
        if j in arrivals:
            return True
        step = waypoints[j].step
        return 1 <= step <= n and step not in with_transition and last_of_step[step] == j

    lengths = np.max(np.abs(np.diff(q, axis=0)), axis=1) if len(q) > 1 else np.zeros(0)
    moving = [i for i in range(len(lengths)) if lengths[i] > 0 or held_at(i + 1)]
    moving_set = set(moving)
    still_steps = set(range(1, n + 1)) - {w.step for w in waypoints[1:]}
    if waypoints[0].step >= 1:
        still_steps.discard(waypoints[0].step)
    budget = max(max_frames - 1 - len(still_steps), len(moving))
    size = frame_step
    counts = _segment_counts(lengths, moving, size)
    while sum(counts) > budget:
        size *= 1.05
        counts = _segment_counts(lengths, moving, size)
    count_of = dict(zip(moving, counts, strict=True))

    qs: list[np.ndarray] = [q[0]]
    segment, ts, situation, steps, holds = [-1], [0.0], [sits[0]], [waypoints[0].step], [start_hold]
    done = max(waypoints[0].step, 0)

    def still(upto: int) -> None:
        """Held frames for the steps after `done` up to `upto` that do not move the robot."""
        for s in range(done + 1, min(upto, n) + 1):
            if s in still_steps:
                qs.append(qs[-1])
                segment.append(segment[-1])
                ts.append(1.0)
                situation.append(s)
                steps.append(s)
                holds.append(hold)

    for i in range(len(lengths)):
        k = waypoints[i + 1].step
        if k > done:
            still(k - 1)
            done = k
        if i not in moving_set:
            continue
        c = count_of[i]
        for m in range(1, c + 1):
            t = m / c
            qs.append(q[i] + t * (q[i + 1] - q[i]))
            segment.append(i)
            ts.append(t)
            if i in transition_of_segment and t < 1.0:
                # before the label change: the situation before the step's action
                situation.append(min(max(waypoints[i + 1].step - 1, 0), n))
            else:
                situation.append(sits[i + 1])
            steps.append(k)
            holds.append(hold if m == c and held_at(i + 1) else 1)
    still(n)
    holds[-1] = max(holds[-1], end_hold)
    return FramePlan(
        np.array(qs, dtype=float),
        np.array(segment, dtype=np.int64),
        np.array(ts, dtype=float),
        np.array(situation, dtype=np.int64),
        np.array(steps, dtype=np.int64),
        np.array(holds, dtype=np.int64),
    )


def step_caption(traj: Trajectory, step: int) -> str:
    """The caption's first line for a frame of plan step `step`."""
    n = len(traj.plan)
    if step <= 0:
        return f"start  ({n} action{'s' if n != 1 else ''} to go)"
    if step > n:
        return "after the plan"
    return f"step {step}/{n}  {traj.plan[step - 1]}"



def _load_theory(traj: Trajectory, theory: Theory | None) -> Theory | None:
    if theory is not None:
        return theory
    if traj.theory and Path(traj.theory).is_file():
        try:
            import sitcalc

            return sitcalc.load(traj.theory)
        except CpmpError:
            return None
    return None


def present_obstacles(
    traj: Trajectory, world: World, theory: Theory | None
) -> list[frozenset[str]]:
    """Per situation s0..sn, the movable-state obstacles present (all of them without a
    theory, or when the plan does not execute)."""
    everything = frozenset(world.movable_names)
    n = len(traj.plan)
    theory = _load_theory(traj, theory)
    if theory is None or not world.movable_obstacles:
        return [everything] * (n + 1)
    from motion.validation.validate import obstacle_conditions
    from sitcalc.progression.evaluate import execute, holds

    try:
        conditions = obstacle_conditions(theory, world)
        run = execute(theory, list(traj.plan))
    except CpmpError:
        return [everything] * (n + 1)
    if not run.ok:
        return [everything] * (n + 1)
    return [
        frozenset(name for name, phi in conditions.items() if holds(theory, phi, state))  # type: ignore[arg-type]
        for state in run.states
    ]


