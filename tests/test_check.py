"""Tests of the checker (`sitcalc/check.py`): every error kind with its exact position, and
the checked theory (sort inference, situation splitting, the initial situation, determinism).

Negative cases live in `tests/theories/bad/*.sc`; each file ends with the errors it must give,
as comments `% expect LINE:COLUMN: words of the message`, and must give no other error.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from sitcalc.check import check, check_action, check_formula, extend
from sitcalc.check.theory import Theory
from sitcalc.errors import CheckError, CheckErrors
from sitcalc.language.ast import (
    S0,
    ActionDecl,
    And,
    App,
    Arith,
    Atom,
    BoolConst,
    Compare,
    Do,
    Effect,
    EffectAxiom,
    FluentDecl,
    Goal,
    Initially,
    Int,
    Member,
    Not,
    Or,
    Pos,
    PossAxiom,
    Quant,
    SetLit,
    SortDecl,
    SortName,
    SymbolKind,
    TheoryFile,
    Var,
    VarDecl,
)
from sitcalc.language.parse import (
    parse_file,
    parse_formula,
    parse_statements,
    parse_term,
    parse_text,
)

ROOT = Path(__file__).resolve().parent.parent
BAD = sorted((ROOT / "tests" / "theories" / "bad").glob("*.sc"))
EXPECT = re.compile(r"^% expect (\d+):(\d+): (.*)$")

K = SymbolKind


def load(text: str, file: str = "t.sc") -> Theory:
    return check(parse_text(text, file))


def errors_of(text: str, file: str = "t.sc") -> tuple[CheckError, ...]:
    with pytest.raises(CheckErrors) as info:
        load(text, file)
    return info.value.errors  # type: ignore[return-value]


def one_error(text: str, line: int, column: int, *words: str) -> CheckError:
    """The text gives exactly one error, at line:column, whose message has all `words`."""
    errors = errors_of(text)
    assert len(errors) == 1, "\n".join(e.render() for e in errors)
    error = errors[0]
    assert error.pos is not None
    assert (error.pos.line, error.pos.column) == (line, column), error.render()
    for word in words:
        assert word in error.message, error.render()
    return error


def caret_column(rendered: str) -> int:
    return rendered.splitlines()[2].index("^") - 3  # "    " indent, columns from 1


# --------------------------------------------------------------------------- bad theories


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_theory_reports_exactly_its_errors(path: Path, monkeypatch: pytest.MonkeyPatch
                                               ) -> None:
    monkeypatch.chdir(ROOT)
    rel = path.relative_to(ROOT).as_posix()
    text = path.read_text(encoding="utf-8")
    expected = [m.groups() for m in map(EXPECT.match, text.splitlines()) if m]
    assert expected, f"{rel} names no expected error"
    with pytest.raises(CheckErrors) as info:
        check(parse_file(rel))
    errors = info.value.errors
    got = sorted((e.pos.line, e.pos.column) for e in errors if e.pos is not None)
    assert got == sorted((int(line), int(col)) for line, col, _ in expected), \
        info.value.render()
    lines = text.splitlines()
    for line, col, words in expected:
        error = next(e for e in errors
                     if e.pos is not None and (e.pos.line, e.pos.column) == (int(line), int(col)))
        assert words in error.message, error.render()
        rendered = error.render().splitlines()
        assert rendered[0] == f"{rel}:{line}:{col}: error: {error.message}"
        assert rendered[1] == "    " + lines[int(line) - 1].rstrip()
        assert rendered[2] == "    " + " " * (int(col) - 1) + "^"


def test_every_bad_theory_is_listed() -> None:
    assert len(BAD) >= 45


# --------------------------------------------------------------------------- error format


def test_error_renders_file_line_column_source_line_and_caret() -> None:
    text = "sort button = {b1, b2}.\nfluent pressed(button).\ngoal pressed(b3).\n"
    with pytest.raises(CheckErrors) as info:
        load(text, "phone.sc")
    assert info.value.render() == (
        "phone.sc:3:14: error: unknown symbol b3\n"
        "    goal pressed(b3).\n"
        "                 ^"
    )
    assert str(info.value) == info.value.render()


def test_all_errors_are_reported_in_one_pass() -> None:
    errors = errors_of("""sort button = {b1, b2}.
