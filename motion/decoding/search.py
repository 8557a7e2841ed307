"""Shortest paths on a roadmap: A* over joint-space edge lengths, in plain Python and numpy.

The decoders (motion/decoding/localplan.py, motion/pickplace/pick.py) search a roadmap of up to
~80,000 vertices and ~800,000 edges once or twice per plan step, from the robot's configuration to
the nearest of a set of goal vertices (the start vertices of a transition's arcs, each with
the length of its arc added). Dijkstra settles most of the free space when the goal is far;
A* with the joint-space distance to the nearest goal (plus that goal's cost) as heuristic
settles a few thousand vertices at most on the phone, without scipy's import.

The heuristic is admissible and consistent (edge weights are the joint-space lengths of the
edges: the triangle inequality), shrunk by a relative 1e-9 so that rounding cannot make it
overestimate; a vertex reached again more cheaply is reopened. The answer is therefore the
shortest path (among equal totals the smallest goal vertex id), the same as an unbounded
Dijkstra's. Everything is deterministic: the heap orders by (estimate, vertex id).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sitcalc.frozen import frozen

MIN_WEIGHT = 1e-12  # coincident samples: a zero-length edge still costs something
_SHRINK = 1.0 - 1e-9  # keeps the heuristic below the true distance despite rounding
STEP = 0.1  # radians: the estimates expanded together in one batch


@frozen
class Adjacency:
    """Both directions of an undirected edge list `edges[k] = (i, j)`, `i < j`, sorted
    lexicographically (as `motion.roadmaps.roadmap.Roadmap.edges` is): vertex u's neighbours are
    `edges[fwd_ptr[u]:fwd_ptr[u+1], 1]` (edges from u upwards) and
    `back_from[back_ptr[u]:back_ptr[u+1]]` (edges `back_edge[...]` into u from below)."""

    edges: np.ndarray  # int [E, 2]
    fwd_ptr: np.ndarray  # int [V+1]
    back_ptr: np.ndarray  # int [V+1]
    back_edge: np.ndarray  # int [E]: edge ids ordered by their second vertex
    back_from: np.ndarray  # int [E]: their first vertex

    @classmethod
    def of(cls, num_vertices: int, edges: np.ndarray) -> Adjacency:
        edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        if len(edges) and not bool(np.all(edges[:, 0] < edges[:, 1])):
            raise ValueError("edges must be (i, j) pairs with i < j")
        first, second = edges[:, 0], edges[:, 1]
        if len(edges) > 1 and not bool(np.all(np.diff(first) >= 0)):
            raise ValueError("edges must be sorted by their first vertex")
        span = np.arange(num_vertices + 1)
        order = _stable_order(second, num_vertices)
        return cls(
            edges=edges,
            fwd_ptr=np.searchsorted(first, span),
            back_ptr=np.searchsorted(second[order], span),
            back_edge=order,
            back_from=first[order],
        )

    def gather(self, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every edge at `vertices`: (the vertex, its neighbour, the edge id), forward edges
        first."""
        lo, hi = self.fwd_ptr[vertices], self.fwd_ptr[vertices + 1]
        fwd = _ranges(lo, hi)
        blo, bhi = self.back_ptr[vertices], self.back_ptr[vertices + 1]
        back = _ranges(blo, bhi)
        owner = np.concatenate([np.repeat(vertices, hi - lo), np.repeat(vertices, bhi - blo)])
        near = np.concatenate([self.edges[fwd, 1], self.back_from[back]])
        ids = np.concatenate([fwd, self.back_edge[back]])
        return owner, near, ids


