"""Differential tests: clingo (compile + solve + query) against the plain-Python oracle.

Random small theories come from `tests/strategies.py` as `.sc` text, so the parser and the
checker are exercised too. For each theory:

* PLAN_FOUND iff breadth-first search finds a plan; clingo's horizon is the oracle's optimum;
* every plan clingo returns (also with `models=3`) is executable and reaches the goal, the
  plans are different, and there are as many as the oracle counts (up to 3);
* when the oracle exhausted the reachable states without a plan, clingo says UNSOLVABLE
  (planner.py's loop-free test is complete once the horizon reaches the number of reachable
  states) and never PLAN_FOUND; UNSOLVABLE is never claimed when a plan exists;
* `legal(...)` and `holds(...)` queries agree with `evaluate.execute` on random sequences.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from strategies import (
    GenTheory,
    action_sequences,
    chain_theories,
    evaluate,
    holds_formulas,
    render,
    theories,
)

from sitcalc.check import check, check_formula
from sitcalc.check.theory import Theory
from sitcalc.language.parse import parse_formula, parse_text
from sitcalc.progression.evaluate import execute, goal_holds, holds
from sitcalc.progression.oracle import OracleResult, shortest_plan
from sitcalc.solving.queries import query
from sitcalc.solving.result import QueryAnswer, Status
from sitcalc.solving.solver import solve

MAX_DEPTH = 12
MAX_STATES = 3000
UNSOLVABLE_HORIZON = 16  # prove UNSOLVABLE up to this many reachable states
SETTINGS = dict(
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                           HealthCheck.data_too_large],
    derandomize=False,
)


def load(gen: GenTheory) -> Theory:
    return check(parse_text(gen.text, "random.sc"))


def oracle_of(theory: Theory) -> OracleResult:
    return shortest_plan(theory, max_depth=MAX_DEPTH, max_states=MAX_STATES)


def assert_valid_plan(theory: Theory, plan: tuple[str, ...], length: int) -> None:
    assert len(plan) == length, plan
    run = execute(theory, plan)
    assert run.ok, f"clingo's plan {plan} fails at {run.index}: {run.failure}"
    assert goal_holds(theory, run.final), f"clingo's plan {plan} does not reach the goal"


def check_against_oracle(gen: GenTheory) -> None:
    theory = load(gen)
    oracle = oracle_of(theory)
    assume(oracle.found or oracle.exhausted)
    event(f"oracle length {oracle.length}" if oracle.found else "no plan exists")
    if oracle.found:
        assert oracle.length is not None
        result = solve(theory, max_horizon=oracle.length)
        assert result.status == Status.PLAN_FOUND, (
            f"oracle plan {oracle.plan} (length {oracle.length}); clingo: "
            f"{result.status.value} {result.reason}")
        assert result.horizon == oracle.length
        assert result.plan is not None
        assert_valid_plan(theory, result.plan, oracle.length)
        several = solve(theory, max_horizon=oracle.length,
                                min_horizon=oracle.length, models=3)
        assert several.status == Status.PLAN_FOUND and several.horizon == oracle.length
        for plan in several.plans:
            assert_valid_plan(theory, plan, oracle.length)
        assert len(set(several.plans)) == len(several.plans), several.plans
        assert len(several.plans) == min(3, oracle.count), (
            f"clingo gave {len(several.plans)} plans, the oracle counts {oracle.count}")
    else:
        # no plan at any length: the loop-free test must fire by horizon `states`
        horizon = min(oracle.states, UNSOLVABLE_HORIZON)
        result = solve(theory, max_horizon=horizon)
        expected = ({Status.UNSOLVABLE} if horizon == oracle.states
                    else {Status.UNSOLVABLE, Status.NO_PLAN_WITHIN_HORIZON})
        assert result.status in expected, (
            f"oracle: no plan exists ({oracle.states} reachable states); clingo: "
            f"{result.status.value} {result.reason} plan={result.plan}")
        short = solve(theory, max_horizon=min(oracle.depth, 2))
        assert short.status in (Status.UNSOLVABLE, Status.NO_PLAN_WITHIN_HORIZON)


@settings(max_examples=150, **SETTINGS)
@given(gen=theories())
def test_clingo_agrees_with_oracle(gen: GenTheory) -> None:
    check_against_oracle(gen)


@settings(max_examples=60, **SETTINGS)
@given(gen=theories(ssa=False, functional=False, constraints=False))
def test_clingo_agrees_with_oracle_plain_effects(gen: GenTheory) -> None:
    check_against_oracle(gen)


@settings(max_examples=40, **SETTINGS)
@given(gen=chain_theories())
def test_clingo_agrees_with_oracle_on_long_plans(gen: GenTheory) -> None:
    check_against_oracle(gen)


@pytest.mark.slow
@settings(max_examples=400, **SETTINGS)
@given(gen=chain_theories())
def test_clingo_agrees_with_oracle_on_long_plans_many(gen: GenTheory) -> None:
    check_against_oracle(gen)


@pytest.mark.slow
@settings(max_examples=1500, **SETTINGS)
@given(gen=theories())
def test_clingo_agrees_with_oracle_many(gen: GenTheory) -> None:
    check_against_oracle(gen)


# --------------------------------------------------------------------------- corners
# Hand-written theories for the semantic corners of SC-LANGUAGE.md: causing and cancelling
# at once, two values or a value out of range (not executable), constraints, arithmetic,
# two-argument symbols, free and quantified variables in conditions, action equalities.

CORNERS = {
    "shared-fluent": """