fluent pressed(button).
action push(button).
push(b3) causes pressed(B).
goal presed(b1).
goal pressed(b1, b2).
""")
    found = [(e.pos.line, e.pos.column) for e in errors if e.pos]
    assert found == [(4, 6), (5, 6), (6, 6)]
    assert "unknown symbol b3" in errors[0].message
    assert "did you mean pressed?" in errors[1].message
    assert "takes 1 argument (button), but is given 2" in errors[2].message


def test_error_in_included_file_names_that_file_and_line(tmp_path: Path) -> None:
    (tmp_path / "common.sc").write_text("sort button = {b1, b2}.\nfluent pressed(buton).\n")
    main = tmp_path / "main.sc"
    main.write_text('include "common.sc".\ngoal pressed(b1).\n')
    with pytest.raises(CheckErrors) as info:
        check(parse_file(main))
    (error,) = info.value.errors
    assert error.pos is not None and Path(error.pos.file).name == "common.sc"
    assert (error.pos.line, error.pos.column) == (2, 16)
    assert "fluent pressed(buton)." in error.render().splitlines()[1]
    assert caret_column(error.render()) == 16


@pytest.mark.parametrize("where", ["start", "middle", "end"])
def test_a_long_source_line_is_cut_around_the_caret(where: str) -> None:
    """A generated file may hold a whole theory on one line: the excerpt under the error is
    at most 120 characters (and the `...` marks), and the caret is still under the token."""
    core = "sort button = {b1}. fluent pressed(button). goal pressed(zz)."
    filler = {letter: f"sort {letter} = {{{', '.join(f'{letter}{i}' for i in range(300))}}}."
              for letter in "cd"}
    statements = {"start": f"{core} {filler['c']}",
                  "middle": f"{filler['c']} {core} {filler['d']}",
                  "end": f"{filler['c']} {core}"}
    text = statements[where] + "\n"
    assert len(text) > 1000
    with pytest.raises(CheckErrors) as info:
        load(text, "long.sc")
    (error,) = info.value.errors
    assert error.pos is not None and text.index("zz") == error.pos.column - 1
    _head, shown, caret = error.render().splitlines()
    assert len(shown) <= 4 + 120 + 6
    assert ("..." in shown[:8]) == (where != "start")
    assert shown.endswith("...") == (where != "end")
    assert shown[caret.index("^"):].startswith("zz")


def test_tabs_in_the_source_line_keep_the_caret_under_the_token() -> None:
    error = one_error("fluent locked.\n\tgoal\tlocked(s0).\n", 2, 14, "situation")
    assert caret_column(error.render()) == 14


# --------------------------------------------------------------------------- more errors


def test_unknown_constant_in_a_membership_set() -> None:
    one_error("sort b = {b1, b2}.\nfluent p(b).\ngoal exists X: b. p(X) & X in {b1, b9}.\n",
              3, 36, "unknown constant b9")


def test_unknown_sort_in_membership_and_quantifier() -> None:
    one_error("sort b = {b1}.\nfluent p(b).\ngoal exists X: bb. p(X).\n", 3, 16,
              "unknown sort bb", "did you mean b?")
    one_error("sort b = {b1}.\nfluent p(b).\ngoal exists X: b. X in bz & p(X).\n", 3, 24,
              "unknown sort bz")


def test_sort_lists_variables_or_terms() -> None:
    """The parser refuses these already; the checker still reports them in a built AST."""
    tf = TheoryFile("h.sc", (SortDecl("b", SetLit((App("b1"), Var("X", Pos("h.sc", 1, 15)))),
                                      Pos("h.sc", 1, 1)),))
    with pytest.raises(CheckErrors) as info:
        check(tf)
    (error,) = info.value.errors
    assert error.pos == Pos("h.sc", 1, 15) and "X is a variable" in error.message


def test_relational_effect_with_a_value() -> None:
    one_error("fluent on.\naction a.\na causes on = 1.\n", 3, 10,
              "on is a relational fluent", "no value")


def test_action_or_constant_as_atom() -> None:
    one_error("action wait.\ngoal wait.\n", 2, 6, "wait is an action")
    one_error("sort b = {b1}.\ngoal b1.\n", 2, 6, "b1 is a constant")


def test_effect_on_an_action_or_constant() -> None:
    one_error("action wait.\naction go.\ngo causes wait.\n", 3, 11, "wait is an action",
              "only cause fluents")
    one_error("fluent on.\naction go.\ngo(X) causes on.\n", 3, 1,
              "action go takes no arguments, but is given 1")


def test_effect_axiom_must_start_with_an_action() -> None:
    one_error("fluent on.\nfluent off.\non causes off.\n", 3, 1, "on is a fluent, not an action")


def test_ssa_for_a_rigid_or_a_constant() -> None:
    one_error("sort r = {r1}.\nrigid adj(r, r).\naction a.\nadj(X, Y, do(A, S)) <-> false.\n",
              4, 1, "adj is a rigid", "only fluents have successor state axioms")


def test_ssa_value_form() -> None:
    one_error("fluent n : 0..2.\naction a.\ninitially n = 0.\nn(do(A, S)) <-> A = a.\n",
              4, 1, "n is a functional fluent", "= Y <->")
    one_error("fluent on.\naction a.\non(do(A, S)) = Y <-> A = a.\n", 3, 16,
              "on is a relational fluent", "has no value")
    one_error("fluent n : 0..2.\naction a.\ninitially n = 0.\nn(do(A, S)) = A <-> A = a.\n",
              4, 15, "must be a new variable")


def test_ssa_action_variable_used_as_an_object() -> None:
    one_error("sort b = {b1}.\nfluent p(b).\naction a.\n"
              "p(X, do(A, S)) <-> A = a | p(A, S).\n", 4, 30, "A is used as an action",
              "and as an object")


def test_situation_variable_used_as_an_argument() -> None:
    one_error("sort b = {b1}.\nfluent p(b).\naction a.\nposs(a, S) <-> p(S).\n", 4, 18,
              "S is the situation of the precondition axiom of a")


def test_poss_for_a_fluent() -> None:
    one_error("fluent on.\nposs(on, S) <-> true.\n", 2, 6, "poss takes an action",
              "on is a fluent")


def test_poss_situation_must_be_a_variable() -> None:
    """The parser refuses `poss(a, s0)` already; a built AST gets the checker's error."""
    p = Pos("h.sc", 2, 9)
    tf = TheoryFile("h.sc", (ActionDecl("a", (), Pos("h.sc", 1, 1)),
                             PossAxiom(App("a", (), Pos("h.sc", 2, 6)), S0(p),  # type: ignore
                                       BoolConst(True), Pos("h.sc", 2, 1))))
    with pytest.raises(CheckErrors) as info:
        check(tf)
    (error,) = info.value.errors
    assert error.pos == p and "must be a variable" in error.message


