"""The edges of a roadmap checked on shards while the graph grows (`EdgeFeed`).

`motion.roadmaps.roadmap` builds on shards by computing the PRM graph block by block as the
sample checks come in (`motion.roadmaps.prm.blocks`); each block's edges are handed to an
`EdgeFeed`, which cuts the edges with interior states into pieces of a batch of states
(`motion.roadmaps.edges.chunk_bounds`), keeps a few of them in flight on the shards, and
puts every answer in its edge's place. Each edge's answer depends on the edge alone, so the
arrays are those of `motion.roadmaps.edges.check_edges` over the sorted edges.
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING, Any

import numpy as np

from motion.errors import MotionError
from motion.progress import Progress
from motion.roadmaps.edges import EdgePiece, chunk_bounds, edge_steps

if TYPE_CHECKING:
    from motion.roadmaps.roadmap import Shards


class EdgeFeed:
    """The edges of a graph that grows block by block, checked on shards as they come:
    `add` a block's edges, `collect` the answers that are in (sending more), `finish` waits
    for the rest and returns everything in the graph's order (edges sorted)."""

    def __init__(self, shards: Shards, points: np.ndarray, labels: np.ndarray,
                 movable: np.ndarray, resolution: float, total: int) -> None:
        self.shards = shards
        self.points, self.labels, self.movable = points, labels, movable
        self.resolution = resolution
        self.edges = np.empty((total, 2), dtype=np.int64)
        self.steps = np.empty(total, dtype=np.int64)
        self.static = np.zeros(total, dtype=bool)
        self.emov = np.zeros(total, dtype=np.int64)
        self.changes = np.zeros(total, dtype=np.int8)
        self.count = 0  # edges added
        self.waiting: list[np.ndarray] = []  # ids of edges with interior states, not sent
        self.waiting_states = 0
        self.pieces: deque[np.ndarray] = deque()  # cut, not sent
        self.pending: dict[Any, np.ndarray] = {}  # handle -> ids
        self.done_states = 0
        self.bar: Progress | None = None

    def add(self, edges: np.ndarray) -> None:
        first, stop = self.count, self.count + len(edges)
        if stop > len(self.edges):  # pragma: no cover - k nearest means k edges per vertex
            raise MotionError("internal error: the graph has more edges than neighbours")
        self.edges[first:stop] = edges
        u, v = edges[:, 0], edges[:, 1]
        steps = edge_steps(self.points[u], self.points[v], self.resolution)
        self.steps[first:stop] = steps
        self.emov[first:stop] = self.movable[u] | self.movable[v]
        self.changes[first:stop] = self.labels[u] != self.labels[v]
        self.count = stop
        inner = np.flatnonzero(steps > 1) + first
        if len(inner):
            self.waiting.append(inner)
            self.waiting_states += int((self.steps[inner] - 1).sum())
        self._cut(final=False)
        self._send()

    def _cut(self, final: bool) -> None:
        """The waiting edges in runs of a batch of states (`chunk_bounds`), the last run
        kept back for more edges unless `final`."""
        if not self.waiting or (not final and self.waiting_states < edge_batch_states()):
            return
        ids = np.concatenate(self.waiting)
        runs = chunk_bounds(self.steps[ids] - 1)
        if not final and len(runs) > 1:
            rest = runs.pop()[0]
            self.waiting = [ids[rest:]]
            self.waiting_states = int((self.steps[ids[rest:]] - 1).sum())
        else:
            self.waiting, self.waiting_states = [], 0
        self.pieces.extend(ids[a:b] for a, b in runs)

    def _send(self) -> None:
        while self.pieces and len(self.pending) < max(2, self.shards.window):
            ids = self.pieces.popleft()
            u, v = self.edges[ids, 0], self.edges[ids, 1]
            part = EdgePiece(self.points[u], self.points[v], self.steps[ids], self.labels[u],
                             self.labels[v])
            self.pending[self.shards.submit_edges(part)] = ids

    def collect(self, wait: bool) -> None:
        if not self.pending:
            return
        for handle in self.shards.ready(list(self.pending), wait):
            ids = self.pending.pop(handle)
            static, movable, changes = self.shards.edges_result(handle)
            self.static[ids] = static
            self.emov[ids] |= movable
            self.changes[ids] = changes
            states = int((self.steps[ids] - 1).sum())
            self.done_states += states
            if self.bar is not None:
                self.bar.update(states)
        self._send()

    def finish(self, progress: bool | None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
        """(edges, static, movable, changes, interior states), the edges sorted."""
        if self.count != len(self.edges):  # pragma: no cover - see add
            raise MotionError("internal error: the graph has fewer edges than neighbours")
        self._cut(final=True)
        self._send()
        total = int((self.steps - 1).sum())
        with Progress(total, "roadmap: edges", progress, unit="state") as bar:
            bar.update(self.done_states)
            self.bar = bar
            while self.pending:
                self.collect(wait=True)
            self.bar = None
        order = np.lexsort((self.edges[:, 1], self.edges[:, 0]))
        return (self.edges[order], self.static[order], self.emov[order], self.changes[order],
                total)


def edge_batch_states() -> int:
    """`motion.roadmaps.edges.EDGE_BATCH_STATES` as it is now (tests change it)."""
    from motion.roadmaps import edges

    return int(edges.EDGE_BATCH_STATES)
