"""Conformance with the language contract (SC-LANGUAGE.md), as an unseen test suite would test.

Every theory here is small enough to reason about by hand: the expected plan lengths were
worked out from the contract's text, and clingo (`sitcalc.solve`) and the reference
interpreter (`sitcalc.progression.oracle.shortest_plan`) must both give them. Errors are checked for
`file:line:column`, message, source line and caret. Regressions of bugs found this way are
marked with what was wrong.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import sitcalc
from sitcalc.check import check_formula
from sitcalc.check.theory import Theory
from sitcalc.errors import CpmpError, ParseError
from sitcalc.language.parse import MAX_DEPTH, parse_formula
from sitcalc.progression.evaluate import execute, goal_holds
from sitcalc.progression.oracle import shortest_plan
from sitcalc.solving.result import Status

ROOT = Path(__file__).resolve().parent.parent


# --------------------------------------------------------------------------- helpers


def load(text: str, file: str = "t.sc") -> Theory:
    return sitcalc.loads(text, file)


def plan_length(theory: Theory, goal: str | None = None, max_horizon: int = 12) -> int | None:
    """The shortest plan length, asserting that clingo and the oracle agree on it and that
    clingo's plan is valid."""
    result = sitcalc.solve(theory, goal, max_horizon=max_horizon)
    checked = None if goal is None else check_formula(theory, parse_formula(goal))
    oracle = shortest_plan(theory, checked, max_depth=max_horizon)
    assert result.horizon == oracle.length, (result.status, result.plan, oracle.plan)
    if result.plan is not None:
        run = execute(theory, result.plan)
        assert run.ok, run.failure
        assert goal_holds(theory, run.final, checked)
    else:
        assert result.status != Status.PLAN_FOUND
    return result.horizon


def length(text: str, goal: str | None = None, max_horizon: int = 12) -> int | None:
    return plan_length(load(text), goal, max_horizon)


def error(text: str, file: str = "e.sc") -> str:
    with pytest.raises(CpmpError) as info:
        load(text, file)
    return info.value.render()


def located(rendered: str, line: int, column: int, message: str, source: str) -> None:
    """The first error is at line:column with `message`, shows `source` and a caret under
    the column."""
    lines = rendered.splitlines()
    head = lines[0]
    assert head.startswith(f"e.sc:{line}:{column}: error: "), rendered
    assert message in head, rendered
    assert lines[1] == "    " + source, rendered
    assert lines[2] == "    " + " " * (column - 1) + "^", rendered


# ------------------------------------------------------------------- the contract's examples

CONTRACT_THEORY = """\
include "common.sc".                      % path relative to the including file
sort button = {key1, key2, unlock, lock, num_a, num_b, num_c, call}.
sort number = {num_a, num_b, num_c}.      % constants may belong to several sorts
sort level  = 0..3.                       % integer range
sort thing  = button + level.             % union of sorts

fluent pressed(button).                   % relational fluent
fluent locked.                            % 0-ary fluent
fluent floor : level.                     % functional fluent, value in a sort
fluent holder(thing) : {hand, table}.     % inline value set
fluent next : 1..3.                       % inline integer range
rigid  adjacent(room, room).              % situation-independent predicate
adjacent(r1, r2).  adjacent(r2, r3).      % its facts (ground atoms)
action push(button).
action wait.
action goto(level).
shared touching(button).                  % a fluent whose value the robot's configuration
                                          % fixes (see "Shared fluents")
fluent called(number).
/* the axioms of the contract */
poss(push(B), S) <-> ~locked(S) | B in {key1, key2, unlock}.
poss(wait, S) <-> true.
locked(do(A, S)) <-> A = push(lock) | locked(S) & A != push(unlock).
floor(do(A, S)) = Y <-> A = goto(Y) | floor(S) = Y & ~exists Z. A = goto(Z).
push(B) causes pressed(B).
push(call) causes ~pressed(B).                   % B free: for every button
push(call) causes called(N) if pressed(N) & N in number.
initially locked & ~pressed(B).
initially floor = 0.
initially holder(X) = table.
initially next = 1.
always ~(pressed(key1) & floor = 3).
goal called(num_a).
goal floor = 2.
"""