def test_action_compared_with_a_constant() -> None:
    one_error("sort b = {b1}.\naction a.\nfluent f(b).\n"
              "f(X, do(A, S)) <-> A = a | b1 = a.\n", 4, 28, "b1 is not an action")


def test_ordering_needs_integers() -> None:
    one_error("sort b = {b1, b2}.\nfluent h : b.\ninitially h = b1.\ngoal h < 2.\n", 4, 6,
              "values of h (b) are not all integers")
    one_error("fluent n : 0..2.\ninitially n = 0.\ngoal n < zero.\n", 3, 10,
              "unknown symbol zero")
    one_error("sort b = {b1}.\nfluent n : 0..2.\ninitially n = 0.\ngoal n < b1.\n", 4, 10,
              "b1 is not an integer")


def test_functional_fluent_as_an_argument() -> None:
    one_error("sort b = {b1, b2}.\nfluent h : b.\nfluent p(b).\ninitially h = b1.\n"
              "goal p(h).\n", 5, 8, "functional fluent h cannot be argument 1 of p")


def test_quantified_twice_and_shadowing() -> None:
    one_error("sort b = {b1}.\nfluent p(b).\ngoal exists X. p(X) & exists X. p(X).\n",
              3, 30, "X is already a variable here")
    one_error("sort b = {b1}.\nfluent p(b).\nalways exists X, X. p(X).\n", 3, 18,
              "X is quantified twice")


def test_body_only_variables_of_poss_and_ssa_are_existential() -> None:
    theory = check(parse_text(
        "sort block = {a, b}.\nfluent on(block, block).\naction pickup(block).\n"
        "poss(pickup(X), S) <-> ~on(Y, X).\n"
        "fluent p(block).\np(X, do(A, S)) <-> A = pickup(Y) & on(X, Y) | p(X, S).\n",
        "t.sc"))
    (poss,) = theory.poss
    assert isinstance(poss.body, Quant) and poss.body.kind == "exists"
    assert [d.name for d in poss.body.vars] == ["Y"]
    (ssa,) = theory.ssas
    assert isinstance(ssa.body, Quant) and ssa.body.kind == "exists"
    assert [d.name for d in ssa.body.vars] == ["Y"]
    y = [v for v in _walk(ssa.body) if isinstance(v, Var) and v.name == "Y"]
    assert y and all(v.domain == ("a", "b") for v in y)


def test_action_variable_with_a_sort() -> None:
    one_error("sort b = {b1}.\nfluent p(b).\naction a.\n"
              "p(X, do(A, S)) <-> (exists B: b. B = a) | p(X, S).\n", 4, 28,
              "B stands for an action; it cannot have the sort b")


def test_contradiction_inside_one_initial_statement() -> None:
    one_error("sort b = {b1, b2}.\nfluent p(b).\ninitially p(B) & ~p(b1).\n", 3, 18,
              "contradictory initial literals: ~p(b1) here and p(b1) at t.sc:3:11")


def test_initially_with_existential_is_not_a_conjunction_of_literals() -> None:
    one_error("sort b = {b1}.\nfluent p(b).\ninitially exists X. p(X).\n", 3, 11,
              "initially takes a conjunction")


def test_initial_value_must_be_a_constant() -> None:
    one_error("fluent n : 0..2.\nfluent m : 0..2.\ninitially m = 0 & n = m.\n", 3, 23,
              "initial value of n must be a constant")