sort b = {k1, k2}. shared touching(b). fluent pressed(b). action reach(b). action push(b).
reach(B) causes touching(B) & ~touching(C) if C != B.
poss(push(B), S) <-> touching(B).
push(B) causes pressed(B).
goal pressed(k1) & pressed(k2).
""",
    "mixed-sort": """
sort lvl = 0..1. sort thing = {a} + lvl.
fluent at(thing). fluent n : thing. action put(thing).
put(X) causes at(X) & n = X. initially n = a. goal at(0) & at(a) & n = 1.
""",
    "functional-comparisons": """
sort lvl = 0..2. fluent n : lvl. fluent m : lvl. action incn. action incm.
incn causes n = n + 1 if n < 2. incm causes m = m + 1 if m < 2. initially n = 0 & m = 0.
goal n > m & m >= 1.
""",
    "free-value-variable": """
sort lvl = 0..3. fluent n : lvl. action set(lvl). action inc.
set(X) causes n = X if X < 2. inc causes n = C + 1 if n = C. initially n = 0. goal n = 3.
""",
    "rigid-in-effect": """
sort r = {r1, r2, r3}. rigid adj(r, r). adj(r1, r2). adj(r2, r3). adj(r2, r1). adj(r3, r2).
fluent at(r). action go(r).
poss(go(Y), S) <-> exists X: r. at(X) & adj(X, Y).
go(Y) causes at(Y) & ~at(X) if X != Y.
initially at(r1). goal at(r3).
""",
    # K ranges over button & key: push(u) presses nothing (phone.sc relies on this)
    "intersection-effect": """
sort button = {k1, k2, u}. sort key = {k1, k2}.
fluent pressed(key). fluent done. action push(button).
push(K) causes pressed(K). push(u) causes done if pressed(k1) & pressed(k2).
goal done.
""",
    # X ranges over s1 & s2: a(c1) lies outside the axiom's range and is not possible
    "intersection-poss": """
sort s1 = {c1, c2}. sort s2 = {c2}.
fluent f2(s2). fluent g. action a(s1).
poss(a(X), S) <-> ~f2(X).
a(X) causes g.
goal g.
""",
    'cause-cancel': """
fluent f. fluent g. action a. action b.
a causes f & ~f. b causes g. b causes ~g. goal f & g.
""",
    'two-values': """
fluent n : 0..3. fluent g. action a. action b.
a causes n = 1. a causes n = 2 if g. b causes g. initially n = 0. goal n = 2.
""",
    'range': """
fluent n : 0..2. action inc. action dbl.
inc causes n = n + 1. dbl causes n = n + n. initially n = 1.
goal n = 2 & false | n = 0 | n + 1 = 3 & n = 2.
""",
    'two-functional': """
sort lvl = 0..3. fluent n : lvl. fluent m : lvl. action copy. action inc.
copy causes m = n. inc causes n = n + 1 & m = m - 1 if m > 0. initially n = 0 & m = 3.
goal m = 2 & n = 2.
""",
    'binary': """
sort b = {x, y, z}. sort p = b + {t}.
fluent on(b, p). action mv(b, p).
poss(mv(X, Y), S) <-> X != Y & ~(exists Z: b. on(Z, X)) & ~(exists Z: b. on(Z, Y) & Y != t).
mv(X, Y) causes on(X, Y).
mv(X, Y) causes ~on(X, Z) if Z != Y.
initially on(x, t) & on(y, x) & on(z, t).
goal on(x, y) & on(y, z).
""",
    'arith-arg': """
sort pos = 0..3. fluent at(pos). action right. action left.
right causes at(P + 1) & ~at(P) if at(P) & P < 3.
left causes at(P - 1) & ~at(P) if at(P) & P > 0.
initially at(0). goal at(3).
""",
    'cond-free-var': """
sort s = {a, b}. fluent f(s). fluent g. action set(s). action chk.
set(X) causes f(X). chk causes g if ~f(Y). goal g & f(a) & f(b).
""",
    'effect-when-forall': """
sort s = {a, b}. fluent f(s). fluent g. action set(s). action chk. action clr.
set(X) causes f(X). clr causes ~f(X). chk causes g if forall X: s. f(X). goal g & ~f(a).
""",
    'action-var-equality': """
