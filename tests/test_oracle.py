"""Unit tests of the reference interpreter (`sitcalc.progression.evaluate`) and the BFS oracle."""

from __future__ import annotations

import pytest

import sitcalc
from sitcalc.check import check_formula
from sitcalc.check.theory import Theory
from sitcalc.errors import QueryError
from sitcalc.language.ast import Formula
from sitcalc.language.parse import parse_formula
from sitcalc.progression.evaluate import (
    Failure,
    State,
    action_str,
    execute,
    goal_holds,
    ground_actions,
    holds,
    initial_state,
    parse_ground_action,
    progress,
    violated_constraint,
)
from sitcalc.progression.oracle import shortest_plan

PHONE = """
sort button = {key1, key2, unlock, call}.
fluent pressed(button).
fluent locked.
fluent called.
action push(button).
poss(push(B), S) <-> ~locked(S) | B in {key1, key2, unlock}.
push(B) causes pressed(B).
push(unlock) causes ~locked if pressed(key1) & pressed(key2).
push(call) causes called & ~pressed(B).
initially locked & ~pressed(B).
goal called.
"""


def load(text: str) -> Theory:
    return sitcalc.loads(text, "test.sc")


def formula(theory: Theory, text: str) -> Formula:
    """A checked formula; free variables universally quantified (as in a statement)."""
    return check_formula(theory, parse_formula(text), where="formula", free_vars=True)


def state_of(theory: Theory, actions: list[str]) -> State:
    run = execute(theory, actions)
    assert run.ok, run.failure
    return run.final


# --------------------------------------------------------------------------- ground actions


def test_ground_actions_in_declaration_and_domain_order() -> None:
    theory = load("""
        sort lvl = 0..2.
        sort place = {b, a}.
        action wait.
        action goto(lvl).
        action move(place, place).
    """)
    texts = [action_str(a) for a in ground_actions(theory)]
    assert texts[:4] == ["wait", "goto(0)", "goto(1)", "goto(2)"]
    assert set(texts[4:]) == {"move(a,a)", "move(a,b)", "move(b,a)", "move(b,b)"}
    assert len(texts) == 8
    assert ("goto", (2,)) in ground_actions(theory)


def test_parse_ground_action_round_trips() -> None:
    theory = load("sort lvl = 0..2. sort place = {a, b}. action goto(lvl). "
                  "action move(place, place). action wait.")
    for action in ground_actions(theory):
        assert parse_ground_action(action_str(action), theory) == action
    assert parse_ground_action("move( a , b )") == ("move", ("a", "b"))
    assert parse_ground_action("goto(-1)") == ("goto", (-1,))
    with pytest.raises(QueryError):
        parse_ground_action("goto(7)", theory)
    with pytest.raises(QueryError):
        parse_ground_action("Move(a)")


# --------------------------------------------------------------------------- states


def test_initial_state_closed_world_and_values() -> None:
    theory = load("""
        sort s = {a, b}.
        fluent f(s).
        fluent g.
        fluent n : 0..3.
        action act.
        initially f(a) & ~g.
        initially n = 2.
    """)
    state = initial_state(theory)
    assert state.true == frozenset({("f", ("a",))})
    assert state.value(("n", ())) == 2
    with pytest.raises(KeyError):
        state.value(("m", ()))


def test_states_are_hashable_and_order_independent() -> None:
    one = State.make([("f", ("a",)), ("g", ())], {("n", ()): 1, ("h", ("b",)): "x"})
    two = State.make([("g", ()), ("f", ("a",))], {("h", ("b",)): "x", ("n", ()): 1})
    assert one == two and hash(one) == hash(two)
    assert len({one, two}) == 1
    assert one != State.make([("g", ())], {("h", ("b",)): "x", ("n", ()): 1})


# --------------------------------------------------------------------------- progression


def test_effects_preconditions_and_inertia() -> None:
    theory = load(PHONE)
    s = state_of(theory, ["push(key1)"])
    assert ("pressed", ("key1",)) in s.true and ("locked", ()) in s.true
    blocked = progress(theory, s, ("push", ("call",)))
    assert isinstance(blocked, Failure) and blocked.kind == "precondition"
    s = state_of(theory, ["push(key1)", "push(key2)", "push(unlock)"])
    assert ("locked", ()) not in s.true
    s2 = progress(theory, s, ("push", ("call",)))
    assert isinstance(s2, State)
    # push(call) causes pressed(call) and, for every B, ~pressed(B): cause wins
    assert s2.true == frozenset({("called", ()), ("pressed", ("call",))})


