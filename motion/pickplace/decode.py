"""Decoding a pick-and-place plan (`decode`): per grasping or releasing step a path in the
current layer to the grasp configuration, fine-checked in the replay's scene (`PickScene`)
and shortcut, then the layer change; per step that changes a `[[label]]` atom a path to one
of the label transition's edges and over it (docs/pick.md, "Decoding")."""

from __future__ import annotations

import heapq
import math

import numpy as np

from motion.checkers.collision import interpolate
from motion.decoding.trajectory import Held, Trajectory, Waypoint
from motion.errors import MotionError
from motion.extraction.abstraction import Move
from motion.extraction.extract import asp_atom
from motion.pickplace.problem import DEFAULT_RESOLUTION, PickProblem
from motion.pickplace.scene import PickScene, grip_of
from motion.planning.cpmp import CpmpResult
from sitcalc.frozen import frozen

# --------------------------------------------------------------------------- decoding


@frozen
class Decoded:
    """A decoded plan: the trajectory and, for each situation 0..n, the layer the robot is in
    (which object it holds, by which grasp)."""

    trajectory: Trajectory
    layers: tuple[int, ...]
    present: tuple[frozenset[str], ...]
    raw_waypoints: int
    removed_edges: int


class _Decoder:
    def __init__(self, problem: PickProblem, scene: PickScene, resolution: float,
                 smooth: bool) -> None:
        self.problem = problem
        self.scene = scene
        self.resolution = resolution
        self.smooth = smooth
        self.grips = [grip_of(problem, i) for i in range(len(problem.layered.layers))]
        # the atoms a region's label speaks of: what the hand holds, the world's [[label]]s
        self.region_atoms = {asp_atom(f"holding({m.name})") for m in problem.pick.movables}
        self.label_atoms = frozenset(asp_atom(a) for a in problem.pick.world.label_atoms)
        self.region_atoms |= self.label_atoms
        self.raw = 0
        self.removed = 0

    def usable(self, layer: int, valuation: frozenset[str], present: frozenset[str]
               ) -> np.ndarray:
        """Per vertex of the layer: its region is usable (label and obstacles)."""
        lr = self.problem.layered.layers[layer]
        ex = self.problem.extractions[layer]
        extra = set() if lr.layer.label is None else {asp_atom(lr.layer.label)}
        want = {asp_atom(a) for a in valuation} & self.region_atoms
        ok = np.array([set(r.label) | extra == want and not (set(r.blocked) & present)
                       for r in ex.regions] + [False], dtype=bool)
        return ok[ex.map.vertex_region]  # -1 (pruned) picks the final False

    def world_labels(self, valuation: frozenset[str]) -> frozenset[str]:
        """The world's `[[label]]` atoms true in a valuation (ASP atoms)."""
        return frozenset(asp_atom(a) for a in valuation) & self.label_atoms

    def segment_ok(self, layer: int, qa: np.ndarray, qb: np.ndarray, present: frozenset[str],
                   labels: tuple[frozenset[str], frozenset[str]]) -> bool:
        """The segment passes the replay's test (`PickScene.segment_fault`): no contact, the
        `[[label]]` atoms `labels[0]`, then `labels[1]`."""
        states = interpolate(qa, qb, self.resolution)
        return self.scene.segment_free(states, present, self.grips[layer], labels)

    def path(self, layer: int, source: int, targets: set[int], usable: np.ndarray,
             present: frozenset[str], labels: frozenset[str]) -> list[int]:
        """Shortest joint-space path in the layer (local ids) to one of `targets` whose edges
        pass the fine check; edges that fail it are removed and the search repeated."""
        rm = self.problem.layered.layers[layer].roadmap
        bits = {name: 1 << i for i, name in enumerate(rm.movable_names)}
        mask = sum(bits.get(name, 0) for name in present)
        edges = rm.edges
        keep = (usable[edges[:, 0]] & usable[edges[:, 1]] & (rm.edge_changes == 0)
                & ((rm.edge_movable & mask) == 0))
        pairs = edges[keep]
        weight = np.linalg.norm(rm.vertices[pairs[:, 0]] - rm.vertices[pairs[:, 1]], axis=1)
        removed: set[tuple[int, int]] = set()
        while True:
            route = _dijkstra(rm.num_vertices, pairs, weight, source, targets, removed)
            if route is None:
                raise MotionError(f"decoding: no path in layer {layer} from vertex {source} to "
                                  f"{sorted(targets)[:5]} (the facts promised one)")
            bad = next(((a, b) for a, b in zip(route, route[1:], strict=False)
                        if not self.segment_ok(layer, rm.vertices[a], rm.vertices[b], present,
                                               (labels, labels))),
                       None)
            if bad is None:
                return route
            removed.add((min(bad), max(bad)))
            self.removed += 1

    def label_crossing(self, layer: int, target_class: str, source: int, usable: np.ndarray,
                       present: frozenset[str],
                       labels: tuple[frozenset[str], frozenset[str]]) -> tuple[list[int], int]:
        """For a move that switches `[[label]]` atoms into class `target_class`: a path in the
        layer from `source` to the first end of an edge of one of the layer's label
        transitions into the class, and that edge's other end (local ids), the edge
        fine-checked with the obstacles of both states (`present`)."""
        name = self.problem.layered.layers[layer].layer.name
        ex = self.problem.extractions[layer]
        regions = set(self.problem.abstraction.class_by_id(target_class).regions)
        arcs = [arc for x in ex.transitions if f"{name}{x.target}" in regions
                for arc in ex.map.transition_arcs.get(x.id, ())]
        if not arcs:
            raise MotionError(f"decoding: no transition of layer {layer} leads into "
                              f"{target_class}")
        rm = self.problem.layered.layers[layer].roadmap
        targets = {int(a) for a, _b in arcs}
        while targets:
            route = self.path(layer, source, targets, usable, present, labels[0])
            end = route[-1]
            for a, b in arcs:
                if int(a) == end and self.segment_ok(layer, rm.vertices[a], rm.vertices[b],
                                                     present, labels):
                    return route, int(b)
            targets.discard(end)
        raise MotionError(f"decoding: no edge into {target_class} passes the fine check")

    def grasps_for(self, layer: int, tag: str, target_class: str) -> list[int]:
        """The grasp configurations a move tagged `tag` (`grasp(B,P,pick|place)`) from layer
        `layer` into `target_class` may use: of that object and pose, their transition out of
        this layer ending in a region of the class."""
        obj, pose, kind = tag[len("grasp("):-1].split(",")
        layered, ex = self.problem.layered, self.problem.extractions
        regions = set(self.problem.abstraction.class_by_id(target_class).regions)
        out = []
        for i, (g, v) in enumerate(zip(layered.grasps, layered.grasp_vertex, strict=True)):
            if g.object != obj or g.pose != pose:
                continue
            held = layered.layers[g.layer]
            local = int(held.local[v])
            if local < 0:
                continue
            free_region = ex[0].map.region_of(v)
            held_region = f"{held.layer.name}{ex[g.layer].map.region_of(local)}"
            if kind == "pick" and layer == 0 and held_region in regions:
                out.append(i)
            elif kind == "place" and layer == g.layer and free_region in regions:
                out.append(i)
        return out

    def shortcut(self, layer: int, points: list[np.ndarray], present: frozenset[str],
                 labels: frozenset[str]) -> list[np.ndarray]:
        if not self.smooth or len(points) < 3:
            return points
        out = [points[0]]
        i = 0
        while i < len(points) - 1:
            j = len(points) - 1
            while j > i + 1 and not self.segment_ok(layer, points[i], points[j], present,
                                                    (labels, labels)):
                j -= 1
            out.append(points[j])
            i = j
        return out


