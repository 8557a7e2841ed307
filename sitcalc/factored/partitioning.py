"""The partition `cpmp partition` prints: PartitionKBtoTree's tree at the ground level, each
node with its fluents, its local actions, the fluents it shares with its parent, and the
ground constraints and goal conjuncts it checks."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from sitcalc.check.theory import GroundAtom, Theory
from sitcalc.errors import SolveError
from sitcalc.factored.formulas import Key, g_show
from sitcalc.factored.model import GroundModel, ground_model
from sitcalc.factored.options import DEFAULT, GiveUp, Options
from sitcalc.factored.tree import Tree, decompose
from sitcalc.frozen import frozen
from sitcalc.language.ast import Formula
from sitcalc.progression.evaluate import atom_str, ground_atoms
from sitcalc.solving.solver import parse_goal

__all__ = ["MotionHook", "PartNode", "Partition", "atom_order", "partition", "resolve_goal"]


@frozen
class PartNode:
    """One node of the partition tree: its bag of fluents, its local actions, the fluents it
    shares with its parent, and the ground constraints and goal conjuncts it checks."""

    index: int
    parent: int | None
    children: tuple[int, ...]
    depth: int
    fluents: tuple[str, ...]
    actions: tuple[str, ...]
    shared: tuple[str, ...]
    constraints: tuple[str, ...]
    goals: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "parent": self.parent,
            "children": list(self.children),
            "fluents": list(self.fluents),
            "actions": list(self.actions),
            "shared_with_parent": list(self.shared),
            "constraints": list(self.constraints),
            "goals": list(self.goals),
        }


@frozen
class Partition:
    """PartitionKBtoTree's result (ground level)."""

    path: str
    heuristic: str
    width: int  # max bag size - 1, on the primal fluent graph
    root: int
    nodes: tuple[PartNode, ...]
    graph_fluents: int  # changeable ground fluent atoms (nodes of the interaction graph)
    graph_actions: int  # ground actions that relaxed grounding keeps
    graph_edges: int  # action-fluent and constraint fluent-fluent edges
    static_fluents: int  # ground atoms no action changes (folded in, not in the graph)
    level: str = "ground"
    extra_nodes: tuple[str, ...] = ()  # from the motion hook (regions, transitions)

    def to_json(self) -> dict[str, Any]:
        return {
            "theory": self.path,
            "level": self.level,
            "heuristic": self.heuristic,
            "width": self.width,
            "root": self.root,
            "graph": {"fluents": self.graph_fluents, "actions": self.graph_actions,
                      "edges": self.graph_edges, "static_fluents": self.static_fluents},
            "nodes": [n.to_json() for n in self.nodes],
            "edges": [{"child": n.index, "parent": n.parent, "shared": list(n.shared)}
                      for n in self.nodes if n.parent is not None],
        }

    def render(self) -> str:
        lines = [
            f"partition of {self.path} ({self.level} interaction graph, {self.heuristic})",
            f"graph: {self.graph_fluents} fluents, {self.graph_actions} actions, "
            f"{self.graph_edges} edges ({self.static_fluents} static fluents folded in)",
            f"tree: {len(self.nodes)} nodes, width {self.width}, root {self.root}",
        ]
        by_index = {n.index: n for n in self.nodes}

        def show(index: int, indent: str, edge: str) -> None:
            n = by_index[index]
            lines.append(f"{indent}{edge}node {n.index}: fluents {{{', '.join(n.fluents)}}}")
            pad = indent + ("    " if edge else "")
            if n.actions:
                lines.append(f"{pad}  actions: {', '.join(n.actions)}")
            if n.constraints:
                lines.append(f"{pad}  constraints: {'; '.join(n.constraints)}")
            if n.goals:
                lines.append(f"{pad}  goals: {'; '.join(n.goals)}")
            for c in n.children:
                shared = ", ".join(by_index[c].shared) or "nothing"
                show(c, pad, f"--[{shared}]-- ")

        show(self.root, "", "")
        return "\n".join(lines)


def atom_order(model: GroundModel) -> dict[Key, int]:
    return {a: i for i, a in enumerate(model.atoms)}


def _names(atoms: Iterable[Key], order: Mapping[Key, int]) -> tuple[str, ...]:
    return tuple(atom_str(a) for a in sorted(atoms, key=lambda a: order[a]))


def _partition_of(tree: Tree, heuristic: str, extra: tuple[str, ...] = ()) -> Partition:
    model = tree.model
    order = atom_order(model)
    nodes = []
    for i in range(len(tree.bags)):
        nodes.append(PartNode(
            index=i,
            parent=tree.parent[i],
            children=tuple(tree.children[i]),
            depth=tree.depth[i],
            fluents=_names(tree.bags[i], order),
            actions=tuple(a.name for a in tree.actions[i]),
            shared=_names(tree.shared[i], order),
            constraints=tuple(g_show(c) for c in tree.constraints[i]),
            goals=tuple(g_show(g) for g in tree.goals[i]),
        ))
    n_atoms = sum(len(ground_atoms(model.theory, s.name)) for s in model.theory.fluents)
    return Partition(
        path=model.theory.path,
        heuristic=heuristic,
        width=tree.width,
        root=tree.root,
        nodes=tuple(nodes),
        graph_fluents=len(model.atoms),
        graph_actions=len(model.actions),
        graph_edges=tree.edges,
        static_fluents=n_atoms - len(model.atoms),
        extra_nodes=extra,
    )


MotionHook = Callable[[Theory], Sequence[Iterable[GroundAtom]]]


def resolve_goal(theory: Theory, goal: Formula | str | None) -> Formula | None:
    """A goal given as text parsed and checked against `theory` (None: the theory's goals)."""
    if isinstance(goal, str):
        return parse_goal(theory, goal)
    return goal


def partition(theory: Theory, heuristic: str = "min-fill", goal: Formula | str | None = None,
              motion_hook: MotionHook | None = None, options: Options = DEFAULT) -> Partition:
    """PartitionKBtoTree at the ground level (docs/factored.md).

    `motion_hook(theory)` may return extra cliques of ground fluent atoms (the fluents a
    roadmap region or transition ties together); the CPMP layer supplies it with a world.
    """
    formula = resolve_goal(theory, goal)
    try:
        model = ground_model(theory, formula, options)
    except GiveUp as give_up:
        raise SolveError(f"cannot partition {theory.path}: {give_up}") from None
    extra = tuple(motion_hook(theory)) if motion_hook is not None else ()
    tree = decompose(model, heuristic, extra, options)
    return _partition_of(tree, heuristic)
