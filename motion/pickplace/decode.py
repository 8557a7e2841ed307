"""Decoding a pick-and-place plan (`decode`): per grasping or releasing step a path in the
current layer to the grasp configuration, fine-checked and shortcut, then the layer change
(docs/pick.md, "Decoding")."""

from __future__ import annotations

import heapq
import math
from typing import Any

import numpy as np

from motion.decoding.trajectory import Held, Trajectory, Waypoint
from motion.errors import MotionError
from motion.extraction.extract import asp_atom
from motion.pickplace.problem import DEFAULT_RESOLUTION, PickProblem, layer_of_region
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
    def __init__(self, problem: PickProblem, resolution: float, smooth: bool) -> None:
        self.problem = problem
        self.resolution = resolution
        self.smooth = smooth
        self.checkers: dict[int, Any] = {}
        self.raw = 0
        self.removed = 0

    def checker(self, layer: int) -> Any:
        if layer not in self.checkers:
            from motion.checkers import make_checker

            world = self.problem.layered.layers[layer].layer.world
            self.checkers[layer] = make_checker(world, self.problem.backend)
        return self.checkers[layer]

    def close(self) -> None:
        for checker in self.checkers.values():
            checker.close()

    def usable(self, layer: int, valuation: frozenset[str], present: frozenset[str]
               ) -> np.ndarray:
        """Per vertex of the layer: its region is usable (label and obstacles)."""
        lr = self.problem.layered.layers[layer]
        ex = self.problem.extractions[layer]
        extra = set() if lr.layer.label is None else {asp_atom(lr.layer.label)}
        held = {asp_atom(a) for a in valuation if a.startswith("holding(")}
        ok = np.array([set(r.label) | extra == held and not (set(r.blocked) & present)
                       for r in ex.regions] + [False], dtype=bool)
        return ok[ex.map.vertex_region]  # -1 (pruned) picks the final False

    def segment_ok(self, layer: int, qa: np.ndarray, qb: np.ndarray,
                   present: frozenset[str]) -> bool:
        contact = self.checker(layer).edge_contacts(qa, qb, self.resolution)
        return not contact.static and not (set(contact.movable) & present)

    def path(self, layer: int, source: int, target: int, usable: np.ndarray,
             present: frozenset[str]) -> list[int]:
        """Shortest joint-space path in the layer (local ids) whose edges pass the fine
        check; edges that fail it are removed and the search repeated."""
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
            route = _dijkstra(rm.num_vertices, pairs, weight, source, target, removed)
            if route is None:
                raise MotionError(f"decoding: no path in layer {layer} from vertex {source} to "
                                  f"{target} (the facts promised one)")
            bad = next(((a, b) for a, b in zip(route, route[1:], strict=False)
                        if not self.segment_ok(layer, rm.vertices[a], rm.vertices[b], present)),
                       None)
            if bad is None:
                return route
            removed.add((min(bad), max(bad)))
            self.removed += 1

    def shortcut(self, layer: int, points: list[np.ndarray], present: frozenset[str]
                 ) -> list[np.ndarray]:
        if not self.smooth or len(points) < 3:
            return points
        out = [points[0]]
        i = 0
        while i < len(points) - 1:
            j = len(points) - 1
            while j > i + 1 and not self.segment_ok(layer, points[i], points[j], present):
                j -= 1
            out.append(points[j])
            i = j
        return out


def _dijkstra(n: int, pairs: np.ndarray, weight: np.ndarray, source: int, target: int,
              removed: set[tuple[int, int]]) -> list[int] | None:
    """Shortest path over undirected edges `pairs` (weights `weight`), without `removed`."""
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
        if u == target:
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
           world_path: str | None = None) -> Decoded:
    """The trajectory of a found plan: for each step that grasps or releases, a path in the
    current layer to the grasp configuration (fine-checked, shortcut), then the layer
    change there (two waypoints with the same configuration: the transition)."""
    if result.plan is None:
        raise MotionError("there is no plan to decode")
    layered = problem.layered
    decoder = _Decoder(problem, resolution, smooth)
    grasp_of = {f"gp{i}": i for i in range(len(layered.grasps))}
    grasp_of.update({f"gr{i}": i for i in range(len(layered.grasps))})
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
            if motion.transition not in grasp_of:
                raise MotionError(f"decoding: transition {motion.transition} is not a grasp")
            index = grasp_of[motion.transition]
            target = layered.grasp_vertex[index]
            lr = layered.layers[layer]
            usable = decoder.usable(layer, result.valuations[k - 1], result.present[k - 1])
            route = decoder.path(layer, int(lr.local[current]), int(lr.local[target]), usable,
                                 result.present[k - 1])
            decoder.raw += len(route) - 1
            points = [lr.roadmap.vertices[v] for v in route]
            # The approach (pre-grasp -> grasp) and the retreat from the last grasp are kept
            # as they are: the shortcut smooths the path between them.
            head = 1 if current in grasp_vertices and len(points) > 2 else 0
            tail = 1 if len(points) - head > 2 else 0
            middle = decoder.shortcut(layer, points[head:len(points) - tail],
                                      result.present[k - 1])
            points = points[:head] + middle + points[len(points) - tail:]
            for q in points[1:] or points[-1:]:
                waypoints.append(Waypoint(tuple(float(x) for x in q), k, motion.action))
                labels.append(tuple(sorted(result.valuations[k - 1])))
                held.append(_held(problem, layer))
            waypoints.append(Waypoint(waypoints[-1].q, k, motion.action))
            labels.append(tuple(sorted(result.valuations[k])))
            transitions.append((k, len(waypoints) - 2, len(waypoints) - 1))
            current = target
            layers.append(layer_of_region(motion.region))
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
        decoder.close()