@pytest.fixture
def contract_theory(tmp_path: Path) -> Theory:
    (tmp_path / "common.sc").write_text("sort room = {r1, r2, r3}.\n")
    main = tmp_path / "main.sc"
    main.write_text(CONTRACT_THEORY)
    return sitcalc.load(main)


def test_contract_declarations_and_axioms(contract_theory: Theory) -> None:
    # locked: push(unlock) first; then push(num_a), push(call), goto(2) in some order
    assert plan_length(contract_theory) == 4
    assert dict(contract_theory.sort_map)["thing"][:4] == (0, 1, 2, 3)
    assert contract_theory.rigid_facts == (("adjacent", ("r1", "r2")),
                                           ("adjacent", ("r2", "r3")))


def test_contract_queries(contract_theory: Theory) -> None:
    answer = sitcalc.query(contract_theory, "holds(pressed(key1), do([push(key1)], s0))")
    assert answer.answer is True
    answer = sitcalc.query(contract_theory, "?- legal(do([push(key1), push(lock)], s0)).")
    assert (answer.answer, answer.index, answer.action) == (False, 1, "push(lock)")
    # push(call) cancels pressed(B) for every B, and causes pressed(call): true afterwards
    answer = sitcalc.query(
        contract_theory,
        "holds(pressed(call) & ~pressed(key1), do([push(key1), push(unlock), push(call)], s0))")
    assert answer.answer is True


def test_contract_initial_fact_with_s0() -> None:
    text = "sort button = {key1, key2}. fluent pressed(button). action a.\n"
    assert length(text + "pressed(key1, s0).", "pressed(key1) & ~pressed(key2)") == 0
    assert length(text + "initially pressed(key1).", "pressed(key1) & ~pressed(key2)") == 0


def test_contract_state_constraint_example() -> None:
    text = """sort door = {d1, d2}. fluent shower_on. fluent door_open(door).
    action open(door). action close(door). action shower.
    open(D) causes door_open(D). close(D) causes ~door_open(D). shower causes shower_on.
    always ~(shower_on & door_open(d1)).
    initially door_open(d1).
    goal shower_on & door_open(d2)."""
    assert length(text) == 3  # close(d1) before shower; open(d2) any time


# --------------------------------------------------------------------------- precedence

PRECEDENCE = {  # p true, q false, r true, f(o1) true, f(o2) false
    "p | q & r": True,
    "q & r | p": True,
    "~p & r": False,
    "~p | r": True,
    "~(p & q)": True,
    "q -> p -> q": True,
    "(q -> p) -> q": False,
    "p -> q | r": True,
    "p | q -> q": False,
    "p <-> q <-> q": True,
    "q <-> q -> p": False,
    "p & q <-> q": True,
    "p <-> q | r": True,
    "exists X: obj. f(X) & q": False,
    "exists X: obj. f(X) | q": True,
    "(exists X: obj. f(X)) <-> q": False,
    "exists X: obj. f(X) <-> q": True,
    "exists X: obj. f(X) & q | p": True,
    "q | exists X: obj. q & f(X)": False,
    "forall X: obj. f(X) | X = o2": True,
    "forall X: obj. f(X) | X = o2 & q": False,
    "~exists X: obj. ~f(X) & X = o2": False,
    "forall X: obj. exists Y: obj. X = Y": True,
    "exists X: obj. forall Y: obj. X = Y": False,
    "exists X, Y: obj. f(X) & ~f(Y)": True,
    "forall X: obj, Y: obj. X = Y | f(X) | f(Y)": True,
    "~~p & true & ~false": True,
}
PRECEDENCE_THEORY = """sort obj = {o1, o2}. fluent p. fluent q. fluent r. fluent f(obj).
action a. initially p & ~q & r & f(o1)."""


@pytest.mark.parametrize("formula", sorted(PRECEDENCE))
def test_precedence_and_quantifier_scope(formula: str) -> None:
    theory = load(PRECEDENCE_THEORY)
    want = PRECEDENCE[formula]
    assert sitcalc.query(theory, f"holds({formula}, s0)").answer is want
    result = sitcalc.solve(theory, formula, max_horizon=1)
    assert (result.horizon == 0) is want


# --------------------------------------------------------------------------- semantics

