"""The PDDL front end: translation, refused requirements, names, IPC plans, round trips.

Round trips solve the translated theory with cpmp and check the plan twice, independently
of the translation: by replaying it in `benchmarks/pddl_sim.py` (a plain simulation of PDDL
semantics over the `pddl` package's reading of the files) and by comparing its length with
a breadth-first search over the same semantics.
"""

from __future__ import annotations

import dataclasses
import itertools
import random
import re
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

import pytest
from pddl_oracle import assert_shortest, files, sim
from sample_theories import pddl_tasks

from sitcalc import pddl
from sitcalc.errors import CpmpError, ParseError
from sitcalc.pddl import commute as pddl_commute
from sitcalc.pddl import lmcut as pddl_lmcut
from sitcalc.pddl import load as pddl_load
from sitcalc.pddl import relaxed as pddl_relaxed
from sitcalc.pddl import solve as pddl_solve
from sitcalc.pddl.read import _Reader
from sitcalc.pddl.simplify import Action, simplify_task
from sitcalc.solving.result import Status

HERE = Path(__file__).parent
DOMAINS = HERE / "pddl"
IPC = HERE.parent.parent / "shared" / "benchmarks" / "ipc"
# the shipped IPC instances live next to the repository (../shared), not in it: a checkout
# without that folder skips the tests that read them
needs_ipc = pytest.mark.skipif(not IPC.is_dir(), reason=f"IPC instances not available ({IPC})")
SMALL = ["briefcase", "transport", "house", "gripper2", "costs", "names", "symblocks",
         "miconic_adl", "ferry", "hanoi", "visitall", "sweep", "typed_transport",
         "cost_functions", "two_classes", "drivers", "storage_types", "noprec", "emptyprec",
         "adl_types", "no_requirements"]


def solve_pddl(domain: Path, problem: Path, **options: object) -> tuple[list[str], int | None]:
    from sitcalc.solving.solver import solve

    theory = pddl.load_pddl(domain, problem, **options)  # type: ignore[arg-type]
    result = solve(theory, max_horizon=30, timeout=60)
    assert result.status is Status.PLAN_FOUND, result.reason
    return pddl.plan_to_ipc(result.plan or (), theory), result.horizon


# --------------------------------------------------------------------------- translation


def test_strips_untyped_type_predicates_become_sorts() -> None:
    text = pddl.translate(*files("gripper2"))
    # (room ?r), (ball ?b) are static unary "type predicates": they become sorts
    assert "sort room = {rooma, roomb}." in text
    assert "sort ball = {ball1, ball2, ball3}." in text
    assert "action move(room, room)." in text
    assert "rigid room" not in text and "room(From)" not in text
    # domain constants take part like objects
    assert "poss(pick_left(Obj, Room), S) <-> at(Obj, Room) & at_robby(Room) & free(left)." \
        in text
    assert "fluent carry(ball, " in text


def test_literal_translation_keeps_guards() -> None:
    text = pddl.translate(*files("gripper2"), infer_sorts=False)
    assert "action move(object, object)." in text
    assert "rigid room(object)." in text
    assert "room(From) & room(To) & at_robby(From)" in text


def test_typing_hierarchy_and_either() -> None:
    text = pddl.translate(*files("transport"))
    assert "sort vehicle = truck + car." in text
    assert "sort locatable = vehicle + package." in text
    assert "sort location = {garage, north, south}." in text  # the constant is a member
    assert "fluent parked(vehicle)." in text  # (either truck car) = vehicle's objects
    assert "action drive(vehicle, location, location)." in text
    assert "goal forall V: vehicle. at(V, garage) & parked(V)." in text


def test_static_predicates_are_rigid_with_facts() -> None:
    translation = pddl.translate_full(*files("transport"))
    assert translation.static_predicates == ("road",)
    assert "rigid road(location, location)." in translation.text
    assert "road(garage, north)." in translation.text
    assert "fluent road" not in translation.text
    assert "fluent at(locatable, location)." in translation.text


def test_negative_disjunctive_quantified_preconditions_and_equality() -> None:
    text = pddl.translate(*files("house"))
    assert ("poss(walk(A, B), S) <-> at(A) & A != B & (door(A, B) | door(B, A)) & "
            "(~locked(A, B) | (exists K: key. holding(K) & fits(K, A, B)))." in text)
    assert "poss(finish, S) <-> forall R: room. R != hall -> visited(R)." in text
    assert "rigid locked(room, room)." in text


def test_conditional_and_forall_effects() -> None:
    text = pddl.translate(*files("briefcase"))
    assert "move(M, L) causes is_at(L) & ~is_at(M)." in text
    assert "move(M, L) causes at(X, L) & ~at(X, M) if in_pred(X)." in text
    assert "poss(move(M, L), S) <-> is_at(M) & M != L." in text


def test_forall_effect_narrower_than_the_fluent_gets_a_membership_guard(tmp_path: Path
                                                                        ) -> None:
    domain = tmp_path / "d.pddl"
    domain.write_text("""(define (domain d) (:requirements :adl)
      (:types a b - thing)
      (:predicates (mark ?x - thing) (go))
      (:action press :parameters () :precondition (go)
        :effect (forall (?x - a) (mark ?x)))
      (:action reset :parameters (?y - b) :precondition (go) :effect (not (mark ?y))))""")
    problem = tmp_path / "p.pddl"
    problem.write_text("""(define (problem p) (:domain d) (:objects a1 a2 - a b1 - b)
      (:init (go)) (:goal (and (mark a1) (mark a2) (not (mark b1)))))""")
    text = pddl.translate(domain, problem)
    assert "press causes mark(X) if X in a." in text
    plan, horizon = solve_pddl(domain, problem)
    assert horizon == 1 and plan == ["(press)"]


def test_translation_is_deterministic_and_checks() -> None:
    for name in SMALL:
        first = pddl.translate(*files(name))
        assert first == pddl.translate(*files(name))
        theory = pddl.load_pddl(*files(name))
        assert theory.actions


def test_unread_and_never_true_parts_are_dropped_with_a_note() -> None:
    translation = pddl.translate_full(*files("names"))
    assert any("predicate s0 is not declared" in n for n in translation.notes)
    assert "s0_pred" not in translation.text


# --------------------------------------------------------------------------- invariants


def _invariants(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith("always ")]


@needs_ipc
def test_blocks_invariants_are_found() -> None:
    text = pddl.translate(IPC / "blocks" / "domain.pddl", IPC / "blocks" / "probBLOCKS-4-0.pddl")
    found = set(_invariants(text))
    assert {
        "always ~(handempty & holding(D)).",          # the hand holds at most one block
        "always holding(C) & holding(D) -> C = D.",
        "always on(X, C) & on(X, D) -> C = D.",       # a block is on at most one thing
        "always on(C, X) & on(D, X) -> C = D.",       # at most one block on another
        "always ~(clear(X) & on(D, X)).",
        "always ~(holding(X) & ontable(X)).",
    } <= found


@needs_ipc
def test_logistics_invariants_are_found() -> None:
    text = pddl.translate(IPC / "logistics00" / "domain.pddl",
                          IPC / "logistics00" / "probLOGISTICS-4-0.pddl")
    assert set(_invariants(text)) == {
        "always at(X, C) & at(X, D) -> C = D.",
        "always ~(at(X, C) & in_pred(X, D)).",
        "always in_pred(X, C) & in_pred(X, D) -> C = D.",
    }


def test_invariants_are_not_claimed_when_an_add_is_unbalanced() -> None:
    # briefcase: `move` adds at(X, L) under a condition that does not require at(X, M), so
    # "a portable is at one place" cannot be proved by induction and must not be claimed
    text = pddl.translate(*files("briefcase"))
    assert not any("at(X, C) & at(X, D)" in line for line in _invariants(text))
    assert "always is_at(C) & is_at(D) -> C = D." in text


@pytest.mark.parametrize("name", ["gripper2", "house", "transport", "briefcase", "names",
                                  "symblocks"])
def test_invariants_hold_in_every_reachable_state(name: str) -> None:
    """Every claimed invariant holds in every state reachable in the theory without them,
    and the invariants remove no optimal plan (the oracle counts them)."""
    from sitcalc.progression import evaluate
    from sitcalc.progression.oracle import shortest_plan

    domain, problem = files(name)
    theory = pddl.load_pddl(domain, problem, symmetry=False)
    plain = pddl.load_pddl(domain, problem, invariants=False, symmetry=False)
    assert len(theory.constraints) > len(plain.constraints) == 0
    actions = evaluate.ground_actions(plain)
    start = evaluate.initial_state(plain)
    seen = {start}
    frontier = [start]
    while frontier:
        state = frontier.pop()
        assert evaluate.constraints_hold(theory, state), state
        for action in actions:
            successor = evaluate.progress(plain, state, action)
            if isinstance(successor, evaluate.State) and successor not in seen:
                seen.add(successor)
                frontier.append(successor)
    with_inv, without = shortest_plan(theory), shortest_plan(plain)
    assert (with_inv.length, with_inv.count) == (without.length, without.count)


