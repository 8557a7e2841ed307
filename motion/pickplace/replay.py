"""The replay of a pick-and-place trajectory in pybullet (`validate`), held objects
included (docs/pick.md, "Replay")."""

from __future__ import annotations

from typing import Any

import numpy as np

from motion.errors import ValidationError
from motion.pickplace.decode import Decoded
from motion.pickplace.problem import DEFAULT_RESOLUTION, PickProblem
from sitcalc.frozen import frozen

# --------------------------------------------------------------------------- replay


@frozen
class PickReport:
    states: int  # interpolated states replayed
    segments: int
    grasps: int  # grasp and release transitions checked
    max_grasp_error: float  # metres: the held object's replayed pose against its pose


class _Replay:
    """The free layer's world in pybullet (`motion.validation.validate.PybulletReplay`: the robot,
    the obstacles, one body per object and pose) plus one body per object for when it is held,
    put at the hand's pose times the grasp in every replayed state."""

    def __init__(self, problem: PickProblem) -> None:
        from motion.validation.validate import PybulletReplay

        self.base = PybulletReplay(problem.world)
        self.p = self.base.p
        self.cid = self.base.checker.client
        self.robot = self.base.checker.body
        checker = self.base.checker
        self.hand_links = set(checker.hand_links)
        self.held: dict[str, int] = {}
        for m in problem.pick.movables:
            self.held[m.name] = checker._static_body(m.shape, _Away())
        self.kind = {body: (kind, name) for body, kind, name, _c in self.base.bodies}
        self.links = [-1, *range(len(self.base.link_names))]
        rows = {link: row for row, link in enumerate(self.links)}
        self.pairs = list(checker.pairs)
        self.pair_a = np.array([rows[a] for a, _b in self.pairs], dtype=np.intp)
        self.pair_b = np.array([rows[b] for _a, b in self.pairs], dtype=np.intp)

    def _overlapping(self, body: int, link: int) -> set[int]:
        """The bodies whose bounding boxes meet the link's (pybullet's broad phase; its boxes
        include the collision margin, so every contact is among them)."""
        lo, hi = self.p.getAABB(body, link, physicsClientId=self.cid)
        found = self.p.getOverlappingObjects(lo, hi, physicsClientId=self.cid) or ()
        return {b for b, _link in found}

    def meets(self) -> list[tuple[str, str, str]]:
        """What `PybulletReplay.meets` finds, asking `getClosestPoints` only about the pairs
        whose bounding boxes overlap: (link, kind, name) for a body, (link, "self", link)."""
        p, robot, cid = self.p, self.robot, self.cid
        found: list[tuple[str, str, str]] = []
        boxes = [p.getAABB(robot, link, physicsClientId=cid) for link in self.links]
        for link in self.links:
            for body in self._overlapping(robot, link):
                if body not in self.kind:
                    continue
                points = p.getClosestPoints(robot, body, 0.0, linkIndexA=link,
                                            physicsClientId=cid)
                if any(point[8] <= 0.0 for point in points):
                    kind, name = self.kind[body]
                    found.append((self.base.link_name(link), kind, name))
        low = np.array([box[0] for box in boxes])
        high = np.array([box[1] for box in boxes])
        ra, rb = self.pair_a, self.pair_b
        overlap = np.all((low[ra] <= high[rb]) & (low[rb] <= high[ra]), axis=1)
        for index in np.flatnonzero(overlap).tolist():  # the pairs whose boxes meet
            a, b = self.pairs[index]
            points = p.getClosestPoints(robot, robot, 0.0, linkIndexA=a, linkIndexB=b,
                                        physicsClientId=cid)
            if any(point[8] <= 0.0 for point in points):
                found.append((self.base.link_name(a), "self", self.base.link_name(b)))
        return found

    def hand(self) -> np.ndarray:
        index = self.base.hand_index
        state = self.p.getLinkState(self.robot, index, computeForwardKinematics=True,
                                    physicsClientId=self.cid)
        mat = np.eye(4)
        mat[:3, :3] = np.asarray(self.p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        mat[:3, 3] = state[4]
        return mat

    def place(self, name: str, mat: np.ndarray) -> None:
        from motion.world.robot import matrix_quaternion

        self.p.resetBasePositionAndOrientation(self.held[name], mat[:3, 3].tolist(),
                                               matrix_quaternion(mat[:3, :3]),
                                               physicsClientId=self.cid)

    def held_meets(self, name: str, present: frozenset[str]) -> list[str]:
        """What the held object touches: static obstacles, present objects, robot links
        other than the hand and its fingers."""
        body = self.held[name]
        out = []
        near = self._overlapping(body, -1)
        for other, kind, oname, _c in self.base.bodies:
            if other not in near or (kind == "movable" and oname not in present):
                continue
            points = self.p.getClosestPoints(body, other, 0.0, physicsClientId=self.cid)
            if any(point[8] <= 0.0 for point in points):
                out.append(f"the obstacle {oname!r}")
        if self.robot in near:
            for point in self.p.getClosestPoints(body, self.robot, 0.0,
                                                 physicsClientId=self.cid):
                if point[8] <= 0.0 and point[4] not in self.hand_links:
                    out.append(f"the robot's {self.base.link_name(point[4])}")
        return out

    def close(self) -> None:
        self.base.close()


class _Away:
    xyz = (0.0, 0.0, -1000.0)
    rpy = (0.0, 0.0, 0.0)


def validate(problem: PickProblem, decoded: Decoded, *,
             resolution: float = DEFAULT_RESOLUTION) -> PickReport:
    """Replay the trajectory in pybullet, held objects included (docs/pick.md, "Replay").

    The plan must be executable in the theory; each situation's layer must hold what the
    theory says is held. Every segment is replayed at `resolution` in its situation: no robot
    link meets a static obstacle, an object the theory puts down, or another link; the held
    object, a body of its own put at the hand's pose times the grasp in every state, meets no
    obstacle, no object put down and no robot link but the hand's. At every grasp and release
    the held object's pose must equal the pose the action names within 1 mm, so it is taken
    from, and put down, where the theory says. Raises `ValidationError` at the first failure."""
    from motion.checkers.collision import interpolate
    from motion.validation.validate import situations
    from motion.world.robot import transform

    traj = decoded.trajectory
    pick, layered = problem.pick, problem.layered
    sit = situations(problem.theory, problem.world, traj.plan, frozenset(pick.atoms()))
    n = len(traj.plan)
    if len(decoded.layers) != n + 1:
        raise ValidationError("the decoded layers do not cover the plan's situations")
    grip: list[tuple[str, np.ndarray] | None] = []
    for s in range(n + 1):
        layer = layered.layers[decoded.layers[s]].layer
        held = {a for a in sit.valuations[s] if a.startswith("holding(")}
        want = set() if layer.label is None else {layer.label}
        if held != want:
            raise ValidationError(f"situation s{s}: the theory holds {sorted(held) or 'nothing'}"
                                  f", the robot's layer {sorted(want) or 'nothing'}")
        if layer.object is None:
            grip.append(None)
        else:
            grasp = next(g for g in pick.movable(layer.object).grasps if g.name == layer.grasp)
            grip.append((layer.object, transform(grasp.xyz, grasp.rpy)))
    sits = traj.situations()
    arcs = {(i, j): step for step, i, j in traj.transitions}
    states = grasps = 0
    worst = 0.0
    lower = np.asarray(problem.world.robot.lower) - 1e-9
    upper = np.asarray(problem.world.robot.upper) + 1e-9
    replay = _Replay(problem)
    try:
        qs = np.asarray([w.q for w in traj.waypoints], dtype=float)
        for i in range(1, len(qs)):
            if (i - 1, i) in arcs:
                step = arcs[(i - 1, i)]
                if not np.allclose(qs[i - 1], qs[i], atol=1e-12):
                    raise ValidationError(f"step {step}: the robot moves while it grasps")
                worst = max(worst, _check_grasp(problem, sit, grip, step, qs[i], replay))
                grasps += 1
                continue
            s = sits[i]
            present = sit.present[s]
            where = f"segment {i - 1}-{i} (step {traj.waypoints[i].step}, s{s})"
            for q in interpolate(qs[i - 1], qs[i], resolution):
                states += 1
                if np.any(q < lower) or np.any(q > upper):
                    raise ValidationError(f"{where}: outside the joint limits")
                replay.base.set(q)
                for link, kind, name in replay.meets():
                    if kind == "static":
                        raise ValidationError(f"{where}: {link} meets the obstacle {name!r}")
                    if kind == "self":
                        raise ValidationError(f"{where}: self-collision {link} - {name}")
                    if kind == "movable" and name in present:
                        raise ValidationError(f"{where}: {link} meets {name!r}, present in s{s}")
                    if kind == "object":
                        raise ValidationError(f"{where}: {link} touches the object {name!r}")
                if grip[s] is not None:
                    obj, hand_obj = grip[s]  # type: ignore[misc]
                    replay.place(obj, replay.hand() @ hand_obj)
                    met = replay.held_meets(obj, present)
                    if met:
                        raise ValidationError(f"{where}: the held {obj} meets {met[0]}")
    finally:
        replay.close()
    return PickReport(states, len(traj.waypoints) - 1, grasps, worst)


def _check_grasp(problem: PickProblem, sit: Any, grip: list[tuple[str, np.ndarray] | None],
                 step: int, q: np.ndarray, replay: _Replay) -> float:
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