SEMANTICS = [
    # causes and cancels at once: true afterwards
    ("fluent p. action a. a causes p. a causes ~p. goal p.", 1),
    ("fluent p. action a. a causes p & ~p. initially ~p. goal p.", 1),
    # two different values: not executable; the same value twice is fine
    ("fluent f : 0..3. action a. action b. a causes f = 1. a causes f = 2. b causes f = 2. "
     "initially f = 0. goal f = 2.", 1),
    ("fluent f : 0..3. action a. a causes f = 1. a causes f = 2. initially f = 0. goal f = 2.",
     None),
    ("fluent f : 0..3. action a. a causes f = 2. a causes f = 2. initially f = 0. goal f = 2.",
     1),
    # count = C + 1 at the top of the range: not executable there
    ("fluent count : 0..2. action inc. inc causes count = C + 1 if count = C. "
     "initially count = 0. goal count = 2.", 2),
    ("fluent count : 0..2. action inc. inc causes count = count + 1. "
     "initially count = 2. goal count = 0.", None),
    ("fluent count : 0..2. fluent done. action inc. action fin. inc causes count = count + 1. "
     "fin causes done. initially count = 2. always count = 2 | ~done. goal done.", 1),
    # state constraints after every action
    ("fluent p. fluent q. action a. action b. action c. a causes p. b causes q. c causes ~p. "
     "initially p. always ~(p & q). goal q.", 2),
    ("fluent f : 0..5. action inc. action jump. inc causes f = f + 1. jump causes f = f + 2. "
     "always f != 2. initially f = 0. goal f = 4.", 3),
    # several goals: their conjunction; free goal variables: universal
    ("fluent p. fluent q. action a. action b. a causes p. b causes q. goal p. goal q.", 2),
    ("sort o = {x, y, z}. fluent p(o). action a(o). a(X) causes p(X). goal p(X).", 3),
    # no goal, no actions, 0-ary everything
    ("fluent p. action a. a causes p.", 0),
    ("fluent p. initially p. goal p.", 0),
    ("fluent p. goal p.", None),
    ("fluent p. fluent v : {on, off}. action a. rigid r. r. a causes p if r. a causes v = on. "
     "initially v = off. goal p & v = on.", 1),
    # conditions are read where the action is done
    ("fluent p. fluent q. action a. action b. a causes p if q. b causes q. goal p.", 2),
    # functional fluents as terms, swaps read the old values
    ("fluent f : 0..3. fluent g : 0..3. action sw. sw causes f = g & g = f. "
     "initially f = 0 & g = 1. goal f = 1 & g = 0.", 1),
    ("fluent f : 0..3. fluent g : 0..3. action a. action b. a causes f = g. b causes g = 3. "
     "initially f = 0 & g = 1. goal f = 3.", 2),
    # a value variable free in an effect: every value at once, so never executable
    ("fluent f : 0..2. action a. a causes f = X. initially f = 0. goal f = 1.", None),
    # negative integers, ranges and arithmetic
    ("sort z = -2..2. fluent x : z. action up. action down. up causes x = x + 1. "
     "down causes x = x - 1. initially x = -2. goal x = 2.", 4),
    ("fluent x : -2..2. action up. action down. up causes x = x+1. down causes x = x-1. "
     "initially x = 0. goal x-1 = -3.", 2),
    ("fluent x : -2..2. action down. down causes x = x--1. initially x = -2. goal x = 0.", 2),
    ("fluent x : -2..2. action set(-2..2). set(N) causes x = N. initially x = 0. "
     "goal x = -1 & x < 0 & x >= -1.", 1),
    # names with digits and underscores, _X variables
    ("sort obj_2 = {a_1, b2_, c__3}. fluent on_Top9(obj_2). action put_1(obj_2). "
     "put_1(_X) causes on_Top9(_X). goal on_Top9(_Y).", 3),
    ("sort o = {a, b}. fluent p(o). action put(o). put(_x) causes p(_x). goal p(_x).", 2),
    # keyword-prefixed names are names
    ("sort door = {d1}. fluent door_open(door). fluent done. fluent s01. fluent iffy. "
     "fluent inside. fluent trueish. action open(door). action do_it. "
     "open(D) causes door_open(D). do_it causes done & s01 & iffy & inside & trueish. "
     "goal door_open(d1) & done & s01.", 2),
    # the name t is the step parameter in the compiled program
    ("sort s = {t, x}. fluent on(s). action put(s). put(X) causes on(X). goal on(t).", 1),
]


