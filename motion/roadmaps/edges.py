"""The roadmap's edge checks: every edge at the resolution, in batches of interpolated
states (coarse to fine, an edge dropped at its first colliding state), over forked
processes or `Shards`; and the splitting of edges whose label changes more than once."""

from __future__ import annotations

import itertools
import multiprocessing
import os
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from motion.errors import MotionError
from motion.progress import Progress

if TYPE_CHECKING:
    from motion.checkers.collision import CollisionChecker
    from motion.roadmaps.roadmap import Shards


EDGE_BATCH_STATES = 131072  # interpolated states per collision batch (memory bound)
MAX_CHANGES = 2  # edge_changes saturates here: 2 means "two or more"


# --------------------------------------------------------------------------- edge checks


def check_edges(
    checker: CollisionChecker,
    vertices: np.ndarray,
    edges: np.ndarray,
    vertex_labels: np.ndarray,
    vertex_movable: np.ndarray,
    resolution: float,
    progress: bool | None = None,
    workers: int | None = None,
    shards: Shards | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Check every edge at `resolution` in batches of interpolated states.

    The states of edge (i, j) are those of `motion.checkers.collision.interpolate`: `n + 1` evenly
    spaced states with `n = max(1, ceil(max |q_j - q_i| / resolution))`; the end points are
    the vertices (already checked), so only the `n - 1` interior states are checked here.
    Returns `(static[E], movable_mask[E], changes[E], interior states checked)`.

    Large jobs are split over `workers` forked processes (default: `$CPMP_WORKERS`, else the
    usable CPUs, at most 2, when there are at least `PARALLEL_STATES` states); each batch is
    checked by the same code either way, so the result does not depend on the split. With
    `shards` the chunks run there instead (`Shards.submit_edges`, as `EdgePiece`s).
    """
    count = len(edges)
    static = np.zeros(count, dtype=bool)
    movable = np.zeros(count, dtype=np.int64)
    changes = np.zeros(count, dtype=np.int8)
    if count == 0:
        return static, movable, changes, 0
    u, v = edges[:, 0], edges[:, 1]
    movable[:] = vertex_movable[u] | vertex_movable[v]
    steps = edge_steps(vertices[u], vertices[v], resolution)
    interior = steps - 1
    total_states = int(interior.sum())
    # Edges without interior states: the label changes at most once, between the ends.
    changes[:] = (vertex_labels[u] != vertex_labels[v]).astype(np.int8)
    chunks = chunk_bounds(interior)
    job = EdgeJob(checker, vertices, u, v, steps, interior, vertex_labels)
    if shards is not None:
        results = _shard_chunks(shards, job, chunks)
    else:
        results = _run_chunks(job, chunks, _workers(workers, total_states))
    with Progress(total_states, "roadmap: edges", progress, unit="state") as bar:
        for first, stop, s_static, s_movable, s_changes in results:
            ids = slice(first, stop)
            static[ids] = s_static
            movable[ids] |= s_movable
            changes[ids] = np.where(interior[ids] > 0, s_changes, changes[ids])
            bar.update(int(interior[ids].sum()))
    return static, movable, changes, total_states


def edge_steps(a: np.ndarray, b: np.ndarray, resolution: float) -> np.ndarray:
    """The steps `n` of the edges from states `a[e]` to `b[e]`: `max(1, ceil(max |b - a| /
    resolution))`, as `motion.checkers.collision.interpolate` takes them."""
    if len(a) == 0:
        return np.zeros(0, dtype=np.int64)
    span = np.max(np.abs(b - a), axis=1)
    return np.maximum(1, np.ceil(span / resolution - 1e-12)).astype(np.int64)


def chunk_bounds(interior: np.ndarray, size: int | None = None) -> list[tuple[int, int]]:
    """Runs `(first, stop)` of consecutive edges whose interior states fit in one batch of
    `size` (default EDGE_BATCH_STATES; at least one edge per run)."""
    size = EDGE_BATCH_STATES if size is None else size
    count = len(interior)
    cumulative = np.cumsum(interior)
    chunks: list[tuple[int, int]] = []
    start = 0
    while start < count:
        base = int(cumulative[start - 1]) if start else 0
        stop = int(np.searchsorted(cumulative, base + size, side="right"))
        stop = min(max(stop, start + 1), count)
        chunks.append((start, stop))
        start = stop
    return chunks


def piece(job: EdgeJob, ids: np.ndarray | slice) -> EdgePiece:
    """The edges `ids` of `job` as a self-contained piece (their end states, steps and end
    labels), what a shard is sent to check them."""
    u, v = job.u[ids], job.v[ids]
    return EdgePiece(np.ascontiguousarray(job.vertices[u]), np.ascontiguousarray(job.vertices[v]),
                     job.steps[ids], job.labels[u], job.labels[v])


@dataclass(frozen=True, eq=False)
class EdgePiece:
    """Edges given by their end states `a[e]`, `b[e]` (steps and end labels too)."""

    a: np.ndarray
    b: np.ndarray
    steps: np.ndarray
    label_a: np.ndarray
    label_b: np.ndarray

    def job(self, checker: CollisionChecker) -> EdgeJob:
        """As an `EdgeJob` of its own: edge e from vertex e to vertex n + e."""
        n = len(self.a)
        ends = np.arange(n, dtype=np.int64)
        return EdgeJob(checker, np.concatenate([self.a, self.b]), ends, ends + n, self.steps,
                       self.steps - 1, np.concatenate([self.label_a, self.label_b]))


def check_piece(checker: CollisionChecker, part: EdgePiece
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`check_chunk` of every edge of `part`: per edge, the answers do not depend on the
    edges it is checked with (each state is checked on its own), so a piece gives what the
    same edges give in any chunk."""
    return check_chunk(part.job(checker), 0, len(part.a))


def _shard_chunks(shards: Shards, job: EdgeJob, chunks: list[tuple[int, int]]
                  ) -> Iterator[tuple[int, int, np.ndarray, np.ndarray, np.ndarray]]:
    handles = {shards.submit_edges(piece(job, slice(first, stop))): (first, stop)
               for first, stop in chunks}
    while handles:
        for handle in shards.ready(list(handles), wait=True):
            first, stop = handles.pop(handle)
            yield (first, stop, *shards.edges_result(handle))


PARALLEL_STATES = 1_000_000


def _workers(requested: int | None, states: int) -> int:
    if requested is None:
        env = os.environ.get("CPMP_WORKERS", "").strip()
        if env:
            try:
                requested = max(1, int(env))
            except ValueError:
                raise MotionError(f"CPMP_WORKERS must be a whole number, not {env!r}") from None
        elif states >= PARALLEL_STATES:
            try:
                requested = min(2, len(os.sched_getaffinity(0)))
            except AttributeError:  # pragma: no cover - not Linux
                requested = min(2, os.cpu_count() or 1)
        else:
            requested = 1
    if requested > 1 and "fork" not in multiprocessing.get_all_start_methods():
        return 1  # pragma: no cover - no fork (Windows): serial
    return max(1, requested)


@dataclass(frozen=True, eq=False)
class EdgeJob:
    checker: Any
    vertices: np.ndarray
    u: np.ndarray
    v: np.ndarray
    steps: np.ndarray
    interior: np.ndarray
    labels: np.ndarray


_JOB: EdgeJob | None = None  # the job forked workers inherit


def _run_chunks(
    job: EdgeJob, chunks: list[tuple[int, int]], workers: int
) -> Iterator[tuple[int, int, np.ndarray, np.ndarray, np.ndarray]]:
    if workers <= 1 or len(chunks) < 2:
        for first, stop in chunks:
            yield (first, stop, *check_chunk(job, first, stop))
        return
    global _JOB
    from concurrent.futures import ProcessPoolExecutor

    _JOB = job
    try:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            yield from pool.map(_forked_chunk, chunks)
    finally:
        _JOB = None


def _forked_chunk(bounds: tuple[int, int]) -> tuple[int, int, np.ndarray, np.ndarray, np.ndarray]:
    assert _JOB is not None
    first, stop = bounds
    return (first, stop, *check_chunk(_JOB, first, stop))


def check_chunk(job: EdgeJob, first: int, stop: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(static, movable mask, label changes) of edges first..stop-1 from their interior
    states (all False / 0 / 0 for edges without interior states).

    The states are checked coarse to fine (`bisection_ranks`: every edge's middle state
    first, then the quarter points, ...), in rounds of one batch each over all the edges
    still free (`ROUNDS`: ranks 0, 1-3, 4-15, then the rest). An edge drops out
    as soon as one of its states is found static, so a colliding edge usually costs a few
    states; an edge found free has had every state checked, and its movable mask and label
    changes are those of all its states. For an edge found static they are 0 (every caller
    drops such edges)."""
    size = stop - first
    static = np.zeros(size, dtype=bool)
    movable = np.zeros(size, dtype=np.int64)
    changes = np.zeros(size, dtype=np.int8)
    local = np.flatnonzero(job.interior[first:stop] > 0)
    if len(local) == 0:
        return static, movable, changes
    ids = local + first
    u, v = job.u[ids], job.v[ids]
    counts = job.interior[ids]
    owner = np.repeat(np.arange(len(ids)), counts)  # chunk-local edge of each state
    offsets = np.zeros(len(ids), dtype=np.int64)
    np.cumsum(counts[:-1], out=offsets[1:])
    k = np.arange(len(owner)) - offsets[owner] + 1  # 1 .. n-1 within its edge
    steps = job.steps[ids]
    rank = bisection_ranks(steps)[steps[owner], k]
    t = k * (1.0 / steps[owner])  # as np.linspace computes them
    a = job.vertices[u][owner]
    b = job.vertices[v][owner]
    states = a + t[:, None] * (b - a)
    s_movable = np.zeros(len(owner), dtype=np.int64)
    s_labels = np.zeros(len(owner), dtype=np.int64)
    hit = np.zeros(len(ids), dtype=bool)  # edges found static so far
    order = np.argsort(rank, kind="stable")  # coarse to fine, edges in order within a rank
    bounds = np.searchsorted(rank[order], ROUNDS + (int(rank.max()) + 1,))
    for lo, hi in itertools.pairwise(bounds.tolist()):
        pick = order[lo:hi]
        pick = pick[~hit[owner[pick]]]
        if len(pick):
            arrays = job.checker.contact_arrays(states[pick])
            s_movable[pick] = np.asarray(arrays.movable, dtype=np.int64)
            s_labels[pick] = np.asarray(arrays.labels, dtype=np.int64)
            hit[owner[pick[np.asarray(arrays.static, dtype=bool)]]] = True
    static[local] = hit
    movable[local] = np.where(hit, 0, np.bitwise_or.reduceat(s_movable, offsets))
    # label sequence: label(u), interior states..., label(v); count the changes
    previous = np.empty_like(s_labels)
    previous[1:] = s_labels[:-1]
    previous[offsets] = job.labels[u]
    flips = (s_labels != previous).astype(np.int64)
    last = s_labels[offsets + counts - 1]
    total = np.add.reduceat(flips, offsets) + (last != job.labels[v])
    changes[local] = np.where(hit, 0, np.minimum(total, MAX_CHANGES)).astype(np.int8)
    return static, movable, changes


ROUNDS = (0, 1, 4, 16)  # the first rank of each round of `check_chunk` (the last: the rest)


def bisection_ranks(steps: np.ndarray) -> np.ndarray:
    """`ranks[n, k]` for 1 <= k < n <= max(steps): the position of interior state k of an
    edge of n steps in coarse-to-fine order (the middle state first, then the middles of the
    two halves, ..., breadth first; ties to the lower half)."""
    top = int(steps.max())
    ranks = np.zeros((top + 1, max(top, 1)), dtype=np.int64)
    for n in np.unique(steps).tolist():
        queue = [(0, n)]  # open intervals (lo, hi) of states not yet ranked
        order = []
        while queue:
            nxt: list[tuple[int, int]] = []
            for lo, hi in queue:
                if hi - lo < 2:
                    continue
                mid = (lo + hi) // 2
                order.append(mid)
                nxt.extend(((lo, mid), (mid, hi)))
            queue = nxt
        ranks[n, order] = np.arange(len(order))
    return ranks


def split_label_edges(
    checker: CollisionChecker,
    vertices: np.ndarray,
    vlab: np.ndarray,
    vmov: np.ndarray,
    edges: np.ndarray,
    emov: np.ndarray,
    echanges: np.ndarray,
    resolution: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Split every valid edge whose label changes more than once along it.

    Such an edge passes through a valuation that neither end point has (the hand brushes a
    button on the way), so no single action explains it. Its checked states are grouped in
    runs of equal labels; the middle state of every run between the first and the last one
    becomes a new vertex, and the edge is replaced by the chain through them. Every new vertex
    is a checked, collision-free state of the edge; the new edges are checked again at
    `resolution` (their own interpolation), and one that still changes its label more than
    once stays in the graph marked so (extraction drops it). New vertices get ids after the
    existing ones, in edge order; edges are re-sorted. (`plan_splits`, then `apply_splits`:
    on shards each piece's edges are planned where they are checked.)
    """
    ambiguous = np.flatnonzero(echanges >= MAX_CHANGES)
    if len(ambiguous) == 0:
        return vertices, vlab, vmov, edges, emov, echanges, 0
    splits = plan_splits(checker, vertices, vlab, vmov, edges[ambiguous], resolution)
    return apply_splits(vertices, vlab, vmov, edges, emov, echanges, splits)


@dataclass(frozen=True, eq=False)
class Splits:
    """The splits of some edges (`plan_splits`), each a function of its edge alone: edge e
    gets `count[e]` new vertices (their states, labels, movable masks and static flags, in
    chain order) and `count[e] + 1` chain edges (u, n1), (n1, n2), ..., (v, n_last) with
    their `check_edges` answers (static, movable, changes)."""

    count: np.ndarray  # int64 [A]
    states: np.ndarray  # float64 [sum count, dof]
    labels: np.ndarray  # int64 [sum count]
    movable: np.ndarray  # int64 [sum count]
    bad: np.ndarray  # bool [sum count]: static (never: they are checked states)
    static: np.ndarray  # bool [sum count + A]
    emov: np.ndarray  # int64 [sum count + A]
    changes: np.ndarray  # int8 [sum count + A]

    def select(self, order: np.ndarray) -> Splits:
        """The splits of the edges `order` (indices into this one's edges), in that order."""
        chain = self.count + 1
        state_ids = _runs(np.concatenate([[0], np.cumsum(self.count)[:-1]]).astype(np.int64),
                          self.count, order)
        chain_ids = _runs(np.concatenate([[0], np.cumsum(chain)[:-1]]).astype(np.int64),
                          chain, order)
        return Splits(self.count[order], self.states[state_ids], self.labels[state_ids],
                      self.movable[state_ids], self.bad[state_ids], self.static[chain_ids],
                      self.emov[chain_ids], self.changes[chain_ids])

    @staticmethod
    def join(parts: list[Splits], dof: int) -> Splits:
        if not parts:
            return Splits(np.zeros(0, np.int64), np.zeros((0, dof)), np.zeros(0, np.int64),
                          np.zeros(0, np.int64), np.zeros(0, bool), np.zeros(0, bool),
                          np.zeros(0, np.int64), np.zeros(0, np.int8))
        fields = ("count", "states", "labels", "movable", "bad", "static", "emov", "changes")
        return Splits(*(np.concatenate([getattr(p, f) for p in parts]) for f in fields))


def _runs(starts: np.ndarray, lengths: np.ndarray, order: np.ndarray) -> np.ndarray:
    """The indices `starts[e] .. starts[e] + lengths[e] - 1` for e in `order`, in order."""
    sizes = lengths[order]
    base = np.repeat(starts[order] - np.concatenate([[0], np.cumsum(sizes)[:-1]]), sizes)
    return (base + np.arange(int(sizes.sum()))).astype(np.int64)


def plan_splits(checker: CollisionChecker, vertices: np.ndarray, vlab: np.ndarray,
                vmov: np.ndarray, pairs: np.ndarray, resolution: float) -> Splits:
    """The splits of the edges `pairs` (`split_label_edges`): their new vertices and chain
    edges, checked, each edge's a function of its end states and their labels alone."""
    from motion.checkers.collision import interpolate

    count = len(pairs)
    paths = [interpolate(vertices[u], vertices[v], resolution) for u, v in pairs.tolist()]
    interior = (np.concatenate([p[1:-1] for p in paths]) if count
                else np.zeros((0, vertices.shape[1])))
    labels = np.asarray(checker.contact_arrays(interior).labels, dtype=np.int64)
    new_states: list[np.ndarray] = []
    counts = np.zeros(count, dtype=np.int64)
    offset = 0
    for e, ((u, v), path) in enumerate(zip(pairs.tolist(), paths, strict=True)):
        inner = len(path) - 2
        sequence = [int(vlab[u]), *labels[offset:offset + inner].tolist(), int(vlab[v])]
        offset += inner
        starts = [0] + [k for k in range(1, len(sequence)) if sequence[k] != sequence[k - 1]]
        ends = starts[1:] + [len(sequence)]
        for first, stop in list(zip(starts, ends, strict=True))[1:-1]:
            new_states.append(path[(first + stop - 1) // 2])
            counts[e] += 1
    added = np.asarray(new_states, dtype=float).reshape(-1, vertices.shape[1])
    arrays = checker.contact_arrays(added)
    bad = np.asarray(arrays.static, dtype=bool)
    added_labels = np.asarray(arrays.labels, dtype=np.int64)
    added_movable = np.asarray(arrays.movable, dtype=np.int64)
    # the chains over local ids: ends u as e, v as count + e, the new states after them, each
    # chain edge in the direction its global ids give it (min first: new ids are the
    # largest, so the last edge runs from v to the last new vertex)
    us, vs = pairs.reshape(-1, 2).T
    local = np.concatenate([vertices[us], vertices[vs], added])
    local_labels = np.concatenate([vlab[us], vlab[vs], added_labels])
    local_movable = np.concatenate([vmov[us], vmov[vs], added_movable])
    chains: list[tuple[int, int]] = []
    next_id = 2 * count
    for e in range(count):
        nodes = list(range(next_id, next_id + int(counts[e])))
        next_id += len(nodes)
        if not nodes:  # pragma: no cover - an ambiguous edge always has a middle run
            chains.append((e, count + e))
            continue
        chains.append((e, nodes[0]))
        chains.extend(itertools.pairwise(nodes))
        chains.append((count + e, nodes[-1]))
    chain_pairs = np.asarray(chains, dtype=np.int64).reshape(-1, 2)
    static, emov, changes, _ = check_edges(checker, local, chain_pairs, local_labels,
                                           local_movable, resolution, workers=1)
    return Splits(counts, added, added_labels, added_movable, bad, static, emov, changes)


def apply_splits(
    vertices: np.ndarray,
    vlab: np.ndarray,
    vmov: np.ndarray,
    edges: np.ndarray,
    emov: np.ndarray,
    echanges: np.ndarray,
    splits: Splits,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """`split_label_edges` with its splits planned: `splits` are those of the edges with
    `echanges >= MAX_CHANGES`, in edge order."""
    ambiguous = np.flatnonzero(echanges >= MAX_CHANGES)
    if len(ambiguous) != len(splits.count):  # pragma: no cover - planned from the same edges
        raise MotionError("internal error: the edge splits do not match the edges")
    if len(ambiguous) == 0:
        return vertices, vlab, vmov, edges, emov, echanges, 0
    base = len(vertices)
    pairs: list[tuple[int, int]] = []
    next_id = base
    for e, c in zip(ambiguous.tolist(), splits.count.tolist(), strict=True):
        chain = [int(edges[e, 0]), *range(next_id, next_id + c), int(edges[e, 1])]
        next_id += c
        pairs.extend((min(a, b), max(a, b)) for a, b in itertools.pairwise(chain))
    pair_array = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    vertices = np.concatenate([vertices, splits.states])
    vlab = np.concatenate([vlab, splits.labels])
    vmov = np.concatenate([vmov, splits.movable])
    keep_pairs = ~splits.static
    bad = np.flatnonzero(splits.bad) + base
    if len(bad):  # pragma: no cover - defensive: drop edges to a state found static
        keep_pairs &= ~np.isin(pair_array, bad).any(axis=1)
    keep = np.ones(len(edges), dtype=bool)
    keep[ambiguous] = False
    edges = np.concatenate([edges[keep], pair_array[keep_pairs]])
    emov = np.concatenate([emov[keep], splits.emov[keep_pairs]])
    echanges = np.concatenate([echanges[keep], splits.changes[keep_pairs]])
    from motion.roadmaps.prm import pair_order

    order = pair_order(edges[:, 0], edges[:, 1], len(vertices))
    return vertices, vlab, vmov, edges[order], emov[order], echanges[order], len(ambiguous)
