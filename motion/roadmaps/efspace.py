"""EF-Space: the roadmap projected to the hand's workspace (the paper's f: CSpace -> EF-Space).

Every configuration maps to the cubic cell of side `cell` (metres) that holds its hand point
(forward kinematics). Within one cell, vertices joined by stable roadmap edges (same label,
no label change along the edge, the same movable obstacles as both end points) are merged
into one EF point; a cell that holds several such groups gives several EF points. This keeps
the paper's two conditions on f:

1. all configurations mapped to one EF point are connected to each other (through stable
   edges inside the cell), and have one label and one blocked set;
2. two EF points are neighbours exactly when some roadmap edge joins their configurations
   (the quotient edges).

The quotient is again a `LabeledGraph`, so extraction runs on it unchanged. Merging only
inside components of stable edges refines the region contraction, so the regions, links and
transitions extracted from EF-Space are the roadmap's (same ids, same facts); what shrinks is
the graph a decoder searches and the number of edges each fact stands for. `lift` maps an
extraction of the EF graph back to roadmap vertices and edges.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from motion.errors import MotionError
from motion.extraction.extract import Extraction, ExtractionMap, LabeledGraph, components
from sitcalc.frozen import frozen


@frozen
class EFStats:
    cell: float
    vertices: int
    edges: int
    cells: int  # occupied workspace cells
    nodes: int  # EF points
    node_edges: int  # quotient edges
    seconds: float

    def to_json(self) -> dict[str, object]:
        return {
            "cell": self.cell,
            "vertices": self.vertices,
            "edges": self.edges,
            "cells": self.cells,
            "nodes": self.nodes,
            "node_edges": self.node_edges,
            "seconds": self.seconds,
        }

    def summary(self) -> str:
        return (
            f"EF-Space (cell {self.cell:g} m): {self.vertices} vertices -> {self.nodes} points "
            f"in {self.cells} cells, {self.edges} edges -> {self.node_edges}"
        )


@dataclass(frozen=True, eq=False)
class EFSpace:
    graph: LabeledGraph  # the quotient (EF points and edges)
    node_of_vertex: np.ndarray  # int64 [V]: the EF point of each roadmap vertex
    edge_of_edge: np.ndarray  # int64 [E]: the quotient edge of each roadmap edge, -1 inside a point
    node_cells: np.ndarray  # int64 [nodes, 3]: the cell of each EF point
    stats: EFStats


def hand_positions(world: object, vertices: np.ndarray) -> np.ndarray:
    """(V, 3) hand points of the roadmap's configurations (motion.world.robot.Kinematics)."""
    from motion.world.robot import Kinematics

    robot = getattr(world, "robot", None)
    if robot is None:
        raise MotionError("EF-Space needs a world with a robot")
    return np.asarray(Kinematics(robot).hand_points(vertices), dtype=float)


