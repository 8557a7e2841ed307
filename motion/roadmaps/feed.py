"""PRM's graph and its edge checks on shards while the samples come in (`GraphFeed`).

`motion.roadmaps.roadmap` builds on shards by handing each run of valid samples to a
`GraphFeed` as it is taken (`share`: sent once, where every worker can read it) and each
block of `motion.roadmaps.prm.blocks` as soon as its vertices are in (`add_block`). The feed
cuts a block into pieces of vertices (`GraphPiece`: about a batch of interpolated states
each, so that the workers stay balanced) and keeps a few in flight on the shards; a worker
computes the piece's edges (`motion.roadmaps.prm.block_edges`: each vertex joined to its k
nearest predecessors) and checks them in the same call (`check_graph_piece`). Each edge
depends on the vertices alone and each answer on its edge alone, so the arrays are those
of `prior_neighbour_edges` and `motion.roadmaps.edges.check_edges` of the local build.
"""

from __future__ import annotations

import math
from collections import deque
from typing import TYPE_CHECKING, Any

import numpy as np

from motion.errors import MotionError
from motion.progress import Progress
from motion.roadmaps.edges import MAX_CHANGES, Splits, check_edges, plan_splits
from motion.roadmaps.prm import block_edges, neighbour_counts, pair_order
from sitcalc.frozen import frozen

if TYPE_CHECKING:
    from motion.checkers.collision import CollisionChecker
    from motion.roadmaps.roadmap import Shards

STATES_PER_EDGE = 10  # the guess of interior states per edge before any piece is answered
MIN_PIECE = 64  # vertices per piece at least


@frozen
class GraphPiece:
    """The vertices `start + lo .. start + hi - 1` of block `[start, stop)` of a PRM graph
    (`planner`, `neighbours`) whose edges are checked at `resolution`."""

    start: int
    stop: int
    lo: int
    hi: int
    planner: str
    neighbours: int
    resolution: float
    split: bool = False  # plan the splits of its edges that brush a label, too


PieceAnswer = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, "Splits | None"]


def check_graph_piece(checker: CollisionChecker, points: np.ndarray, labels: np.ndarray,
                      movable: np.ndarray, piece: GraphPiece, trees: dict[int, Any] | None = None
                      ) -> PieceAnswer:
    """What a shard computes for `piece` from the vertices `points[:piece.stop]` (their
    labels and movable masks too): the other end j of each of the piece's edges (j, i), in
    the order of i (vertex i has k(i) edges), with `check_edges`' static flags, movable masks
    and label changes, the interior states checked, and (`piece.split`) the splits of its
    valid edges whose label changes more than once (`plan_splits`, in edge order; None when
    not asked). `trees`: see `block_edges`."""
    ks = neighbour_counts(piece.stop, piece.planner, piece.neighbours, points.shape[1])
    edges = block_edges(points, piece.start, piece.stop, ks, piece.lo, piece.hi, trees)
    static, emov, changes, states = check_edges(checker, points, edges, labels, movable,
                                                piece.resolution, progress=False, workers=1)
    splits = None
    if piece.split:
        ambiguous = edges[_ambiguous(static, changes)]
        splits = plan_splits(checker, points, labels, movable, ambiguous, piece.resolution)
    return edges[:, 0], static, emov, changes, states, splits


def _ambiguous(static: np.ndarray, changes: np.ndarray) -> np.ndarray:
    """The valid edges that `split_label_edges` splits."""
    return np.flatnonzero(~static & (changes >= MAX_CHANGES))


