"""The leaves' values, defined once (`sitcalc.language.semantics`) and read by both readings
of a formula: the evaluator (`progression.evaluate`, a formula decided in one state) and the
factored grounder (`factored.grounding`, what is left of it when some fluents are unknown).
Where a comparison or a sum is defined both give the same value; where it is not, the
evaluator reports a located error and the grounder reads false (or no value)."""

from __future__ import annotations

import pytest

import sitcalc
from sitcalc.errors import CheckError
from sitcalc.factored.formulas import FALSE, TRUE
from sitcalc.factored.grounding import Grounder
from sitcalc.language.ast import App, Arith, Compare, Int, SymbolKind, Var
from sitcalc.language.semantics import (
    NO_VALUE,
    arith_value,
    compare_values,
    match_args,
    symbol_kind,
)
from sitcalc.progression.evaluate import holds, initial_state

THEORY = """\
sort num = 0..3.
sort item = {a, b}.
fluent level(item) : num.
rigid small(item).
action set(item, num).
small(a).
level(a, s0) = 1.
level(b, s0) = 2.
"""


def _theory() -> sitcalc.Theory:
    return sitcalc.loads(THEORY, "leaves.sc")


def test_comparisons_and_sums() -> None:
    assert compare_values("=", "a", "a") is True and compare_values("!=", 1, 1) is False
    assert compare_values("<", 1, 2) is True and compare_values(">=", 1, 2) is False
    assert compare_values("<=", 2, 2) is True and compare_values(">", 3, 2) is True
    assert compare_values("<", "a", 2) is None  # an ordering of non-integers: undefined
    assert compare_values("~", 1, 2) is None
    assert arith_value("+", 2, 3) == 5 and arith_value("-", 2, 3) == -1
    assert arith_value("+", "a", 3) is None and arith_value("*", 2, 3) is None


def test_symbol_kind_reads_the_checker_then_the_declaration() -> None:
    theory = _theory()
    sigs = theory.symbol_map
    assert symbol_kind(App("small", (), kind=SymbolKind.RIGID), sigs) is SymbolKind.RIGID
    assert symbol_kind(App("level", ()), sigs) is SymbolKind.FUNCTIONAL
    assert symbol_kind(App("nowhere", ()), sigs) is SymbolKind.CONSTANT


def test_matching_binds_checks_ranges_and_values() -> None:
    x = Var("X", domain=("a",))
    env: dict[str, object] = {}
    assert match_args((x, Int(2)), ("a", 2), env, lambda t, e: t.value)  # type: ignore[attr-defined]
    assert env == {"X": "a"}
    assert not match_args((x,), ("b",), {}, lambda t, e: None)  # outside X's range
    assert not match_args((x, x), ("a", "b"), {}, lambda t, e: None)  # X bound twice
    assert not match_args((Int(2),), (2,), {}, lambda t, e: NO_VALUE)  # no value: no match
    assert not match_args((x,), ("a", "b"), {}, lambda t, e: None)


@pytest.mark.parametrize(("op", "left", "right"), [
    ("<", 1, 2), (">", 1, 2), ("=", 2, 2), ("!=", 1, 2), (">=", 2, 2), ("<=", 3, 2),
])
def test_both_readings_agree_where_a_comparison_is_defined(op: str, left: int, right: int
                                                          ) -> None:
    theory = _theory()
    phi = Compare(op, Arith("+", Int(left), Int(0)), Int(right))
    truth = holds(theory, phi, initial_state(theory))
    assert truth is compare_values(op, left, right)
    assert Grounder(theory).formula(phi, {}) == (TRUE if truth else FALSE)


def test_an_undefined_comparison_is_an_error_to_the_evaluator_and_false_to_the_grounder(
) -> None:
    theory = _theory()
    a = App("a", (), kind=SymbolKind.CONSTANT)
    ordering = Compare("<", a, Int(1))
    with pytest.raises(CheckError, match="< compares non-integers 'a' and 1"):
        holds(theory, ordering, initial_state(theory))
    assert Grounder(theory).formula(ordering, {}) == FALSE
    summed = Compare("=", Arith("+", a, Int(1)), Int(1))
    with pytest.raises(CheckError, match="arithmetic on non-integers 'a' \\+ 1"):
        holds(theory, summed, initial_state(theory))
    assert Grounder(theory).formula(summed, {}) == FALSE  # the sum has no value: no case