def test_unlock_condition_is_read_before_the_action() -> None:
    theory = load(PHONE)
    # pressing unlock first does not unlock (condition false in the state it is done in)
    s = state_of(theory, ["push(unlock)"])
    assert ("locked", ()) in s.true


def test_cause_and_cancel_at_once_leaves_fluent_true() -> None:
    theory = load("""
        fluent f. fluent g.
        action a. action b.
        a causes f & ~f.
        b causes g.
        b causes ~g.
        initially ~f & ~g.
    """)
    s0 = initial_state(theory)
    after_a = progress(theory, s0, ("a", ()))
    after_b = progress(theory, s0, ("b", ()))
    assert isinstance(after_a, State) and ("f", ()) in after_a.true
    assert isinstance(after_b, State) and ("g", ()) in after_b.true


def test_functional_conflicts_and_range() -> None:
    theory = load("""
        fluent n : 0..2.
        action inc. action both. action same. action reset.
        inc causes n = n + 1.
        both causes n = 1.
        both causes n = 2.
        same causes n = 1 & n = 1.
        reset causes n = 0.
        initially n = 1.
    """)
    s0 = initial_state(theory)
    conflict = progress(theory, s0, ("both", ()))
    assert isinstance(conflict, Failure) and conflict.kind == "conflict"
    same = progress(theory, s0, ("same", ()))
    assert isinstance(same, State) and same.value(("n", ())) == 1
    run = execute(theory, ["inc", "inc"])
    assert run.index == 1 and run.failure is not None and run.failure.kind == "conflict"
    assert run.final.value(("n", ())) == 2
    assert len(run.states) == 2
    ok = execute(theory, ["inc", "reset", "inc"])
    assert ok.ok and ok.final.value(("n", ())) == 1


def test_conditional_functional_effect_avoids_range_error() -> None:
    theory = load("""
        fluent n : 0..2.
        action inc.
        inc causes n = n + 1 if n < 2.
        initially n = 2.
    """)
    s = progress(theory, initial_state(theory), ("inc", ()))
    assert isinstance(s, State) and s.value(("n", ())) == 2


def test_state_constraint_blocks_action() -> None:
    theory = load("""
        sort door = {d1, d2}.
        fluent open(door). fluent shower.
        action toggle. action open_door(door).
        toggle causes shower if ~shower.
        toggle causes ~shower if shower.
        open_door(D) causes open(D).
        always ~(shower & open(d1)).
        goal shower & open(d1).
    """)
    run = execute(theory, ["toggle", "open_door(d1)"])
    assert run.index == 1 and run.failure is not None and run.failure.kind == "constraint"
    assert violated_constraint(theory, initial_state(theory)) is None
    result = shortest_plan(theory)
    assert result.length is None and result.exhausted and result.unsolvable


def test_quantified_condition_and_free_condition_variable() -> None:
    theory = load("""
        sort s = {a, b}.
        fluent f(s). fluent all. fluent some.
        action set(s). action check.
        set(X) causes f(X).
        check causes all if forall Y: s. f(Y).
        check causes some if f(Z).
    """)
    s = state_of(theory, ["set(a)", "check"])
    assert ("some", ()) in s.true and ("all", ()) not in s.true
    s = state_of(theory, ["set(a)", "set(b)", "check"])
    assert ("all", ()) in s.true


def test_successor_state_axioms() -> None:
    theory = load("""
        sort lvl = 0..3.
        sort btn = {lock, unlock}.
        fluent locked.
        fluent floor : lvl.
        action push(btn).
        action goto(lvl).
        locked(do(A, S)) <-> A = push(lock) | locked(S) & A != push(unlock).
        floor(do(A, S)) = Y <-> A = goto(Y) | floor(S) = Y & ~exists Z: lvl. A = goto(Z).
        initially floor = 0.
        goal floor = 3 & locked.
    """)
    s = state_of(theory, ["push(lock)", "goto(2)"])
    assert ("locked", ()) in s.true and s.value(("floor", ())) == 2
    s = state_of(theory, ["push(lock)", "goto(2)", "push(unlock)"])
    assert ("locked", ()) not in s.true and s.value(("floor", ())) == 2
    result = shortest_plan(theory)
    assert result.length == 2 and result.count == 2
    assert set(result.plan or ()) == {"push(lock)", "goto(3)"}