def test_missing_value_of_a_0_ary_functional_fluent() -> None:
    one_error("fluent floor : 0..3.\naction up.\n", 1, 1,
              "functional fluent floor has no initial value")


def test_missing_values_are_listed_with_a_limit() -> None:
    error = one_error("fluent h(0..20) : 0..1.\n", 1, 1, "h(0), h(1)", "and 13 more")
    assert "h(8)" not in error.message


def test_negative_rigid_fact() -> None:
    one_error("sort r = {r1}.\nrigid adj(r, r).\n~adj(r1, r1).\n", 3, 1,
              "rigid facts are positive ground atoms")


def test_fluent_fact_with_do() -> None:
    one_error("fluent on.\naction a.\non(do(a, s0)).\n", 3, 4, "only the initial situation s0")


def test_symbol_named_like_an_earlier_constant() -> None:
    one_error("sort b = {lock}.\naction lock.\n", 2, 1,
              "action lock has the name of a constant (introduced at t.sc:1:11)")


def test_constant_used_before_its_sort() -> None:
    one_error("fluent p(b).\nsort b = {b1}.\n", 1, 10, "sort b is used before it is declared")
    one_error("sort a = {a1}.\nfluent p(a).\ngoal exists X: a. p(X) & X != b1.\nsort b = {b1}.\n",
              3, 31, "constant b1 is used before the sort that introduces it")


def test_empty_inline_sort_of_a_parameter() -> None:
    one_error("fluent p(3..1).\n", 1, 10, "the sort of argument 1 of p has no values")


def test_reserved_name_cannot_be_declared() -> None:
    """The parser refuses these already; a built AST gets the checker's error."""
    tf = TheoryFile("h.sc", (ActionDecl("poss", (), Pos("h.sc", 1, 1)),
                             SortDecl("b", SetLit((App("s0", (), Pos("h.sc", 2, 11)),)),
                                      Pos("h.sc", 2, 1))))
    with pytest.raises(CheckErrors) as info:
        check(tf)
    assert [(e.pos, e.message) for e in info.value.errors] == [  # in statement order
        (Pos("h.sc", 1, 1), "poss is reserved and cannot be declared"),
        (Pos("h.sc", 2, 11), "s0 is reserved and cannot be a constant"),
    ]


def test_variable_in_arithmetic_without_integer_values() -> None:
    one_error("sort b = {b1}.\nfluent p(b).\ngoal exists X: b. p(X) & X + 1 = 2.\n", 3, 26,
              "X is used as an integer but can be b1")


# --------------------------------------------------------------------------- check_formula


PHONE = """
sort button = {key1, key2, unlock, lock, num_a, num_b, num_c, call}.
sort number = {num_a, num_b, num_c}.      % constants may belong to several sorts
sort level  = 0..3.
sort thing  = button + level.
fluent pressed(button).
fluent called(number).
fluent locked.
fluent floor : level.
fluent holder(thing) : {hand, table}.
fluent next : 1..3.
rigid  adjacent(button, button).
adjacent(key1, key2).  adjacent(key2, unlock).
action push(button).
action goto(level).
action wait.
shared touching(button).
poss(push(B), S) <-> ~locked(S) | B in {key1, key2, unlock}.
poss(wait, S) <-> true.
locked(do(A, S)) <-> A = push(lock) | locked(S) & A != push(unlock).
floor(do(A, S)) = Y <-> A = goto(Y) | floor(S) = Y & ~exists Z. A = goto(Z).
push(B) causes pressed(B) & touching(B).
push(unlock) causes ~pressed(key1) if pressed(key1) & pressed(key2).
push(call) causes ~pressed(B).
push(call) causes called(N) if pressed(N).
wait causes next = C + 1 if next = C & C < 3.
initially locked & ~called(N).
initially holder(X) = hand.
initially next = 1.
pressed(key1, s0).
floor(s0) = 2.
always ~(pressed(key1) & pressed(call)).
goal called(num_a) & called(num_b).
"""


@pytest.fixture(scope="module")
def phone() -> Theory:
    return load(PHONE, "phone.sc")


def test_check_formula_gives_domains_and_kinds(phone: Theory) -> None:
    phi = check_formula(phone, parse_formula("exists X: number. pressed(X)"))
    assert isinstance(phi, Quant)
    (decl,) = phi.vars
    assert isinstance(decl.sort, SetLit)
    assert [i.name for i in decl.sort.items] == ["num_a", "num_b", "num_c"]  # type: ignore
    assert isinstance(phi.body, Atom)
    (x,) = phi.body.term.args
    assert isinstance(x, Var) and x.domain == ("num_a", "num_b", "num_c") and x.kind == "object"
    assert phi.body.term.kind == K.FLUENT