def _dijkstra(n: int, pairs: np.ndarray, weight: np.ndarray, source: int, targets: set[int],
              removed: set[tuple[int, int]]) -> list[int] | None:
    """Shortest path to one of `targets` over undirected edges `pairs` (weights `weight`),
    without `removed`."""
    both = np.concatenate([pairs, pairs[:, ::-1]])
    w = np.concatenate([weight, weight])
    order = np.argsort(both[:, 0], kind="stable")
    heads, w = both[order, 1].tolist(), w[order].tolist()
    start = np.searchsorted(both[order, 0], np.arange(n + 1)).tolist()
    dist = [math.inf] * n
    prev = [-1] * n
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, u = heapq.heappop(heap)
        if u in targets:
            route = [u]
            while route[-1] != source:
                route.append(prev[route[-1]])
            return route[::-1]
        if d > dist[u]:
            continue
        for k in range(start[u], start[u + 1]):
            v = heads[k]
            if (min(u, v), max(u, v)) in removed:
                continue
            nd = d + w[k]
            if nd < dist[v]:
                dist[v] = nd
                prev[v] = u
                heapq.heappush(heap, (nd, v))
    return None


def _held(problem: PickProblem, layer: int) -> Held | None:
    """What the hand holds in roadmap layer `layer` (0: the free layer, nothing)."""
    spec = problem.layered.layers[layer].layer
    if spec.object is None:
        return None
    grasp = next(g for g in problem.pick.movable(spec.object).grasps if g.name == spec.grasp)
    return Held(spec.object, grasp.name, grasp.xyz, grasp.rpy)


