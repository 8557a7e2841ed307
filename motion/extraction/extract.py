"""FindActionFromMP: from a labeled roadmap to the CPMP facts (docs/motion-facts.md).

Input is a `LabeledGraph`: every vertex carries its shared-fluent valuation (an index into
`label_sets`) and the movable-state obstacles it meets (an index into `obstacle_sets`); every
edge carries the movable-state obstacles met anywhere along it (end points included) and the
number of label changes seen along it at the checking resolution.

The contraction (the paper's `Pstable` classes):

- an edge is *stable* when its end points have the same label, the label does not change along
  it, and the edge meets exactly the movable obstacles both end points meet (for the usual free
  vertices: it meets none). Regions are the connected components of the stable edges (a
  vectorised union-find); every vertex of a region has the region's label and blocked set;
- an edge with equal labels that is not stable and joins two regions is a *link*: crossing it
  needs every movable obstacle it meets to be absent (`link_needs_clear`);
- an edge whose label changes exactly once is a *transition*, in both directions (one fact per
  direction: switching `touching(key1)` on one way, off the other);
- an edge whose label changes more than once at the checking resolution (it passes through a
  third valuation, or leaves and re-enters one) is dropped and counted (`ambiguous`): no single
  action explains it.

Regions not reachable from the start region through links and transitions (ignoring their
conditions) are pruned by default: no plan can use them.

Everything is deterministic: region, link and transition ids follow the smallest vertex id,
then sorted keys.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from motion.errors import MotionError
from motion.extraction import facts as F
from sitcalc.compile.program import Program
from sitcalc.frozen import frozen
from sitcalc.timers import timing

_CONSTANT = re.compile(r"[a-z][A-Za-z0-9_]*\Z")


def asp_name(name: str) -> str:
    """An obstacle or object name as an ASP term: a constant when it is one, else a string."""
    if _CONSTANT.match(name):
        return name
    return asp_string(name)


def asp_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def asp_atom(atom: str) -> str:
    """A ground shared atom (`touching(key1)`) normalised as clingo prints it."""
    try:
        import clingo
    except ImportError:  # pragma: no cover - clingo is a core dependency
        return atom.replace(" ", "")
    try:
        symbol = clingo.parse_term(atom)
    except RuntimeError as error:
        raise MotionError(f"label {atom!r} is not a ground atom: {error}") from None
    if symbol.type is not clingo.SymbolType.Function or not symbol.name:
        raise MotionError(f"label {atom!r} is not a ground atom")
    return str(symbol)


# --------------------------------------------------------------------------- input


@dataclass(frozen=True, eq=False)
class LabeledGraph:
    """The plain-array graph extraction works on (a roadmap, or its EF-Space quotient)."""

    vertex_label: np.ndarray  # int [V] -> label_sets
    vertex_movable: np.ndarray  # int [V] -> obstacle_sets
    edges: np.ndarray  # int [E, 2], i < j
    edge_movable: np.ndarray  # int [E] -> obstacle_sets (end points included)
    edge_changes: np.ndarray  # int [E]: label changes along the edge (0, 1, 2 = more)
    label_sets: tuple[frozenset[str], ...]
    obstacle_sets: tuple[frozenset[str], ...]
    start: int = 0

    @property
    def num_vertices(self) -> int:
        return int(len(self.vertex_label))

    @property
    def num_edges(self) -> int:
        return int(len(self.edges))


# --------------------------------------------------------------------------- output


@frozen
class Region:
    """A `Pstable` class: connected vertices of one label and one blocked set."""

    id: str
    label: frozenset[str]  # shared atoms true here
    blocked: frozenset[str]  # movable obstacles met here: usable only while all are absent
    size: int  # vertices


@frozen
class Link:
    """Same-label edges between two regions that need movable obstacles absent (`Pmove`)."""

    id: str
    a: str  # region ids, a < b by index; links are crossed both ways
    b: str
    needs_clear: frozenset[str]
    edges: int  # how many roadmap edges the link stands for


@frozen
class Transition:
    """Label-changing edges from one region to another, in this direction."""

    id: str
    source: str
    target: str
    on: frozenset[str]  # atoms false in source, true in target
    off: frozenset[str]  # atoms true in source, false in target
    needs_clear: frozenset[str]
    edges: int


@dataclass(frozen=True, eq=False)
class ExtractionMap:
    """From facts back to roadmap vertices and edges (for decoding, issue 5).

    `vertex_region[v]` is the region index of vertex `v` (-1: pruned, unreachable).
    `link_edges[L]` are roadmap edge ids; `transition_arcs[X]` are oriented `(from, to)`
    vertex pairs with `from` in the source region, parallel to `transition_edges[X]`.
    """

    region_ids: tuple[str, ...]
    vertex_region: np.ndarray
    link_edges: Mapping[str, tuple[int, ...]]
    transition_edges: Mapping[str, tuple[int, ...]]
    transition_arcs: Mapping[str, tuple[tuple[int, int], ...]]

    def region_index(self, region_id: str) -> int:
        return self.region_ids.index(region_id)

    def vertices_of(self, region_id: str) -> np.ndarray:
        """Roadmap vertex ids of a region, ascending."""
        return np.flatnonzero(self.vertex_region == self.region_index(region_id))

    def region_of(self, vertex: int) -> str | None:
        index = int(self.vertex_region[vertex])
        return None if index < 0 else self.region_ids[index]


@frozen
class ExtractStats:
    vertices: int
    edges: int
    regions: int
    links: int
    link_edges: int
    transitions: int  # directed transition facts
    transition_edges: int  # label-changing roadmap edges (undirected), the paper's "33"
    internal_edges: int  # conditional same-label edges inside one region (not needed)
    ambiguous_edges: int  # label changes more than once along the edge: dropped
    pruned_regions: int  # unreachable from the start region
    per_atom: tuple[tuple[str, int], ...]  # atom -> transition edges that switch it
    seconds: tuple[tuple[str, float], ...]  # stage -> seconds

    def to_json(self) -> dict[str, object]:
        return {
            "vertices": self.vertices,
            "edges": self.edges,
            "regions": self.regions,
            "links": self.links,
            "link_edges": self.link_edges,
            "transitions": self.transitions,
            "transition_edges": self.transition_edges,
            "internal_edges": self.internal_edges,
            "ambiguous_edges": self.ambiguous_edges,
            "pruned_regions": self.pruned_regions,
            "transitions_per_atom": dict(self.per_atom),
            "seconds": dict(self.seconds),
        }


@frozen
class Extraction:
    """The extracted motion theory (the paper's ATM) and its map back to the roadmap."""

    regions: tuple[Region, ...]
    links: tuple[Link, ...]
    transitions: tuple[Transition, ...]
    start_region: str
    atoms: tuple[str, ...]  # every shared atom the world labels
    obstacles: tuple[tuple[str, str], ...]  # movable obstacle -> its presence condition text
    map: ExtractionMap = field(compare=False)
    stats: ExtractStats = field(compare=False)

    def facts(self) -> tuple[str, ...]:
        """The facts in the vocabulary of docs/motion-facts.md (`motion.extraction.facts`), without
        final periods."""
        out: list[str] = [F.LABELED.fact(atom) for atom in self.atoms]
        for name, condition in self.obstacles:
            out.append(F.MOVABLE.fact(asp_name(name)))
            out.append(F.OBSTACLE_WHEN.fact(asp_name(name), asp_string(condition)))
        out.extend(self.region_facts())
        out.append(F.START_REGION.fact(self.start_region))
        out.extend(self.link_facts())
        out.extend(self.transition_facts())
        return tuple(out)

    def region_facts(self, prefix: str = "", label: tuple[str, ...] = ()) -> list[str]:
        """The regions' facts, their ids prefixed by `prefix` and `label`'s atoms added to
        every region's label (pick and place writes each layer so,
        motion.pickplace.pick.layer_facts)."""
        out: list[str] = []
        for region in self.regions:
            rid = f"{prefix}{region.id}"
            out.append(F.REGION.fact(rid))
            out.extend(F.REGION_LABEL.fact(rid, atom)
                       for atom in sorted(set(region.label) | set(label)))
            out.extend(F.REGION_BLOCKED.fact(rid, asp_name(o)) for o in sorted(region.blocked))
        return out

    def link_facts(self, prefix: str = "") -> list[str]:
        """The links' facts (both directions), their ids prefixed by `prefix`."""
        out: list[str] = []
        for link in self.links:
            a, b, lid = (f"{prefix}{x}" for x in (link.a, link.b, link.id))
            out.append(F.LINK.fact(a, b, lid))
            out.append(F.LINK.fact(b, a, lid))
            out.extend(F.LINK_NEEDS_CLEAR.fact(lid, asp_name(o)) for o in sorted(link.needs_clear))
        return out

    def transition_facts(self, prefix: str = "") -> list[str]:
        """The label transitions' facts, their ids (and regions') prefixed by `prefix`."""
        out: list[str] = []
        for trans in self.transitions:
            tid = f"{prefix}{trans.id}"
            out.append(F.TRANSITION.fact(tid, f"{prefix}{trans.source}",
                                         f"{prefix}{trans.target}"))
            out.extend(F.TRANS_ON.fact(tid, atom) for atom in sorted(trans.on))
            out.extend(F.TRANS_OFF.fact(tid, atom) for atom in sorted(trans.off))
            out.extend(F.TRANS_NEEDS_CLEAR.fact(tid, asp_name(o))
                       for o in sorted(trans.needs_clear))
        return out

    def text(self) -> str:
        """The facts as one ASP text, with the paper's names in comments."""
        return _HEADER + "".join(f"{fact}.\n" for fact in self.facts())

    def add_to(self, program: Program, part: str = "base") -> Program:
        """Emit the facts through the grounding API."""
        return program.add(part, self.text())

    def transitions_for(self, atom: str) -> tuple[Transition, ...]:
        return tuple(t for t in self.transitions if atom in t.on or atom in t.off)


_HEADER = """\
% CPMP motion facts (motion/extraction/extract.py, docs/motion-facts.md).
% Pfree/Pstable: region(R), region_label(R,F), region_blocked(R,O), start_region(R).
% Pmove: link(R1,R2,L) + link_needs_clear(L,O); transition(X,R1,R2) + trans_on/off(X,F).
% Prealize is the CPMP layer's: the region the robot is in at each state.
"""


# --------------------------------------------------------------------------- algorithm


def components(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Union-find over `n` vertices and edges `(u[k], v[k])`, vectorised with numpy.

    Returns `root[n]`: the smallest vertex id of each vertex's component. Hooks every root to
    the smallest root it shares an edge with, then compresses paths completely; roots only
    decrease, so it terminates, and the smallest vertex of a component is its root.
    """
    parent = np.arange(n, dtype=np.int64)
    u = np.asarray(u, dtype=np.int64)
    v = np.asarray(v, dtype=np.int64)
    while len(u):
        pu = parent[u]
        pv = parent[v]
        differ = pu != pv
        if not differ.any():
            break
        u, v, pu, pv = u[differ], v[differ], pu[differ], pv[differ]
        low = np.minimum(pu, pv)
        high = np.maximum(pu, pv)
        np.minimum.at(parent, high, low)
        while True:
            jumped = parent[parent]
            if np.array_equal(jumped, parent):
                break
            parent = jumped
    return parent


def _group(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows of `keys` in sorted order, and each row's group index."""
    if len(keys) == 0:
        return keys.reshape(0, keys.shape[1] if keys.ndim == 2 else 0), np.zeros(0, np.int64)
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    return unique, inverse.reshape(-1)


def _members(inverse: np.ndarray, count: int, values: np.ndarray) -> list[np.ndarray]:
    """For each group 0..count-1, the `values` of its rows, in row order."""
    order = np.argsort(inverse, kind="stable")
    bounds = np.searchsorted(inverse[order], np.arange(count + 1))
    return [values[order[bounds[k]:bounds[k + 1]]] for k in range(count)]


def extract(
    graph: LabeledGraph,
    obstacles: Iterable[tuple[str, str]] = (),
    atoms: Iterable[str] | None = None,
    prune: bool = True,
) -> Extraction:
    """FindActionFromMP over a labeled graph; `obstacles` are (name, condition text) pairs of
    the movable-state obstacles, `atoms` every shared atom the world labels."""
    seconds: dict[str, float] = {}
    with timing("label", seconds):
        n = graph.num_vertices
        if n == 0:
            raise MotionError("the roadmap has no vertices")
        if not 0 <= graph.start < n:
            raise MotionError(f"start vertex {graph.start} is not in the roadmap")
        label_atoms = [tuple(sorted(asp_atom(a) for a in s)) for s in graph.label_sets]
        obstacle_names = [tuple(sorted(s)) for s in graph.obstacle_sets]
        all_atoms = sorted({a for s in label_atoms for a in s} | {asp_atom(a) for a in atoms or ()})
        lab = np.asarray(graph.vertex_label, dtype=np.int64)
        mov = np.asarray(graph.vertex_movable, dtype=np.int64)
        edges = np.asarray(graph.edges, dtype=np.int64).reshape(-1, 2)
        emov = np.asarray(graph.edge_movable, dtype=np.int64)
        changes = np.asarray(graph.edge_changes, dtype=np.int64)
        u, v = edges[:, 0], edges[:, 1]
        lu, lv = lab[u], lab[v]

    # Pstable: regions are the components of the stable edges.
    with timing("contract", seconds):
        same = (lu == lv) & (changes == 0)
        stable = same & (mov[u] == mov[v]) & (emov == mov[u])
        root = components(n, u[stable], v[stable])
        roots, component = np.unique(root, return_inverse=True)
        component = component.reshape(-1)
        ru, rv = component[u], component[v]
        conditional = same & ~stable
        link_mask = conditional & (ru != rv)
        internal = int(np.count_nonzero(conditional & (ru == rv)))
        trans_mask = (changes == 1) & (lu != lv)
        ambiguous = int(np.count_nonzero(~(same | trans_mask)))

        # Prune regions unreachable from the start region (through any link or transition).
        keep = np.ones(len(roots), dtype=bool)
        if prune:
            moves = link_mask | trans_mask
            reach = components(len(roots), ru[moves], rv[moves])
            keep = reach == reach[component[graph.start]]
        new_index = np.full(len(roots), -1, dtype=np.int64)
        new_index[keep] = np.arange(int(np.count_nonzero(keep)))
        vertex_region = new_index[component]
        region_ids = tuple(f"r{k}" for k in range(int(np.count_nonzero(keep))))
        kept_roots = roots[keep]
        sizes = np.bincount(vertex_region[vertex_region >= 0], minlength=len(region_ids))
        regions = tuple(
            Region(
                id=region_ids[k],
                label=frozenset(label_atoms[int(lab[r])]),
                blocked=frozenset(obstacle_names[int(mov[r])]),
                size=int(sizes[k]),
            )
            for k, r in enumerate(kept_roots)
        )
        ru, rv = vertex_region[u], vertex_region[v]
        link_mask &= (ru >= 0) & (rv >= 0)
        trans_mask &= (ru >= 0) & (rv >= 0)

        # Pmove, conditional: links grouped by (region pair, obstacles crossed).
        edge_ids = np.arange(len(edges), dtype=np.int64)
        lidx = edge_ids[link_mask]
        lkeys = np.stack(
            [np.minimum(ru[lidx], rv[lidx]), np.maximum(ru[lidx], rv[lidx]), emov[lidx]], axis=1
        )
        lgroups, linverse = _group(lkeys)
        lmembers = _members(linverse, len(lgroups), lidx)
        links = tuple(
            Link(
                id=f"l{k}",
                a=region_ids[int(a)],
                b=region_ids[int(b)],
                needs_clear=frozenset(obstacle_names[int(o)]),
                edges=len(lmembers[k]),
            )
            for k, (a, b, o) in enumerate(lgroups)
        )
        link_edges = {f"l{k}": tuple(int(e) for e in lmembers[k]) for k in range(len(links))}

        # Transitions, one per direction, grouped by (source, target, obstacles crossed).
        tidx = edge_ids[trans_mask]
        t_src = np.concatenate([ru[tidx], rv[tidx]])
        t_dst = np.concatenate([rv[tidx], ru[tidx]])
        t_obs = np.concatenate([emov[tidx], emov[tidx]])
        t_edge = np.concatenate([tidx, tidx])
        t_from = np.concatenate([u[tidx], v[tidx]])
        t_to = np.concatenate([v[tidx], u[tidx]])
        tgroups, tinverse = _group(np.stack([t_src, t_dst, t_obs], axis=1))
        rows = np.arange(len(t_edge))
        tmembers = _members(tinverse, len(tgroups), rows)
        transitions = []
        transition_edges: dict[str, tuple[int, ...]] = {}
        transition_arcs: dict[str, tuple[tuple[int, int], ...]] = {}
        for k, (s, d, o) in enumerate(tgroups):
            source, target = regions[int(s)], regions[int(d)]
            tid = f"x{k}"
            transitions.append(Transition(
                id=tid,
                source=source.id,
                target=target.id,
                on=target.label - source.label,
                off=source.label - target.label,
                needs_clear=frozenset(obstacle_names[int(o)]),
                edges=len(tmembers[k]),
            ))
            members = tmembers[k]
            transition_edges[tid] = tuple(int(e) for e in t_edge[members])
            transition_arcs[tid] = tuple(
                (int(a), int(b)) for a, b in zip(t_from[members], t_to[members], strict=True)
            )

    per_atom = []
    switched = [frozenset(label_atoms[int(a)]) ^ frozenset(label_atoms[int(b)])
                for a, b in zip(lu[tidx], lv[tidx], strict=True)]
    for atom in all_atoms:
        per_atom.append((atom, sum(1 for s in switched if atom in s)))

    start_region = region_ids[int(vertex_region[graph.start])]
    stats = ExtractStats(
        vertices=n,
        edges=len(edges),
        regions=len(regions),
        links=len(links),
        link_edges=int(len(lidx)),
        transitions=len(transitions),
        transition_edges=int(len(tidx)),
        internal_edges=internal,
        ambiguous_edges=ambiguous,
        pruned_regions=int(np.count_nonzero(~keep)),
        per_atom=tuple(per_atom),
        seconds=tuple(seconds.items()),
    )
    return Extraction(
        regions=regions,
        links=links,
        transitions=tuple(transitions),
        start_region=start_region,
        atoms=tuple(all_atoms),
        obstacles=tuple(sorted((name, text) for name, text in obstacles)),
        map=ExtractionMap(
            region_ids=region_ids,
            vertex_region=vertex_region,
            link_edges=link_edges,
            transition_edges=transition_edges,
            transition_arcs=transition_arcs,
        ),
        stats=stats,
    )
