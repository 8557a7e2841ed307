"""FindActionFromMP (motion/extraction/extract.py) and EF-Space (motion/roadmaps/efspace.py)."""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from motion.errors import MotionError
from motion.extraction.extract import LabeledGraph, asp_atom, components, extract
from motion.roadmaps import efspace
from sitcalc.compile.program import Program

ROOT = Path(__file__).resolve().parent.parent
B1 = frozenset({"touching(b1)"})
LABELS = (frozenset(), B1, frozenset({"touching(b2)"}))
OBSTACLES = (frozenset(), frozenset({"door"}), frozenset({"door", "gate"}))


def graph(labels: list[int], movable: list[int], edges: list[tuple[int, int, int, int]],
          start: int = 0) -> LabeledGraph:
    """edges: (i, j, movable set index, label changes)."""
    e = np.array([(i, j) for i, j, _, _ in edges], dtype=np.int64).reshape(-1, 2)
    return LabeledGraph(
        vertex_label=np.array(labels),
        vertex_movable=np.array(movable),
        edges=e,
        edge_movable=np.array([m for _, _, m, _ in edges], dtype=np.int64),
        edge_changes=np.array([c for _, _, _, c in edges], dtype=np.int8),
        label_sets=LABELS,
        obstacle_sets=OBSTACLES,
        start=start,
    )


def random_graph(rng: np.random.Generator, n: int, m: int) -> LabeledGraph:
    labels = rng.integers(0, 3, n)
    movable = np.where(rng.random(n) < 0.2, rng.integers(1, 3, n), 0)
    pairs = rng.integers(0, n, (m, 2))
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    pairs = np.unique(np.sort(pairs, axis=1), axis=0)
    u, v = pairs[:, 0], pairs[:, 1]
    emov = np.maximum(movable[u], movable[v])  # obstacle sets 1 ⊂ 2: max is their union
    emov = np.where(rng.random(len(u)) < 0.1, 2, emov)
    changes = np.where(labels[u] != labels[v], 1, np.where(rng.random(len(u)) < 0.05, 2, 0))
    return LabeledGraph(labels, movable, pairs, emov, changes.astype(np.int8), LABELS,
                        OBSTACLES, 0)


# --------------------------------------------------------------------------- contraction


@pytest.mark.parametrize("seed", range(20))
def test_union_find_matches_networkx(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 60))
    m = int(rng.integers(0, 80))
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    root = components(n, u, v)
    g = nx.Graph()
    g.add_nodes_from(range(n))
    g.add_edges_from(zip(u.tolist(), v.tolist(), strict=True))
    for comp in nx.connected_components(g):
        members = sorted(comp)
        assert set(root[members].tolist()) == {members[0]}  # one root: the smallest vertex