sort s = {a, b}. fluent f(s). action set(s). action tog.
f(X, do(A, S)) <-> A = set(X) | f(X, S) & A != tog & ~(A = set(b) & X = a).
goal f(a) & f(b).
""",
    'iff-goal': """
fluent p. fluent q. action a. action b. a causes p. b causes q if p. b causes ~p.
goal (p <-> ~q) & q.
""",
    'constraint-blocks': """
fluent p. fluent q. action a. action b. action c.
a causes p. b causes q. c causes ~p. always ~(p & q). goal p & q | q & ~p.
""",
    'neg-int': """
fluent n : -2..1. action dec. dec causes n = n - 1. initially n = 1. goal n = -2.
""",
    'member-range': """
fluent n : 0..4. action inc. inc causes n = n + 1. initially n = 0. goal n in 3..4.
""",
    'value-set-inline': """
fluent h : {hand, table}. action pick. action put.
pick causes h = hand. put causes h = table. initially h = table. goal h = hand.
""",
    'union-value': """
sort num = {na, nb}. fluent sel : num + {none}. action push(num). action clr.
push(N) causes sel = N. clr causes sel = none. initially sel = none. goal sel = nb.
""",
    'exists-two': """
sort s = {a, b}. fluent e(s, s). action link(s, s).
poss(link(X, Y), S) <-> X != Y. link(X, Y) causes e(X, Y).
goal forall X, Y: s. X = Y | e(X, Y).
""",
    'ssa-functional-goto': """
sort lvl = 0..3. fluent floor : lvl. action goto(lvl). action up.
floor(do(A, S)) = Y <-> A = goto(Y) & Y != 3 | A = up & Y = floor(S) + 1
    | floor(S) = Y & ~(exists Z: lvl. A = goto(Z)) & A != up.
initially floor = 0. goal floor = 3.
""",
    'implies-poss': """
fluent p. fluent q. action a. action b. poss(a, S) <-> p(S) -> q(S). a causes q. b causes p.
initially q. goal p & q.
""",
}


def check_corner(text: str, name: str) -> None:
    theory = check(parse_text(text, f"{name}.sc"))
    oracle = shortest_plan(theory, max_depth=15)
    assert oracle.found or oracle.exhausted
    bound = oracle.length if oracle.length is not None else min(oracle.states, 16)
    result = solve(theory, max_horizon=bound, models=3)
    if oracle.length is None:
        assert result.status == Status.UNSOLVABLE, result
        return
    assert result.status == Status.PLAN_FOUND and result.horizon == oracle.length, (
        oracle, result)
    for plan in result.plans:
        assert_valid_plan(theory, plan, oracle.length)
    assert len(result.plans) == min(3, oracle.count)


@pytest.mark.parametrize("name", sorted(CORNERS))
def test_corner_theories(name: str) -> None:
    check_corner(CORNERS[name], name)


# --------------------------------------------------------------------------- queries


def do_list(actions: tuple[str, ...]) -> str:
    return f"do([{', '.join(actions)}], s0)"


def check_queries(data: st.DataObject) -> None:
    gen = data.draw(st.one_of(theories(), theories(), chain_theories()), label="theory")
    theory = load(gen)
    actions = data.draw(action_sequences(gen, max_size=6), label="actions")
    run = execute(theory, actions)
    answer = query(theory, f"legal({do_list(actions)})")
    assert isinstance(answer, QueryAnswer) and answer.kind == "legal"
    assert answer.answer == run.ok, (actions, run.failure, answer)
    event(f"legal: {run.ok}" if run.ok else f"illegal: {run.failure.kind}")  # type: ignore[union-attr]
    if not run.ok:
        assert run.failure is not None
        assert answer.index == run.index, (actions, run.failure, answer)
        assert answer.action is not None and answer.action.replace(" ", "") == actions[
            run.index or 0]
        if run.failure.kind in ("precondition", "constraint"):
            assert (answer.reason or "").startswith(run.failure.kind), (run.failure, answer)
        return
    phi = data.draw(holds_formulas(gen), label="formula")
    rigid = frozenset(gen.rigids)
    text = render(phi, "", rigid)
    state = run.final
    expected = evaluate(gen, phi, state.true, dict(state.values))
    answer = query(theory, f"holds({text}, {do_list(actions)})")
    assert isinstance(answer, QueryAnswer) and answer.kind == "holds"
    assert answer.answer == expected, (text, actions, state.describe())
    # the reference interpreter agrees with the formula model too

    checked = check_formula(theory, parse_formula(text), where="goal")
    assert holds(theory, checked, state) == expected


@settings(max_examples=150, **SETTINGS)
@given(data=st.data())
def test_queries_agree_with_execution(data: st.DataObject) -> None:
    check_queries(data)


@pytest.mark.slow
@settings(max_examples=1000, **SETTINGS)
@given(data=st.data())
def test_queries_agree_with_execution_many(data: st.DataObject) -> None:
    check_queries(data)