def _ranges(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The concatenation of `arange(lo[k], hi[k])` over k."""
    lengths = hi - lo
    total = int(lengths.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    starts = np.cumsum(lengths) - lengths  # where each range begins in the output
    return np.arange(total) - np.repeat(starts - lo, lengths)


def _stable_order(keys: np.ndarray, bound: int) -> np.ndarray:
    """`np.argsort(keys, kind="stable")` for keys in [0, bound): two stable 16-bit passes
    (numpy sorts 16-bit keys by radix), several times faster on 800,000 edges."""
    if bound <= 1 << 16:
        return np.argsort(keys.astype(np.uint16), kind="stable")
    if bound > 1 << 32:
        return np.argsort(keys, kind="stable")
    order = np.argsort((keys & 0xFFFF).astype(np.uint16), kind="stable")
    return order[np.argsort((keys[order] >> 16).astype(np.uint16), kind="stable")]


def shortest_path(adjacency: Adjacency, points: np.ndarray, source: int,
                  goals: Mapping[int, float], allowed: np.ndarray, *, step: float = STEP
                  ) -> tuple[list[int], int, float] | None:
    """The path `[source, ..., goal]` minimising its joint-space length plus `goals[goal]`
    over the edges with `allowed[edge]`, with its goal and total; None when no goal is
    reachable. `points[v]` is vertex v's configuration.

    A* expanding, in one vectorised batch, every open vertex whose estimate is within `step`
    of the smallest (label-correcting: a vertex reached again more cheaply is opened again),
    until every open estimate exceeds the best total found: the result does not depend on
    `step`, only the number of batches does."""
    if not goals:
        return None
    goal_ids = np.asarray(sorted(goals), dtype=np.int64)
    goal_cost = np.asarray([float(goals[int(g)]) for g in goal_ids])
    goal_q = points[goal_ids]
    n = len(points)
    is_goal = np.zeros(n, dtype=bool)
    is_goal[goal_ids] = True
    cost_at = np.zeros(n)
    cost_at[goal_ids] = goal_cost

    def estimate(vs: np.ndarray) -> np.ndarray:
        out = np.empty(len(vs))
        chunk = max(1, 200_000 // max(1, len(goal_ids) * points.shape[1]))
        for lo in range(0, len(vs), chunk):
            part = points[vs[lo:lo + chunk]]
            d = np.sqrt(((part[:, None, :] - goal_q[None, :, :]) ** 2).sum(axis=2))
            out[lo:lo + chunk] = (d + goal_cost[None, :]).min(axis=1) * _SHRINK
        return out

    g = np.full(n, np.inf)
    f = np.full(n, np.inf)  # estimates of the open vertices, inf elsewhere
    h = np.full(n, np.nan)
    pred = np.full(n, -1, dtype=np.int64)
    g[source] = 0.0
    h[source] = estimate(np.asarray([source]))[0]
    f[source] = h[source]
    best, best_goal = np.inf, -1
    while True:
        low = float(f.min())
        if low == np.inf or low > best:  # none open, or every estimate exceeds the best
            break
        batch = np.flatnonzero(f <= low + step)
        f[batch] = np.inf
        goal_batch = batch[is_goal[batch]]
        if len(goal_batch):
            totals = g[goal_batch] + cost_at[goal_batch]
            k = int(np.lexsort((goal_batch, totals))[0])
            if totals[k] < best or (totals[k] == best and goal_batch[k] < best_goal):
                best, best_goal = float(totals[k]), int(goal_batch[k])
        owner, near, ids = adjacency.gather(batch)
        keep = allowed[ids]
        owner, near = owner[keep], near[keep]
        if not len(near):
            continue
        weight = np.maximum(np.sqrt(((points[near] - points[owner]) ** 2).sum(axis=1)),
                            MIN_WEIGHT)
        reached = g[owner] + weight
        better = reached < g[near]
        if not better.any():
            continue
        owner, near, reached = owner[better], near[better], reached[better]
        # the cheapest way into each vertex (ties: the smallest predecessor)
        order = np.lexsort((owner, reached, near))
        near, owner, reached = near[order], owner[order], reached[order]
        first = np.ones(len(near), dtype=bool)
        first[1:] = near[1:] != near[:-1]
        near, owner, reached = near[first], owner[first], reached[first]
        g[near] = reached
        pred[near] = owner
        fresh = near[np.isnan(h[near])]
        if len(fresh):
            h[fresh] = estimate(fresh)
        f[near] = reached + h[near]
    if best_goal < 0:
        return None
    path = [best_goal]
    while path[-1] != source:
        path.append(int(pred[path[-1]]))
    path.reverse()
    return path, best_goal, best