class GraphFeed:
    """The graph of a build on shards, block by block: `share` the vertices as they are
    taken, `add_block` a block once its vertices are shared, `collect` the answers that are
    in (sending more), `finish` waits for the rest and returns the sorted edges and their
    checks."""

    def __init__(self, shards: Shards, ks: np.ndarray, planner: str, neighbours: int,
                 resolution: float, split: bool, dof: int) -> None:
        self.shards = shards
        self.ks = ks
        self.offsets = np.zeros(len(ks) + 1, dtype=np.int64)  # vertex i's edges start there
        np.cumsum(ks, out=self.offsets[1:])
        total = int(self.offsets[-1])
        self.cols = np.empty(total, dtype=np.int64)  # edge (cols[e], i) in the order of i
        self.static = np.zeros(total, dtype=bool)
        self.emov = np.zeros(total, dtype=np.int64)
        self.changes = np.zeros(total, dtype=np.int8)
        self.planner, self.neighbours, self.resolution = planner, neighbours, resolution
        self.split, self.dof = split, dof
        self.splits: list[tuple[np.ndarray, Splits]] = []  # (edge ids, their splits)
        self.shared: list[Any] = []  # the shards' handles of the vertex runs shared
        self.covered: list[int] = []  # vertices shared up to each of them
        self.pieces: deque[GraphPiece] = deque()  # cut, not sent
        self.pending: dict[Any, GraphPiece] = {}  # handle -> piece
        self.states = 0  # interior states checked (answered pieces)
        self.answered = 0  # vertices of the answered pieces
        self.done_edges = 0
        self.bar: Progress | None = None

    def share(self, rows: np.ndarray, labels: np.ndarray, movable: np.ndarray) -> None:
        """The next vertices (in order), their labels and movable masks."""
        if len(rows):
            self.shared.append(self.shards.share(rows, labels, movable))
            self.covered.append((self.covered[-1] if self.covered else 0) + len(rows))

    def add_block(self, start: int, stop: int) -> None:
        """Block `[start, stop)`, its vertices shared, cut into pieces of about a batch of
        states at the states per vertex seen so far."""
        from motion.roadmaps.edges import EDGE_BATCH_STATES

        size = max(MIN_PIECE, round(EDGE_BATCH_STATES / self._states_per_vertex()))
        count = stop - start
        parts = max(1, math.ceil(count / size))
        bounds = np.linspace(0, count, parts + 1).round().astype(np.int64).tolist()
        for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
            if self.offsets[start + hi] > self.offsets[start + lo]:  # vertex 0 has no edges
                self.pieces.append(GraphPiece(start, stop, lo, hi, self.planner,
                                              self.neighbours, self.resolution, self.split))
        self._send()

    def _states_per_vertex(self) -> float:
        if self.answered:
            return max(1.0, self.states / self.answered)
        return max(1.0, STATES_PER_EDGE * float(self.ks.mean()) if len(self.ks) else 1.0)

    def _send(self) -> None:
        while self.pieces and len(self.pending) < max(2, self.shards.window):
            piece = self.pieces.popleft()
            runs = int(np.searchsorted(self.covered, piece.stop)) + 1  # runs holding stop
            guess = round((piece.hi - piece.lo) * self._states_per_vertex())
            handle = self.shards.submit_graph(self.shared[:runs], piece, guess)
            self.pending[handle] = piece

    def collect(self, wait: bool, also: Any = None) -> bool:
        """Take in the answers that are in (waiting for one when `wait`: of a piece, or of
        the call `also`, which is not the feed's) and send more pieces; whether `also` is
        answered."""
        handles = list(self.pending) + ([] if also is None else [also])
        if not handles:
            return False
        answered = False
        for handle in self.shards.ready(handles, wait):
            if also is not None and handle == also:
                answered = True
                continue
            piece = self.pending.pop(handle)
            cols, static, emov, changes, states, splits = self.shards.graph_result(handle)
            ids = slice(int(self.offsets[piece.start + piece.lo]),
                        int(self.offsets[piece.start + piece.hi]))
            if len(cols) != ids.stop - ids.start:  # pragma: no cover - k(i) edges per vertex
                raise MotionError("internal error: a graph piece has the wrong edge count")
            self.cols[ids], self.static[ids] = cols, static
            self.emov[ids], self.changes[ids] = emov, changes
            self.states += states
            if splits is not None:
                self.splits.append((_ambiguous(static, changes) + ids.start, splits))
            self.answered += piece.hi - piece.lo
            self.done_edges += len(cols)
            if self.bar is not None:
                self.bar.update(len(cols))
        self._send()
        return answered

    def finish(self, progress: bool | None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, Splits | None]:
        """(edges, static, movable, changes, interior states, splits), the edges sorted, the
        splits (when asked) those of the valid edges to split, in the sorted order."""
        self._send()
        with Progress(len(self.cols), "roadmap: edges", progress, unit="edge") as bar:
            bar.update(self.done_edges)
            self.bar = bar
            while self.pending:
                self.collect(wait=True)
            self.bar = None
        if self.done_edges != len(self.cols):  # pragma: no cover - every piece is sent
            raise MotionError("internal error: graph pieces were not answered")
        rows = np.repeat(np.arange(len(self.ks), dtype=np.int64), self.ks)
        order = pair_order(self.cols, rows, len(self.ks))
        edges = np.stack([self.cols[order], rows[order]], axis=1)
        splits = None
        if self.split:
            position = np.empty(len(order), dtype=np.int64)  # an edge's place, sorted
            position[order] = np.arange(len(order))
            ids = np.concatenate([i for i, _ in self.splits] or [np.zeros(0, np.int64)])
            joined = Splits.join([p for _, p in self.splits], self.dof)
            splits = joined.select(np.argsort(position[ids]))
        return (edges, self.static[order], self.emov[order], self.changes[order], self.states,
                splits)
