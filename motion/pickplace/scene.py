"""The pick world in pybullet (`PickScene`): where decoded segments are checked and where the
trajectory is replayed (docs/pick.md, "Decoding" and "Replay").

One scene serves both: the decoder fine-checks every segment it keeps with `fault`, the
same test the replay applies to every state, so a decoded trajectory is checked by the engine
that validates it, and a plan run loads the robot into pybullet once.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from motion.pickplace.problem import PickProblem

Grip = tuple[str, np.ndarray] | None  # the held object and its hand-from-object transform


class PickScene:
    """The free layer's world in pybullet (`motion.validation.validate.PybulletReplay`: the
    robot, the obstacles, one body per object and pose) plus one body per object for when it
    is held, put at the hand's pose times the grasp in every checked state."""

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
        from motion.checkers.geometry import LabelFunctions
        from motion.extraction.extract import asp_atom

        self.labels = LabelFunctions(problem.world)
        # the hand (and the links below it) may touch the objects a hand_near label names
        self.hand_names = frozenset(self.base.link_name(i) for i in checker.hand_links)
        self.touchable = frozenset(label.object for label in problem.world.labels
                                   if label.kind == "hand_near")
        self.label_atoms = [asp_atom(a) for a in problem.world.label_atoms]
        self.lower = np.asarray(problem.world.robot.lower, dtype=float) - 1e-9
        self.upper = np.asarray(problem.world.robot.upper, dtype=float) + 1e-9

    def __enter__(self) -> PickScene:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def fault(self, q: np.ndarray, present: frozenset[str], grip: Grip) -> str | None:
        """What makes configuration `q` invalid in a situation with the movable obstacles
        `present` and the hand holding `grip` (None: nothing), or None: outside the joint
        limits; a robot link meeting a static obstacle, a present object, another link, or
        touching an object (button) unless it is the hand and a `hand_near` label names the
        object (as in `motion.validation.validate`); the held object meeting an obstacle, a
        present object or a robot link but the hand's."""
        if np.any(q < self.lower) or np.any(q > self.upper):
            return "outside the joint limits"
        self.base.set(q)
        for link, kind, name in self.meets():
            if kind == "static":
                return f"{link} meets the obstacle {name!r}"
            if kind == "self":
                return f"self-collision {link} - {name}"
            if kind == "movable" and name in present:
                return f"{link} meets {name!r}, which is present"
            if kind == "object" and (link not in self.hand_names or name not in self.touchable):
                which = "the hand" if link in self.hand_names else link
                return f"{which} touches the object {name!r}, which no hand_near label names"
        if grip is not None:
            obj, hand_obj = grip
            self.place(obj, self.hand() @ hand_obj)
            met = self.held_meets(obj, present)
            if met:
                return f"the held {obj} meets {met[0]}"
        return None

    def labels_here(self) -> frozenset[str]:
        """The world's `[[label]]` atoms true in the configuration last set (its labeling
        functions at pybullet's hand point), as ASP atoms."""
        if not self.label_atoms:
            return frozenset()
        truth = self.labels.truth(self.base.hand_point()[None, :])[0]
        return frozenset(a for a, t in zip(self.label_atoms, truth.tolist(), strict=True) if t)

    def segment_fault(self, states: Sequence[np.ndarray] | np.ndarray,
                      present: frozenset[str], grip: Grip,
                      labels: tuple[frozenset[str], frozenset[str]] = (frozenset(), frozenset()),
                      ) -> str | None:
        """The first state of a segment (`motion.checkers.collision.interpolate`) that fails
        `fault`, or whose `[[label]]` atoms are not `labels[0]` up to some state and
        `labels[1]` from it on (one change, the moment a label transition's action happens;
        equal: no change), as a message; None when the segment passes."""
        before, after = labels
        switched = before == after
        for j, q in enumerate(states):
            fault = self.fault(q, present, grip)
            if fault is None and self.label_atoms:
                seen = self.labels_here()
                if seen == after:
                    switched = True
                elif seen != before or switched:
                    fault = (f"the labels are {{{', '.join(sorted(seen))}}}, the theory's "
                             f"{{{', '.join(sorted(after if switched else before))}}}")
            if fault is not None:
                return f"state {j + 1} of {len(states)}: {fault}"
        if not switched:
            return f"the labels do not change to {{{', '.join(sorted(after))}}}"
        return None

    def segment_free(self, states: Sequence[np.ndarray] | np.ndarray,
                     present: frozenset[str], grip: Grip,
                     labels: tuple[frozenset[str], frozenset[str]] = (frozenset(), frozenset()),
                     ) -> bool:
        """`segment_fault` finds nothing."""
        return self.segment_fault(states, present, grip, labels) is None

    def _overlapping(self, low: Sequence[float], high: Sequence[float]) -> set[int]:
        """The bodies whose bounding boxes meet the box `low`..`high` (pybullet's broad
        phase; its boxes include the collision margin, so every contact is among them)."""
        found = self.p.getOverlappingObjects(low, high, physicsClientId=self.cid) or ()
        return {b for b, _link in found}

    def meets(self) -> list[tuple[str, str, str]]:
        """What `PybulletReplay.meets` finds, asking `getClosestPoints` only about the pairs
        whose bounding boxes overlap: (link, kind, name) for a body, (link, "self", link)."""
        p, robot, cid = self.p, self.robot, self.cid
        found: list[tuple[str, str, str]] = []
        boxes = [p.getAABB(robot, link, physicsClientId=cid) for link in self.links]
        for link, (lo, hi) in zip(self.links, boxes, strict=True):
            for body in self._overlapping(lo, hi):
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
        """The hand link's world frame in the configuration last set."""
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
        near = self._overlapping(*self.p.getAABB(body, -1, physicsClientId=self.cid))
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


def grip_of(problem: PickProblem, layer: int) -> Grip:
    """What the hand holds in roadmap layer `layer`: the object and the grasp's transform
    (hand link to object), or None in the free layer."""
    from motion.world.robot import transform

    spec = problem.layered.layers[layer].layer
    if spec.object is None:
        return None
    grasp = next(g for g in problem.pick.movable(spec.object).grasps if g.name == spec.grasp)
    return spec.object, transform(grasp.xyz, grasp.rpy)


class _Away:
    xyz = (0.0, 0.0, -1000.0)
    rpy = (0.0, 0.0, 0.0)

