"""The replay of a pick-and-place trajectory in pybullet (`validate`), held objects
included (docs/pick.md, "Replay")."""

from __future__ import annotations

from typing import Any

import numpy as np

from motion.errors import ValidationError
from motion.extraction.extract import asp_atom
from motion.pickplace.decode import Decoded
from motion.pickplace.problem import DEFAULT_RESOLUTION, PickProblem
from motion.pickplace.scene import Grip, PickScene, grip_of
from sitcalc.frozen import frozen

# --------------------------------------------------------------------------- replay


@frozen
class PickReport:
    states: int  # interpolated states replayed
    segments: int
    grasps: int  # grasp and release transitions checked
    max_grasp_error: float  # metres: the held object's replayed pose against its pose


def validate(problem: PickProblem, decoded: Decoded, *,
             resolution: float = DEFAULT_RESOLUTION,
             scene: PickScene | None = None) -> PickReport:
    """Replay the trajectory in pybullet, held objects included (docs/pick.md, "Replay").

    The plan must be executable in the theory; each situation's layer must hold what the
    theory says is held. Every segment is replayed at `resolution` in its situation: no robot
    link meets a static obstacle, an object the theory puts down, or another link; the held
    object, a body of its own put at the hand's pose times the grasp in every state, meets no
    obstacle, no object put down and no robot link but the hand's; the world's `[[label]]`
    atoms are the situation's (changing once on a label transition's segment, and only
    there: `PickScene.segment_fault`). At every grasp and release
    the held object's pose must equal the pose the action names within 1 mm, so it is taken
    from, and put down, where the theory says. Raises `ValidationError` at the first failure.
    `scene`: the `PickScene` to replay in (the one the decoder checked in; else a new one)."""
    from motion.checkers.collision import interpolate
    from motion.validation.validate import situations

    traj = decoded.trajectory
    pick, layered = problem.pick, problem.layered
    sit = situations(problem.theory, problem.world, traj.plan, frozenset(pick.atoms()))
    n = len(traj.plan)
    if len(decoded.layers) != n + 1:
        raise ValidationError("the decoded layers do not cover the plan's situations")
    grip: list[Grip] = []
    for s in range(n + 1):
        layer = layered.layers[decoded.layers[s]].layer
        held = {a for a in sit.valuations[s] if a.startswith("holding(")}
        want = set() if layer.label is None else {layer.label}
        if held != want:
            raise ValidationError(f"situation s{s}: the theory holds {sorted(held) or 'nothing'}"
                                  f", the robot's layer {sorted(want) or 'nothing'}")
        grip.append(grip_of(problem, decoded.layers[s]))
    sits = traj.situations()
    arcs = {(i, j): step for step, i, j in traj.transitions}
    states = grasps = 0
    worst = 0.0
    world_atoms = frozenset(asp_atom(a) for a in pick.world.label_atoms)
    labels = [frozenset(asp_atom(a) for a in v) & world_atoms for v in sit.valuations]
    replay = scene if scene is not None else PickScene(problem)
    try:
        qs = np.asarray([w.q for w in traj.waypoints], dtype=float)
        for i in range(1, len(qs)):
            step = arcs.get((i - 1, i))
            if step is not None and decoded.layers[step - 1] != decoded.layers[step]:
                if not np.allclose(qs[i - 1], qs[i], atol=1e-12):
                    raise ValidationError(f"step {step}: the robot moves while it grasps")
                worst = max(worst, _check_grasp(problem, sit, grip, step, qs[i], replay))
                grasps += 1
                continue
            s = sits[i]
            where = f"segment {i - 1}-{i} (step {traj.waypoints[i].step}, s{s})"
            states_here = interpolate(qs[i - 1], qs[i], resolution)
            if step is None:
                fault = replay.segment_fault(states_here, sit.present[s], grip[s],
                                             (labels[s], labels[s]))
            else:  # a [[label]] atom's change: the labels switch once, here
                present = sit.present[step - 1] | sit.present[step]
                fault = replay.segment_fault(states_here, present, grip[step],
                                             (labels[step - 1], labels[step]))
            states += len(states_here)
            if fault is not None:
                raise ValidationError(f"{where}: {fault}")
        _check_label_steps(traj, sit, labels, arcs)
    finally:
        if scene is None:
            replay.close()
    return PickReport(states, len(traj.waypoints) - 1, grasps, worst)


def _check_label_steps(traj: Any, sit: Any, labels: list[frozenset[str]],
                       arcs: dict[tuple[int, int], int]) -> None:
    """Every plan step that changes a `[[label]]` atom has its transition in the trajectory
    (where the replay saw the labels change)."""
    crossed = set(arcs.values())
    for k in range(1, len(labels)):
        if labels[k] != labels[k - 1] and k not in crossed:
            raise ValidationError(f"plan step {k} ({traj.plan[k - 1]}) changes the labels "
                                  f"{{{', '.join(sorted(labels[k - 1]))}}} to "
                                  f"{{{', '.join(sorted(labels[k]))}}}, the trajectory has no "
                                  "transition for it")


def _check_grasp(problem: PickProblem, sit: Any, grip: list[Grip], step: int,
                 q: np.ndarray, replay: PickScene) -> float:
    """The held object's pose at the grasp (or release) of `step` against the pose the
    theory takes it from (or puts it at)."""
    pick = problem.pick
    before, after = grip[step - 1], grip[step]
    if (before is None) == (after is None):
        raise ValidationError(f"step {step}: a transition that neither grasps nor releases")
    obj, hand_obj = after if after is not None else before  # type: ignore[misc]
    movable = pick.movable(obj)
    moved = [p for p in pick.poses_of(movable)
             if (f"at({obj},{p.name})" in sit.valuations[step - 1])
             != (f"at({obj},{p.name})" in sit.valuations[step])]
    if len(moved) != 1:
        raise ValidationError(f"step {step}: the theory does not move {obj} from or to one pose")
    replay.base.set(q)
    got = replay.hand() @ hand_obj
    want = pick.object_matrix(movable, moved[0])
    pos_err = float(np.linalg.norm(got[:3, 3] - want[:3, 3]))
    ang = float(np.arccos(np.clip((np.trace(got[:3, :3].T @ want[:3, :3]) - 1) / 2, -1, 1)))
    if pos_err > 1e-3 or ang > 1e-2:
        raise ValidationError(f"step {step}: the hand holds {obj} {pos_err * 1000:.1f} mm / "
                              f"{ang:.3f} rad away from its pose {moved[0].name}")
    return pos_err
