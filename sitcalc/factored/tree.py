"""PartitionKBtoTree: the tree decomposition of a ground model's interaction graph.

The interaction graph joins the fluents of one ground action, of one ground state
constraint and of one ground goal conjunct (the *primal* fluent graph, in which the fluents
of one action are a clique, so every action is local to one node: the deepest bag holding
all its fluents). Its tree decomposition comes from networkx (min-fill or min-degree); bags
contained in a neighbour are contracted; the root is the bag where the agent starts; with
`options.sink_bags` bags are re-hung as deep as their interface allows (`sink`).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from sitcalc.errors import SolveError
from sitcalc.factored.formulas import GF, Key, g_atoms
from sitcalc.factored.model import GroundAction, GroundModel
from sitcalc.factored.options import DEFAULT, HEURISTICS, Options

__all__ = ["Tree", "decompose", "sink"]


@dataclass
class Tree:
    model: GroundModel
    bags: list[frozenset[Key]]
    root: int
    parent: list[int | None]
    children: list[list[int]]
    depth: list[int]
    order: list[int]  # leaves to root
    actions: list[list[GroundAction]]
    constraints: list[list[GF]]
    goals: list[list[GF]]
    shared: list[frozenset[Key]]
    width: int
    edges: int

    def subtree(self, n: int) -> set[int]:
        """Node n and its descendants."""
        out, stack = set(), [n]
        while stack:
            m = stack.pop()
            out.add(m)
            stack.extend(self.children[m])
        return out


def _cliques(model: GroundModel, extra_cliques: Sequence[Iterable[Key]]
             ) -> tuple[list[set[Key]], int]:
    """The cliques of the interaction graph and its number of edges as reported (action-
    fluent pairs and constraint fluent-fluent pairs)."""
    cliques: list[set[Key]] = [a.fluents for a in model.actions]
    edges = sum(len(a.fluents) for a in model.actions)
    for c in model.constraints:
        atoms = g_atoms(c)
        cliques.append(atoms)
        edges += len(atoms) * (len(atoms) - 1) // 2
    cliques += [g_atoms(g) for g in model.goal]
    cliques += [set(c) for c in extra_cliques]
    return cliques, edges


def _contract(sets: dict[int, set[int]], adj: dict[int, set[int]]) -> None:
    """Contract every bag into a neighbour that contains it (in place)."""
    changed = True
    while changed:
        changed = False
        for i in list(sets):
            j = next((j for j in sorted(adj[i]) if sets[i] <= sets[j]), None)
            if j is None:
                continue
            for k in adj[i] - {j}:
                adj[k].discard(i)
                adj[k].add(j)
                adj[j].add(k)
            adj[j].discard(i)
            del adj[i]
            del sets[i]
            changed = True
            break


def _tree_decomposition(graph: Any, heuristic: str) -> tuple[dict[int, set[int]],
                                                             dict[int, set[int]]]:
    """networkx's tree decomposition of `graph`: bag i's nodes and bag i's neighbours."""
    try:
        from networkx.algorithms.approximation import (
            treewidth_min_degree,
            treewidth_min_fill_in,
        )
    except ImportError:  # pragma: no cover - networkx is installed with the motion extra
        raise SolveError("partitioning needs networkx (pip install networkx)") from None
    func = treewidth_min_fill_in if heuristic == "min-fill" else treewidth_min_degree
    _, decomposition = func(graph)
    raw = list(decomposition.nodes())
    pos = {b: i for i, b in enumerate(raw)}
    adj: dict[int, set[int]] = {i: set() for i in range(len(raw))}
    for u, v in decomposition.edges():
        adj[pos[u]].add(pos[v])
        adj[pos[v]].add(pos[u])
    return {i: set(b) for i, b in enumerate(raw)}, adj


def _bags(model: GroundModel, cliques: list[set[Key]], heuristic: str
          ) -> tuple[list[frozenset[Key]], list[tuple[int, int]]]:
    """The contracted bags of the decomposition and its tree edges."""
    try:
        import networkx as nx
    except ImportError:  # pragma: no cover - networkx is installed with the motion extra
        raise SolveError("partitioning needs networkx (pip install networkx)") from None
    index = {a: i for i, a in enumerate(model.atoms)}
    graph = nx.Graph()
    graph.add_nodes_from(range(len(model.atoms)))
    for clique in cliques:
        ids = sorted(index[a] for a in clique if a in index)
        graph.add_edges_from(itertools.combinations(ids, 2))
    if graph.number_of_nodes() == 0:
        return [frozenset()], []
    sets, adj = _tree_decomposition(graph, heuristic)
    _contract(sets, adj)
    keep = sorted(sets)
    renum = {old: new for new, old in enumerate(keep)}
    bags = [frozenset(model.atoms[x] for x in sets[old]) for old in keep]
    return bags, [(renum[i], renum[j]) for i in keep for j in adj[i] if i < j]


