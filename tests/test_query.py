"""Queries: projection (`holds`), legality (`legal`) and plan queries, answered by clingo."""

from __future__ import annotations

import importlib.util

import pytest

from sitcalc.check.theory import Theory
from sitcalc.errors import CpmpError
from sitcalc.solving.result import QueryAnswer, Result, Status

pytestmark = pytest.mark.skipif(
    not all(importlib.util.find_spec(m) is not None
            for m in ("sitcalc.language.parse", "sitcalc.check", "sitcalc.compile")),
    reason="parser/checker/compiler absent",
)

LIGHTS = """\
sort lamp = {l1, l2, l3}.
fluent on(lamp).
fluent level : 0..2.
action toggle(lamp).
action up.
action both.
poss(toggle(L), S) <-> L != l3 | on(l1, S).
toggle(L) causes on(L) if ~on(L).
toggle(L) causes ~on(L) if on(L).
up causes level = level + 1.
both causes level = 1 & level = 2.
initially ~on(L) & level = 0.
always ~(on(l1) & on(l2)).
always level < 2 | ~on(l3).
goal on(l3).
"""
# line numbers of the two `always` statements above
FIRST_CONSTRAINT = 13
SECOND_CONSTRAINT = 14


@pytest.fixture(scope="module")
def theory() -> Theory:
    from sitcalc.check import check
    from sitcalc.language.parse import parse_text

    return check(parse_text(LIGHTS, "lights.sc"))


def ask(theory: Theory, text: str) -> QueryAnswer:
    from sitcalc.solving.queries import query

    answer = query(theory, text)
    assert isinstance(answer, QueryAnswer)
    return answer


# --------------------------------------------------------------------------- holds


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("holds(on(l1), do([toggle(l1)], s0))", True),
        ("holds(on(l2), do([toggle(l1)], s0))", False),
        ("holds(~on(l1), do([toggle(l1), toggle(l1)], s0))", True),
        ("holds(level = 2, do([up, up], s0))", True),
        ("holds(level = 1, do([up, up], s0))", False),
        ("holds(exists L: lamp. on(L), do([toggle(l2)], s0))", True),
        ("holds(forall L: lamp. ~on(L), s0)", True),
        ("holds(forall L: lamp. ~on(L), do([], s0))", True),
        ("holds(on(l3) <-> on(l1), do([toggle(l1), toggle(l3)], s0))", True),
        # a free variable is universally quantified (SC-LANGUAGE.md, Formulas)
        ("holds(~on(L), s0)", True),
        ("holds(~on(L), do([toggle(l2)], s0))", False),
    ],
)
def test_holds(theory: Theory, text: str, expected: bool) -> None:
    answer = ask(theory, text)
    assert answer.kind == "holds"
    assert answer.answer is expected
    assert answer.index is None


def test_holds_is_false_when_the_sequence_is_not_executable(theory: Theory) -> None:
    answer = ask(theory, "holds(true, do([up, toggle(l3)], s0))")
    assert answer.answer is False
    assert answer.index == 1 and answer.action == "toggle(l3)"
    assert answer.reason == "not executable: precondition"


@pytest.mark.parametrize(
    "text",
    [
        "holds(on(l1), do([toggle(l1)], s0))",
        "?- holds(on(l1), do([toggle(l1)], s0))",
        "holds(on(l1), do([toggle(l1)], s0)).",
        "  ?- holds(on(l1), do([toggle(l1)], s0)) .  ",
    ],
)
def test_prefix_and_final_period_are_optional(theory: Theory, text: str) -> None:
    assert ask(theory, text).answer is True


# --------------------------------------------------------------------------- legal


def test_legal_sequence(theory: Theory) -> None:
    answer = ask(theory, "legal(do([toggle(l1), toggle(l3), up], s0))")
    assert answer == QueryAnswer(True, "legal")
    assert answer.to_json() == {"answer": True, "query": "legal"}
    assert ask(theory, "?- legal(do([], s0)).").answer is True


def test_legal_precondition(theory: Theory) -> None:
    answer = ask(theory, "legal(do([up, toggle(l3), toggle(l1)], s0))")
    assert answer.answer is False
    assert answer.index == 1
    assert answer.action == "toggle(l3)"
    assert answer.reason == "precondition"
    assert answer.to_json() == {"answer": False, "query": "legal", "index": 1,
                                "action": "toggle(l3)", "reason": "precondition"}


def test_legal_constraint_names_the_statement(theory: Theory) -> None:
    answer = ask(theory, "legal(do([toggle(l1), toggle(l2)], s0))")
    assert (answer.answer, answer.index, answer.action) == (False, 1, "toggle(l2)")
    assert answer.reason == f"constraint lights.sc:{FIRST_CONSTRAINT}"
    second = ask(theory, "legal(do([toggle(l1), toggle(l3), up, up], s0))")
    assert (second.index, second.action) == (3, "up")
    assert second.reason == f"constraint lights.sc:{SECOND_CONSTRAINT}"


def test_legal_value_out_of_sort_and_conflicting_values(theory: Theory) -> None:
    out_of_sort = ask(theory, "legal(do([up, up, up], s0))")
    assert (out_of_sort.answer, out_of_sort.index, out_of_sort.action) == (False, 2, "up")
    assert out_of_sort.reason == "conflicting values for level"
    two_values = ask(theory, "legal(do([toggle(l2), both], s0))")
    assert (two_values.index, two_values.action) == (1, "both")
    assert two_values.reason == "conflicting values for level"


def test_legal_agrees_with_the_reference_interpreter(theory: Theory) -> None:
    from sitcalc.progression.evaluate import execute

    sequences = [
        ["toggle(l1)", "toggle(l3)", "toggle(l1)", "toggle(l2)", "up", "up"],
        ["toggle(l2)", "toggle(l1)"],
        ["up", "both"],
        ["toggle(l1)", "toggle(l1)", "toggle(l3)"],
    ]
    for actions in sequences:
        run = execute(theory, actions)
        answer = ask(theory, f"legal(do([{', '.join(actions)}], s0))")
        assert answer.answer == run.ok
        assert answer.index == run.index
        if run.failure is not None:
            assert answer.reason is not None
            assert answer.reason.split()[0] in (run.failure.kind, "conflicting")


# --------------------------------------------------------------------------- plans and errors


def test_plan_query_returns_a_result(theory: Theory) -> None:
    from sitcalc.solving.queries import query

    result = query(theory, "?- on(l3) & level = 1.", max_horizon=5)
    assert isinstance(result, Result)
    assert result.status is Status.PLAN_FOUND and result.horizon == 3


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("legal(do([toggle(X)], s0))", "ground"),
        ("legal(do([toggle(l4)], s0))", "l4"),
        ("legal(do([push(l1)], s0))", "push"),
        ("holds(on(l1, l2), s0)", ""),
    ],
)
def test_bad_queries_raise_located_errors(theory: Theory, text: str, message: str) -> None:
    with pytest.raises(CpmpError) as info:
        ask(theory, text)
    rendered = info.value.render()
    assert message in rendered
    assert "<query>:1:" in rendered


def test_parsed_query_objects_are_accepted(theory: Theory) -> None:
    from sitcalc.language.parse import parse_query
    from sitcalc.solving.queries import query

    answer = query(theory, parse_query("legal(do([toggle(l3)], s0))"))
    assert isinstance(answer, QueryAnswer) and answer.index == 0