def test_free_variables_of_goals_are_universal(phone: Theory) -> None:
    phi = check_formula(phone, parse_formula("pressed(K)", "<goal>"), text="pressed(K)")
    assert isinstance(phi, Quant) and phi.kind == "forall"
    assert [d.name for d in phi.vars] == ["K"]
    theory = check(parse_text("sort b = {b1, b2}.\nfluent p(b).\ngoal p(B).\n", "g.sc"))
    (goal,) = theory.goals
    assert isinstance(goal.formula, Quant) and goal.formula.kind == "forall"


def test_check_formula_rejects_free_variables_on_request(phone: Theory) -> None:
    with pytest.raises(CheckErrors) as info:
        check_formula(phone, parse_formula("pressed(B)", "<goal>"), text="pressed(B)",
                      free_vars=False)
    (error,) = info.value.errors
    assert "goal has a free variable B; quantify it" in error.message
    assert error.render().splitlines()[1:] == ["    pressed(B)", "            ^"]


def test_check_formula_free_variables_on_request(phone: Theory) -> None:
    phi = check_formula(phone, parse_formula("pressed(B) -> B = key1"), free_vars=True)
    variables = [v for v in _walk(phi) if isinstance(v, Var)]
    assert {v.domain for v in variables} == {phone.sort_map["button"]}
    phi2 = check_formula(phone, parse_formula("pressed(B)"), where="formula")
    assert isinstance(phi2, Quant) and isinstance(phi2.body, Atom)


def test_check_formula_rejects_situations_and_unknown_symbols(phone: Theory) -> None:
    with pytest.raises(CheckErrors) as info:
        check_formula(phone, parse_formula("locked(s0) & pressd(key1)"))
    messages = [e.message for e in info.value.errors]
    assert any("a situation term cannot appear in goal" in m for m in messages)
    assert any("unknown symbol pressd; did you mean pressed?" in m for m in messages)


def test_check_formula_functional_values(phone: Theory) -> None:
    phi = check_formula(phone, parse_formula("exists X: {key1}. holder(X) = hand & floor = 3"))
    assert isinstance(phi, Quant) and isinstance(phi.body, And)
    with pytest.raises(CheckErrors) as info:
        check_formula(phone, parse_formula("floor = 4"))
    assert "4 is not in level, the sort of the value of floor" in info.value.render()
    with pytest.raises(CheckErrors):
        check_formula(phone, parse_formula("holder(key1) = box"))


def test_check_formula_action_variables_only_in_ssas(phone: Theory) -> None:
    with pytest.raises(CheckErrors) as info:
        check_formula(phone, parse_formula("exists A. A = wait"))
    assert "action variables can only appear in successor state axioms" in info.value.render()


# --------------------------------------------------------------------------- check_action


def test_check_action_ground_terms(phone: Theory) -> None:
    app = check_action(phone, parse_term("push(key1)"))
    assert app == App("push", (App("key1", (), kind=K.CONSTANT),), kind=K.ACTION)
    app = check_action(phone, parse_term("goto(2)"))
    assert app.args == (Int(2),) and app.kind == K.ACTION
    assert check_action(phone, parse_term("wait")).kind == K.ACTION


@pytest.mark.parametrize("text, words", [
    ("jump(key1)", "unknown symbol jump"),
    ("push(key1, key2)", "action push takes 1 argument (button), but is given 2"),
    ("push(hand)", "sort mismatch: hand is not in button"),
    ("goto(7)", "7 is not in level"),
    ("push(B)", "must be ground; B is a variable"),
    ("pressed(key1)", "pressed is a fluent, not an action"),
])
def test_check_action_errors(phone: Theory, text: str, words: str) -> None:
    with pytest.raises(CheckErrors) as info:
        check_action(phone, parse_term(text))
    assert words in info.value.render()


# --------------------------------------------------------------------------- extend


def test_extend_adds_statements_and_rechecks(phone: Theory) -> None:
    more = parse_statements("goal exists X: number. called(X).\nfluent lamp.\n"
                            "initially lamp.\n")
    bigger = extend(phone, more)
    assert len(bigger.goals) == 2 and ("lamp", ()) in bigger.init_true
    assert "lamp" in bigger.symbol_map
    with pytest.raises(CheckErrors) as info:
        extend(phone, parse_statements("fluent locked.\n"))
    assert "locked is already declared at phone.sc:8:1" in info.value.render()
    with pytest.raises(CheckErrors) as info:
        extend(phone, parse_statements("goal lockd.\n", "<repl>"),
               sources=(("<repl>", "goal lockd.\n"),))
    assert info.value.render() == ("<repl>:1:6: error: unknown symbol lockd; did you mean "
                                   "locked?\n    goal lockd.\n         ^")


# --------------------------------------------------------------------------- the checked theory


