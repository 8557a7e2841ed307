"""motion/decoding/search.py: the decoders' A* against a plain Dijkstra on random roadmap-like
graphs."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from motion.decoding.search import Adjacency, _stable_order, shortest_path


def random_graph(seed: int, n: int = 300, dof: int = 3, degree: int = 6
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Points in a cube, each joined to its nearest neighbours (as a PRM joins them)."""
    rng = np.random.default_rng(seed)
    points = rng.uniform(-1.0, 1.0, size=(n, dof))
    d = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
    pairs = set()
    for i in range(n):
        for j in np.argsort(d[i])[1:degree + 1]:
            pairs.add((min(i, int(j)), max(i, int(j))))
    return points, np.asarray(sorted(pairs), dtype=np.int64)


def reference(points: np.ndarray, edges: np.ndarray, source: int, goals: dict[int, float],
              allowed: np.ndarray) -> float:
    """The least path length plus goal cost (a heap Dijkstra over the allowed edges)."""
    out: dict[int, list[tuple[int, float]]] = {}
    for k, (a, b) in enumerate(edges.tolist()):
        if allowed[k]:
            w = max(math.dist(points[a], points[b]), 1e-12)
            out.setdefault(a, []).append((b, w))
            out.setdefault(b, []).append((a, w))
    dist = {source: 0.0}
    heap = [(0.0, source)]
    best = math.inf
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        if u in goals:
            best = min(best, d + goals[u])
        for v, w in out.get(u, ()):
            if d + w < dist.get(v, math.inf):
                dist[v] = d + w
                heapq.heappush(heap, (d + w, v))
    return best


def path_length(points: np.ndarray, path: list[int]) -> float:
    return sum(math.dist(points[a], points[b]) for a, b in zip(path, path[1:], strict=False))


@pytest.mark.parametrize("seed", range(12))
def test_shortest_path_matches_dijkstra(seed: int) -> None:
    points, edges = random_graph(seed)
    rng = np.random.default_rng(100 + seed)
    adjacency = Adjacency.of(len(points), edges)
    allowed = rng.random(len(edges)) < 0.8
    keys = {(int(a), int(b)): k for k, (a, b) in enumerate(edges.tolist())}
    for _ in range(5):
        source = int(rng.integers(len(points)))
        chosen = rng.choice(len(points), size=int(rng.integers(1, 30)), replace=False)
        goals = {int(g): float(rng.uniform(0.0, 0.5)) for g in chosen}
        expected = reference(points, edges, source, goals, allowed)
        found = shortest_path(adjacency, points, source, goals, allowed)
        if math.isinf(expected):
            assert found is None
            continue
        assert found is not None
        path, goal, total = found
        assert path[0] == source and path[-1] == goal and goal in goals
        for a, b in zip(path, path[1:], strict=False):  # every step is an allowed edge
            assert allowed[keys[(min(a, b), max(a, b))]]
        assert total == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert path_length(points, path) + goals[goal] == pytest.approx(total, rel=1e-9)
        # the batch width changes how many batches run, never the answer
        for step in (0.0, 0.03, 1.0, 10.0):
            assert shortest_path(adjacency, points, source, goals, allowed, step=step) == found


def test_unreachable_and_trivial() -> None:
    points = np.asarray([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [5.0, 5.0]])
    edges = np.asarray([[0, 1], [1, 2]])
    adjacency = Adjacency.of(4, edges)
    allowed = np.ones(2, dtype=bool)
    assert shortest_path(adjacency, points, 0, {3: 0.0}, allowed) is None
    assert shortest_path(adjacency, points, 0, {}, allowed) is None
    assert shortest_path(adjacency, points, 0, {0: 0.25}, allowed) == ([0], 0, 0.25)
    assert shortest_path(adjacency, points, 0, {2: 0.0, 1: 5.0}, allowed) == ([0, 1, 2], 2, 2.0)
    # an edge left out: the far goal is cut off
    assert shortest_path(adjacency, points, 0, {2: 0.0}, np.asarray([True, False])) is None
    # equal totals: the smallest goal vertex
    assert shortest_path(adjacency, points, 1, {0: 0.0, 2: 0.0}, allowed) == ([1, 0], 0, 1.0)


def test_adjacency_lists_both_directions() -> None:
    points, edges = random_graph(3, n=120)
    adjacency = Adjacency.of(len(points), edges)
    for u in range(len(points)):
        owner, near, ids = adjacency.gather(np.asarray([u]))
        assert set(owner.tolist()) <= {u}
        expected = {(int(b) if a == u else int(a), k) for k, (a, b) in enumerate(edges.tolist())
                    if u in (a, b)}
        assert set(zip(near.tolist(), ids.tolist(), strict=True)) == expected
    with pytest.raises(ValueError):
        Adjacency.of(3, np.asarray([[1, 0]]))
    with pytest.raises(ValueError):
        Adjacency.of(3, np.asarray([[1, 2], [0, 1]]))


@pytest.mark.parametrize("bound", [10, 70_000, 300_000])
def test_stable_order_is_a_stable_argsort(bound: int) -> None:
    keys = np.random.default_rng(bound).integers(0, bound, size=50_000)
    assert np.array_equal(_stable_order(keys, bound), np.argsort(keys, kind="stable"))