def test_ssa_without_a_value_is_a_conflict() -> None:
    theory = load("""
        fluent n : 0..1.
        action inc. action wait.
        n(do(A, S)) = Y <-> A = inc & Y = n(S) + 1 | n(S) = Y & A != inc.
        initially n = 1.
    """)
    s0 = initial_state(theory)
    failure = progress(theory, s0, ("inc", ()))
    assert isinstance(failure, Failure) and failure.kind == "conflict"
    assert isinstance(progress(theory, s0, ("wait", ())), State)


# --------------------------------------------------------------------------- formulas


def test_holds_with_action_variable_and_free_variables() -> None:
    theory = load(PHONE)
    s0 = initial_state(theory)
    phi = formula(theory, "pressed(B) -> B = key1")
    assert holds(theory, phi, s0)  # B free: for every button
    s1 = state_of(theory, ["push(key2)"])
    assert not holds(theory, phi, s1)
    open_phi = phi.body  # the checked formula binds B by forall; its body has B free
    assert holds(theory, open_phi, s1, {"B": "key1"})
    assert not holds(theory, open_phi, s1, {"B": "key2"})
    assert holds(theory, formula(theory, "exists B: button. pressed(B)"), s1)
    assert not holds(theory, formula(theory, "forall B: button. pressed(B)"), s1)


def test_holds_arithmetic_membership_and_rigid() -> None:
    theory = load("""
        sort room = {r1, r2, r3}.
        rigid adjacent(room, room).
        adjacent(r1, r2). adjacent(r2, r3).
        fluent at : room.
        fluent n : 0..3.
        action go(room).
        poss(go(R), S) <-> exists X: room. at(S) = X & adjacent(X, R).
        go(R) causes at = R & n = n + 1.
        initially at = r1 & n = 0.
        goal at = r3.
    """)
    s0 = initial_state(theory)
    assert holds(theory, formula(theory, "n + 1 = 1 & n - 1 < 0 & n >= 0"), s0)
    assert holds(theory, formula(theory, "at in {r1, r3} & at in room"), s0)
    assert holds(theory, formula(theory, "adjacent(r1, r2) & ~adjacent(r2, r1)"), s0)
    result = shortest_plan(theory)
    assert result.plan == ("go(r2)", "go(r3)") and result.count == 1
    assert goal_holds(theory, state_of(theory, list(result.plan)))


# --------------------------------------------------------------------------- oracle


def test_oracle_shortest_plan_and_count() -> None:
    theory = load(PHONE)
    result = shortest_plan(theory)
    assert result.length == 4
    assert result.plan is not None and result.plan[-1] == "push(call)"
    assert set(result.plan[:2]) == {"push(key1)", "push(key2)"}
    assert result.count == 2  # key1/key2 in either order
    run = execute(theory, result.plan)
    assert run.ok and goal_holds(theory, run.final)
    assert not result.exhausted


def test_oracle_goal_override_and_trivial_goal() -> None:
    theory = load(PHONE)
    goal = formula(theory, "pressed(key1)")
    assert shortest_plan(theory, goal).plan == ("push(key1)",)
    assert shortest_plan(theory, formula(theory, "locked")).length == 0
    no_goal = load("fluent f. action a. a causes f.")
    assert shortest_plan(no_goal).length == 0


def test_oracle_exhaustion_and_limits() -> None:
    theory = load("""
        fluent n : 0..5.
        fluent never.
        action inc.
        inc causes n = n + 1.
        initially n = 0.
        goal never.
    """)
    result = shortest_plan(theory)
    assert result.length is None and result.exhausted and result.states == 6
    assert result.depth == 5
    cut = shortest_plan(theory, max_depth=3)
    assert cut.length is None and not cut.exhausted and not cut.unsolvable
    capped = shortest_plan(theory, max_states=3)
    assert capped.length is None and not capped.exhausted
    reach = shortest_plan(theory, formula(theory, "n = 5"))
    assert reach.length == 5 and reach.plan == ("inc",) * 5