@pytest.mark.parametrize(("text", "expected"), SEMANTICS)
def test_semantics(text: str, expected: int | None) -> None:
    assert length(text) == expected


def test_successor_state_axioms_of_the_contract() -> None:
    text = """sort button = {lock, unlock, k}. sort level = 0..3. fluent floor : level.
    fluent locked. action goto(level). action push(button).
    floor(do(A, S)) = Y <-> A = goto(Y) | floor(S) = Y & ~exists Z. A = goto(Z).
    locked(do(A, S)) <-> A = push(lock) | locked(S) & A != push(unlock).
    poss(goto(Y), S) <-> ~locked(S).
    initially floor = 1. initially locked.
    goal floor = 3 & locked."""
    assert length(text) == 3  # push(unlock), goto(3), push(lock)


def test_functional_successor_state_axiom_with_arithmetic() -> None:
    text = """fluent c : 0..3. action inc. action reset.
    c(do(A, S)) = Y <-> A = inc & Y = c(S) + 1 | A = reset & Y = 0
                      | A != inc & A != reset & c(S) = Y.
    initially c = 3. goal c = 2."""
    assert length(text) == 3  # inc is not executable at 3 (no value): reset, inc, inc


def test_variables_range_over_intersections() -> None:
    base = """sort button = {key1, key2, num_a, num_b}. sort number = {num_a, num_b}.
    fluent called(number). fluent pressed(button). action push(button).
    push(N) causes called(N). push(B) causes pressed(B).\n"""
    assert length(base + "goal called(num_a) & pressed(key1).") == 2
    blocks = """sort block = {a, b}. sort place = block + {table}.
    fluent on(block, place). action move(block, place). fluent top(place).
    poss(move(X, Y), S) <-> X != Y & ~(exists Z: block. on(Z, X, S))
        & (Y = table | ~exists Z: block. on(Z, Y, S)).
    move(X, Y) causes on(X, Y). move(X, Y) causes ~on(X, Z) if Z != Y.
    initially on(a, table) & on(b, table).\n"""
    assert length(blocks + "goal exists X: block, Z: place. on(X, Z) & Z != table.") == 1
    # a written sort wider than the position: the intersection (the blocks)
    assert length(blocks + "goal forall X: place. X = a | ~on(X, table).") == 1
    theory = load(blocks)
    assert sitcalc.query(theory, "holds(forall X: place. on(X, table), s0)").answer is True


def test_membership_in_sets_and_sorts() -> None:
    text = """sort place = {a, b, table}. sort block = {a, b}.
    fluent on(place). action put(place). put(X) causes on(X).\n"""
    assert length(text + "goal forall X: place. X in block -> on(X).") == 2
    assert length(text + "goal forall X: place. X in {a, table} -> on(X).") == 2
    assert length(text + "goal exists X. on(X) & ~(X in block).") == 1


def test_rigid_facts_and_successor_state_axiom() -> None:
    text = """sort r = {r1, r2, r3}. rigid adj(r, r). adj(r1, r2). adj(r2, r3).
    fluent at(r). action go(r).
    poss(go(Y), S) <-> exists X. at(X, S) & adj(X, Y).
    at(X, do(A, S)) <-> A = go(X) | at(X, S) & ~exists Y. A = go(Y).
    at(r1, s0).
    goal at(r3)."""
    assert length(text) == 2


def test_include_resolves_relative_and_once(tmp_path: Path) -> None:
    (tmp_path / "sub" / "deeper").mkdir(parents=True)
    (tmp_path / "sub" / "deeper" / "more.sc").write_text(
        "sort door = {d1, d2}. fluent door_open(door). action open(door).")
    (tmp_path / "sub" / "decls.sc").write_text('include "deeper/more.sc".\nfluent on.')
    (tmp_path / "sub" / "main.sc").write_text(
        'include "decls.sc".\ninclude "deeper/more.sc".\n'
        "open(D) causes door_open(D).\ngoal door_open(d2).")  # no final newline
    assert plan_length(sitcalc.load(tmp_path / "sub" / "main.sc")) == 1