def test_sorts_enums_ranges_unions_and_multi_sort_constants(phone: Theory) -> None:
    sorts = phone.sort_map
    assert sorts["number"] == ("num_a", "num_b", "num_c")
    assert sorts["level"] == (0, 1, 2, 3)
    assert sorts["thing"] == (0, 1, 2, 3, "call", "key1", "key2", "lock", "num_a", "num_b",
                              "num_c", "unlock")  # integers first, then constants sorted
    assert [name for name, _ in phone.sorts] == ["button", "number", "level", "thing"]
    assert phone.constants == ("call", "hand", "key1", "key2", "lock", "num_a", "num_b",
                               "num_c", "table", "unlock")


def test_union_of_names_sets_and_ranges() -> None:
    theory = load("sort a = {x, y}.\nsort u = a + {z} + 5..6 + {y, 1}.\n")
    assert theory.sort_map["u"] == (1, 5, 6, "x", "y", "z")
    assert theory.sort_map["a"] == ("x", "y")


def test_signatures(phone: Theory) -> None:
    sig = phone.symbol_map["holder"]
    assert sig.kind == K.FUNCTIONAL and sig.arg_sorts == ("thing",)
    assert sig.args == (phone.sort_map["thing"],)
    assert sig.value == ("hand", "table") and sig.value_sort == "{hand, table}"
    assert phone.symbol_map["next"].value == (1, 2, 3)
    assert phone.symbol_map["next"].value_sort == "1..3"
    assert phone.symbol_map["touching"].shared and phone.symbol_map["touching"].kind == K.FLUENT
    assert phone.symbol_map["adjacent"].kind == K.RIGID
    assert phone.symbol_map["adjacent"].arity == 2
    assert [s.name for s in phone.actions] == ["push", "goto", "wait"]  # declaration order
    assert [s.name for s in phone.shared] == ["touching"]
    pos = phone.symbol_map["pressed"].pos
    assert pos is not None and (pos.file, pos.line, pos.column) == ("phone.sc", 6, 1)


def test_variable_sort_is_the_intersection_of_its_positions() -> None:
    theory = load("""sort block = {a, b}.
sort place = block + {table}.
sort red = {a, table}.
fluent on(block, place).
fluent clear(place).
fluent tinted(red).
initially on(a, table) & on(b, table) & clear(a) & clear(b).
goal exists X, Y. on(X, Y) & clear(X) & tinted(Y).
goal exists X: {b, table}. clear(X).
""")
    g1, g2 = theory.goals
    assert isinstance(g1.formula, Quant)
    domains = {v.name: v.domain for v in _walk(g1.formula) if isinstance(v, Var)}
    assert domains == {"X": ("a", "b"), "Y": ("a", "table")}
    decls = {d.name: d.sort for d in g1.formula.vars}
    assert decls["X"] == SetLit((App("a", (), kind=K.CONSTANT), App("b", (), kind=K.CONSTANT)))
    domains2 = {v.name: v.domain for v in _walk(g2.formula) if isinstance(v, Var)}
    assert domains2 == {"X": ("b", "table")}


def test_functional_value_gives_the_sort_and_arithmetic_keeps_integers(phone: Theory) -> None:
    effect = phone.effects[-1]
    assert effect.action.name == "wait"
    (eff,) = effect.effects
    assert isinstance(eff.value, Arith)
    assert isinstance(eff.value.left, Var) and eff.value.left.domain == (1, 2, 3)
    assert eff.fluent.kind == K.FUNCTIONAL and eff.fluent.sit is None
    theory = load("""sort b = {b1, b2}.
fluent holder(b) : {hand, table}.
initially holder(X) = hand.
goal exists X: b, Y. holder(X) = Y & Y != table.
""")
    (goal,) = theory.goals
    domains = {v.name: v.domain for v in _walk(goal.formula) if isinstance(v, Var)}
    assert domains == {"X": ("b1", "b2"), "Y": ("hand", "table")}


def test_effect_value_may_be_another_functional_fluent() -> None:
    theory = load("fluent n : 0..3.\nfluent m : 0..3.\naction a.\na causes n = m & m = n + 1.\n"
                  "initially n = 0 & m = 2.\n")
    first, second = theory.effects[0].effects
    assert first.value == App("m", (), kind=K.FUNCTIONAL)
    assert isinstance(second.value, Arith) and second.value.left == App("n", (),
                                                                        kind=K.FUNCTIONAL)
    # but not an argument of another symbol, nor a relational fluent as a value
    one_error("fluent n : 0..3.\nfluent p(0..3).\naction a.\na causes p(n).\n"
              "initially n = 0.\n", 4, 12, "functional fluent n cannot be argument 1 of p")
    one_error("fluent n : 0..3.\nfluent on.\naction a.\na causes n = on.\n"
              "initially n = 0.\n", 4, 14, "fluent on is true or false")