def test_the_invariants_the_checker_is_spared_hold_in_the_initial_state(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """load_pddl checks its translation without evaluating the state invariants in s0 (their
    induction starts there); the checker's own evaluation agrees on every task."""
    from sitcalc.check import check
    from sitcalc.language.parse import parse_text
    from sitcalc.progression import evaluate

    tasks = pddl_tasks()
    assert len(tasks) > 30
    with_invariants = 0
    for domain, problem in tasks:
        text = pddl.translate(domain, problem, symmetry=True)
        theory = check(parse_text(text, pddl.sc_file_name(problem)))  # evaluates them in s0
        with_invariants += bool(theory.constraints)
    assert with_invariants > 20

    def refuse(*args: object, **kwargs: object) -> bool:
        raise AssertionError("load_pddl evaluated a constraint in s0")

    monkeypatch.setattr(evaluate, "holds", refuse)
    domain, problem = files("gripper2")
    assert pddl.load_pddl(domain, problem).constraints
    with pytest.raises(AssertionError, match="evaluated"):
        check(parse_text(pddl.translate(domain, problem), "g.sc"))


def test_stats_count_the_search_work_the_same_in_every_run() -> None:
    """Each step records clasp's conflicts and choices, the totals are their sums, and with
    one solver thread the counts are the same in two runs (the times are not)."""
    domain, problem = files("gripper2")
    runs = [pddl.solve_pddl(domain, problem) for _ in range(2)]
    for result in runs:
        assert result.status is Status.PLAN_FOUND
        stats = result.stats
        assert stats.conflicts == sum(s.conflicts for s in stats.steps) > 0
        assert stats.choices == sum(s.choices for s in stats.steps) > 0
        refuted = [s for s in stats.steps if s.result == "UNSAT"]
        assert refuted and any(s.conflicts > 0 for s in refuted)
        data = result.to_json()["stats"]
        assert data["conflicts"] == stats.conflicts and data["choices"] == stats.choices
        assert [s["conflicts"] for s in data["steps"]] == [s.conflicts for s in stats.steps]
    first, second = ([(s.horizon, s.result, s.conflicts, s.choices) for s in r.stats.steps]
                     for r in runs)
    assert first == second


def _brute_relaxed(actions: Sequence[Action], static: dict[str, frozenset[tuple[str, ...]]],
                   init: frozenset[tuple[str, tuple[str, ...]]]
                   ) -> set[tuple[str, tuple[str, ...]]]:
    """The names of the relaxed-ground actions, by trying every binding of every action's
    parameters until no atom is added: the oracle of the join `_ground_relaxed` runs."""
    from itertools import product

    from sitcalc.pddl.model import FAtom, conjuncts

    reached = set(init)
    names: set[tuple[str, tuple[str, ...]]] = set()
    changed = True
    while changed:
        changed = False
        for action in actions:
            params = [p for p, _ in action.params]
            atoms = [c for c in conjuncts(action.pre) if isinstance(c, FAtom)]
            for values in product(*(sorted(d) for _, d in action.params)):
                env = dict(zip(params, values, strict=True))
                ground = [(a.pred, tuple(env[n] if k == "?" else n for k, n in a.args))
                          for a in atoms]
                if not all(args in static[pred] if pred in static else (pred, args) in reached
                           for pred, args in ground):
                    continue
                possible, _pre = pddl_relaxed.required_atoms(action.pre, env, static)
                if not possible:
                    continue
                names.add((action.name, values))
                for eff in action.effects:
                    evars = [v for v, _ in eff.vars]
                    for more in product(*(sorted(d) for _, d in eff.vars)):
                        inner = {**env, **dict(zip(evars, more, strict=True))}
                        fires, cond = pddl_relaxed.required_atoms(eff.cond, inner, static)
                        if not fires or not cond <= reached:
                            continue
                        for lit in eff.literals:
                            atom = (lit.pred, tuple(inner[n] if k == "?" else n
                                                    for k, n in lit.args))
                            if lit.positive and atom not in reached:
                                reached.add(atom)
                                changed = True
    return names


@pytest.mark.parametrize("name", ["ferry", "gripper2", "transport", "briefcase", "hanoi",
                                  "symblocks", "drivers", "visitall", "sweep", "house"])
def test_relaxed_grounding_finds_what_trying_every_binding_finds(name: str) -> None:
    """The join (atoms indexed by the positions earlier atoms bind, static atoms first) grounds
    exactly the actions a brute-force fixpoint over all parameter bindings does."""
    task = pddl.read_task(*files(name))
    prepared = pddl_relaxed.prepare(task, True)
    ground = pddl_relaxed._ground_relaxed(prepared.actions, prepared.static, prepared.init)
    expected = _brute_relaxed(prepared.actions, prepared.static, prepared.init)
    assert ground and {g.name for g in ground} == expected


@needs_ipc
def test_grounding_for_invariants_has_a_deterministic_work_limit() -> None:
    task = pddl.read_task(IPC / "blocks" / "domain.pddl", IPC / "blocks" / "probBLOCKS-4-0.pddl")
    actions, _goal, static_names, _notes = simplify_task(task, True)
    static = {p: frozenset(a for n, a in task.init if n == p) for p in static_names}
    assert len(pddl_relaxed._ground_relaxed(actions, static, task.init)) == 40
    with pytest.raises(pddl_relaxed._TooBig):
        pddl_relaxed._ground_relaxed(actions, static, task.init, work=10)
    with pytest.raises(pddl_relaxed._TooBig):
        pddl_relaxed._ground_relaxed(actions, static, task.init, limit=5)


def test_invariants_can_be_turned_off() -> None:
    text = pddl.translate(*files("gripper2"), invariants=False)
    assert not _invariants(text)


def _all_reachable_states(domain: Path, problem: Path, limit: int = 5_000
                          ) -> set[frozenset[tuple[str, tuple[str, ...]]]] | None:
    """Every state reachable from the initial one under the PDDL semantics (pddl_sim), or
    None past `limit` states."""
    task = sim.Task(domain, problem)
    actions = list(task.ground_actions())
    seen = {task.init}
    frontier = [task.init]
    while frontier:
        state = frontier.pop()
        for name, args in actions:
            if task.applicable(name, args, state) is None:
                successor = task.apply(name, args, state)
                if successor not in seen:
                    if len(seen) >= limit:
                        return None
                    seen.add(successor)
                    frontier.append(successor)
    return seen


def _mutexes_hold(domain: Path, problem: Path) -> tuple[int, int]:
    """(mutex pairs, reachable states) of a task; asserts that no reachable state holds
    both atoms of a pair, and that no action the analyses leave out for a pair in its
    precondition is possible in one. (0, 0) when the task has too many states."""
    from sitcalc.pddl.mutexes import h2_mutexes

    prepared = pddl_relaxed.prepare(pddl.read_task(domain, problem), True)
    states = _all_reachable_states(domain, problem)
    if states is None or prepared.relaxed is None or prepared.ground is None:
        return 0, 0
    pairs = h2_mutexes(prepared.relaxed, prepared.init)
    assert pairs is not None and pairs == prepared.mutexes
    kept = {g.name for g in prepared.ground}
    left_out = [g.name for g in prepared.relaxed if g.name not in kept]
    task = sim.Task(domain, problem)
    for state in states:
        for p, q in pairs:
            assert not (p in state and q in state), (domain, problem, p, q)
        for name, args in left_out:
            assert task.applicable(name, args, state) is not None, (domain, name, args)
    return len(pairs), len(states)


# the first task of these benchmarks/domains folders has a state space the plain simulation
# enumerates in well under a second (the others take minutes)
ENUMERABLE = ("assembly", "briefcase", "depot", "driverlog", "fridge", "maintenance",
              "miconic-simple", "movie", "openstacks", "schedule", "storage", "transport",
              "trucks", "visitall", "zenotravel")


def test_h2_mutexes_hold_in_every_reachable_state() -> None:
    """On the tasks of tests/pddl and small ones of benchmarks/domains (STRIPS and ADL,
    conditional and universal effects among them): no state reachable under the PDDL
    semantics has both atoms of a pair h^2 calls mutex."""
    checked = pairs = 0
    for domain, problem in pddl_tasks():
        if domain.parent.parent.name == "domains" and domain.parent.name not in ENUMERABLE:
            continue
        found, states = _mutexes_hold(domain, problem)
        checked += states > 0
        pairs += found
    assert checked >= 30 and pairs > 500, (checked, pairs)


def test_h2_mutexes_hold_on_random_strips_tasks(tmp_path: Path) -> None:
    rng = random.Random(1213)
    with_pairs = 0
    for k in range(80):
        domain, problem = tmp_path / f"d{k}.pddl", tmp_path / f"p{k}.pddl"
        _random_strips(rng, domain, problem)
        found, states = _mutexes_hold(domain, problem)
        with_pairs += found > 0 and states > 1
    assert with_pairs >= 15


def test_h2_mutexes_beyond_the_invariants_are_written_and_keep_the_optimum() -> None:
    """trucks (benchmarks/domains): a package is at one place, but no at-most-one invariant
    says so (a package is delivered, carried or somewhere); h^2 finds it, the translation
    writes the pairs as a rigid and one `always`, and the plans stay as short."""
    domain = HERE.parent / "benchmarks" / "domains" / "trucks" / "domain.pddl"
    problem = domain.parent / "p01.pddl"
    text = pddl.translate(domain, problem)
    assert "mutex_at_at(package1, l1, package1, l2)." in text
    assert "always ~(mutex_at_at(X1, X2, Y1, Y2) & at(X1, X2) & at(Y1, Y2))." in text
    assert "mutex_" not in pddl.translate(domain, problem, invariants=False)
    result = pddl.solve_pddl(domain, problem)
    assert result.horizon == sim.shortest_plan_length(domain, problem)
    blocks = pddl.translate(DOMAINS / "symblocks" / "domain.pddl",
                            DOMAINS / "symblocks" / "p1.pddl")
    # an invariant already makes these exclusive: no pair of its atoms is written again
    assert "always on(X, C) & on(X, D) -> C = D." in blocks
    assert not any(line.startswith("mutex_on_on(") and _same_block_twice(line)
                   for line in blocks.splitlines())


def _same_block_twice(line: str) -> bool:
    """A `mutex_on_on(x, y, x, z)` fact: one block on two things, which the invariant
    already forbids."""
    for fact in re.findall(r"mutex_on_on\(([^)]*)\)", line):
        x1, _y1, x2, _y2 = (a.strip() for a in fact.split(","))
        if x1 == x2:
            return True
    return False


def test_h2_mutexes_have_a_work_limit() -> None:
    from sitcalc.pddl.mutexes import h2_mutexes

    prepared = pddl_relaxed.prepare(pddl.read_task(*files("gripper2")), True)
    assert prepared.relaxed is not None
    assert h2_mutexes(prepared.relaxed, prepared.init)
    assert h2_mutexes(prepared.relaxed, prepared.init, work=3) is None


def test_actions_no_reachable_state_allows_are_left_out() -> None:
    """trucks p02: drive and deliver instances whose precondition holds an h^2 mutex pair (a
    truck at two places, a time and a later one) are left out of the analyses and of the
    translation; LM-cut over the others is one higher (8, still at most the optimum 8), and
    the plan stays as short."""
    domain = HERE.parent / "benchmarks" / "domains" / "trucks" / "domain.pddl"
    problem = domain.parent / "p02.pddl"
    prepared = pddl_relaxed.prepare(pddl.read_task(domain, problem), True)
    assert prepared.relaxed is not None and prepared.ground is not None
    assert len(prepared.ground) < len(prepared.relaxed)
    unpruned = pddl_relaxed.prepare(pddl.read_task(domain, problem), True)
    unpruned.__dict__["ground"] = unpruned.relaxed  # the analyses over every instance
    assert pddl_lmcut.landmarks_of(unpruned, None).value == 7
    assert pddl_lmcut.landmarks_of(prepared, None).value == 8
    optimal = 8  # benchmarks/domains/optimal.tsv (a breadth-first search takes a minute)
    result = pddl.solve_pddl(domain, problem)
    assert result.status is Status.PLAN_FOUND and result.horizon == optimal
    assert sim.validate(domain, problem, pddl.plan_to_ipc(result.plan or ())).valid
    # the relevance guards list the useful instances: none that is left out, though some
    # would count as relevant over every instance
    from sitcalc.pddl.relevance import relevant_actions

    left_out = {g.name for g in prepared.relaxed} - {g.name for g in prepared.ground}
    assert left_out & (relevant_actions(unpruned) or set())
    text = pddl.translate_full(domain, problem, relevance=True).text
    listed = {("deliver", tuple(a.strip() for a in m.split(",")))
              for m in re.findall(r"useful_deliver\(([^)]*)\)\.", text)}
    assert listed and not listed & left_out


def test_a_goal_that_needs_a_mutex_pair_is_unsolvable_at_once(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A ball in both rooms: the horizons would each be refuted, but proving that no plan
    of any length exists took the search past two minutes; h^2 says so before any
    grounding, and names the two atoms."""
    from sitcalc.tools.cli import main

    domain, problem = files("gripper2")
    other = tmp_path / "both.pddl"
    other.write_text(problem.read_text().replace(
        "(:goal (and", "(:goal (and (at ball1 rooma)"))
    assert sim.shortest_plan_length(domain, other) is None
    result = pddl.solve_pddl(domain, other)
    assert result.status is Status.UNSOLVABLE and not result.stats.steps
    assert "(at ball1 rooma) and (at ball1 roomb)" in result.reason
    capsys.readouterr()
    assert main(["solve", str(domain), str(other)]) == 1
    assert "no reachable state has both" in capsys.readouterr().out
    assert pddl.solve_pddl(domain, problem).status is Status.PLAN_FOUND


# --------------------------------------------------------------------------- symmetry


@needs_ipc
def test_interchangeable_objects_are_found() -> None:
    gripper = pddl.translate(IPC / "gripper" / "domain.pddl", IPC / "gripper" / "prob01.pddl",
                             symmetry=True)
    assert "swappable(ball4, ball3)." in gripper and "swappable(left, right)." in gripper
    assert "swappable(rooma" not in gripper  # the goal tells the rooms apart
    # domain constants are never swapped
    assert "swappable(left" not in pddl.translate(*files("gripper2"), symmetry=True)
    # the goal tells these blocks apart: no symmetry, nothing added
    blocks = pddl.translate(IPC / "blocks" / "domain.pddl",
                            IPC / "blocks" / "probBLOCKS-4-0.pddl", symmetry=True)
    assert "swappable" not in blocks


def test_translate_is_faithful_and_load_breaks_symmetry() -> None:
    assert "swappable" not in pddl.translate(*files("symblocks"))
    theory = pddl.load_pddl(*files("symblocks"))
    assert "swappable" in theory.symbol_map


@pytest.mark.parametrize("name", ["symblocks", "gripper2"])
def test_symmetry_breaking_keeps_the_optimum(name: str) -> None:
    from sitcalc.progression.oracle import shortest_plan

    domain, problem = files(name)
    broken = shortest_plan(pddl.load_pddl(domain, problem, symmetry=True))
    plain = shortest_plan(pddl.load_pddl(domain, problem, symmetry=False))
    assert broken.length == plain.length == sim.shortest_plan_length(domain, problem)
    assert 0 < broken.count < plain.count  # fewer plans: symmetric copies are cut
    plan, horizon = solve_pddl(domain, problem)
    assert sim.validate(domain, problem, plan).valid and horizon == plain.length


# --------------------------------------------------------------------------- no-op instances


def _action(text: str) -> tuple[object, object, object]:
    """params, precondition and effects of the one action of a small typed domain."""
    domain = f"""(define (domain d) (:requirements :typing :negative-preconditions :equality)
      (:types place) (:constants home - place)
      (:predicates (at ?p - place) (seen ?p - place) (busy))
      {text})"""
    problem = ("(define (problem p) (:domain d) (:objects a b - place) (:init (at a))"
               " (:goal (at b)))")
    reader = _Reader("d.pddl", domain, "p.pddl", problem)
    action = reader.read().actions[0]
    return action.params, action.pre, action.effects


NOOP_CASES = [
    # an add that is a precondition, a delete that is added again
    ("(:action go :parameters (?f ?t - place) :precondition (at ?f)"
     " :effect (and (at ?t) (not (at ?f))))", [[("?t", "?f")]]),
    # a delete of an atom the precondition requires false
    ("(:action mark :parameters (?p - place) :precondition (and (seen ?p) (not (at ?p)))"
     " :effect (and (seen ?p) (not (at ?p))))", [[]]),
    # with a domain constant
    ("(:action back :parameters (?f - place) :precondition (at ?f)"
     " :effect (and (at home) (not (at ?f))))", [[("?f", "home")]]),
    # the precondition already excludes the case
    ("(:action go :parameters (?f ?t - place) :precondition (and (at ?f) (not (= ?f ?t)))"
     " :effect (and (at ?t) (not (at ?f))))", []),
    # an add that nothing requires: it can change the state
    ("(:action go :parameters (?f ?t - place) :precondition (at ?f)"
     " :effect (and (at ?t) (busy) (not (at ?f))))", []),
    # a conditional effect: not analysed
    ("(:action go :parameters (?f ?t - place) :precondition (at ?f)"
     " :effect (and (at ?t) (not (at ?f)) (when (busy) (seen ?t))))", []),
]


@pytest.mark.parametrize(("text", "expected"), NOOP_CASES)
def test_noop_cases_name_the_instances_that_change_nothing(text: str,
                                                           expected: list[list[tuple[str, str]]]
                                                           ) -> None:
    params, pre, effects = _action(text)
    cases = pddl.noop_cases(params, pre, effects)  # type: ignore[arg-type]
    def name(term: tuple[str, str]) -> str:
        return ("?" if term[0] == "?" else "") + term[1]
    assert [[(name(x), name(y)) for x, y in case] for case in cases] == expected


def test_load_leaves_out_noop_instances_and_translate_keeps_them() -> None:
    domain, problem = files("gripper2")
    assert "!=" not in pddl.translate(domain, problem)
    text = pddl.translate_full(domain, problem, noops=True).text
    assert "poss(move(From, To), S) <-> at_robby(From) & To != From." in text
    theory = pddl.load_pddl(domain, problem)
    assert pddl.solve_pddl(domain, problem, theory=theory).horizon == \
        sim.shortest_plan_length(domain, problem)


def _plans_kept_and_lost(programs: dict[bool, str], optimal: int
                         ) -> Iterator[tuple[int, set[frozenset[str]], set[frozenset[str]]]]:
    """At the optimal length and the two after it, the plans of the program with a
    reduction (`programs[True]`) and those of the one without it that it lost; a reduction
    only removes plans (asserted). Horizons with too many plans to list are skipped."""
    for horizon in range(optimal, optimal + 3):
        plans = {n: _plans_at(programs[n], horizon, idle_end=False, limit=5000)
                 for n in (False, True)}
        if plans[False] is None or plans[True] is None:
            continue
        assert plans[True] <= plans[False]
        yield horizon, plans[True], plans[False] - plans[True]


# the tasks of SMALL with no-op instances (ferry, sweep and typed_transport exclude them in
# their PDDL already)
NOOP_TASKS = ["gripper2", "hanoi", "costs", "drivers", "storage_types", "miconic_adl",
              "cost_functions"]


@pytest.mark.parametrize("name", NOOP_TASKS)
def test_noop_instances_are_only_steps_that_change_nothing(name: str) -> None:
    """At the optimal length the plans are the same with and without the no-op instances;
    one or two steps longer, every plan that is lost has a step that leaves the state as it was
    (replayed by the PDDL simulation). Plans may keep such steps where an action changes
    nothing only in some states: only instances that never change a state are left out."""
    from sitcalc.compile import compile_theory

    domain, problem = files(name)
    task = sim.Task(domain, problem)
    optimal = sim.shortest_plan_length(domain, problem)
    assert optimal is not None
    theories = {n: pddl.load_pddl(domain, problem, symmetry=False, noops=n) for n in (False, True)}
    programs = {n: compile_theory(t).text() for n, t in theories.items()}
    assert programs[False] != programs[True]

    def idles(plan: frozenset[str]) -> bool:
        steps = sorted(plan, key=lambda atom: int(atom.rsplit(",", 1)[1][:-1]))
        lines = pddl.plan_to_ipc(tuple(a[len("occurs("):a.rindex(",")] for a in steps),
                                 theories[False])
        state = task.init
        for line in lines:
            step_name, args = sim.parse_plan_line(line)
            after = task.apply(step_name, args, state)
            if after == state:
                return True
            state = after
        return False

    cut = 0
    for horizon, _kept, lost in _plans_kept_and_lost(programs, optimal):
        assert all(idles(plan) for plan in lost), horizon
        if horizon == optimal:
            assert not lost
        cut += len(lost)
    # where a no-op instance is ever possible, longer plans with it were cut (elsewhere its
    # guard is never needed: hanoi's move(D, X, X) needs on(D, X) and clear(X))
    assert (cut > 0) == (name in ("gripper2", "costs"))


# --------------------------------------------------------------------------- relevance

DOMAIN_SUITE = HERE.parent / "benchmarks" / "domains"
# tasks with instances that cannot help reach the goal, small enough to enumerate plans
RELEVANCE_TASKS = [files("relevance"),
                   *[(DOMAIN_SUITE / d / "domain.pddl", DOMAIN_SUITE / d / f"{p}.pddl")
                     for d, p in (("trucks", "p01"), ("maintenance", "p02"),
                                  ("satellite", "p02"))]]


def test_relevance_leaves_out_the_instances_that_cannot_help() -> None:
    """The courier moves p1; loading p2, stamping and sealing add nothing the goal needs."""
    domain, problem = files("relevance")
    assert "useful" not in pddl.translate(domain, problem)
    text = pddl.translate_full(domain, problem, relevance=True).text
    assert "useful_load(p1, a).  useful_load(p1, b).  useful_load(p1, c)." in text
    assert "p2, " not in text.split("% ---- fluents")[0].split("% ---- the action")[1]
    assert "poss(load(P, L), S) <-> truck_at(L) & at(P, L) & useful_load(P, L)." in text
    assert "poss(seal(P), S) <-> stamped(P) & false." in text
    assert pddl.solve_pddl(domain, problem).horizon == sim.shortest_plan_length(domain, problem)


def test_relevance_lists_the_fewer_instances() -> None:
    """A rigid lists the relevant instances, or the others when they are fewer."""
    domain = DOMAIN_SUITE / "trucks" / "domain.pddl"
    text = pddl.translate_full(domain, domain.parent / "p02.pddl", relevance=True).text
    assert "& useful_deliver(" in text  # few of the deliveries help
    # of the drives, the few left out are those no reachable state allows (h^2)
    assert "& ~useless_drive(" in text
    domain = IPC / "logistics00" / "domain.pddl"
    if domain.is_file():
        text = pddl.translate_full(domain, domain.parent / "probLOGISTICS-4-0.pddl",
                                   relevance=True).text
        assert "& ~useless_load_truck(Obj, Truck, Loc)" in text  # 2 packages of 6 unused


@pytest.mark.parametrize("text", [
    # a negative precondition: `clean` adds nothing, but `finish` needs what it deletes
    "(:action clean :parameters () :precondition (dirty) :effect (not (dirty)))"
    "(:action finish :parameters () :precondition (not (dirty)) :effect (done))",
    # an effect condition that reads a fluent: dropping a step can make one fire
    "(:action clean :parameters () :precondition (dirty) :effect (not (dirty)))"
    "(:action finish :parameters () :precondition (and)"
    " :effect (and (when (dirty) (not (done))) (when (not (dirty)) (done))))",
])
def test_relevance_stays_off_where_a_left_out_step_could_matter(tmp_path: Path,
                                                                  text: str) -> None:
    from sitcalc.pddl.relevance import relevant_actions

    domain, problem = tmp_path / "domain.pddl", tmp_path / "p.pddl"
    domain.write_text("(define (domain d) (:requirements :adl) (:predicates (dirty) (done))"
                      f" {text})")
    problem.write_text("(define (problem p) (:domain d) (:init (dirty)) (:goal (done)))")
    prepared = pddl_relaxed.prepare(pddl.read_task(domain, problem), True)
    assert prepared.ground is not None and relevant_actions(prepared) is None
    assert pddl.solve_pddl(domain, problem).horizon == 2 == \
        sim.shortest_plan_length(domain, problem)


def test_relevance_reads_atomic_preconditions_off_the_grounding(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A precondition of atoms and (in)equalities mentions exactly the atoms the relaxed
    grounding found the instance to require: the shortcut finds the same relevant actions
    as the walk over the formula, on every task of tests/pddl and benchmarks/domains (34
    where the analysis applies)."""
    from sitcalc.pddl import relevance

    compared = 0
    for domain, problem in pddl_tasks():
        prepared = pddl_relaxed.prepare(pddl.read_task(domain, problem), True)
        fast = relevance.relevant_actions(prepared)
        with monkeypatch.context() as m:
            m.setattr(relevance, "_atomic", lambda pre, static: False)
            slow = relevance.relevant_actions(prepared)
        assert fast == slow, (domain, problem)
        compared += fast is not None
    assert compared >= 30, compared


def test_relevance_gives_up_past_its_work_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    """A count of formula nodes, not a time, bounds the analysis: past it nothing is left
    out, and the translation is the same in every run."""
    from sitcalc.pddl import relevance

    domain, problem = files("relevance")
    prepared = pddl_relaxed.prepare(pddl.read_task(domain, problem), True)
    assert relevance.relevant_actions(prepared) is not None
    monkeypatch.setattr(relevance, "WORK_LIMIT", 5)
    assert relevance.relevant_actions(prepared) is None
    text = pddl.translate_full(domain, problem, relevance=True).text
    assert text == pddl.translate_full(domain, problem).text


@pytest.mark.parametrize(("domain", "problem"), RELEVANCE_TASKS,
                         ids=[f"{d.parent.name}-{p.stem}" for d, p in RELEVANCE_TASKS])
def test_no_shortest_plan_has_an_irrelevant_step(domain: Path, problem: Path) -> None:
    """At the optimal length the plans are the same with and without the irrelevant
    instances; one or two steps longer, every plan that is lost has one."""
    from sitcalc.compile import compile_theory
    from sitcalc.pddl.relevance import relevant_actions

    optimal = sim.shortest_plan_length(domain, problem)
    assert optimal is not None
    theories = {n: pddl.load_pddl(domain, problem, symmetry=False, relevance=n)
                for n in (False, True)}
    programs = {n: compile_theory(t).text() for n, t in theories.items()}
    prepared = pddl_relaxed.prepare(pddl.read_task(domain, problem), True)
    useful = relevant_actions(prepared)
    assert useful is not None and prepared.ground is not None
    assert len(useful) < len(prepared.ground)
    names = pddl.name_map_of(theories[False])

    def irrelevant(plan: frozenset[str]) -> bool:
        steps = [a[len("occurs("):a.rindex(",")] for a in plan]
        for line in pddl.plan_to_ipc(steps, names):
            name, *args = line[1:-1].split()
            if (name, tuple(args)) not in useful:
                return True
        return False

    cut = 0
    for horizon, kept, lost in _plans_kept_and_lost(programs, optimal):
        assert all(irrelevant(plan) for plan in lost), horizon
        assert not any(irrelevant(plan) for plan in kept), horizon
        if horizon == optimal:
            assert not lost and kept
        cut += len(lost)
    # in trucks a left-out delivery puts a package where or when the goal does not want
    # it, so no plan of these lengths has one; elsewhere longer plans with them were cut
    assert (cut > 0) == (domain.parent.name != "trucks")


@pytest.mark.parametrize(("name", "goal", "pddl_goal"), [
    ("relevance", "at(p2, c)", "(at p2 c)"),        # relevance was read off at(p1, c)
    ("gripper2", "at(ball2, roomb)", "(at ball2 roomb)"),  # symmetry, off all three balls
])
def test_goal_option_plans_without_what_was_read_off_the_problems_goal(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, goal: str,
        pddl_goal: str) -> None:
    """`cpmp solve D P --goal G` plans for G: without the symmetry breaking and relevance
    guards read off the problem's goal, its plan is as short as a breadth-first search for
    G finds (with them the courier's p2 could not move, and gripper's ball2 waited for the
    balls before it)."""
    from sitcalc.tools.cli import main

    domain, problem = files(name)
    text = problem.read_text()
    start = text.index("(:goal")
    other = tmp_path / "goal.pddl"
    other.write_text(text[:start] + f"(:goal {pddl_goal}))")
    optimal = sim.shortest_plan_length(domain, other)
    capsys.readouterr()
    assert main(["solve", str(domain), str(problem), "--goal", goal,
                 "--plan-format", "ipc"]) == 0
    steps = [line for line in capsys.readouterr().out.splitlines() if line.startswith("(")]
    assert len(steps) == optimal and sim.validate(domain, other, steps).valid
    for given in (False, True):
        assert main(["compile", str(domain), str(problem)]
                    + (["--goal", goal] if given else [])) == 0
        out = capsys.readouterr().out
        guards = "useful_" in out or "useless_" in out or "swappable(" in out
        assert guards != given


def test_solve_pddl_refuses_another_goal() -> None:
    """Its reductions are read off the problem's goal: a named error says what to do."""
    from sitcalc.errors import SolveError

    with pytest.raises(SolveError, match="symmetry=False, relevance=False"):
        pddl.solve_pddl(*files("relevance"), goal="at(p2, c)")


def _random_strips(rng: random.Random, domain: Path, problem: Path) -> None:
    """Write a random untyped STRIPS task over three objects: unary and binary fluents, a
    static relation, actions with positive preconditions and add and delete lists, and as
    the goal some atoms that a random walk of up to eight steps made true."""
    objs = ["a", "b", "c"]
    preds = [("p", 1), ("q", 1), ("r", 2)]

    def atom(params: list[str]) -> str:
        name, arity = rng.choice(preds)
        return f"({name} {' '.join(rng.choice(params) for _ in range(arity))})"

    actions = []
    for k in range(rng.randint(3, 5)):
        params = [f"?x{i}" for i in range(rng.randint(1, 2))]
        pre = [atom(params) for _ in range(rng.randint(1, 2))]
        if len(params) == 2 and rng.random() < 0.5:
            pre.append("(link ?x0 ?x1)")
        adds = [atom(params) for _ in range(rng.randint(1, 2))]
        dels = [atom(params) for _ in range(rng.randint(0, 2))]
        effect = " ".join(adds + [f"(not {d})" for d in dels if d not in adds])
        actions.append(f"(:action act{k} :parameters ({' '.join(params)})"
                       f" :precondition (and {' '.join(pre)}) :effect (and {effect}))")
    domain.write_text("(define (domain rnd) (:requirements :strips)"
                      " (:predicates (p ?x) (q ?x) (r ?x ?y) (link ?x ?y)) "
                      + " ".join(actions) + ")")
    ground = [f"({n} {' '.join(args)})" for n, k in preds
              for args in itertools.product(objs, repeat=k)]
    init = [g for g in ground if rng.random() < 0.35]
    init += [f"(link {x} {y})" for x in objs for y in objs if rng.random() < 0.5]

    def write(goal: Sequence[str]) -> None:
        problem.write_text(f"(define (problem rp) (:domain rnd) (:objects {' '.join(objs)})"
                           f" (:init {' '.join(init)}) (:goal (and {' '.join(goal)})))")

    write([])
    task = sim.Task(domain, problem)
    steps = list(task.ground_actions())
    state = task.init
    for _ in range(rng.randint(2, 8)):
        possible = [s for s in steps if task.applicable(*s, state) is None]
        if not possible:
            break
        state = task.apply(*rng.choice(possible), state)
    made = sorted(f"({name} {' '.join(args)})" for name, args in state - task.init)
    write(rng.sample(made, min(len(made), rng.randint(1, 3))))


def test_relevance_keeps_the_optimum_of_random_strips_tasks(tmp_path: Path) -> None:
    """Against breadth-first search over the PDDL semantics, on random tasks that have
    instances that cannot help: the same optimum with them left out, and a valid plan."""
    from sitcalc.pddl.relevance import relevant_actions

    rng = random.Random(20261213)
    tried = 0
    lengths: list[int] = []
    while len(lengths) < 30 and tried < 300:
        tried += 1
        domain, problem = tmp_path / f"d{tried}.pddl", tmp_path / f"p{tried}.pddl"
        _random_strips(rng, domain, problem)
        optimal = sim.shortest_plan_length(domain, problem)
        prepared = pddl_relaxed.prepare(pddl.read_task(domain, problem), True)
        useful = relevant_actions(prepared)
        if (optimal is None or optimal < 2 or useful is None or prepared.ground is None
                or len(useful) == len(prepared.ground)):
            continue
        theory = pddl.load_pddl(domain, problem)
        result = pddl.solve_pddl(domain, problem, theory=theory, max_horizon=20, timeout=30)
        assert result.status is Status.PLAN_FOUND and result.horizon == optimal, tried
        steps = pddl.plan_to_ipc(result.plan or (), theory)
        assert sim.validate(domain, problem, steps).valid, tried
        lengths.append(optimal)
    assert len(lengths) == 30 and lengths.count(3) >= 3, (tried, lengths)


def test_min_horizon_keeps_the_steps_that_change_nothing(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A plan of exactly two steps from a to b needs a step that changes nothing (two
    places): `--min-horizon 2` still finds one, and the default search the one-step plan."""
    domain = tmp_path / "domain.pddl"
    problem = tmp_path / "p.pddl"
    domain.write_text("(define (domain walk) (:requirements :strips) (:predicates (at ?p))"
                      " (:action go :parameters (?f ?t) :precondition (at ?f)"
                      " :effect (and (at ?t) (not (at ?f)))))")
    problem.write_text("(define (problem p) (:domain walk) (:objects a b)"
                       " (:init (at a)) (:goal (at b)))")
    from sitcalc.tools.cli import main

    assert pddl.solve_pddl(domain, problem).horizon == 1
    result = pddl.solve_pddl(domain, problem, min_horizon=2, max_horizon=5)
    assert result.status is Status.PLAN_FOUND and result.horizon == 2
    capsys.readouterr()
    assert main(["solve", str(domain), str(problem), "--min-horizon", "2",
                 "--max-horizon", "5", "--plan-format", "ipc"]) == 0
    steps = [line for line in capsys.readouterr().out.splitlines() if line.startswith("(")]
    assert len(steps) == 2 and sim.validate(domain, problem, steps).valid


# --------------------------------------------------------------------------- lower bound


@pytest.mark.parametrize("name", SMALL)
def test_lower_bound_is_admissible(name: str) -> None:
    domain, problem = files(name)
    assert 0 <= pddl.lower_bound(domain, problem) <= sim.shortest_plan_length(domain, problem)


def test_lower_bound_reads_a_universally_quantified_goal() -> None:
    # miconic ADL's goal is (forall (?p - passenger) (served ?p)): its three instances are
    # required, so LM-cut is not 0 (it was, when only a top-level conjunction of atoms was read)
    domain, problem = files("miconic_adl")
    assert sim.shortest_plan_length(domain, problem) == 8
    assert pddl.lower_bound(domain, problem) == 7


@needs_ipc
def test_lower_bound_on_ipc_instances() -> None:
    for (domain_name, problem_name), optimal in _optimal().items():
        bound = pddl.lower_bound(IPC / domain_name / "domain.pddl",
                                 IPC / domain_name / f"{problem_name}.pddl")
        assert 0 < bound <= optimal, (domain_name, problem_name)
    # LM-cut is exact on this miconic instance
    assert pddl.lower_bound(IPC / "miconic" / "domain.pddl", IPC / "miconic" / "s7-0.pddl") == 23


def test_lower_bound_charges_an_action_once_for_all_its_effects() -> None:
    # briefcase p2: one move achieves both goals through two conditional effects
    domain, problem = DOMAINS / "briefcase" / "domain.pddl", DOMAINS / "briefcase" / "p2.pddl"
    assert sim.shortest_plan_length(domain, problem) == 1
    assert pddl.lower_bound(domain, problem) == 1


def _plan_terms(plan: Sequence[str]) -> set[tuple[str, tuple[str, ...]]]:
    return {sim.parse_plan_line(line) for line in plan}


@pytest.mark.parametrize("name", SMALL)
def test_every_plan_hits_every_landmark(name: str) -> None:
    """The cuts are landmarks: plans found without them (no symmetry breaking, several
    models, the optimal length and one more) each do an action of every cut."""
    from sitcalc.solving.solver import solve

    domain, problem = files(name)
    marks = pddl.landmarks(domain, problem)
    optimal = sim.shortest_plan_length(domain, problem)
    assert optimal is not None and marks.value == len(marks.cuts) <= optimal
    theory = pddl.load_pddl(domain, problem, symmetry=False)
    checked = 0
    for length in (optimal, optimal + 1):
        result = solve(theory, min_horizon=length, max_horizon=length, models=20,
                       loop_check=False, timeout=60)
        for plan in result.plans:
            ipc = pddl.plan_to_ipc(plan, theory)
            assert sim.validate(domain, problem, ipc).valid
            done = _plan_terms(ipc)
            for cut in marks.cuts:
                assert done & set(cut), (name, cut, ipc)
            checked += 1
    assert checked > 0


@needs_ipc
def test_landmarks_stopped_by_their_time_limit_keep_the_cuts_found() -> None:
    domain = IPC / "logistics00" / "domain.pddl"
    problem = IPC / "logistics00" / "probLOGISTICS-5-0.pddl"
    full = pddl.landmarks(domain, problem)
    cut_short = pddl.landmarks(domain, problem, time_limit=0.0)
    assert full.value == 25 and len(full.cuts) == 25
    assert cut_short.value == len(cut_short.cuts) == 1  # one iteration, then the limit
    assert cut_short.cuts[0] == full.cuts[0]


def test_landmark_cuts_are_disjoint_and_named_like_the_theory() -> None:
    import clingo

    from sitcalc.compile import compile_theory

    for name in SMALL:
        domain, problem = files(name)
        marks = pddl.landmarks(domain, problem)
        seen: set[tuple[str, tuple[str, ...]]] = set()
        for cut in marks.cuts:
            assert not seen & set(cut)
            seen |= set(cut)
        theory = pddl.load_pddl(domain, problem)
        program = pddl.landmark_program(compile_theory(theory), marks, theory)
        ctl = clingo.Control(["--warn=none"])
        ctl.add("base", [], program.part_text("base"))
        ctl.ground([("base", [])])
        actions = {a.symbol.arguments[0] for a in ctl.symbolic_atoms.by_signature("action", 1)}
        by_cut: dict[int, set[clingo.Symbol]] = {}
        for atom in ctl.symbolic_atoms.by_signature("lm_act", 2):
            index, action = atom.symbol.arguments
            by_cut.setdefault(index.number, set()).add(action)
        assert len(by_cut) == len(marks.cuts), name
        for index, terms in by_cut.items():
            # every cut names actions the compiled theory has (a misnamed cut would make
            # every horizon unsatisfiable)
            assert terms & actions, (name, index, terms)


def test_landmarks_keep_the_best_of_four_tie_breakings(monkeypatch: pytest.MonkeyPatch
                                                       ) -> None:
    """LM-cut runs with ties between preconditions of equal h_max going to the greatest atom,
    then with the other tie-breakings of `LMCUT_TIES` (the least atom first, so no bound is
    below the two runs used before), and keeps the highest value: typed_transport gives 8
    with the greatest atom and 9 with the least."""
    runs: list[tuple[tuple[bool, bool, int], int | None]] = []
    lmcut = pddl_lmcut._lmcut_cuts

    def spy(*args: object, **kwargs: object) -> tuple[int | None, list[list[int]]]:
        value, cuts = lmcut(*args, **kwargs)  # type: ignore[arg-type]
        ties = (bool(kwargs.get("greatest", True)), bool(kwargs.get("fresh", False)),
                int(kwargs.get("achievers", 0)))  # type: ignore[call-overload]
        runs.append((ties, value))
        return value, cuts

    monkeypatch.setattr(pddl_lmcut, "_lmcut_cuts", spy)
    domain, problem = files("typed_transport")
    marks = pddl.landmarks(domain, problem)
    assert [ties for ties, _value in runs] == [(True, False, 0), *pddl_lmcut.LMCUT_TIES]
    assert runs[0][1] == 8 and runs[1] == ((False, False, 0), 9)  # the least atom first
    assert marks.value == max(value or 0 for _ties, value in runs) == 9
    assert marks.value == len(marks.cuts) <= sim.shortest_plan_length(domain, problem)
    seen: set[tuple[str, tuple[str, ...]]] = set()
    for cut in marks.cuts:
        assert not seen & set(cut)
        seen |= set(cut)
    # stopped by its time limit, LM-cut does not run a second time
    runs.clear()
    assert pddl.landmarks(domain, problem, time_limit=0.0).value == 1
    assert len(runs) == 1


def test_landmarks_prefer_fresh_subgoals_in_visitall() -> None:
    """Cutting behind a subgoal no earlier cut has lowered: in the visitall test task the
    greatest-atom tie-breaking gives 7 and the fresh one 8 (each cell's entries a cut), and
    every value is admissible."""
    domain, problem = files("visitall")
    prepared = pddl_relaxed.prepare(pddl.read_task(domain, problem), True)
    _ok, goal = pddl_relaxed.required_atoms(prepared.goal, {}, prepared.static)
    assert prepared.ground is not None
    relaxed = [(g.pre | g.effects[0].cond, frozenset(g.effects[0].adds))
               for g in prepared.ground if len(g.effects) == 1 and g.effects[0].adds]
    assert len(relaxed) == len(prepared.ground)
    greatest = pddl_lmcut._lmcut_cuts(prepared.init, goal, relaxed)[0]
    fresh = pddl_lmcut._lmcut_cuts(prepared.init, goal, relaxed, fresh=True)[0]
    assert (greatest, fresh) == (7, 8)
    shortest = sim.shortest_plan_length(domain, problem)
    assert shortest is not None and pddl.landmarks(domain, problem).value == 8 <= shortest


@needs_ipc
def test_landmarks_of_logistics_6_0_come_from_the_least_atom_tie_breaking() -> None:
    domain = IPC / "logistics00" / "domain.pddl"
    problem = IPC / "logistics00" / "probLOGISTICS-6-0.pddl"
    assert pddl.landmarks(domain, problem).value == 23  # 22 with the greatest atom


_PLAN_LIMIT = 400


def _plans_at(program_text: str, horizon: int, idle_end: bool,
              limit: int = _PLAN_LIMIT) -> set[frozenset[str]] | None:
    """Every plan of `horizon` steps (of at most `horizon` steps with `idle_end`) of a
    compiled program, read straight from clingo; None when there are more than `limit`."""
    import clingo

    ctl = clingo.Control(["--warn=none", "--project", str(limit + 1)])
    ctl.add("base", [], "idle_end." if idle_end else "")
    ctl.add(program_text)
    ctl.ground([("base", [])] + [(part, [clingo.Number(k)]) for k in range(1, horizon + 1)
                                 for part in ("step", "check")])
    ctl.assign_external(clingo.Function("query", [clingo.Number(horizon)]), True)
    plans: set[frozenset[str]] = set()
    ctl.solve(on_model=lambda m: plans.add(frozenset(map(str, m.symbols(shown=True)))))
    return None if len(plans) > limit else plans


@pytest.mark.parametrize("name", SMALL)
def test_landmark_constraints_keep_every_plan(name: str) -> None:
    """Every cut hit, and at most t - K steps that hit no new cut (an action in no cut, in
    a cut hit before, or an idle step): both hold for every plan. So at the optimal length
    and the two after it the plans are exactly those of the program without the
    constraints, with exact horizons and with plans of at most t steps (`idle_end`). The
    count is required there on 16 of these 18 tasks (at most `LANDMARK_SLACK` free steps)."""
    from sitcalc.compile import compile_theory

    domain, problem = files(name)
    theory = pddl.load_pddl(domain, problem, symmetry=False)
    marks = pddl.landmarks(domain, problem)
    plain = compile_theory(theory)
    marked = pddl.landmark_program(plain, marks, theory)
    optimal = sim.shortest_plan_length(domain, problem)
    assert optimal is not None and marks.value <= optimal
    compared = 0
    for horizon in range(max(optimal, 1), optimal + 3):
        for idle_end in (False, True):
            without = _plans_at(plain.text(), horizon, idle_end)
            if without is None:
                continue
            assert _plans_at(marked.text(), horizon, idle_end) == without, (horizon, idle_end)
            compared += bool(without)
    assert compared > 0


def _commuting_program(domain: Path, problem: Path, symmetry: bool
                       ) -> tuple[str, str, bool]:
    """The compiled program of a task without and with the commuting-step constraints
    (`encodings/commute.lp`), and whether any action got an index."""
    from sitcalc.compile import compile_theory

    theory = pddl.load_pddl(domain, problem, symmetry=symmetry)
    plain = compile_theory(theory)
    prepared = pddl_load.prepared_for(theory, domain, problem)
    assert prepared is not None
    ordered = pddl.commute_program(plain, prepared, theory)
    return plain.text(), ordered.text(), "co_idx(" in ordered.text()


def _has_reordering(plan: frozenset[str], program: str, horizon: int) -> bool:
    """Whether `program` has a plan of `horizon` steps with the same actions as `plan` (as
    many times each), in some order."""
    import clingo

    actions = [s[len("occurs("):s.rindex(",")] for s in plan]
    pins = "\n".join(f":- #count{{ T : occurs({a},T) }} != {actions.count(a)}."
                     for a in sorted(set(actions)))
    ctl = clingo.Control(["--warn=none"])
    ctl.add(program)
    ctl.add("pin", [], pins)
    ctl.ground([("base", []), ("pin", [])]
               + [(part, [clingo.Number(k)]) for k in range(1, horizon + 1)
                  for part in ("step", "check")])
    ctl.assign_external(clingo.Function("query", [clingo.Number(horizon)]), True)
    return bool(ctl.solve().satisfiable)


def _commuted_plans(name: str, symmetry: bool) -> tuple[set[frozenset[str]] | None,
                                                          set[frozenset[str]] | None,
                                                          str, int]:
    """The plans of optimal length of a task without and with the commuting-step
    constraints (None past `_PLAN_LIMIT`), the constrained program and the length."""
    domain, problem = files(name)
    optimal = sim.shortest_plan_length(domain, problem)
    assert optimal is not None
    horizon = max(optimal, 1)
    plain, ordered, _indexed = _commuting_program(domain, problem, symmetry)
    return _plans_at(plain, horizon, False), _plans_at(ordered, horizon, False), ordered, horizon


@pytest.mark.parametrize("name", SMALL)
def test_commuting_steps_keep_a_reordering_of_every_plan(name: str) -> None:
    """At the optimal length, the plans with the commuting-step constraints are plans
    without them, and every plan without them has a reordering of its actions among them
    (without symmetry breaking, which renames objects); with symmetry breaking too, some
    optimal plan is left."""
    for symmetry in (False, True):
        without, kept, ordered, horizon = _commuted_plans(name, symmetry)
        if without is None or kept is None:
            continue
        assert kept and kept <= without
        if not symmetry:
            for plan in without - kept:
                assert _has_reordering(plan, ordered, horizon), sorted(plan)


def test_commuting_steps_leave_out_plans() -> None:
    """Where independent actions can be swapped, the constraints keep fewer plans."""
    for name, before, after in (("transport", 36, 6), ("gripper2", 144, 36),
                                ("two_classes", 48, 8), ("noprec", 12, 1)):
        without, kept, _ordered, _horizon = _commuted_plans(name, False)
        assert without is not None and kept is not None
        assert (len(without), len(kept)) == (before, after), name


def test_commute_facts_name_reads_and_writes_of_each_ground_action() -> None:
    domain, problem = files("gripper2")
    theory = pddl.load_pddl(domain, problem)
    prepared = pddl_load.prepared_for(theory, domain, problem)
    assert prepared is not None and prepared.ground
    mapping = pddl.name_map_of(theory)
    facts = pddl_commute.commute_facts(prepared, pddl_load.predicate_names(theory),
                                       {p: s for s, p in mapping.objects},
                                       {p: s for s, p in mapping.actions})
    indexes = re.findall(r"co_idx\(([^ ]+),(\d+)\)\.", facts)
    assert sorted(int(i) for _a, i in indexes) == list(range(1, len(indexes) + 1))
    assert len(indexes) == len(prepared.ground)
    for ground in prepared.ground:
        name = ground.name[0].replace("-", "_")
        term = f"{name}({','.join(ground.name[1])})"
        for atom in ground.pre:
            text = f"{atom[0].replace('-', '_')}({','.join(atom[1])})"
            assert f"co_read({term},{text})." in facts
        for effect in ground.effects:
            for atom in (*effect.adds, *effect.dels):
                text = f"{atom[0].replace('-', '_')}({','.join(atom[1])})"
                assert f"co_write({term},{text})." in facts


@pytest.mark.parametrize("name", SMALL)
def test_solve_pddl_with_landmarks_is_optimal(name: str) -> None:
    domain, problem = files(name)
    result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30)
    assert_shortest(result, domain, problem)


@pytest.mark.parametrize("name", SMALL)
@pytest.mark.parametrize("commute", [False, True])
def test_the_second_pass_is_optimal(name: str, commute: bool,
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """With a first pass stopped at its first conflict, the second pass (another
    configuration, with or without the commuting steps) searches on from the horizons the
    first refuted, and below the plan it found: still a valid, shortest plan."""
    monkeypatch.setattr(pddl_solve, "FIRST_PASS_CONFLICTS", 1)
    domain, problem = files(name)
    result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30, commute=commute)
    assert_shortest(result, domain, problem)
    stopped = [s for s in result.stats.steps if s.result == "UNKNOWN"]
    extra = dict(result.stats.extra)
    assert ("first_pass_conflicts" in extra) == bool(stopped)


def test_the_second_pass_runs_where_a_call_needs_more_conflicts(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pddl_solve, "FIRST_PASS_CONFLICTS", 1)
    for name in ("gripper2", "transport", "two_classes"):
        domain, problem = files(name)
        result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30)
        assert result.status is Status.PLAN_FOUND, result.reason
        assert "first_pass_conflicts" in dict(result.stats.extra), name
    monkeypatch.setattr(pddl_solve, "FIRST_PASS_CONFLICTS", 10**9)
    domain, problem = files("gripper2")
    result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30)
    assert "first_pass_conflicts" not in dict(result.stats.extra)


@pytest.mark.parametrize("name", SMALL)
def test_solve_pddl_with_two_threads_is_optimal(name: str) -> None:
    domain, problem = files(name)
    result = pddl.solve_pddl(domain, problem, timeout=60, max_horizon=30, threads=2)
    assert dict(result.stats.extra)["threads"] == 2
    assert_shortest(result, domain, problem)


@needs_ipc
def test_landmarks_refute_the_horizons_below_the_optimum_on_logistics() -> None:
    domain = IPC / "logistics00" / "domain.pddl"
    problem = IPC / "logistics00" / "probLOGISTICS-4-1.pddl"
    result = pddl.solve_pddl(domain, problem, timeout=60)
    assert result.status is Status.PLAN_FOUND and result.horizon == 19
    # LM-cut's bound is 17; with idle_end the search skips to 19 and then refutes 18, which
    # (plans of at most 18 steps) covers every shorter horizon
    steps = [(s.horizon, s.result) for s in result.stats.steps]
    assert steps == [(17, "UNSAT"), (19, "SAT"), (18, "UNSAT")]
    ipc = pddl.plan_to_ipc(result.plan or (), pddl.load_pddl(domain, problem))
    assert sim.validate(domain, problem, ipc).valid


def test_benchmark_names_a_missing_suite_without_a_traceback(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sys.path.insert(0, str(HERE.parent / "benchmarks"))
    import ipc

    missing = tmp_path / "no-suite"
    with pytest.raises(SystemExit) as stop:
        ipc.main(["--suite", str(missing), "--planners", "cpmp"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert f"{missing}: no such folder" in err and "Traceback" not in err


def test_startup_benchmark_measures_two_trees_side_by_side(
        capsys: pytest.CaptureFixture[str]) -> None:
    """benchmarks/startup.py: every row for this tree and a baseline (here the same tree),
    with their ratio; a baseline that is not a checkout is a clear error."""
    sys.path.insert(0, str(HERE.parent / "benchmarks"))
    import startup

    root = HERE.parent
    assert startup.main(["--runs", "1", "--suite", str(DOMAINS), "--instances", "ferry/p1",
                         "--baseline", str(root)]) == 0
    out = capsys.readouterr().out
    rows = {}
    for line in out.splitlines()[3:]:  # after the title, the header and its rule
        name, *cells = re.split(r"\s{2,}", line.strip())
        rows[name] = cells
    names = ["python", "clingo", "imports", "dataclasses", "ferry/p1: cpmp solve",
             *(f"ferry/p1: {stage}" for stage in startup.STAGES)]
    assert list(rows) == names, out
    for cells in rows.values():  # this tree, the baseline (min / median each), the ratio
        assert len(cells) == 3 and 0 < float(cells[2]) < 10, out
    assert float(rows["dataclasses"][0].split("/")[0]) > 0  # the child timed their creation
    with pytest.raises(SystemExit) as stop:
        startup.main(["--runs", "1", "--suite", str(DOMAINS), "--baseline", str(DOMAINS)])
    assert stop.value.code == 2
    assert "no sitcalc/ package in this folder" in capsys.readouterr().err


def _gripper2_suite(tmp_path: Path) -> tuple[Path, int]:
    """A benchmark suite of one task (tests/pddl's gripper2) and its optimal length."""
    import shutil

    suite = tmp_path / "suite"
    (suite / "gripper2").mkdir(parents=True)
    domain, problem = files("gripper2")
    shutil.copy(domain, suite / "gripper2" / "domain.pddl")
    shutil.copy(problem, suite / "gripper2" / "p1.pddl")
    optimal = sim.shortest_plan_length(domain, problem)
    (suite / "optimal.tsv").write_text(f"domain\tproblem\toptimal\ngripper2\tp1\t{optimal}\n")
    return suite, optimal


def test_benchmark_repeats_every_run_and_keeps_the_median(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    sys.path.insert(0, str(HERE.parent / "benchmarks"))
    import ipc

    suite, optimal = _gripper2_suite(tmp_path)
    out = tmp_path / "runs.json"
    assert ipc.main(["--suite", str(suite), "--results", str(tmp_path), "--planners", "cpmp",
                     "--repeat", "3",
                     "--json", str(out)]) == 0
    run = json.loads(out.read_text())[0]["runs"]["cpmp"]
    assert run["status"] == "solved" and run["valid"] and run["optimal"]
    assert len(run["repeats"]) == 3 and run["seconds"] == sorted(run["repeats"])[1]
    assert "median of 3 runs" in capsys.readouterr().out
    with pytest.raises(SystemExit) as stop:
        ipc.main(["--suite", str(suite), "--planners", "cpmp", "--repeat", "0"])
    assert stop.value.code == 2 and "--repeat 0" in capsys.readouterr().err
    # a failed repetition is the record, not hidden behind the median
    runs = [ipc.Run("cpmp", "solved", 0.3), ipc.Run("cpmp", "timeout", 9.0),
            ipc.Run("cpmp", "solved", 0.1)]
    assert ipc.median_run(runs).status == "timeout"


def test_benchmark_runs_another_checkout_side_by_side(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """benchmarks/ipc.py --prev DIR: the planner cpmp-prev is `cpmp solve` of that checkout
    (here a copy of this one's sitcalc and encodings, linked as a checkout links them, so
    that the test does not depend on which tree is installed), in the same rounds as cpmp,
    with the ratio cpmp/cpmp-prev."""
    import json
    import shutil

    sys.path.insert(0, str(HERE.parent / "benchmarks"))
    import ipc

    suite, optimal = _gripper2_suite(tmp_path)
    tree = tmp_path / "checkout"
    for part in ("sitcalc", "encodings"):
        shutil.copytree(HERE.parent / part, tree / part,
                        ignore=shutil.ignore_patterns("__pycache__"))
    (tree / "cpmp_encodings").symlink_to("encodings")
    out = tmp_path / "runs.json"
    assert ipc.main(["--suite", str(suite), "--results", str(tmp_path),
                     "--planners", "cpmp,cpmp-prev",
                     "--prev", str(tree), "--json", str(out)]) == 0
    runs = json.loads(out.read_text())[0]["runs"]
    for name in ("cpmp", "cpmp-prev"):
        assert runs[name]["status"] == "solved" and runs[name]["valid"], runs[name]
        assert runs[name]["length"] == optimal
    assert "cpmp/cpmp-prev" in capsys.readouterr().out
    for argv, message in ((["--planners", "cpmp-prev"], "go together"),
                          (["--planners", "cpmp,cpmp-prev", "--prev", str(tmp_path)],
                           "no sitcalc package")):
        with pytest.raises(SystemExit) as stop:
            ipc.main(["--suite", str(suite), *argv])
        assert stop.value.code == 2
        assert message in capsys.readouterr().err


@needs_ipc
def test_baseline_encoding_solves_a_strips_instance() -> None:
    sys.path.insert(0, str(HERE.parent / "benchmarks"))
    import ipc

    from sitcalc.solving.solver import solve_program

    domain, problem = IPC / "blocks" / "domain.pddl", IPC / "blocks" / "probBLOCKS-4-1.pddl"
    facts, steps, sizes = ipc.strips_facts(domain, problem)
    assert sizes["actions"] > 0 and "init(clear(" in facts
    result = solve_program(ipc.baseline_program(facts), max_horizon=20, timeout=60)
    plan = [steps[s.replace(" ", "")] for s in result.plan or ()]
    assert sim.validate(domain, problem, plan).valid
    assert result.horizon == _optimal()[("blocks", "probBLOCKS-4-1")]
    with pytest.raises(ipc.NotStrips):
        ipc.strips_facts(*files("briefcase"))


# --------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("name", SMALL)
@pytest.mark.parametrize(("infer", "invariants"), [(True, True), (False, False)])
def test_round_trip_plans_are_valid_and_shortest(name: str, infer: bool, invariants: bool
                                                 ) -> None:
    domain, problem = files(name)
    plan, horizon = solve_pddl(domain, problem, infer_sorts=infer, invariants=invariants,
                               symmetry=invariants)
    verdict = sim.validate(domain, problem, plan)
    assert verdict.valid, verdict.message
    assert horizon == len(plan) == sim.shortest_plan_length(domain, problem)


def test_unsolvable_problem_is_reported(tmp_path: Path) -> None:
    from sitcalc.solving.solver import solve

    domain, _ = files("house")
    problem = tmp_path / "p.pddl"
    problem.write_text("""(define (problem stuck) (:domain house)
      (:objects study - room k - key)
      (:init (at hall) (door hall study) (locked hall study))
      (:goal (at study)))""")
    assert sim.shortest_plan_length(domain, problem) is None
    result = solve(pddl.load_pddl(domain, problem), max_horizon=10, timeout=60)
    assert result.status in (Status.UNSOLVABLE, Status.NO_PLAN_WITHIN_HORIZON)
    assert result.plan is None


def test_solve_pddl_proves_unsolvable_with_plans_of_at_most_t_steps(tmp_path: Path) -> None:
    # relaxed, x and y reach the goal together; really each consumes `a`, so no execution is
    # longer than one step. LM-cut says 1, query(1) is refuted (and with it 0), then
    # query(3); the first loop-free test runs where the horizon has doubled from LM-cut's, at
    # 3, and ends the search. Each two goal atoms hold together after one of x, y, z, so h^2
    # finds no pair of them mutex (only the three together are never reached)
    domain, problem = tmp_path / "d.pddl", tmp_path / "p.pddl"
    domain.write_text("""(define (domain oneway) (:requirements :strips)
      (:predicates (a) (b) (c) (d))
      (:action x :parameters () :precondition (a) :effect (and (not (a)) (b) (c)))
      (:action y :parameters () :precondition (a) :effect (and (not (a)) (c) (d)))
      (:action z :parameters () :precondition (a) :effect (and (not (a)) (b) (d))))""")
    problem.write_text("""(define (problem all) (:domain oneway)
      (:init (a)) (:goal (and (b) (c) (d))))""")
    assert sim.shortest_plan_length(domain, problem) is None
    result = pddl.solve_pddl(domain, problem, timeout=60)
    assert result.status is Status.UNSOLVABLE, result.reason
    assert "no loop-free execution of length 3" in result.reason
    assert [(s.horizon, s.result) for s in result.stats.steps] == [(1, "UNSAT"), (3, "UNSAT")]
    extra = dict(result.stats.extra)
    assert extra["loopfree_checks"] == 1 and extra["loopfree_ground_seconds"] > 0


def test_solve_pddl_times_out_in_the_skipping_search() -> None:
    # trucks p04 takes about 30 s (benchmarks/domains)
    domain = SECOND_SUITE / "trucks" / "domain.pddl"
    problem = SECOND_SUITE / "trucks" / "p04.pddl"
    result = pddl.solve_pddl(domain, problem, timeout=0.5)
    assert result.status is Status.TIMEOUT and result.plan is None
    assert "time-out after 0.5 s" in result.reason


# --------------------------------------------------------------------------- refusals


REFUSED = [
    ("numeric.pddl", "plain_p.pddl", ":numeric-fluents", "numeric.pddl:2:26"),
    ("durative.pddl", "plain_p.pddl", ":durative-actions", "durative.pddl:2:26"),
    ("derived.pddl", "plain_p.pddl", ":derived-predicates", "derived.pddl:2:26"),
    ("undeclared_numeric.pddl", "plain_p.pddl", ":numeric-fluents",
     "undeclared_numeric.pddl:6:26"),
    ("plain.pddl", "til.pddl", ":timed-initial-literals", "til.pddl:4:10"),
    ("plain.pddl", "constraints.pddl", ":constraints", "constraints.pddl:3:18"),
]


@pytest.mark.parametrize(("domain", "problem", "requirement", "where"), REFUSED)
def test_unsupported_requirements_are_refused_with_position(
        domain: str, problem: str, requirement: str, where: str) -> None:
    with pytest.raises(ParseError) as info:
        pddl.translate(DOMAINS / "refused" / domain, DOMAINS / "refused" / problem)
    error = info.value
    assert requirement in error.message
    assert str(error.pos).endswith(where)
    rendered = error.render()
    assert rendered.splitlines()[0].endswith(error.message)
    assert "^" in rendered.splitlines()[-1]


def test_refused_before_anything_else(tmp_path: Path) -> None:
    # an unknown predicate later in the file does not hide the unsupported requirement
    domain = tmp_path / "d.pddl"
    domain.write_text("(define (domain d)\n (:requirements :strips :preferences)\n"
                      " (:action a :parameters () :precondition (nope) :effect ()))")
    with pytest.raises(ParseError, match=":preferences") as info:
        pddl.translate(domain, DOMAINS / "refused" / "plain_p.pddl")
    assert (info.value.pos.line, info.value.pos.column) == (2, 25)


def test_plain_problem_is_accepted() -> None:
    text = pddl.translate(DOMAINS / "refused" / "plain.pddl",
                          DOMAINS / "refused" / "plain_p.pddl")
    assert "goal at(a)." in text


def test_action_costs_are_ignored_with_a_warning(capsys: pytest.CaptureFixture[str]) -> None:
    domain, problem = files("costs")
    text = pddl.translate(domain, problem)
    err = capsys.readouterr().err
    assert re.search(r"costs/domain\.pddl:3:34: warning: :action-costs is read and ignored",
                     err)
    assert "total" not in text and "increase" not in text
    plan, horizon = solve_pddl(domain, problem)
    assert horizon == 1 and plan == ["(jump n1 n3)"]  # shortest by steps, not by cost


def test_a_pddl_1_2_length_hint_is_ignored_with_a_warning(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # PDDL 1.2 problems (UCPOP's, early IPC ones) may suggest a plan length
    domain, _ = files("noprec")
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem p) (:domain noprec) (:objects chips)\n"
                       " (:init (snack chips)) (:goal (have chips))\n"
                       " (:length (:serial 5) (:parallel 5)))")
    plan, horizon = solve_pddl(domain, problem)
    assert horizon == 1 and plan == ["(get chips)"]
    assert re.search(r"p\.pddl:3:2: warning: the :length is ignored", capsys.readouterr().err)


def test_cost_functions_are_ignored_with_action_costs(capsys: pytest.CaptureFixture[str]
                                                      ) -> None:
    # static functions as costs (IPC 2008 elevators, parking): declared, given values in the
    # initial state and added to (total-cost); :action-costs allows them, cpmp drops them
    domain, problem = files("cost_functions")
    text = pddl.translate(domain, problem)
    assert "warning: :action-costs is read and ignored" in capsys.readouterr().err
    assert "road_length" not in text and "total" not in text
    plan, horizon = solve_pddl(domain, problem)
    assert horizon == 1 and plan == ["(drive a d)"]  # one step, though a-b-c-d costs less


@pytest.mark.parametrize("requirements", [":strips", ":strips :action-costs"])
def test_functions_are_costs_only_with_action_costs(tmp_path: Path, requirements: str
                                                    ) -> None:
    # without :action-costs (and no (total-cost) to imply it) a function is a numeric fluent
    domain = tmp_path / "d.pddl"
    domain.write_text(f"(define (domain plain) (:requirements {requirements})\n"
                      " (:predicates (at ?x) (done))\n (:functions (len ?x) - number)\n"
                      " (:action go :parameters (?x) :precondition (at ?x)\n"
                      "  :effect (and (done) (increase (total-cost) (len ?x)))))")
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem p) (:domain plain) (:objects a)\n"
                       " (:init (at a) (= (len a) 3)) (:goal (done)))")
    if "action-costs" in requirements:
        assert "go(X) causes done." in pddl.translate(domain, problem)
        return
    with pytest.raises(ParseError, match="a numeric function") as info:
        pddl.translate(domain, problem)
    assert (info.value.pos.line, info.value.pos.column) == (3, 14)


def test_a_cost_function_in_a_condition_is_refused(tmp_path: Path) -> None:
    domain = tmp_path / "d.pddl"
    domain.write_text("(define (domain plain) (:requirements :strips :action-costs)\n"
                      " (:predicates (at ?x)) (:functions (len ?x) - number)\n"
                      " (:action go :parameters (?x)\n"
                      "  :precondition (and (at ?x) (= (len ?x) 3)) :effect (at ?x)))")
    with pytest.raises(ParseError, match="numeric-fluents") as info:
        pddl.translate(domain, DOMAINS / "refused" / "plain_p.pddl")
    assert (info.value.pos.line, info.value.pos.column) == (4, 30)


def test_a_translation_that_does_not_check_is_reported_as_a_bug(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    # a translation bug must not read as an error in a file that does not exist: the message
    # names both PDDL files, says it is cpmp's bug and how to write the translated theory
    from sitcalc.errors import TranslationError
    from sitcalc.tools.cli import main

    real = pddl.translate_full

    def broken(*args: object, **kwargs: object) -> pddl.Translation:
        translation = real(*args, **kwargs)  # type: ignore[arg-type]
        return dataclasses.replace(translation, text=translation.text + "goal nosuch(a).\n")

    monkeypatch.setattr(pddl_load, "translate_full", broken)
    domain, problem = files("ferry")
    with pytest.raises(TranslationError) as info:
        pddl.load_pddl(domain, problem)
    text = info.value.render()
    assert f"cpmp translated {domain} and {problem}" in text and "bug" in text
    assert f"cpmp translate {domain} {problem} -o {problem}.sc" in text
    assert re.search(r"p1\.pddl\.sc:\d+:6: error: .*nosuch", text)  # the inner position
    assert "goal nosuch(a)." in text  # with the offending line, though no such file exists
    assert main(["solve", str(domain), str(problem)]) == 2
    err = capsys.readouterr().err
    assert "internal error: cpmp translated" in err and "Traceback" not in err


SECOND_SUITE = HERE.parent / "benchmarks" / "domains"


def _second_suite() -> list[tuple[str, str, int]]:
    """Of each domain of benchmarks/domains, the task with the shortest optimum."""
    best: dict[str, tuple[int, str]] = {}
    for line in (SECOND_SUITE / "optimal.tsv").read_text().splitlines()[1:]:
        domain, problem, length = line.split("\t")
        if domain not in best or int(length) < best[domain][0]:
            best[domain] = (int(length), problem)
    return [(d, p, n) for d, (n, p) in sorted(best.items())]


@pytest.mark.parametrize(("domain", "problem", "optimum"), _second_suite())
def test_reconstructed_ipc_domains_solve_to_valid_shortest_plans(domain: str, problem: str,
                                                                 optimum: int) -> None:
    # the classic IPC domains of benchmarks/domains (7 ADL), one small task each: what
    # `cpmp solve D P` returns is a valid plan (the PDDL simulator) of Fast Downward's length
    paths = (SECOND_SUITE / domain / "domain.pddl", SECOND_SUITE / domain / f"{problem}.pddl")
    theory = pddl.load_pddl(*paths)
    result = pddl.solve_pddl(*paths, theory=theory, timeout=60)
    assert result.status is Status.PLAN_FOUND, result.reason
    plan = pddl.plan_to_ipc(result.plan or (), theory)
    verdict = sim.validate(*paths, plan)
    assert verdict.valid, verdict.message
    assert len(plan) == optimum


def test_a_question_mark_starts_a_variable_without_a_space(tmp_path: Path) -> None:
    # IPC 2002 zenotravel writes `(aircraft?a)`: Fast Downward reads `(aircraft ?a)`
    domain = tmp_path / "d.pddl"
    domain.write_text("(define (domain d) (:predicates (at ?x) (plane ?x))\n"
                      " (:action go :parameters (?a) :precondition (and (plane?a) (not (at?a)))"
                      " :effect (at ?a)))")
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem p) (:domain d) (:objects a b)"
                       " (:init (plane a)) (:goal (at a)))")
    items = pddl.read_sexprs(domain.read_text(), str(domain))[0].items
    action = items[3].items
    assert [x.text for x in action[5].items[1].items] == ["plane", "?a"]
    result = pddl.solve_pddl(domain, problem)
    assert result.status is Status.PLAN_FOUND
    assert result.plan == ("go(a)",)


# --------------------------------------------------------------------------- errors


BAD_DOMAINS = [
    ("(define (domain d) (:predicates (p ?x))\n (:action a :parameters (?x)"
     " :precondition (q ?x) :effect (p ?x)))", "unknown predicate q", (2, 45)),
    ("(define (domain d) (:predicates (p ?x))\n (:action a :parameters (?x)"
     " :precondition (p ?x ?x) :effect (p ?x)))", "predicate p takes 1 argument", (2, 44)),
    ("(define (domain d) (:requirements :typing) (:types t)\n (:predicates (p ?x - u)))",
     "unknown type u", (2, 23)),
    ("(define (domain d) (:predicates (p ?x))\n (:action a :parameters ()"
     " :precondition (p ?y) :effect ()))", "variable ?y is not a parameter", (2, 45)),
    ("(define (domain d) (:predicates (p ?x))\n (:action a :parameters ()"
     " :precondition (p c) :effect ()))", "unknown domain constant c", (2, 45)),
    ("(define (domain d) (:predicates (p ?x))", "'(' is never closed", (1, 1)),
    ("(define (domain d) (:requirements :strips :foo))", "unknown requirement :foo",
     (1, 43)),
    ("(define (domain d) (:predicates (p))\n (:action a :effect (= a b)))",
     "unknown domain constant a", (2, 24)),
]


@pytest.mark.parametrize(("text", "message", "where"), BAD_DOMAINS)
def test_pddl_errors_have_positions(tmp_path: Path, text: str, message: str,
                                    where: tuple[int, int]) -> None:
    domain = tmp_path / "d.pddl"
    domain.write_text(text)
    with pytest.raises(ParseError) as info:
        pddl.translate(domain, DOMAINS / "refused" / "plain_p.pddl")
    assert message in info.value.message
    assert info.value.pos.file == str(domain)
    assert (info.value.pos.line, info.value.pos.column) == where


def test_problem_errors_have_positions(tmp_path: Path) -> None:
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem p) (:domain plain)\n (:objects a)\n"
                       " (:init (at b))\n (:goal (at a)))")
    with pytest.raises(ParseError, match="unknown object or constant b") as info:
        pddl.translate(DOMAINS / "refused" / "plain.pddl", problem)
    assert (info.value.pos.line, info.value.pos.column) == (3, 13)


def test_missing_file_is_a_cpmp_error(tmp_path: Path) -> None:
    with pytest.raises(CpmpError):
        pddl.translate(tmp_path / "none.pddl", tmp_path / "none2.pddl")


# --------------------------------------------------------------------------- names


def test_names_are_mapped_deterministically() -> None:
    translation = pddl.translate_full(*files("names"))
    text = translation.text
    names = translation.names
    # upper case is lowered, '-' becomes '_', a valid name keeps itself, clashes give way
    assert names.action("move_block") == "move_block"
    assert names.action("move_block_act") == "move-block"
    assert names.obj("b_1") == "b_1"
    assert names.obj("b_1_obj") == "b-1"
    assert names.obj("p_1") == "p-1"
    # keywords and reserved words are never used as names
    assert names.obj("s0_obj") == "s0" and names.obj("do_obj") == "do"
    assert "fluent in_pred(block, place)." in text
    assert "fluent goal_pred(block)." in text
    assert "fluent sort_pred." in text
    assert "%@pddl action move_block_act move-block" in text


def test_plan_to_ipc_uses_pddl_names() -> None:
    translation = pddl.translate_full(*files("names"))
    plan = ("move_block_act(b_1_obj,p_1,s0_obj)", "move_block(b_1)", "move_block_act")
    assert pddl.plan_to_ipc(plan, translation.names) == [
        "(move-block b-1 p-1 s0)", "(move_block b_1)", "(move-block)"]


def test_plan_to_ipc_reads_the_map_from_a_theory() -> None:
    from sitcalc.check import check
    from sitcalc.language.parse import parse_text

    domain, problem = files("names")
    direct = pddl.load_pddl(domain, problem)
    assert pddl.plan_to_ipc(["move_block_act(b_1_obj, p_1, s0_obj)"], direct) == [
        "(move-block b-1 p-1 s0)"]
    # a theory loaded from the translated text finds the map in its %@pddl header
    text = pddl.translate(domain, problem)
    reloaded = check(parse_text(text, "names.sc"))
    assert pddl.name_map_of(reloaded).action("move_block_act") == "move-block"
    assert pddl.plan_to_ipc(["move_block_act(b_1_obj,p_1,s0_obj)"], reloaded) == [
        "(move-block b-1 p-1 s0)"]


def test_names_round_trip() -> None:
    domain, problem = files("names")
    plan, horizon = solve_pddl(domain, problem)
    assert sim.validate(domain, problem, plan).valid
    assert any(step.startswith("(move-block b-1 ") for step in plan)


def test_is_pddl(tmp_path: Path) -> None:
    assert pddl.is_pddl(DOMAINS / "costs" / "domain.pddl")
    other = tmp_path / "blocks.txt"
    other.write_text("; a comment\n  (DEFINE (domain x))")
    assert pddl.is_pddl(other)
    theory = tmp_path / "t.sc"
    theory.write_text("sort s = {a}.")
    assert not pddl.is_pddl(theory)
    assert not pddl.is_pddl(tmp_path / "missing")


# --------------------------------------------------------------------------- IPC instances


def _optimal() -> dict[tuple[str, str], int]:
    table = IPC / "optimal.tsv"
    rows = [line.split("\t") for line in table.read_text().splitlines()[1:] if line.strip()]
    return {(d, p): int(n) for d, p, n in rows}


IPC_FAST = [("blocks", "probBLOCKS-4-0"), ("miconic", "s2-0"), ("gripper", "prob01")]
IPC_SLOW = [("blocks", "probBLOCKS-6-0"), ("logistics00", "probLOGISTICS-4-2"),
            ("miconic", "s5-0"), ("gripper", "prob02")]


def _ipc_round_trip(domain_name: str, problem_name: str) -> None:
    domain = IPC / domain_name / "domain.pddl"
    problem = IPC / domain_name / f"{problem_name}.pddl"
    plan, horizon = solve_pddl(domain, problem)
    verdict = sim.validate(domain, problem, plan)
    assert verdict.valid, verdict.message
    assert horizon == len(plan) == _optimal()[(domain_name, problem_name)]


@needs_ipc
@pytest.mark.parametrize(("domain_name", "problem_name"), IPC_FAST)
def test_ipc_instances_solved_to_optimal_length(domain_name: str, problem_name: str) -> None:
    _ipc_round_trip(domain_name, problem_name)


@pytest.mark.slow
@needs_ipc
@pytest.mark.parametrize(("domain_name", "problem_name"), IPC_SLOW)
def test_larger_ipc_instances(domain_name: str, problem_name: str) -> None:
    _ipc_round_trip(domain_name, problem_name)


@needs_ipc
def test_every_shipped_ipc_instance_translates_and_checks() -> None:
    count = 0
    for domain in sorted(IPC.glob("*/domain.pddl")):
        for problem in sorted(domain.parent.glob("*.pddl")):
            if problem.name != "domain.pddl":
                theory = pddl.load_pddl(domain, problem)
                assert theory.actions
                count += 1
    assert count == len(_optimal())


@needs_ipc
def test_cli_starts_pddl_solving_at_the_lm_cut_bound(capsys: pytest.CaptureFixture[str]) -> None:
    import json as _json

    from sitcalc.tools.cli import main

    blocks = IPC / "blocks"
    code = main(["solve", str(blocks / "domain.pddl"), str(blocks / "probBLOCKS-7-1.pddl"),
                 "--json"])
    data = _json.loads(capsys.readouterr().out)
    assert code == 0 and data["horizon"] == 22  # optimal.tsv
    first = data["stats"]["steps"][0]["horizon"]
    assert 0 < first <= 22  # horizons below the admissible bound were not solved


@needs_ipc
def test_cli_adds_landmark_constraints_unless_told_not_to(
        capsys: pytest.CaptureFixture[str]) -> None:
    import json as _json

    from sitcalc.tools.cli import main

    logistics = IPC / "logistics00"
    files = [str(logistics / "domain.pddl"), str(logistics / "probLOGISTICS-4-2.pddl")]
    runs = {}
    for flags in ([], ["--no-landmarks"]):
        code = main(["solve", *files, "--json", *flags])
        data = _json.loads(capsys.readouterr().out)
        assert code == 0 and data["horizon"] == 15  # optimal.tsv
        runs[bool(flags)] = data["stats"]
    assert runs[False]["landmarks"] == runs[False]["lower_bound"] > 0
    assert runs[True]["landmarks"] == 0
    assert runs[True]["lower_bound"] == runs[False]["lower_bound"]
    # --min-horizon overrides the bound
    code = main(["solve", *files, "--json", "--min-horizon", "3"])
    data = _json.loads(capsys.readouterr().out)
    assert code == 0 and data["stats"]["steps"][0]["horizon"] == 3 and data["horizon"] == 15


LINE_DOMAIN = """(define (domain line) (:requirements :strips :typing)
  (:types cell)
  (:predicates (at ?c - cell) (next ?a ?b - cell))
  (:action step :parameters (?a ?b - cell)
    :precondition (and (at ?a) (next ?a ?b)) :effect (and (not (at ?a)) (at ?b))))"""


def _line(tmp_path: Path, cells: int) -> list[str]:
    """A walk along `cells` cells: the shortest plan has `cells - 1` steps."""
    domain, problem = tmp_path / "line.pddl", tmp_path / f"line{cells}.pddl"
    domain.write_text(LINE_DOMAIN)
    names = " ".join(f"c{i}" for i in range(cells))
    nexts = " ".join(f"(next c{i} c{i + 1})" for i in range(cells - 1))
    problem.write_text(f"(define (problem line{cells}) (:domain line) (:objects {names} - cell)"
                       f" (:init (at c0) {nexts}) (:goal (at c{cells - 1})))")
    return [str(domain), str(problem)]


def test_cli_pddl_looks_for_plans_longer_than_50_steps_by_default(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json as _json

    from sitcalc.tools import cli

    files = _line(tmp_path, 56)
    code = cli.main(["solve", *files, "--json"])
    data = _json.loads(capsys.readouterr().out)
    assert code == 0 and data["horizon"] == 55
    assert pddl.MAX_HORIZON == 200  # what `cpmp solve --help` says
    code = cli.main(["solve", *files, "--max-horizon", "54"])
    out = capsys.readouterr().out
    assert code == 1 and "no plan of length 0..54" in out and "raise it" not in out
    # a .sc theory (exact horizons) keeps 50, and says that the limit was the default
    theory = tmp_path / "count.sc"
    theory.write_text("sort n = 0..70.\nfluent count : n.\naction inc.\n"
                      "poss(inc, S) <-> count < 70.\ninc causes count = count + 1.\n"
                      "initially count = 0.\ngoal count = 60.\n")
    code = cli.main(["solve", str(theory)])
    out = capsys.readouterr().out
    assert code == 1 and "no plan of length 0..50" in out
    assert "the default --max-horizon 50: raise it to look further" in out
    code = cli.main(["solve", str(theory), "--max-horizon", "60"])
    assert code == 0 and "PLAN_FOUND" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["briefcase", "miconic_adl", "typed_transport", "gripper2"])
def test_solve_pddl_reads_and_grounds_the_task_once(name: str,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """load_pddl then solve_pddl (what `cpmp solve D P` does): LM-cut starts from the task the
    translation read and relaxed-ground, and finds the same landmarks as on its own."""
    domain, problem = files(name)
    alone = pddl.landmarks(domain, problem)
    reads: list[str] = []
    grounds: list[int] = []
    read_task, ground = pddl.read_task, pddl_relaxed._ground_relaxed
    for module in (pddl_load, pddl_lmcut):  # where the task is read
        monkeypatch.setattr(module, "read_task",
                            lambda d, p: reads.append(str(p)) or read_task(d, p))
    monkeypatch.setattr(pddl_relaxed, "_ground_relaxed",
                        lambda *a, **k: grounds.append(1) or ground(*a, **k))
    theory = pddl.load_pddl(domain, problem)
    result = pddl.solve_pddl(domain, problem, theory=theory, timeout=60)
    assert result.status is Status.PLAN_FOUND
    assert len(reads) == 1 and len(grounds) <= 1
    extra = dict(result.stats.extra)
    assert extra["lower_bound"] == alone.value and extra["landmarks"] == len(alone.cuts)
    # a theory load_pddl did not make (parsed from the translation's text) gets LM-cut's own
    # reading of the task
    from sitcalc.check import check
    from sitcalc.language.parse import parse_text

    text = pddl.translate(domain, problem, symmetry=True)
    other = check(parse_text(text, pddl.sc_file_name(problem)))
    reads.clear()
    again = pddl.solve_pddl(domain, problem, theory=other, timeout=60)
    assert again.status is Status.PLAN_FOUND and len(reads) == 1
    assert dict(again.stats.extra)["lower_bound"] == alone.value


def _sort_sizes(text: str) -> dict[str, int]:
    return {m.group(1): len(m.group(2).split(","))
            for m in re.finditer(r"^sort (\w+) = \{([^}]*)\}\.", text, re.M)}


def test_a_many_parameter_action_is_ground_for_its_reachable_instances() -> None:
    """convoy: `cross` has 10 parameters (eight trucks, two places) and a forall over every
    truck, which the compiler makes an auxiliary predicate over all ten. Over their sorts
    that is millions of tuples at every step (the lifted rules did not ground in minutes);
    relaxed reachability allows 25 instances, so the translation lists them
    (`reachable_cross`) and guards the action's rules with them: the ground program stays
    proportional to the reachable task, and the plan is the shortest (each of the four
    convoys crosses once)."""
    # outside tests/pddl: the tests that enumerate every binding or state of those tasks
    # (pddl_sim) could not enumerate this one's
    domain = HERE / "pddl_large" / "convoy" / "domain.pddl"
    problem = domain.parent / "p1.pddl"
    lifted = pddl.translate_full(domain, problem, reachable=False).text
    assert "reachable_cross" not in lifted
    text = pddl.translate_full(domain, problem, symmetry=True, noops=True, relevance=True,
                               reachable=True).text
    listed = re.findall(r"reachable_cross\(t\d+[^)]*\)\.", text)
    sizes = _sort_sizes(text)
    params = ["cross_a", "cross_b", "cross_c", "cross_d", "cross_e", "cross_f", "cross_g",
              "cross_h", "cross_from", "cross_to"]
    product = 1
    for sort in params:
        product *= sizes[sort]
    assert 0 < len(listed) <= 28 and product > 100_000 * len(listed)
    assert "poss(cross(A, B, C, D, E, F, G, H, From, To), S) <-> reachable_cross(" in text
    result = pddl.solve_pddl(domain, problem, timeout=300)
    assert result.status is Status.PLAN_FOUND and result.horizon == 4, result.reason
    plan = pddl.plan_to_ipc(result.plan or ())
    assert sim.validate(domain, problem, plan).valid
    # proportional to the reachable task: a few hundred rules per listed instance and step
    # (about 20,000 in all), against the millions of tuples of the lifted rules
    assert result.stats.ground_rules < 200 * len(listed) * result.horizon + 50_000


def test_a_weak_lower_bound_is_climbed_faster_and_the_plan_stays_shortest(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """outandback: LM-cut sees only the way out (12 of the optimum 23). Far above the bound,
    once refuting is hard (planner.IDLE_HARD conflicts; here every refutation counts as
    hard, the task being small), the horizon grows by half the distance climbed
    (planner.IDLE_GROWTH), so a plan is found after fewer refuted horizons than one every
    IDLE_SKIP; the plan is then proven shortest by refuting one step less, and is as short
    as a breadth-first search finds."""
    from sitcalc.solving import planner
    from sitcalc.solving.planner import IDLE_SKIP

    domain, problem = files("outandback")
    cheap = pddl.solve_pddl(domain, problem, timeout=120)  # every refutation cheap
    assert [s.horizon for s in cheap.stats.steps] == [12, 14, 16, 18, 20, 22, 24, 23]
    assert cheap.horizon == 23
    monkeypatch.setattr(planner, "IDLE_HARD", -1)
    optimal = sim.shortest_plan_length(domain, problem)
    result = pddl.solve_pddl(domain, problem, timeout=120)
    assert result.status is Status.PLAN_FOUND and result.horizon == optimal == 23
    assert sim.validate(domain, problem, pddl.plan_to_ipc(result.plan or ())).valid
    bound = dict(result.stats.extra)["lower_bound"]
    assert bound == 12
    steps = [(s.horizon, s.result) for s in result.stats.steps]
    climbed = [h for h, r in steps if r == "UNSAT" and h < optimal - 1]
    assert len(climbed) < (optimal - 1 - bound) // IDLE_SKIP + 1
    assert any(b - a > IDLE_SKIP for a, b in itertools.pairwise(climbed))
    assert steps[-1] == (optimal - 1, "UNSAT")  # the optimality proof
