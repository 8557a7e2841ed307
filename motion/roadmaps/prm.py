"""PRM's graph in batch: every vertex joined to its k nearest predecessors.

OMPL's `PRM::growRoadmap` adds milestones one at a time; each new milestone `m` is offered an
edge to each of the k nearest milestones already in the roadmap (`KStrategy`: k fixed, the
`neighbours` setting; `KStarStrategy` for PRM*: k = ceil((e + e/d) log n) with n the milestone
count including `m`), and with the edge checks deferred every offer becomes an edge. So once
the vertices and their order are known, the graph is a function of them alone:

    edges = {(j, i) : j < i, j among the k(i) nearest of vertices[:i]}   (Euclidean distance)

`prior_neighbour_edges` computes that set with scipy's k-d tree in blocks instead of one
nearest-neighbour query per vertex from Python callbacks: for a block of vertices
`[s, e)`, a tree over the prefix `vertices[:s]` gives each vertex's k nearest prefix vertices
and so a radius that holds every nearer vertex; a tree over the block itself then finds the
block's own predecessors within that radius. Merging the two candidate lists per vertex and
keeping the k nearest is exact. tests/test_prm.py compares the result with OMPL's own growth.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

BLOCK = 4096  # vertices per block (the prefix tree is rebuilt once per block)
FIRST = 256  # the first vertices are compared with each other directly


def neighbour_counts(count: int, planner: str, neighbours: int, dof: int) -> np.ndarray:
    """k(i) for vertices 0..count-1: how many predecessors each one is offered to."""
    if planner == "prmstar":
        constant = math.e + math.e / dof
        n = np.arange(1, count + 1, dtype=np.float64)  # milestones, the new one included
        k = np.ceil(constant * np.log(n)).astype(np.int64)
    else:
        k = np.full(count, int(neighbours), dtype=np.int64)
    return np.minimum(k, np.arange(count, dtype=np.int64))  # vertex i has i predecessors


def prior_neighbour_edges(points: np.ndarray, ks: np.ndarray) -> np.ndarray:
    """Edges (j, i), j < i, from each vertex i to its ks[i] nearest among points[:i];
    sorted lexicographically, int64 [E, 2]."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    parts = [block_edges(points, start, stop, ks) for start, stop in blocks(len(points))]
    edges = np.concatenate(parts) if parts else np.empty((0, 2), dtype=np.int64)
    return edges[pair_order(edges[:, 0], edges[:, 1], len(points))]


def pair_order(first: np.ndarray, second: np.ndarray, count: int) -> np.ndarray:
    """The order that sorts distinct pairs (first[e], second[e]) of values below `count`
    lexicographically (`np.lexsort((second, first))`, in a quarter of its time: one key)."""
    if count > 3_000_000_000:  # pragma: no cover - the key would overflow int64
        return np.lexsort((second, first))
    return np.argsort(first.astype(np.int64) * count + second)


def blocks(count: int) -> list[tuple[int, int]]:
    """The blocks `[start, stop)` of vertices whose edges are computed together: the first
    FIRST vertices, then blocks that at most double the prefix, BLOCK vertices at most."""
    bounds: list[tuple[int, int]] = []
    first = min(count, FIRST)
    if first:
        bounds.append((0, first))
    start = first
    while start < count:
        stop = min(count, start + min(start, BLOCK))
        bounds.append((start, stop))
        start = stop
    return bounds


def block_edges(points: np.ndarray, start: int, stop: int, ks: np.ndarray, lo: int = 0,
                hi: int | None = None, trees: dict[int, Any] | None = None) -> np.ndarray:
    """The edges (j, i) of the vertices i of block `[start, stop)` (one of `blocks`) to their
    ks[i] nearest predecessors, in the order of i (each vertex's edges nearest first); they
    depend on `points[:stop]` only, so a block's edges can be computed as soon as its
    vertices are known (`motion.roadmaps.roadmap` on shards does, on the workers). With `lo`,
    `hi`: only those of the vertices `start + lo .. start + hi - 1` (the same edges: the
    trees and every query are the whole block's, each vertex's answer is its own). `trees`:
    where the prefix's k-d tree is kept for the next piece of the same block (the tree of
    `points[:start]` is a function of them)."""
    hi = stop - start if hi is None else hi
    if start == 0:
        edges = _brute_block(points[:stop], ks[:stop])
        return edges[(edges[:, 1] >= lo) & (edges[:, 1] < hi)] if (lo, hi) != (0, stop) else edges
    return _tree_block(points, start, stop, ks[start:stop], lo, hi, {} if trees is None else trees)