def test_odd_but_valid_text() -> None:
    theory = "% ünïcødé comment ✓\r\nfluent p. /* ☃ \r\n */ action a.\r\n\ta causes p.\r\ngoal p."
    assert length(theory) == 1
    assert length("fluent p.\faction a.\fa causes p.\ngoal\tp.") == 1  # no final newline


# --------------------------------------------------------------------------- errors


def test_contradictory_initial_literals() -> None:
    located(error("fluent p. action a.\ninitially p & ~p."), 2, 15,
            "contradictory initial literals: ~p here and p at e.sc:2:11", "initially p & ~p.")
    located(error("sort o = {x, y}. fluent p(o).\ninitially p(X).\n~p(y, s0)."), 3, 1,
            "contradictory initial literals: ~p(y)", "~p(y, s0).")


def test_missing_initial_values_named() -> None:
    rendered = error("sort o = {x, y}. fluent f : 0..3.\nfluent g(o) : 1..2.\n"
                     "initially g(x) = 1.")
    assert "e.sc:1:18: error: functional fluent f has no initial value" in rendered
    assert "e.sc:2:1: error: functional fluent g has no initial value for g(y)" in rendered


def test_state_constraint_false_in_s0() -> None:
    located(error("fluent p. action a.\nalways p."), 2, 1,
            "state constraint is false in the initial situation", "always p.")


def test_effects_and_ssa_name_both_places(tmp_path: Path) -> None:
    located(error("fluent p. action a. a causes p.\np(do(A, S)) <-> A = a."), 2, 1,
            "fluent p has effect axioms (at e.sc:1:30)", "p(do(A, S)) <-> A = a.")
    located(error("fluent p. action a.\np(do(A, S)) <-> A = a.\na causes p."), 3, 10,
            "fluent p has a successor state axiom (at e.sc:2:1)", "a causes p.")
    # regression: across files the later statement in reading order (includes spliced in)
    # is the one reported, not the one of the file read first
    (tmp_path / "ssa.sc").write_text("fluent p.\naction a.\np(do(A, S)) <-> A = a.\n")
    (tmp_path / "main.sc").write_text('include "ssa.sc".\na causes p.\n')
    with pytest.raises(CpmpError) as info:
        sitcalc.load(tmp_path / "main.sc")
    head = info.value.render().splitlines()[0]
    assert head.startswith(f"{tmp_path / 'main.sc'}:2:10: error: fluent p has a successor "
                           f"state axiom (at {tmp_path / 'ssa.sc'}:3:1)"), head


ERRORS = [
    # (text, line, column, message part, source line)
    ("fluent p. fluent q. action a.\np(do(A, S)) <-> q(do(A,S)).", 2, 19,
     "not uniform in S: it mentions do(A, S)", "p(do(A, S)) <-> q(do(A,S))."),
    ("fluent p. fluent q. action a.\np(do(A, S)) <-> q(s0).", 2, 19,
     "not uniform in S: it mentions s0", "p(do(A, S)) <-> q(s0)."),
    ("fluent p. action a.\ngoal p(s0).", 2, 8, "a situation term cannot appear in goal",
     "goal p(s0)."),
    ("fluent p. action a.\nalways p(S).", 2, 10,
     "a situation term cannot appear in a state constraint", "always p(S)."),
    ("fluent p. action a.\na causes p if p(do(a, s0)).", 2, 17,
     "a situation term cannot appear in an effect axiom", "a causes p if p(do(a, s0))."),
    ("sort s = {x}. fluent p. action a(s).\nposs(a(X), S) <-> p(s0).", 2, 21,
     "may only mention the situation S, not s0", "poss(a(X), S) <-> p(s0)."),
    ("fluent p. action a.\ngoal zork.", 2, 6, "unknown symbol zork", "goal zork."),
    ("sort o = {x}. fluent p(o). action a.\ngoal p(x, x).", 2, 6,
     "fluent p takes 1 argument (o), but is given 2", "goal p(x, x)."),
    ("sort o = {x}. sort n = {y}. fluent p(o). action a.\ngoal p(y).", 2, 8,
     "sort mismatch: y is not in o", "goal p(y)."),
    ("sort o = {x}. fluent p(o). action a.\ngoal X = x.", 2, 6, "cannot infer the sort of X",
     "goal X = x."),
    ("sort o = {x}. sort n = {y}. fluent p(o). fluent q(n). action a.\ngoal p(X) & q(X).",
     2, 8, "X has no possible value", "goal p(X) & q(X)."),
    ("fluent p. action a.\ngoal p", 2, 7, "expected '.' at end of statement", "goal p"),
    ("fluent p. fluent p.", 1, 11, "p is already declared at e.sc:1:1", "fluent p. fluent p."),
    ("fluent p. action a.\ngoal p &", 2, 9, "unexpected end of input", "goal p &"),
    ("fluent p. /* unterminated\ngoal p.", 1, 11, "unterminated comment",
     "fluent p. /* unterminated"),
    ("fluent p.\r\naction a.\r\ngoal zork.\r\n", 3, 6, "unknown symbol zork", "goal zork."),
    # a tab counts one column, and is shown as one space so the caret lines up
    ("fluent p.\n\tgoal\tzork.", 2, 7, "unknown symbol zork", " goal zork."),
    ("sort s = {x}. fluent p. action a(s).\nposs(a(X), S) <-> p.\nposs(a(Y), S) <-> ~p.", 3, 1,
     "action a already has a precondition axiom (at e.sc:2:1)", "poss(a(Y), S) <-> ~p."),
    ("fluent p. action a.\ngoal exists X. X = a.", 2, 16, "X stands for an action",
     "goal exists X. X = a."),
]