def project(graph: LabeledGraph, hands: np.ndarray, cell: float) -> EFSpace:
    """Merge connected same-label vertices of one workspace cell (see the module docstring)."""
    if not cell > 0:
        raise MotionError(f"the EF-Space cell size must be positive, not {cell}")
    t0 = time.perf_counter()
    n = graph.num_vertices
    hands = np.asarray(hands, dtype=float).reshape(n, 3)
    cells = np.floor(hands / cell).astype(np.int64)
    _, cell_id = np.unique(cells, axis=0, return_inverse=True)
    cell_id = cell_id.reshape(-1)
    edges = np.asarray(graph.edges, dtype=np.int64).reshape(-1, 2)
    u, v = edges[:, 0], edges[:, 1]
    lab = np.asarray(graph.vertex_label, dtype=np.int64)
    mov = np.asarray(graph.vertex_movable, dtype=np.int64)
    emov = np.asarray(graph.edge_movable, dtype=np.int64)
    changes = np.asarray(graph.edge_changes, dtype=np.int64)
    stable = (
        (lab[u] == lab[v]) & (changes == 0) & (mov[u] == mov[v]) & (emov == mov[u])
    )
    merge = stable & (cell_id[u] == cell_id[v])
    root = components(n, u[merge], v[merge])
    roots, node = np.unique(root, return_inverse=True)  # nodes ordered by smallest vertex
    node = node.reshape(-1)
    a, b = node[u], node[v]
    cross = a != b
    lo, hi = np.minimum(a, b)[cross], np.maximum(a, b)[cross]
    keys = np.stack([lo, hi, emov[cross], changes[cross]], axis=1)
    edge_of_edge = np.full(len(edges), -1, dtype=np.int64)
    if len(keys):
        qedges, inverse = np.unique(keys, axis=0, return_inverse=True)
        edge_of_edge[cross] = inverse.reshape(-1)
    else:
        qedges = np.zeros((0, 4), dtype=np.int64)
    quotient = LabeledGraph(
        vertex_label=lab[roots],
        vertex_movable=mov[roots],
        edges=qedges[:, :2].copy(),
        edge_movable=qedges[:, 2].copy(),
        edge_changes=qedges[:, 3].astype(np.int8),
        label_sets=graph.label_sets,
        obstacle_sets=graph.obstacle_sets,
        start=int(node[graph.start]),
    )
    stats = EFStats(
        cell=float(cell),
        vertices=n,
        edges=len(edges),
        cells=int(cell_id.max() + 1) if n else 0,
        nodes=len(roots),
        node_edges=len(qedges),
        seconds=time.perf_counter() - t0,
    )
    return EFSpace(quotient, node, edge_of_edge, cells[roots], stats)


def lift(extraction: Extraction, ef: EFSpace, graph: LabeledGraph) -> Extraction:
    """An extraction of `ef.graph` with its map expressed in roadmap vertices and edges
    (`graph` is the roadmap's labeled graph that `ef` was projected from)."""
    emap = extraction.map
    vertex_region = emap.vertex_region[ef.node_of_vertex]
    edges = np.asarray(graph.edges, dtype=np.int64).reshape(-1, 2)
    by_qedge = np.argsort(ef.edge_of_edge, kind="stable")
    sorted_q = ef.edge_of_edge[by_qedge]

    def roadmap_edges(qedges: tuple[int, ...]) -> list[int]:
        out: list[int] = []
        for q in qedges:
            lo = int(np.searchsorted(sorted_q, q, side="left"))
            hi = int(np.searchsorted(sorted_q, q, side="right"))
            out.extend(int(e) for e in by_qedge[lo:hi])
        return sorted(out)

    link_edges = {lid: tuple(roadmap_edges(qs)) for lid, qs in emap.link_edges.items()}
    transition_edges: dict[str, tuple[int, ...]] = {}
    transition_arcs: dict[str, tuple[tuple[int, int], ...]] = {}
    index = {rid: k for k, rid in enumerate(emap.region_ids)}
    for trans in extraction.transitions:
        ids = roadmap_edges(tuple(sorted(set(emap.transition_edges[trans.id]))))
        source = index[trans.source]
        arcs = []
        for e in ids:
            p, q = int(edges[e, 0]), int(edges[e, 1])
            arcs.append((p, q) if vertex_region[p] == source else (q, p))
        transition_edges[trans.id] = tuple(ids)
        transition_arcs[trans.id] = tuple(arcs)
    lifted = ExtractionMap(
        region_ids=emap.region_ids,
        vertex_region=vertex_region,
        link_edges=link_edges,
        transition_edges=transition_edges,
        transition_arcs=transition_arcs,
    )
    links = tuple(replace(link, edges=len(link_edges[link.id])) for link in extraction.links)
    transitions = tuple(
        replace(t, edges=len(transition_edges[t.id])) for t in extraction.transitions
    )
    sizes = np.bincount(vertex_region[vertex_region >= 0], minlength=len(emap.region_ids))
    regions = tuple(replace(r, size=int(sizes[k])) for k, r in enumerate(extraction.regions))
    return replace(extraction, regions=regions, links=links, transitions=transitions,
                   map=lifted)