def test_situations_are_split_off_and_suppressed_means_s(phone: Theory) -> None:
    explicit = load("fluent on.\naction a.\nposs(a, S) <-> on(S).\n"
                    "on(do(A, S)) <-> A = a | on(S).\n")
    suppressed = load("fluent on.\naction a.\nposs(a, S) <-> on.\n"
                      "on(do(A, S)) <-> A = a | on.\n")
    assert explicit.poss == suppressed.poss
    assert explicit.ssas == suppressed.ssas
    (poss,) = explicit.poss
    assert poss.body == Atom(App("on", (), sit=None, kind=K.FLUENT))
    assert poss.sit == Var("S", domain=None, kind="situation")
    (ssa,) = explicit.ssas
    assert ssa.action_var == Var("A", kind="action") and ssa.sit.kind == "situation"
    # the phone's poss axiom: push(B) with B a button, the body without S
    push = next(p for p in phone.poss if p.action.name == "push")
    (b,) = push.action.args
    assert isinstance(b, Var) and b.domain == phone.sort_map["button"]
    assert isinstance(push.body, Or)
    locked = push.body.parts[0]
    assert isinstance(locked, Not) and isinstance(locked.body, Atom)
    assert locked.body.term.args == () and locked.body.term.sit is None
    member = push.body.parts[1]
    assert isinstance(member, Member) and isinstance(member.collection, SetLit)


def test_ssa_variables(phone: Theory) -> None:
    floor = next(s for s in phone.ssas if s.fluent.name == "floor")
    assert floor.fluent.kind == K.FUNCTIONAL and floor.fluent.args == ()
    assert floor.value == Var("Y", domain=(0, 1, 2, 3), kind="object")
    quants = [n for n in _walk(floor.body) if isinstance(n, Quant)]
    (q,) = quants
    assert q.vars[0].sort == SetLit(tuple(Int(i) for i in range(4)))
    actions = {v.name: v for v in _walk(floor.body) if isinstance(v, Var)}
    assert actions["A"].kind == "action" and actions["A"].domain is None
    assert actions["Z"].domain == (0, 1, 2, 3)
    pressed = load("sort b = {b1, b2}.\nfluent p(b).\naction a(b).\n"
                   "p(X, do(A, S)) <-> A = a(X) | p(X, S) & ~exists Z. A = a(Z) & Z != X.\n")
    (ssa,) = pressed.ssas
    assert ssa.fluent.args == (Var("X", domain=("b1", "b2")),)


def test_member_of_a_sort_name_is_expanded() -> None:
    theory = load("sort b = {b1, b2, b3}.\nsort odd = {b1, b3}.\nfluent p(b).\n"
                  "always forall X. p(X) -> X in odd.\n")
    members = [n for n in _walk(theory.constraints[0].formula) if isinstance(n, Member)]
    (m,) = members
    assert [i.name for i in m.collection.items] == ["b1", "b3"]  # type: ignore[union-attr]


def test_initial_situation(phone: Theory) -> None:
    assert phone.init_true == (("locked", ()), ("pressed", ("key1",)))
    values = dict(phone.init_values)
    assert values[("floor", ())] == 2 and values[("next", ())] == 1
    assert values[("holder", (0,))] == "hand" and values[("holder", ("key1",))] == "hand"
    assert len(values) == 2 + len(phone.sort_map["thing"])
    keys = [atom for atom, _ in phone.init_values]
    assert keys == sorted(keys, key=lambda a: (a[0], [(isinstance(v, str), v) for v in a[1]]))
    assert phone.rigid_facts == (("adjacent", ("key1", "key2")), ("adjacent", ("key2", "unlock")))


def test_initially_universal_forall_and_closed_world() -> None:
    theory = load("""sort b = {b1, b2, b3}.
fluent p(b).
fluent q(b).
initially forall X: {b1, b2}. p(X).
initially ~q(b1) & ~p(b3) & true.
q(b3, s0).
""")
    assert theory.init_true == (("p", ("b1",)), ("p", ("b2",)), ("q", ("b3",)))


def test_initial_values_with_integers() -> None:
    theory = load("fluent n(0..2) : 0..5.\ninitially n(X) = 1.\nn(2, s0) = 1.\n")
    assert theory.init_values == ((("n", (0,)), 1), (("n", (1,)), 1), (("n", (2,)), 1))


def test_no_poss_axiom_and_effects_on_shared_fluents(phone: Theory) -> None:
    assert {p.action.name for p in phone.poss} == {"push", "wait"}  # goto: always possible
    first = phone.effects[0]
    assert [e.fluent.name for e in first.effects] == ["pressed", "touching"]


def test_constraint_true_in_s0_is_kept(phone: Theory) -> None:
    (constraint,) = phone.constraints
    assert isinstance(constraint.formula, Not)


def test_effect_condition_only_variable_ranges_over_its_sort(phone: Theory) -> None:
    called = next(e for e in phone.effects if e.effects[0].fluent.name == "called")
    (n,) = called.effects[0].fluent.args
    assert isinstance(n, Var) and n.domain == ("num_a", "num_b", "num_c")
    assert called.action.args == (App("call", (), kind=K.CONSTANT),)