@pytest.mark.parametrize(("text", "line", "column", "message", "source"), ERRORS)
def test_errors_are_located(text: str, line: int, column: int, message: str,
                            source: str) -> None:
    located(error(text), line, column, message, source)


def test_error_source_line_split_like_the_parser() -> None:
    # regression: the checker split sources with str.splitlines, which also splits at form
    # feeds, vertical tabs and Unicode line separators (allowed in comments and as
    # whitespace), so the line shown under an error was the wrong one
    for separator in ("\u2028", "\x85", "\x0b", "\x1c"):
        located(error(f"fluent p. % a{separator}b\ngoal zork."), 2, 6, "unknown symbol zork",
                "goal zork.")
    rendered = error("fluent p. /* a\u2029b */ goal zork.")
    assert rendered.split("\n")[1] == "    fluent p. /* a\u2029b */ goal zork."


def test_the_name_not_is_refused_not_passed_to_clingo() -> None:
    # regression: `not` is a valid .sc name but a clingo keyword; the compiled program
    # was a clingo syntax error at solve time
    located(error("sort gate = {and, or, not}."), 1, 23, "'not' cannot be used as a name",
            "sort gate = {and, or, not}.")
    located(error("fluent p. action not."), 1, 11, "'not' cannot be used as a name",
            "fluent p. action not.")
    assert "'not' cannot be used as a name" in error("sort not = {a}.")
    assert length("sort gate = {and, or, xor}. fluent on(gate). action set(gate). "
                  "set(G) causes on(G). goal on(or) & on(and).") == 2


def test_article_in_messages() -> None:
    assert "go is an action, not a constant" in error(
        "sort s = {c}. fluent p(s). action go.\ngoal exists X. p(X) & X in {go}.")


# --------------------------------------------------------------------------- deep formulas


def test_chains_of_iff_compile_linearly() -> None:
    # regression: `a <-> b` was rewritten into `a & b | ~a & ~b`, copying both operands, so
    # a chain of n `<->` compiled into 2^n rules (n = 20 did not finish)
    chain = " <-> ".join(["p"] * 41)  # 41 p's: the chain is equivalent to p
    theory = load(f"fluent p. fluent q. action a. a causes p. goal {chain}.")
    assert len(sitcalc.compile_text(theory)) < 100_000
    assert plan_length(theory) == 1
    assert sitcalc.query(theory, f"holds({chain}, s0)").answer is False
    nested = "(p <-> (q <-> (p <-> ~q)))"  # false in every state (<-> is associative)
    theory = load(f"fluent p. fluent q. action a. action b. a causes p. b causes q if p. "
                  f"goal ~{nested} & ~(~{nested} <-> q) & p.")  # that is: ~q & p
    assert plan_length(theory) == 1
    assert sitcalc.solve(theory, nested, max_horizon=6).status == Status.UNSOLVABLE


