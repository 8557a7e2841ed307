"""PRM's graph in batch (motion/roadmaps/prm.py) against OMPL's own growth of the same vertices."""

from __future__ import annotations

import numpy as np
import pytest

from motion.roadmaps import roadmap as rm
from motion.roadmaps.ompl_prm import grow_with_ompl
from motion.roadmaps.prm import neighbour_counts, prior_neighbour_edges


class _Free:
    """Every state valid: the graph is then PRM's alone."""

    def __init__(self, dof: int) -> None:
        self.dof = dof

    def contact_arrays(self, qs: np.ndarray) -> object:
        class Contact:
            static = np.zeros(len(qs), dtype=bool)

        return Contact()


def _ompl_graph(planner: str, count: int, dof: int, neighbours: int,
                seed: int) -> tuple[np.ndarray, np.ndarray]:
    lower, upper = -np.pi * np.ones(dof), np.pi * np.ones(dof)
    settings = rm.Settings(planner=planner, vertices=count, neighbours=neighbours, seed=seed)
    source = rm.SampleSource(_Free(dof), lower, upper, np.zeros(dof), seed, True)
    return grow_with_ompl(dof, lower, upper, settings, source, None, False)


@pytest.mark.parametrize(("planner", "count", "dof", "neighbours"), [
    ("prm", 3000, 5, 10),
    ("prm", 3000, 2, 3),
    ("prm", 2000, 9, 10),
    ("prmstar", 3000, 5, 10),
    ("prmstar", 2000, 7, 10),
    ("prm", 700, 3, 300),  # more neighbours than the first block holds
])
def test_batch_graph_equals_ompls_growth(planner: str, count: int, dof: int,
                                         neighbours: int) -> None:
    vertices, edges = _ompl_graph(planner, count, dof, neighbours, seed=3)
    counts = neighbour_counts(len(vertices), planner, neighbours, dof)
    batch = prior_neighbour_edges(vertices, counts)
    assert len(edges) > count
    assert batch.shape == edges.shape
    assert np.array_equal(batch, edges)


def test_neighbour_counts() -> None:
    assert neighbour_counts(5, "prm", 3, 4).tolist() == [0, 1, 2, 3, 3]
    star = neighbour_counts(1000, "prmstar", 10, 2)
    assert star[0] == 0 and star[1] == 1  # ceil((e + e/2) ln 2) = 3, capped by 1 predecessor
    assert star[999] == int(np.ceil((np.e + np.e / 2) * np.log(1000)))


def test_each_vertex_keeps_its_nearest_predecessors() -> None:
    rng = np.random.default_rng(7)
    points = rng.uniform(0, 1, size=(1200, 3))
    counts = neighbour_counts(len(points), "prm", 4, 3)
    edges = prior_neighbour_edges(points, counts)
    for i in (0, 1, 5, 255, 256, 257, 700, 1199):
        mine = sorted(edges[edges[:, 1] == i, 0].tolist())
        dist = np.linalg.norm(points[:i] - points[i], axis=1)
        assert mine == sorted(np.argsort(dist)[:min(4, i)].tolist())
