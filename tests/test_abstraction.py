"""The compact abstraction (motion/extraction/abstraction.py) does not change which plans exist.

Three planners are compared on small random worlds (seeded random labeled graphs, extracted
as a roadmap is, with a theory of buttons and a gate that a door's state makes present):

* an independent breadth-first oracle over (theory state, region of the *extraction*) that
  follows docs/cpmp.md literally: within a state the robot moves through usable regions and
  crossable links, then one transition realizes an action that changes the shared atoms;
* `motion.planning.cpmp.plan` with the compact abstraction (simulation-reduced exact quotient);
* the same with every entry region a class of its own (`quotient=False`).

They must agree on whether a plan exists and on the shortest length, every plan found must
be realized by `motion.planning.cpmp.realize` and accepted step by step by clingo (`check_plan`),
and UNSOLVABLE must never be answered where the oracle finds a plan. tests/test_cpmp.py does the
same on the example worlds.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sitcalc
import sitcalc.solving.solver
from sitcalc.solving.result import Status

ROOT = Path(__file__).resolve().parent.parent

THEORY = """
sort button = {b1, b2, b3}.
sort door = {d}.
shared touching(button).
fluent pressed(button).
fluent opened(door).
action push(button).
action release(button).
action toggle(door).
poss(release(B), S) <-> touching(B, S).
push(B) causes touching(B) & pressed(B).
release(B) causes ~touching(B).
toggle(D) causes opened(D) if ~opened(D).
toggle(D) causes ~opened(D) if opened(D).
goal pressed(b1) & pressed(b2).
"""
GOALS = ("pressed(b1) & pressed(b2)", "pressed(b1) & pressed(b2) & pressed(b3)",
         "pressed(b3) & ~opened(d)")

ATOMS = ("touching(b1)", "touching(b2)", "touching(b3)", "touching(b4)")  # b4: not shared
LABELS = (
    frozenset(),
    frozenset({"touching(b1)"}),
    frozenset({"touching(b2)"}),
    frozenset({"touching(b3)"}),
    frozenset({"touching(b1)", "touching(b2)"}),
    frozenset({"touching(b4)"}),
)
OBSTACLES = (frozenset(), frozenset({"gate"}))
MAX_HORIZON = 10


@dataclass(frozen=True)
class _Obstacle:
    name: str
    condition_text: str
    condition: Any = None
    pos: Any = None


@dataclass(frozen=True)
class _World:
    """What motion/planning/cpmp.py reads of a world when the roadmap is given."""

    file: str = "<random world>"
    label_atoms: tuple[str, ...] = ATOMS
    movable_obstacles: tuple[_Obstacle, ...] = (_Obstacle("gate", "~opened(d)"),)
    obstacles: tuple[_Obstacle, ...] = field(default=())


def random_graph(seed: int) -> Any:
    """A labeled graph: mostly free vertices, islands of one button, a few touching two
    buttons or the unshared b4, some vertices inside the gate; edges that change the label
    once, a few twice (dropped) and a few crossing the gate."""
    from motion.extraction.extract import LabeledGraph

    rng = np.random.default_rng(seed)
    n = int(rng.integers(25, 60))
    label = rng.choice(len(LABELS), size=n, p=[0.5, 0.14, 0.14, 0.1, 0.06, 0.06])
    movable = (rng.random(n) < 0.15).astype(np.int64)
    label[0], movable[0] = 0, 0
    pairs = set()
    for _ in range(int(rng.integers(n // 2, 2 * n))):
        i, j = (int(x) for x in rng.integers(0, n, 2))
        if i != j:
            pairs.add((min(i, j), max(i, j)))
    edges = np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2)
    u, v = edges[:, 0], edges[:, 1]
    changes = np.where(label[u] == label[v], 0, 1)
    changes[rng.random(len(edges)) < 0.05] = 2
    edge_movable = np.maximum(movable[u], movable[v])
    edge_movable[rng.random(len(edges)) < 0.1] = 1
    return LabeledGraph(
        vertex_label=label.astype(np.int64),
        vertex_movable=movable,
        edges=edges,
        edge_movable=edge_movable.astype(np.int64),
        edge_changes=changes.astype(np.int64),
        label_sets=LABELS,
        obstacle_sets=OBSTACLES,
    )


def problem_of(theory: Any, graph: Any, quotient: bool = True) -> Any:
    from motion.extraction.extract import extract
    from motion.extraction.shared import check_coverage
    from motion.planning.cpmp import CpmpProblem, analyse

    world = _World()
    extraction = extract(graph, [("gate", "~opened(d)")], ATOMS)
    analysis = analyse(theory, extraction, quotient=quotient)
    return CpmpProblem(theory, world, None, extraction, analysis,  # type: ignore[arg-type]
                       coverage=check_coverage(theory, world))


def oracle(problem: Any, goal: str) -> int | None:
    """The shortest plan's length by breadth-first search over (state, region) of the
    extraction (module docstring), or None when no plan exists at all."""
    from sitcalc.check import check_formula
    from sitcalc.language.parse import parse_formula
    from sitcalc.progression.evaluate import (
        atom_str,
        goal_holds,
        ground_actions,
        holds,
        initial_state,
        progress,
    )

    theory, ex = problem.theory, problem.extraction
    shared = {s.name for s in theory.shared}
    labeled = set(ex.atoms)
    gate = next(iter(problem.world.movable_obstacles))
    gate_formula = check_formula(theory, parse_formula(gate.condition_text, "<gate>"),
                                 where="a present_while formula", text=gate.condition_text)

    def valuation(state: Any) -> frozenset[str]:
        return frozenset(a for a in (atom_str(x).replace(" ", "") for x in state.true
                                     if x[0] in shared) if a in labeled)

    def present(state: Any) -> frozenset[str]:
        return frozenset({"gate"}) if holds(theory, gate_formula, state) else frozenset()

    regions = {r.id: r for r in ex.regions}
    links: dict[str, list[tuple[str, frozenset[str]]]] = {}
    for link in ex.links:
        links.setdefault(link.a, []).append((link.b, link.needs_clear))
        links.setdefault(link.b, []).append((link.a, link.needs_clear))
    out: dict[str, list[Any]] = {}
    for x in ex.transitions:
        out.setdefault(x.source, []).append(x)

    def ok(region: str, state: Any) -> bool:
        r = regions[region]
        return r.label == valuation(state) and not (r.blocked & present(state))

    actions = ground_actions(theory)
    goal_formula = sitcalc.solving.solver.parse_goal(theory, goal)
    start = (initial_state(theory), ex.start_region)
    assert ok(ex.start_region, start[0])
    depth = {start: 0}
    queue = deque([start])
    while queue:
        state, region = queue.popleft()
        if goal_holds(theory, state, goal_formula):
            return depth[(state, region)]
        for action in actions:
            nxt = progress(theory, state, action)
            if not isinstance(nxt, type(state)):
                continue
            targets: set[str] = set()
            if valuation(nxt) == valuation(state):
                if ok(region, nxt):
                    targets.add(region)
            else:
                seen = {region}
                todo = [region]
                for here in todo:  # moves within the state, through crossable links
                    for other, clear in links.get(here, ()):
                        if other not in seen and not (clear & present(state)) \
                                and ok(other, state):
                            seen.add(other)
                            todo.append(other)
                for here in seen:
                    for x in out.get(here, ()):
                        if not (x.needs_clear & (present(state) | present(nxt))) \
                                and ok(x.target, nxt):
                            targets.add(x.target)
            for target in targets:
                key = (nxt, target)
                if key not in depth:
                    depth[key] = depth[(state, region)] + 1
                    queue.append(key)
    return None


def _agree(problem: Any, goal: str, expected: int | None) -> Any:
    from motion.planning.cpmp import check_plan, plan, realize

    result = plan(problem, goal, max_horizon=MAX_HORIZON)
    if expected is not None and expected <= MAX_HORIZON:
        assert result.status is Status.PLAN_FOUND, (result.status, result.result.reason)
        assert result.plan is not None and len(result.plan) == expected
        blocked, steps = realize(problem, result.plan)
        assert blocked is None and steps == result.steps
        assert check_plan(problem, result.plan) is None
    elif expected is not None:
        assert result.status is Status.NO_PLAN_WITHIN_HORIZON
    else:
        assert result.status in (Status.UNSOLVABLE, Status.NO_PLAN_WITHIN_HORIZON)
    return result


@pytest.mark.parametrize("seed", range(24))
def test_random_worlds_have_the_oracles_plans(seed: int, tmp_path: Path) -> None:
    path = tmp_path / "buttons.sc"
    path.write_text(THEORY)
    theory = sitcalc.load(path)
    graph = random_graph(seed)
    goal = GOALS[seed % len(GOALS)]
    compact = problem_of(theory, graph)
    expected = oracle(compact, goal)
    a = compact.analysis
    assert a.compact.stats.classes <= a.exact.stats.classes <= a.exact.stats.entry_regions
    _agree(compact, goal, expected)
    _agree(problem_of(theory, graph, quotient=False), goal, expected)


def test_random_worlds_cover_plans_none_and_the_gate(tmp_path: Path) -> None:
    """The seeds above are not all alike: some have plans, some none, some need the gate
    open or crossed (a link), some have no class for a button at all."""
    path = tmp_path / "buttons.sc"
    path.write_text(THEORY)
    theory = sitcalc.load(path)
    found, none, links, merged = 0, 0, 0, 0
    for seed in range(24):
        problem = problem_of(theory, random_graph(seed))
        expected = oracle(problem, GOALS[seed % len(GOALS)])
        found += expected is not None
        none += expected is None
        links += bool(problem.extraction.links)
        merged += problem.analysis.compact.stats.classes < problem.analysis.exact.stats.classes
    assert found >= 5 and none >= 3 and links >= 10 and merged >= 5, (found, none, links, merged)


# --------------------------------------------------------------------------- small cases


def _extraction(regions: list[tuple[str, frozenset[str], frozenset[str]]],
                transitions: list[tuple[str, str, frozenset[str]]],
                links: list[tuple[str, str, frozenset[str]]] = ()) -> Any:
    """An Extraction written by hand (the map is not needed by the abstraction)."""
    from motion.extraction.extract import Extraction, ExtractStats, Link, Region, Transition

    by_id = {}
    rs = []
    for rid, label, blocked in regions:
        r = Region(rid, label, blocked, 1)
        by_id[rid] = r
        rs.append(r)
    xs = []
    for k, (a, b, clear) in enumerate(transitions):
        xs.append(Transition(f"x{k}", a, b, by_id[b].label - by_id[a].label,
                             by_id[a].label - by_id[b].label, clear, 1))
    ls = [Link(f"l{k}", a, b, clear, 1) for k, (a, b, clear) in enumerate(links)]
    atoms = tuple(sorted({x for _, label, _ in regions for x in label}))
    stats = ExtractStats(0, 0, len(rs), len(ls), 0, len(xs), 0, 0, 0, 0, (), ())
    return Extraction(tuple(rs), tuple(ls), tuple(xs), "r0", atoms, (), None, stats)  # type: ignore[arg-type]


A, B = frozenset({"touching(a)"}), frozenset({"touching(b)"})
NONE = frozenset()


def test_islands_of_one_button_merge_and_pockets_are_little_brothers() -> None:
    from motion.extraction.abstraction import abstract, simulation_reduce

    # r0 the main free region; r1, r2 islands of button a; r3 a pocket only r2 reaches; r4
    # an island of b from r0
    ex = _extraction(
        [("r0", NONE, NONE), ("r1", A, NONE), ("r2", A, NONE), ("r3", NONE, NONE),
         ("r4", B, NONE)],
        [("r0", "r1", NONE), ("r1", "r0", NONE), ("r0", "r2", NONE), ("r2", "r0", NONE),
         ("r2", "r3", NONE), ("r3", "r2", NONE), ("r0", "r4", NONE), ("r4", "r0", NONE)],
    )
    exact = abstract(ex)
    # r1 and r2 differ (r2 also leads into the pocket): not bisimilar
    assert exact.region_class["r1"] != exact.region_class["r2"]
    compact = simulation_reduce(exact)
    # the pocket offers nothing r0 does not: r2 is simulated by r1 and merged with it
    assert len(compact.classes) == 3 and len(compact.moves) == 4
    assert {c.label for c in compact.classes} == {NONE, A, B}
    assert compact.region_class["r1"] == compact.region_class["r2"]


def test_moves_keep_the_minimal_obstacle_conditions() -> None:
    from motion.extraction.abstraction import abstract

    gate, door = frozenset({"gate"}), frozenset({"door"})
    # r0 -> r1 (same label) through a link needing the gate or through r2 (inside the door
    # volume: blocked by it); from r1 a transition into an island of a needing nothing
    ex = _extraction(
        [("r0", NONE, NONE), ("r1", NONE, NONE), ("r2", NONE, door), ("r3", A, NONE)],
        [("r1", "r3", NONE), ("r3", "r1", NONE)],
        [("r0", "r1", gate), ("r0", "r2", door), ("r2", "r1", door)],
    )
    exact = abstract(ex, quotient=False)
    start = exact.region_class["r0"]
    into = [m for m in exact.moves if m.source == start]
    assert sorted((sorted(m.before), sorted(m.after)) for m in into) == [
        (["door"], []), (["gate"], [])]
    # r1 itself needs nothing: its move has no condition, and r1 is its own class
    r1 = exact.region_class["r1"]
    assert [(m.before, m.after) for m in exact.moves if m.source == r1] == [(NONE, NONE)]
    # with the quotient r0 and r1 stay apart (r0's move needs an obstacle absent)
    assert abstract(ex).region_class["r0"] != abstract(ex).region_class["r1"]


def test_tagged_transitions_keep_their_moves_apart() -> None:
    """Two transitions into the same island under the same conditions are one move; tagged
    differently (pick and place: which object, which pose) they are two, each with its tag,
    neither dropped for the other, and the tag is a fact; the regions they lead from stay
    apart when their tagged moves differ."""
    from motion.extraction.abstraction import abstract, simulation_reduce

    ex = _extraction(
        [("r0", NONE, NONE), ("r1", A, NONE), ("r2", NONE, NONE)],
        [("r0", "r1", NONE), ("r2", "r1", NONE), ("r1", "r0", NONE), ("r1", "r2", NONE)],
        [("r0", "r2", NONE)],
    )
    plain = abstract(ex)
    into = [m for m in plain.moves if m.target == plain.region_class["r1"]]
    assert len(into) == 1 and into[0].tag == ""
    tags = {"x0": "grasp(b,p0,pick)", "x1": "grasp(b,p1,pick)"}
    tagged = abstract(ex, tags=tags)
    into = [m for m in tagged.moves if m.target == tagged.region_class["r1"]]
    assert sorted(m.tag for m in into) == ["grasp(b,p0,pick)", "grasp(b,p1,pick)"]
    assert all(m.before == NONE and m.after == NONE for m in into)
    facts = tagged.facts()
    assert {f"move_tag({m.id},{m.tag})" for m in into} <= set(facts)
    assert simulation_reduce(tagged) is tagged  # the simulation does not know tags


def test_filters_drop_unshared_labels_and_unexplained_changes() -> None:
    from motion.extraction.abstraction import abstract

    both = A | B
    ex = _extraction(
        [("r0", NONE, NONE), ("r1", A, NONE), ("r2", both, NONE), ("r3", B, NONE)],
        [("r0", "r1", NONE), ("r1", "r0", NONE), ("r1", "r2", NONE), ("r2", "r1", NONE),
         ("r0", "r3", NONE), ("r3", "r0", NONE), ("r1", "r3", NONE)],
    )
    only_a = abstract(ex, usable_atoms={"touching(a)"})
    assert {c.label for c in only_a.classes} == {NONE, A}
    assert only_a.stats.unusable_regions == 2
    # no action switches touching(a) off and touching(b) on at once
    one_at_a_time = abstract(ex, allowed=lambda on, off: len(on) + len(off) == 1)
    assert one_at_a_time.stats.unexplained_transitions == 1
    assert all(len(m.on) + len(m.off) == 1 for m in one_at_a_time.moves)


def test_abstraction_is_deterministic() -> None:
    from motion.extraction.abstraction import abstract, simulation_reduce
    from motion.extraction.extract import extract

    for seed in range(3):
        ex = extract(random_graph(seed), [("gate", "~opened(d)")], ATOMS)
        one, two = simulation_reduce(abstract(ex)), simulation_reduce(abstract(ex))
        assert one.facts() == two.facts() and one.region_class == two.region_class