def test_checking_twice_gives_equal_theories() -> None:
    first, second = load(PHONE, "phone.sc"), load(PHONE, "phone.sc")
    assert first == second
    assert repr(first) == repr(second)


def test_checked_ast_has_no_unknown_kinds_or_untyped_variables(phone: Theory) -> None:
    nodes = list(_walk((phone.poss, phone.ssas, phone.effects, phone.constraints,
                        phone.goals)))
    for node in nodes:
        if isinstance(node, App):
            assert node.kind != K.UNKNOWN, node
            assert node.sit is None
            assert not any(isinstance(a, S0 | Do) for a in node.args)
        if isinstance(node, Var):
            assert node.kind in ("object", "action", "situation")
            assert node.kind != "object" or node.domain is not None, node
        if isinstance(node, VarDecl):
            assert node.sort is None or isinstance(node.sort, SetLit)


def test_the_contracts_examples_check() -> None:
    theory = load("""
sort button = {key1, key2, unlock, lock, num_a, num_b, num_c, call}.
sort number = {num_a, num_b, num_c}.
sort level  = 0..3.
sort room = {r1, r2, r3}.
sort thing  = button + level.
sort door = {d1}.
fluent pressed(button).
fluent locked.
fluent floor : level.
fluent holder(thing) : {hand, table}.
fluent next : 1..3.
fluent shower_on.
fluent door_open(door).
rigid  adjacent(room, room).
adjacent(r1, r2).  adjacent(r2, r3).
action push(button).
action wait.
action goto(level).
shared touching(button).
poss(push(B), S) <-> ~locked(S) | B in {key1, key2, unlock}.
poss(wait, S) <-> true.
locked(do(A, S)) <-> A = push(lock) | locked(S) & A != push(unlock).
floor(do(A, S)) = Y <-> A = goto(Y) | floor(S) = Y & ~exists Z. A = goto(Z).
push(B) causes pressed(B).
push(call) causes ~pressed(B).
initially locked & ~pressed(B).
initially floor = 0.
initially holder(X) = table & next = 1.
always ~(shower_on & door_open(d1)).
goal pressed(key1) & exists X: room, Y: room. adjacent(X, Y).
""")
    assert theory.init_values[0] == (("floor", ()), 0)


# --------------------------------------------------------------------------- hand-built ASTs


def test_check_works_on_a_hand_built_ast() -> None:
    """The checker reads the parser's conventions: situation arguments inside `App.args`."""
    f = "hand.sc"

    def p(col: int) -> Pos:
        return Pos(f, 1, col)

    b1, b2 = App("b1", (), p(1)), App("b2", (), p(2))
    tf = TheoryFile(f, (
        SortDecl("button", SetLit((b1, b2), p(3)), p(4)),
        FluentDecl("pressed", (SortName("button", p(5)),), pos=p(6)),
        ActionDecl("push", (SortName("button", p(7)),), p(8)),
        PossAxiom(App("push", (Var("B", p(9)),), p(10)), Var("S", p(11)),
                  Not(Atom(App("pressed", (Var("B", p(12)), Var("S", p(13))), p(14)), p(14)),
                      p(15)), p(16)),
        EffectAxiom(App("push", (Var("B", p(17)),), p(18)),
                    (Effect(App("pressed", (Var("B", p(19)),), p(20)), pos=p(20)),), None, p(21)),
        Initially(Not(Atom(App("pressed", (Var("X", p(22)),), p(23)), p(23)), p(24)), p(25)),
        Goal(And((Atom(App("pressed", (App("b1", (), p(26)),), p(27)), p(27)),
                  Compare("=", App("b2", (), p(28)), App("b2", (), p(29)), p(30))), p(31)),
             p(32)),
    ))
    theory = check(tf)
    (poss,) = theory.poss
    assert isinstance(poss.body, Not) and isinstance(poss.body.body, Atom)
    atom = poss.body.body.term
    assert atom.args == (Var("B", domain=("b1", "b2")),) and atom.sit is None
    assert atom.kind == K.FLUENT
    assert theory.init_true == ()
    bad = TheoryFile(f, tf.statements + (Goal(Atom(App("pressed", (S0(p(40)),), p(41)), p(41)),
                                              p(42)),))
    with pytest.raises(CheckErrors) as info:
        check(bad)
    (error,) = info.value.errors
    assert error.pos == p(41) and "takes 1 argument (button), but is given 0" in error.message


# --------------------------------------------------------------------------- helpers


def _walk(node: object):  # type: ignore[no-untyped-def]
    """Every AST node under `node` (tuples and dataclasses)."""
    from dataclasses import fields, is_dataclass

    if isinstance(node, tuple):
        for item in node:
            yield from _walk(item)
        return
    if isinstance(node, Pos) or not is_dataclass(node):
        return
    yield node
    for f in fields(node):
        yield from _walk(getattr(node, f.name))