def _levels(root: int, children: list[list[int]]) -> tuple[list[int], list[int]]:
    """Depth of every node and the nodes from the root down (children in index order)."""
    depth = [0] * len(children)
    order_down = [root]
    for i in order_down:
        for j in sorted(children[i]):
            depth[j] = depth[i] + 1
            order_down.append(j)
    return depth, order_down


def _rooted(n: int, tree_edges: list[tuple[int, int]], root: int
            ) -> tuple[list[int | None], list[list[int]]]:
    adjacency: list[set[int]] = [set() for _ in range(n)]
    for i, j in tree_edges:
        adjacency[i].add(j)
        adjacency[j].add(i)
    parent: list[int | None] = [None] * n
    children: list[list[int]] = [[] for _ in range(n)]
    order_down = [root]
    seen = {root}
    for i in order_down:
        for j in sorted(adjacency[i]):
            if j not in seen:
                seen.add(j)
                parent[j] = i
                children[i].append(j)
                order_down.append(j)
    return parent, children


def _children_of(parent: list[int | None]) -> list[list[int]]:
    children: list[list[int]] = [[] for _ in parent]
    for i, p in enumerate(parent):
        if p is not None:
            children[p].append(i)
    return children


def decompose(model: GroundModel, heuristic: str,
              extra_cliques: Sequence[Iterable[Key]] = (),
              options: Options = DEFAULT) -> Tree:
    if heuristic not in HEURISTICS:
        raise SolveError(f"unknown heuristic {heuristic!r}; expected one of "
                         f"{', '.join(HEURISTICS)}")
    cliques, edges = _cliques(model, extra_cliques)
    bags, tree_edges = _bags(model, cliques, heuristic)
    n = len(bags)

    # root: the bag with the most initially true changeable atoms (where the agent starts)
    def score(i: int) -> tuple[int, int, int]:
        true_here = sum(1 for a in bags[i] if model.init.get(a) is True)
        return (true_here, len(bags[i]), -i)

    root = max(range(n), key=score)
    parent, children = _rooted(n, tree_edges, root)
    if options.sink_bags:
        sink(bags, parent, root)
        children = _children_of(parent)
    depth, order_down = _levels(root, children)

    def deepest(atoms: set[Key]) -> int:
        best = [i for i in range(n) if atoms <= bags[i]]
        if not best:
            raise SolveError("internal error: no bag holds a clique of the interaction graph")
        return max(best, key=lambda i: (depth[i], -i))

    actions: list[list[GroundAction]] = [[] for _ in range(n)]
    for a in model.actions:
        actions[deepest(a.fluents)].append(a)
    constraints: list[list[GF]] = [[] for _ in range(n)]
    for c in model.constraints:
        constraints[deepest(g_atoms(c))].append(c)
    goals: list[list[GF]] = [[] for _ in range(n)]
    for g in model.goal:
        goals[deepest(g_atoms(g))].append(g)
    shared = [_shared(bags, parent, i) for i in range(n)]
    width = max((len(b) for b in bags), default=0) - 1
    return Tree(model, bags, root, parent, children, depth, list(reversed(order_down)),
                actions, constraints, goals, shared, max(width, 0), edges)


def _shared(bags: Sequence[frozenset[Key]], parent: list[int | None], i: int
            ) -> frozenset[Key]:
    p = parent[i]
    return frozenset() if p is None else bags[i] & bags[p]


def _depth_of(parent: list[int | None], i: int) -> int:
    d = 0
    up = parent[i]
    while up is not None:
        up = parent[up]
        d += 1
    return d


def _subtree(parent: list[int | None], i: int) -> set[int]:
    n = len(parent)
    inside = {i}
    stack = [c for c in range(n) if parent[c] == i]
    while stack:
        c = stack.pop()
        inside.add(c)
        stack.extend(x for x in range(n) if parent[x] == c)
    return inside


def _better_parent(bags: Sequence[frozenset[Key]], parent: list[int | None], i: int,
                   p: int) -> int:
    shared = bags[i] & bags[p]
    inside = _subtree(parent, i)
    best = p
    for j in range(len(bags)):
        if j in inside or not shared <= bags[j]:
            continue
        if (_depth_of(parent, j), -j) > (_depth_of(parent, best), -best):
            best = j
    return best


def sink(bags: Sequence[frozenset[Key]], parent: list[int | None], root: Any = None) -> None:
    """Re-hang every bag below the deepest bag outside its own subtree that holds all it
    shares with its parent (a bag on the path to it holds them too, so the tree stays a tree
    decomposition). A room's switch then hangs below the node that walks the hand on from
    that room, which can switch it on the way instead of coming back for it."""
    changed = True
    while changed:
        changed = False
        for i in range(len(bags)):
            p = parent[i]
            if p is None:
                continue
            best = _better_parent(bags, parent, i, p)
            if best != p:
                parent[i] = best
                changed = True
                break