def _brute_block(points: np.ndarray, ks: np.ndarray) -> np.ndarray:
    """Vertices compared with all their predecessors directly (a small first block)."""
    count = len(points)
    rows, cols = np.tril_indices(count, -1)  # cols < rows
    dist = _distance(points[rows], points[cols])
    return _nearest(rows, cols, dist, ks, 0)


def _tree_block(points: np.ndarray, start: int, stop: int, ks: np.ndarray, lo: int,
                hi: int, trees: dict[int, Any]) -> np.ndarray:
    # scipy.spatial takes half a second to import: only a build pays it, not a plan that
    # reads its roadmap from the cache
    from scipy.spatial import cKDTree

    block = points[start:stop]
    kmax = int(ks.max(initial=0))
    if kmax == 0 or hi <= lo:
        return np.empty((0, 2), dtype=np.int64)
    width = min(kmax, start)
    # an unbalanced tree builds and answers k-nearest queries faster on uniform samples
    prefix = trees.get(start)
    if prefix is None:
        prefix = cKDTree(points[:start], balanced_tree=False, compact_nodes=False)
        trees.clear()  # the blocks come in order: one tree is enough
        trees[start] = prefix
    query = block[lo:hi]
    local = np.arange(lo, hi, dtype=np.int64)  # the rows asked, as indices into the block
    dist, index = prefix.query(query, k=width)
    dist = dist.reshape(len(query), width)
    index = index.reshape(len(query), width)
    ask = ks[lo:hi]
    # prefix candidates: the first ks[r] of each row (all of the prefix if ks[r] > start)
    keep = np.arange(width)[None, :] < ask[:, None]
    prefix_rows = np.broadcast_to(local[:, None], dist.shape)[keep]
    prefix_cols = index[keep].astype(np.int64)
    prefix_dist = _distance(block[prefix_rows], points[prefix_cols])
    # block candidates: earlier vertices of the block no farther than the k-th prefix one
    # (every earlier one when the prefix holds fewer than ks[r] vertices)
    kth = dist[local - lo, np.clip(ask - 1, 0, width - 1)]
    radius = np.where(ask > width, np.inf, np.where(ask > 0, kth, -1.0))
    found = cKDTree(block).query_ball_point(query, r=np.maximum(radius, 0.0),
                                            return_sorted=False)
    lengths = np.fromiter(map(len, found), dtype=np.int64, count=len(found))
    flat = np.fromiter(itertools.chain.from_iterable(found), dtype=np.int64,
                       count=int(lengths.sum()))
    rows = np.repeat(local, lengths)
    earlier = (flat < rows) & np.repeat(radius >= 0, lengths)
    rows, flat = rows[earlier], flat[earlier]
    block_dist = _distance(block[rows], block[flat])
    all_rows = np.concatenate([prefix_rows, rows])
    all_cols = np.concatenate([prefix_cols, flat + start])
    all_dist = np.concatenate([prefix_dist, block_dist])
    return _nearest(all_rows, all_cols, all_dist, ks, start)


def _nearest(rows: np.ndarray, cols: np.ndarray, dist: np.ndarray, ks: np.ndarray,
             offset: int) -> np.ndarray:
    """Of the candidates (rows[c], cols[c]) at distance dist[c], keep per row the ks[row]
    nearest (ties to the lower col); return (col, offset + row) pairs in the order of the
    rows. Only the rows with more candidates than that are sorted."""
    over = np.bincount(rows, minlength=len(ks)) > ks
    pick = over[rows]
    sub = np.flatnonzero(pick)
    order = sub[np.lexsort((cols[sub], dist[sub], rows[sub]))]
    ranked = rows[order]
    rank = np.arange(len(ranked)) - np.searchsorted(ranked, ranked, side="left")
    keep = np.concatenate([np.flatnonzero(~pick), order[rank < ks[ranked]]])
    keep = keep[np.argsort(rows[keep], kind="stable")]
    return np.stack([cols[keep], rows[keep] + offset], axis=1).astype(np.int64)


def _distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distance row by row, summed over the joints in order (as OMPL's
    RealVectorStateSpace does)."""
    total = np.zeros(len(a), dtype=np.float64)
    for k in range(a.shape[1]):
        diff = a[:, k] - b[:, k]
        total += diff * diff
    return np.sqrt(total)