@pytest.mark.parametrize("kind", ["not", "imp", "iff", "exists", "mixed", "sum"])
def test_deep_nesting_up_to_the_limit(kind: str) -> None:
    n = MAX_DEPTH - 4
    if kind == "not":
        goal = "~" * n + "p"
    elif kind == "imp":
        goal = " -> ".join(["q"] * n) + " -> p"
    elif kind == "iff":
        goal = " <-> ".join(["p"] * (n | 1))
    elif kind == "exists":
        goal = " ".join(f"exists X{i}: o." for i in range(n)) + " p"
    elif kind == "mixed":
        goal = "p"
        for i in range(n * 5 // 6 - 2):  # six levels every five rounds
            goal = ["~~(%s)", "(q | %s)", "(p & %s)", "(q -> %s)",
                    f"(exists Y{i}: o. %s)"][i % 5] % goal
    else:
        goal = "p & n" + " + 0" * (n - 4) + " = 0"
    text = (f"sort o = {{c}}. fluent p. fluent q. fluent n : 0..1. action a. a causes p. "
            f"initially n = 0 & ~q. goal {goal}.")
    theory = load(text)
    expected = 0 if kind == "imp" else 1
    assert plan_length(theory) == expected
    sitcalc.query(theory, f"holds({goal}, do([a], s0))")


def test_nesting_beyond_the_limit_is_a_located_error() -> None:
    goal = "~" * (MAX_DEPTH + 50) + "p"
    rendered = error(f"fluent p. action a.\ngoal {goal}.")
    assert rendered.startswith(f"e.sc:2:{6 + MAX_DEPTH}: error: formula nested too deeply")
    with pytest.raises(ParseError):
        parse_formula(" -> ".join(["p"] * 2000))


def test_long_do_chains_in_queries() -> None:
    theory = load("fluent p. fluent q. action a. action b. a causes p. b causes q if p.")
    sit = "s0"
    for _ in range(300):
        sit = f"do(a, {sit})"
    assert sitcalc.query(theory, f"holds(q, do(b, {sit}))").answer is True
    assert sitcalc.query(theory, "holds(q, do([b], do(a, s0)))").answer is True
    assert sitcalc.query(theory, "holds(q, do([a], do(b, s0)))").answer is False


# --------------------------------------------------------------------------- command line


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "sitcalc", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=60)


def test_cli_solve_and_errors(tmp_path: Path) -> None:
    (tmp_path / "common.sc").write_text("sort room = {r1, r2, r3}.\n")
    (tmp_path / "main.sc").write_text(CONTRACT_THEORY)
    done = cli("solve", "main.sc", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "push(unlock)" in done.stdout
    (tmp_path / "bad.sc").write_text("fluent p.\naction a.\ngoal\tzork.")
    done = cli("solve", "bad.sc", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.startswith("bad.sc:3:6: error: unknown symbol zork\n    goal zork.\n"
                                  "         ^")
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize(
    ("text", "line", "column"),
    [
        ("sort n = 1..2000000000.\nfluent f : n.\ninitially f = 1.\n", 1, 10),
        ("fluent f : 0..2000000.\ninitially f = 0.\n", 1, 12),
        ("sort n = 1..3.\nfluent f : n.\ninitially f = 1.\ngoal f in 1..2000000000.\n", 4, 11),
    ],
)
def test_a_range_too_large_to_ground_is_a_located_error(text: str, line: int,
                                                         column: int) -> None:
    # it used to build the whole range in memory, past any timeout or Ctrl-C
    with pytest.raises(CpmpError) as info:
        sitcalc.loads(text, "big.sc")
    rendered = info.value.render()
    assert rendered.startswith(f"big.sc:{line}:{column}: error: the range")
    assert "at most 1,000,000" in rendered


def test_a_range_of_a_million_values_is_accepted() -> None:
    theory = sitcalc.loads("fluent f : 1..1000000.\ninitially f = 1.\n", "ok.sc")
    assert len(theory.symbol_map["f"].value) == 1_000_000