def decode(problem: PickProblem, result: CpmpResult, *, resolution: float = DEFAULT_RESOLUTION,
           smooth: bool = True, theory_path: str | None = None,
           world_path: str | None = None, scene: PickScene | None = None) -> Decoded:
    """The trajectory of a found plan: for each step that grasps or releases, a path in the
    current layer to the grasp configuration (fine-checked, shortcut), then the layer
    change there (two waypoints with the same configuration: the transition). Segments are
    checked in `scene` (the replay's `PickScene`; a new one when None), at `resolution`."""
    if result.plan is None:
        raise MotionError("there is no plan to decode")
    layered = problem.layered
    own = scene is None
    scene = scene if scene is not None else PickScene(problem)
    decoder = _Decoder(problem, scene, resolution, smooth)
    moves = {m.id: m for m in problem.abstraction.moves}
    grasp_vertices = set(layered.grasp_vertex)
    try:
        current = 0  # shared vertex id (the start configuration is vertex 0)
        verts = layered.layers[0].roadmap.vertices
        waypoints = [Waypoint(tuple(float(x) for x in verts[0]), 0, None)]
        labels = [tuple(sorted(result.valuations[0]))]
        transitions: list[tuple[int, int, int]] = []
        layers = [0]
        held = [_held(problem, 0)]
        for motion in result.steps:
            k = motion.step
            layer = layers[-1]
            if motion.transition is None:
                layers.append(layer)
                continue
            lr = layered.layers[layer]
            points, grasp, crossing = _step_points(decoder, problem, result, k, layer, current,
                                                   moves[motion.transition], grasp_vertices)
            for q in points[1:] or points[-1:]:
                waypoints.append(Waypoint(tuple(float(x) for x in q), k, motion.action))
                labels.append(tuple(sorted(result.valuations[k - 1])))
                held.append(_held(problem, layer))
            if grasp is not None:
                waypoints.append(Waypoint(waypoints[-1].q, k, motion.action))
                current = layered.grasp_vertex[grasp]
                layers.append(layered.grasps[grasp].layer if layer == 0 else 0)
            else:
                assert crossing is not None
                q = lr.roadmap.vertices[crossing]
                waypoints.append(Waypoint(tuple(float(x) for x in q), k, motion.action))
                current = int(lr.base[crossing])
                layers.append(layer)
            labels.append(tuple(sorted(result.valuations[k])))
            transitions.append((k, len(waypoints) - 2, len(waypoints) - 1))
            held.append(_held(problem, layers[-1]))
        traj = Trajectory(
            joint_names=tuple(problem.world.robot.joint_names), waypoints=tuple(waypoints),
            plan=tuple(result.plan), theory=theory_path or str(problem.theory.path),
            world=world_path or str(problem.pick.world.file),
            transitions=tuple(transitions), labels=tuple(labels),
            held=tuple(held) if any(h is not None for h in held) else ())
        return Decoded(traj, tuple(layers), tuple(result.present), decoder.raw,
                       decoder.removed)
    finally:
        if own:
            scene.close()


def _step_points(decoder: _Decoder, problem: PickProblem, result: CpmpResult, k: int,
                 layer: int, current: int, move: Move,
                 grasp_vertices: set[int]) -> tuple[list[np.ndarray], int | None, int | None]:
    """Step `k`'s path in layer `layer` from the shared vertex `current`, smoothed: to a
    grasp configuration of the move's tag (a grasp or release; the grasp's index returned)
    or over one of the edges that change a [[label]] atom (the crossing vertex returned)."""
    layered = problem.layered
    lr = layered.layers[layer]
    before, after = result.present[k - 1], result.present[k]
    usable = decoder.usable(layer, result.valuations[k - 1], before)
    source = int(lr.local[current])
    was = decoder.world_labels(result.valuations[k - 1])
    grasp: int | None = None
    crossing: int | None = None
    if move.tag:  # a grasp or a release: the layer changes there
        candidates = decoder.grasps_for(layer, move.tag, move.target)
        at = {int(lr.local[layered.grasp_vertex[i]]): i for i in candidates}
        route = decoder.path(layer, source, set(at), usable, before, was)
        grasp = at[route[-1]]
    else:  # a [[label]] atom's change: over one of a transition's edges
        route, crossing = decoder.label_crossing(
            layer, move.target, source, usable, before | after,
            (was, decoder.world_labels(result.valuations[k])))
    decoder.raw += len(route) - 1
    points = [lr.roadmap.vertices[v] for v in route]
    # The approach (pre-grasp -> grasp) and the retreat from the last grasp are kept as they
    # are: the shortcut smooths the path between them.
    head = 1 if current in grasp_vertices and len(points) > 2 else 0
    tail = 1 if crossing is None and len(points) - head > 2 else 0
    middle = decoder.shortcut(layer, points[head:len(points) - tail], before, was)
    return points[:head] + middle + points[len(points) - tail:], grasp, crossing
