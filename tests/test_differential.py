"""Differential tests: clingo (compile + solve + query) against the plain-Python oracle.

Random small theories come from `tests/strategies.py` as `.sc` text, so the parser and the
checker are exercised too. For each theory:

* PLAN_FOUND iff breadth-first search finds a plan; clingo's horizon is the oracle's optimum;
* every plan clingo returns (also with `models=3`) is executable and reaches the goal, the
  plans are different, and there are as many as the oracle counts (up to 3);
* when the oracle exhausted the reachable states without a plan, clingo says UNSOLVABLE
  (solve.py's loop-free test is complete once the horizon reaches the number of reachable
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
from sitcalc.evaluate import execute, goal_holds, holds
from sitcalc.oracle import OracleResult, shortest_plan
from sitcalc.parse import parse_formula, parse_text
from sitcalc.query import query
from sitcalc.result import QueryAnswer, Status
from sitcalc.solve import solve
from sitcalc.theory import Theory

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