@pytest.mark.parametrize("seed", range(15))
def test_regions_are_the_components_of_stable_edges(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    g = random_graph(rng, int(rng.integers(5, 80)), int(rng.integers(0, 200)))
    ex = extract(g, prune=False)
    nxg = nx.Graph()
    nxg.add_nodes_from(range(g.num_vertices))
    for (i, j), m, c in zip(g.edges.tolist(), g.edge_movable.tolist(),
                            g.edge_changes.tolist(), strict=True):
        lab, mov = g.vertex_label, g.vertex_movable
        if lab[i] == lab[j] and c == 0 and mov[i] == mov[j] == m:
            nxg.add_edge(i, j)
    expected = {frozenset(c) for c in nx.connected_components(nxg)}
    got = {frozenset(ex.map.vertices_of(r.id).tolist()) for r in ex.regions}
    assert got == expected
    for region in ex.regions:
        members = ex.map.vertices_of(region.id)
        assert {LABELS[int(k)] for k in g.vertex_label[members]} == {region.label}
        assert {OBSTACLES[int(k)] for k in g.vertex_movable[members]} == {region.blocked}
        assert region.size == len(members)


@pytest.mark.parametrize("seed", range(10))
def test_links_and_transitions_cover_the_other_edges(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    g = random_graph(rng, 60, 150)
    ex = extract(g, prune=False)
    region_of = ex.map.vertex_region
    linked = {e for ids in ex.map.link_edges.values() for e in ids}
    crossing = {e for ids in ex.map.transition_edges.values() for e in ids}
    for e, ((i, j), c) in enumerate(zip(g.edges.tolist(), g.edge_changes.tolist(),
                                        strict=True)):
        same = g.vertex_label[i] == g.vertex_label[j] and c == 0
        if c == 1:
            assert e in crossing and e not in linked
        elif not same:
            assert e not in crossing and e not in linked  # ambiguous: dropped
        elif region_of[i] != region_of[j]:
            assert e in linked
        else:
            assert e not in linked and e not in crossing
    for link in ex.links:
        for e in ex.map.link_edges[link.id]:
            assert OBSTACLES[int(g.edge_movable[e])] == link.needs_clear
    for trans in ex.transitions:
        source = ex.map.region_index(trans.source)
        for a, b in ex.map.transition_arcs[trans.id]:
            assert region_of[a] == source and region_of[b] == ex.map.region_index(trans.target)
        src, dst = ex.regions[source].label, ex.regions[ex.map.region_index(trans.target)].label
        assert trans.on == dst - src and trans.off == src - dst


def test_classification_on_a_small_graph() -> None:
    # 0-1 free; 1-2 crosses the door; 3 stands in the door; 4 touches b1; 5 is unreachable;
    # 0-4 brushes b1 twice (ambiguous)
    g = graph(
        labels=[0, 0, 0, 0, 1, 0],
        movable=[0, 0, 0, 1, 0, 0],
        edges=[(0, 1, 0, 0), (1, 2, 1, 0), (2, 3, 1, 0), (1, 4, 0, 1), (0, 4, 0, 2),
               (2, 4, 1, 1)],
    )
    ex = extract(g, obstacles=[("door", "~door_open"), ("gate", "~gate_open")],
                 atoms=["touching(b1)", "touching(b2)"])
    assert [r.id for r in ex.regions] == ["r0", "r1", "r2", "r3"]
    assert ex.map.vertex_region.tolist() == [0, 0, 1, 2, 3, -1]
    assert ex.regions[2].blocked == {"door"}
    assert ex.regions[3].label == B1
    assert ex.start_region == "r0"
    assert ex.stats.pruned_regions == 1 and ex.stats.ambiguous_edges == 1
    assert [(lk.a, lk.b, lk.needs_clear) for lk in ex.links] == [
        ("r0", "r1", {"door"}), ("r1", "r2", {"door"})]
    trans = {(t.source, t.target, t.needs_clear): t for t in ex.transitions}
    DOOR = frozenset({"door"})  # noqa: N806
    assert set(trans) == {("r0", "r3", frozenset()), ("r3", "r0", frozenset()),
                          ("r1", "r3", DOOR), ("r3", "r1", DOOR)}
    assert trans[("r0", "r3", frozenset())].on == B1
    assert trans[("r3", "r0", frozenset())].off == B1
    assert ex.map.transition_arcs[trans[("r3", "r0", frozenset())].id] == ((4, 1),)
    facts = set(ex.facts())
    assert {"region(r0)", "region_label(r3,touching(b1))", "region_blocked(r2,door)",
            "link(r0,r1,l0)", "link(r1,r0,l0)", "link_needs_clear(l0,door)",
            "start_region(r0)", "movable(gate)", 'obstacle_when(door,"~door_open")',
            "labeled(touching(b2))"} <= facts
    assert dict(ex.stats.per_atom) == {"touching(b1)": 2, "touching(b2)": 0}


def test_facts_ground_in_clingo_through_the_program_api() -> None:
    import clingo

    rng = np.random.default_rng(7)
    ex = extract(random_graph(rng, 40, 100), obstacles=[("door", "~open(d)")])
    program = ex.add_to(Program())
    text = program.part_text("base")
    assert "% Pfree/Pstable" in text
    ctl = clingo.Control()
    ctl.add("base", [], text + "\nnregion(N) :- N = #count { R : region(R) }.")
    ctl.ground([("base", [])])
    seen: list[str] = []
    ctl.solve(on_model=lambda m: seen.extend(str(s) for s in m.symbols(atoms=True)))
    assert f"nregion({len(ex.regions)})" in seen
    assert sum(1 for s in seen if s.startswith("transition(")) == len(ex.transitions)


def test_extraction_is_deterministic() -> None:
    g = random_graph(np.random.default_rng(3), 70, 200)
    assert extract(g).facts() == extract(g).facts()


def test_bad_inputs() -> None:
    with pytest.raises(MotionError):
        asp_atom("Touching(x)")
    with pytest.raises(MotionError):
        extract(graph([], [], []))
    assert asp_atom("touching( key1 )") == "touching(key1)"


# --------------------------------------------------------------------------- EF-Space


@pytest.mark.parametrize("seed", range(6))
def test_efspace_keeps_facts_and_lifts_the_map(seed: int) -> None:
    rng = np.random.default_rng(300 + seed)
    g = random_graph(rng, 120, 400)
    hands = rng.random((g.num_vertices, 3))
    direct = extract(g)
    for cell in (0.1, 0.5, 10.0):
        ef = efspace.project(g, hands, cell)
        assert ef.stats.nodes <= g.num_vertices
        assert len(ef.node_of_vertex) == g.num_vertices
        # one EF point: one cell, one label, one blocked set
        for k in range(ef.stats.nodes):
            members = np.flatnonzero(ef.node_of_vertex == k)
            assert len({tuple(np.floor(hands[m] / cell).astype(int)) for m in members}) == 1
            assert len(set(g.vertex_label[members].tolist())) == 1
        on_ef = extract(ef.graph)
        assert on_ef.facts() == direct.facts()
        lifted = efspace.lift(on_ef, ef, g)
        assert np.array_equal(lifted.map.vertex_region, direct.map.vertex_region)
        assert dict(lifted.map.link_edges) == dict(direct.map.link_edges)
        for tid, arcs in direct.map.transition_arcs.items():
            assert sorted(lifted.map.transition_arcs[tid]) == sorted(arcs)
        assert lifted.regions == direct.regions and lifted.transitions == direct.transitions
    huge = efspace.project(g, hands, 1e6)  # one cell: EF points are the unpruned regions
    assert huge.stats.nodes == len(extract(g, prune=False).regions)


# --------------------------------------------------------------------------- real worlds


def _build(path: Path, vertices: int) -> tuple[object, object, object]:
    from motion.checkers import make_checker
    from motion.roadmaps.roadmap import Settings, build_roadmap
    from motion.world import load_world

    world = load_world(path)
    checker = make_checker(world, "fast")
    roadmap = build_roadmap(world, checker, Settings.from_world(world, vertices=vertices),
                            progress=False)
    ex = extract(roadmap.graph(),
                 [(o.name, o.condition_text or "") for o in world.movable_obstacles],
                 world.label_atoms)
    return world, checker, ex


def _touchable(world: object, checker: object, samples: int = 60000) -> set[str]:
    """Buttons some collision-free configuration touches (by uniform sampling)."""
    rng = np.random.default_rng(0)
    found: set[str] = set()
    for _ in range(samples // 20000):
        qs = rng.uniform(checker.lower, checker.upper, (20000, checker.dof))
        arrays = checker.contact_arrays(qs)
        for m in np.unique(arrays.labels[~arrays.static]).tolist():
            found |= {a for j, a in enumerate(arrays.label_atoms) if m >> j & 1}
    return found


def test_phone_transitions_for_every_reachable_button_and_none_out_of_reach() -> None:
    path = ROOT / "examples" / "phone" / "world_out_of_reach.toml"
    world, checker, ex = _build(path, 2000)
    reachable = _touchable(world, checker)
    buttons = {f"touching({b})" for b in
               ("key1", "key2", "unlock", "lock", "num_a", "num_b", "num_c", "call")}
    assert reachable == buttons
    for atom in buttons:
        into = [t for t in ex.transitions if atom in t.on]
        assert into, f"no transition into {atom}"
    assert not ex.transitions_for("touching(out_of_reach)")
    assert not any("touching(out_of_reach)" in r.label for r in ex.regions)
    # and it is out of reach geometrically: farther from the shoulder than the arm reaches
    arm = world.robot.generated
    button = np.array(world.object("out_of_reach").pose.xyz)
    shoulder = np.array(world.robot.base.xyz) + (0.0, 0.0, arm.link_lengths[0])
    assert np.linalg.norm(button - shoulder) > arm.reach + arm.hand_radius + 0.1


def test_glasshouse_doors_make_links_and_blocked_regions() -> None:
    path = ROOT / "examples" / "glasshouse" / "world.toml"
    world, _, ex = _build(path, 1500)
    doors = set(world.movable_names)
    assert doors
    assert any(link.needs_clear and link.needs_clear <= doors for link in ex.links)
    assert all(r.blocked <= doors for r in ex.regions)
    rooms = [a for a in world.label_atoms if a.startswith("hand_in(")]
    for region in ex.regions:
        assert len(region.label & set(rooms)) <= 1


@pytest.mark.slow
def test_phone_80k_finds_every_button() -> None:
    world, _, ex = _build(ROOT / "examples" / "phone" / "world.toml", 80000)
    for b in ("key1", "key2", "unlock", "lock", "num_a", "num_b", "num_c", "call"):
        assert [t for t in ex.transitions if f"touching({b})" in t.on], b
