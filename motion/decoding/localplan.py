"""LocalMotionPlan: a CPMP result (plan + transition per step) -> a joint-space trajectory.

For each plan step k whose action changes shared atoms, the result names the transition X
that realizes it (`CpmpResult.steps`). The decoder

1. searches the roadmap (A* over joint-space edge lengths, `motion.decoding.search`) from
   the current configuration to the start vertex of one of X's arcs
   (`ExtractionMap.transition_arcs[X]`), using only what is valid in state k-1: vertices of
   regions whose label is the valuation of k-1 and that no present obstacle blocks, edges
   with no label change whose movable obstacles are all absent (links included) and no
   transition edge; the cost of an arc is added, so the arc with the shortest total is taken;
2. re-checks every roadmap edge of that path and the arc at the fine `resolution` with the
   collision checker (the roadmap checked them at its own, coarser resolution); an edge that
   fails is removed and the search is repeated; the arc must change the label exactly once,
   from the valuation of k-1 to that of k, and meet no obstacle present in k-1 or k;
3. smooths the path (shortcuts): greedily replaces sub-paths by straight segments that are
   free at the fine resolution, meet no obstacle present in k-1 and keep the label of k-1 in
   every checked state; the arc itself is kept as it is, so the label changes exactly there;
4. crosses the arc. The arc's end is in state k; the next step starts from it.

Steps whose action changes no shared atom do not move the robot (no waypoints). The output
is a `motion.decoding.trajectory.Trajectory`: step 0 is the start configuration; the waypoints of
step k are the path and the arc end, tagged with action k; `transitions` lists the arcs.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from motion.checkers import make_checker
from motion.checkers.collision import interpolate
from motion.decoding.search import Adjacency, shortest_path
from motion.decoding.trajectory import Trajectory, Waypoint
from motion.errors import MotionError
from sitcalc.frozen import frozen

if TYPE_CHECKING:
    from motion.checkers.collision import CollisionChecker
    from motion.extraction.extract import Transition
    from motion.planning.cpmp import CpmpProblem, CpmpResult

DEFAULT_RESOLUTION = 0.01  # radians between checked states (the validator's default)
MAX_RETRIES = 200  # edges removed and searches repeated per step before giving up


@frozen
class LocalPlanStats:
    steps_moved: int
    roadmap_waypoints: int  # path vertices before smoothing (arc ends included)
    waypoints: int  # after smoothing
    removed_edges: int  # roadmap edges that failed the fine re-check
    path_length: float  # joint-space length of the smoothed trajectory
    raw_length: float  # ... and of the roadmap path

    def to_json(self) -> dict[str, Any]:
        return {"steps_moved": self.steps_moved, "roadmap_waypoints": self.roadmap_waypoints,
                "waypoints": self.waypoints, "removed_edges": self.removed_edges,
                "path_length": round(self.path_length, 4),
                "roadmap_path_length": round(self.raw_length, 4)}


class _Decoder:
    def __init__(self, problem: CpmpProblem, checker: CollisionChecker, resolution: float,
                 smooth: bool) -> None:
        self.problem = problem
        self.rm = problem.roadmap
        self.ex = problem.extraction
        self.exact = problem.analysis.exact
        self.checker = checker
        self.resolution = resolution
        self.smooth_on = smooth
        rm = self.rm
        self.q = np.asarray(rm.vertices, dtype=float)
        edges = np.asarray(rm.edges, dtype=np.int64).reshape(-1, 2)
        self.adjacency = Adjacency.of(len(self.q), edges)
        self.edge_keys = edges[:, 0] * len(self.q) + edges[:, 1]  # sorted: edges are
        labels = np.asarray(rm.vertex_labels, dtype=np.int64)
        # same label at both ends and no change along: the edges of moves within a state
        # (they never leave a label, so a search from the robot stays in its valuation)
        self.stable_label = ((labels[edges[:, 0]] == labels[edges[:, 1]])
                             & (np.asarray(rm.edge_changes) == 0))
        self.edge_movable = np.asarray(rm.edge_movable, dtype=np.int64)
        self.removed = np.zeros(len(edges), dtype=bool)
        self.removed_count = 0
        self._allowed: dict[int, np.ndarray] = {}  # present mask -> the edges searched
        self._into: dict[str, list[tuple[int, Transition]]] | None = None
        self.regions = {r.id: r for r in self.ex.regions}
        # bit masks in the checker's orders (they follow the world's, but do not rely on it)
        self.c_label_bit = {a: 1 << j for j, a in enumerate(checker.label_atoms)}
        self.c_movable_bit = {o: 1 << j for j, o in enumerate(checker.movable_names)}
        self.r_movable_bit = {o: 1 << j for j, o in enumerate(rm.movable_names)}

    # ------------------------------------------------------------------ masks

    def _mask(self, bits: dict[str, int], names: frozenset[str]) -> int:
        out = 0
        for name in names:
            out |= bits.get(name, 0)
        return out

    def edge_index(self, a: int, b: int) -> int:
        i, j = (a, b) if a < b else (b, a)
        key = i * len(self.q) + j
        pos = int(np.searchsorted(self.edge_keys, key))
        return pos if pos < len(self.edge_keys) and int(self.edge_keys[pos]) == key else -1

    def remove(self, edge: int) -> None:
        if edge >= 0 and not self.removed[edge]:
            self.removed[edge] = True
            self.removed_count += 1
            for allowed in self._allowed.values():
                allowed[edge] = False

    # ------------------------------------------------------------------ search

    def allowed(self, present_mask: int) -> np.ndarray:
        """The stable edges whose movable obstacles are absent and that passed the fine
        checks so far: one mask per set of obstacles."""
        found = self._allowed.get(present_mask)
        if found is None:
            found = (self.stable_label & ((self.edge_movable & present_mask) == 0)
                     & ~self.removed)
            self._allowed[present_mask] = found
        return found

    def search(self, source: int, present_mask: int,
               arcs: dict[int, list[tuple[int, int]]]) -> tuple[list[int], tuple[int, int]]:
        """The path from `source` to the arc start with the least path + arc length, over the
        stable edges whose obstacles are absent (A*, `motion.decoding.search`; among arcs of equal
        total the smallest start vertex, then the first of its arcs). Stable edges keep the
        label, so the search stays among the vertices of the robot's valuation; the edges
        of a region blocked by a present obstacle meet it and are left out."""
        flat = [pair for pairs in arcs.values() for pair in pairs]
        ends = np.asarray(flat, dtype=np.int64).reshape(-1, 2)
        lengths = np.sqrt(((self.q[ends[:, 1]] - self.q[ends[:, 0]]) ** 2).sum(axis=1))
        goals: dict[int, float] = {}
        chosen: dict[int, tuple[int, int]] = {}
        for (v, b), cost in zip(flat, lengths.tolist(), strict=True):
            if v not in goals or cost < goals[v]:
                goals[v], chosen[v] = cost, (v, b)
        found = shortest_path(self.adjacency, self.q, source, goals, self.allowed(present_mask))
        if found is None:
            raise MotionError("no roadmap path to a transition of the chosen move (the motion "
                              "facts and the roadmap disagree)")
        path, goal, _ = found
        return path, chosen[goal]

    def arcs_into(self, target: str, val_before: frozenset[str], present_before: frozenset[str],
                  present_after: frozenset[str]) -> dict[int, list[tuple[int, int]]]:
        """The roadmap arcs of the transitions into a region of class `target` that the step
        may cross: from a region of the valuation before, free of the obstacles present
        before, meeting none present before or after (the exact quotient guarantees that one
        of them is reachable from wherever in the source class the robot is)."""
        both = present_before | present_after
        both_mask = self._mask(self.r_movable_bit, both)
        pairs: list[tuple[int, int]] = []
        edges: list[int] = []
        for x in self._transitions_into(target):
            source = self.regions[x.source]
            if source.label != val_before or source.blocked & present_before \
                    or x.needs_clear & both:
                continue
            pairs.extend(self.ex.map.transition_arcs.get(x.id, ()))
            edges.extend(self.ex.map.transition_edges.get(x.id, ()))
        ids = np.asarray(edges, dtype=np.int64)
        usable = ((self.edge_movable[ids] & both_mask) == 0) & ~self.removed[ids]
        arcs: dict[int, list[tuple[int, int]]] = {}
        for (a, b), ok in zip(pairs, usable.tolist(), strict=True):
            if ok:
                arcs.setdefault(a, []).append((a, b))
        return arcs

    def _transitions_into(self, target: str) -> list[Transition]:
        """`self.exact.transitions_into(self.ex, target)`, from an index built once."""
        if self._into is None:
            self._into = {}
            for k, x in enumerate(self.ex.transitions):
                if x.id in self.exact.transitions:
                    self._into.setdefault(x.target, []).append((k, x))
        found = [kx for r in self.exact.class_by_id(target).regions
                 for kx in self._into.get(r, ())]
        return [x for _, x in sorted(found, key=lambda kx: kx[0])]

    # ------------------------------------------------------------------ fine checks

    def _states(self, qa: np.ndarray, qb: np.ndarray) -> Any:
        return self.checker.contact_arrays(interpolate(qa, qb, self.resolution))

    def segment_ok(self, qa: np.ndarray, qb: np.ndarray, label_mask: int,
                   present_mask: int) -> bool:
        arrays = self._states(qa, qb)
        return bool(not arrays.static.any()
                    and not (np.asarray(arrays.movable) & present_mask).any()
                    and (np.asarray(arrays.labels) == label_mask).all())

    def bad_segments(self, points: Sequence[np.ndarray], label_mask: int,
                     present_mask: int) -> list[int]:
        """The indices k of the segments points[k] -> points[k+1] that fail `segment_ok`,
        all checked in one batch."""
        if len(points) < 2:
            return []
        states = [interpolate(a, b, self.resolution) for a, b in zip(points, points[1:],
                                                                     strict=False)]
        arrays = self.checker.contact_arrays(np.concatenate(states))
        bad = (np.asarray(arrays.static, dtype=bool)
               | ((np.asarray(arrays.movable) & present_mask) != 0)
               | (np.asarray(arrays.labels) != label_mask))
        bounds = np.cumsum([0] + [len(x) for x in states])
        return [k for k in range(len(states)) if bad[bounds[k]:bounds[k + 1]].any()]

    def arc_ok(self, qa: np.ndarray, qb: np.ndarray, before: int, after: int,
               present_mask: int) -> bool:
        arrays = self._states(qa, qb)
        labels = np.asarray(arrays.labels).tolist()
        if arrays.static.any() or (np.asarray(arrays.movable) & present_mask).any():
            return False
        if labels[0] != before or labels[-1] != after:
            return False
        changes = sum(1 for x, y in zip(labels, labels[1:], strict=False) if x != y)
        return changes == 1

    # ------------------------------------------------------------------ one step

    def step(self, current: int, target: str, val_before: frozenset[str],
             val_after: frozenset[str], present_before: frozenset[str],
             present_after: frozenset[str]) -> tuple[list[np.ndarray], int]:
        """Waypoints (configurations after `current`) for one step into class `target`, and
        the arc end vertex."""
        r_present = self._mask(self.r_movable_bit, present_before)
        c_present = self._mask(self.c_movable_bit, present_before)
        c_present_both = self._mask(self.c_movable_bit, present_before | present_after)
        label_before = self._mask(self.c_label_bit, val_before)
        label_after = self._mask(self.c_label_bit, val_after)
        arcs = self.arcs_into(target, val_before, present_before, present_after)
        for _ in range(MAX_RETRIES):
            if not arcs:
                break
            path, (a, b) = self.search(current, r_present, arcs)
            bad = self.bad_segments([self.q[v] for v in path], label_before, c_present)
            if bad:
                for k in bad:
                    self.remove(self.edge_index(path[k], path[k + 1]))
                continue
            if not self.arc_ok(self.q[a], self.q[b], label_before, label_after, c_present_both):
                arcs[a] = [p for p in arcs[a] if p != (a, b)]
                if not arcs[a]:
                    del arcs[a]
                continue
            self.raw_points += len(path)  # path minus current, plus the arc end
            self.raw_length += sum(float(np.linalg.norm(self.q[w] - self.q[u]))
                                   for u, w in zip(path + [b], path[1:] + [b], strict=False))
            points = [self.q[v] for v in path]
            if self.smooth_on:
                points = self.shortcut(points, label_before, c_present)
            return points[1:] + [self.q[b]], b
        raise MotionError(f"class {target}: no transition into it passes the check at "
                          f"resolution {self.resolution:g} from the robot's configuration")

    def shortcut(self, points: list[np.ndarray], label_mask: int, present_mask: int
                 ) -> list[np.ndarray]:
        """Greedy shortcutting: from each kept point, jump to the farthest later point that a
        valid straight segment reaches (consecutive points are valid already)."""
        out = [points[0]]
        i = 0
        m = len(points) - 1
        while i < m:
            j = m
            while j > i + 1 and not self.segment_ok(points[i], points[j], label_mask,
                                                    present_mask):
                j -= 1
            out.append(points[j])
            i = j
        return out

    raw_points = 0
    raw_length = 0.0


def local_plan(problem: CpmpProblem, result: CpmpResult, *, resolution: float = DEFAULT_RESOLUTION,
               smooth: bool = True, checker: CollisionChecker | None = None,
               theory_path: str | None = None, world_path: str | None = None
               ) -> tuple[Trajectory, LocalPlanStats]:
    """Decode a CPMP result into a trajectory (see the module docstring)."""
    if result.plan is None:
        raise MotionError("there is no plan to decode")
    if not resolution > 0:
        raise MotionError(f"the decoding resolution must be positive, not {resolution}")
    own = checker is None
    checker = checker or make_checker(problem.world, problem.backend)
    try:
        decoder = _Decoder(problem, checker, resolution, smooth)
        rm = problem.roadmap
        current = int(rm.start)
        waypoints = [Waypoint(tuple(float(x) for x in rm.vertices[current]), 0, None)]
        labels = [tuple(sorted(result.valuations[0])) if result.valuations else ()]
        transitions: list[tuple[int, int, int]] = []
        moved = 0
        for motion in result.steps:
            k = motion.step
            if motion.transition is None:
                continue
            moved += 1
            points, end = decoder.step(
                current, motion.region, result.valuations[k - 1], result.valuations[k],
                result.present[k - 1], result.present[k])
            for index, q in enumerate(points):
                waypoints.append(Waypoint(tuple(float(x) for x in q), k, motion.action))
                last = index == len(points) - 1
                labels.append(tuple(sorted(result.valuations[k if last else k - 1])))
            transitions.append((k, len(waypoints) - 2, len(waypoints) - 1))
            current = end
        traj = Trajectory(
            joint_names=tuple(problem.world.robot.joint_names),
            waypoints=tuple(waypoints),
            plan=tuple(result.plan),
            theory=theory_path or str(problem.theory.path),
            world=world_path or str(problem.world.file),
            transitions=tuple(transitions),
            labels=tuple(labels),
        )
        stats = LocalPlanStats(
            steps_moved=moved,
            roadmap_waypoints=decoder.raw_points,
            waypoints=len(waypoints),
            removed_edges=decoder.removed_count,
            path_length=_length(traj.waypoints),
            raw_length=decoder.raw_length,
        )
        return traj, stats
    finally:
        if own:
            checker.close()


def _length(waypoints: Sequence[Waypoint]) -> float:
    qs = np.asarray([w.q for w in waypoints], dtype=float)
    if len(qs) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(qs, axis=0), axis=1).sum())
