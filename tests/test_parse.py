"""Tests of the parser (sitcalc/language/parse.py, sitcalc/language/grammar.lark): text -> AST,
positions, includes, syntax errors, queries, the example theories."""

from __future__ import annotations

import gc
import re
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sitcalc.errors import CpmpError, IncludeError, ParseError, QueryError, SourceError
from sitcalc.language.ast import (
    S0,
    ActionDecl,
    Always,
    And,
    App,
    Arith,
    Atom,
    BoolConst,
    Compare,
    Do,
    Effect,
    EffectAxiom,
    Fact,
    FluentDecl,
    Goal,
    HoldsQuery,
    Iff,
    Implies,
    Include,
    Initially,
    Int,
    LegalQuery,
    Member,
    Not,
    Or,
    PlanQuery,
    Pos,
    PossAxiom,
    Quant,
    RangeLit,
    RigidDecl,
    SetLit,
    SortDecl,
    SortName,
    SSAxiom,
    SymbolKind,
    UnionSort,
    Var,
    VarDecl,
)
from sitcalc.language.parse import (
    parse_file,
    parse_formula,
    parse_query,
    parse_statements,
    parse_term,
    parse_text,
)

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


# --------------------------------------------------------------------------- helpers
# Positions do not take part in node equality, so expected trees are written without them.


def a(name: str, *args: object) -> App:
    return App(name, tuple(args))  # type: ignore[arg-type]


def at(name: str, *args: object) -> Atom:
    return Atom(a(name, *args))


def v(name: str) -> Var:
    return Var(name)


def one(text: str) -> object:
    statements = parse_text(text).statements
    assert len(statements) == 1, statements
    return statements[0]


def f(text: str) -> object:
    return parse_formula(text)


def p(line: int, column: int, file: str = "<string>") -> Pos:
    return Pos(file, line, column)


def error_of(text: str, file: str = "<string>") -> ParseError:
    with pytest.raises(ParseError) as info:
        parse_text(text, file)
    return info.value


def located(error: SourceError) -> str:
    """`line:column` of an error."""
    assert error.pos is not None
    return f"{error.pos.line}:{error.pos.column}"


# --------------------------------------------------------------------------- declarations


def test_sort_declarations() -> None:
    assert one("sort button = {key1, key2}.") == SortDecl(
        "button", SetLit((a("key1"), a("key2")))
    )
    assert one("sort level = 0..3.") == SortDecl("level", RangeLit(0, 3))
    assert one("sort temp = -3..-1.") == SortDecl("temp", RangeLit(-3, -1))
    assert one("sort thing = button + level.") == SortDecl(
        "thing", UnionSort((SortName("button"), SortName("level")))
    )
    assert one("sort place = block + {table} + 1..2.") == SortDecl(
        "place", UnionSort((SortName("block"), SetLit((a("table"),)), RangeLit(1, 2)))
    )
    assert one("sort mixed = {a, 3, -2}.") == SortDecl(
        "mixed", SetLit((a("a"), Int(3), Int(-2)))
    )
    assert one("sort alias = button.") == SortDecl("alias", SortName("button"))
    assert one("sort none = {}.") == SortDecl("none", SetLit(()))


def test_sort_positions() -> None:
    decl = one("sort place = block + {table}.")
    assert isinstance(decl, SortDecl) and isinstance(decl.expr, UnionSort)
    assert decl.pos == p(1, 1)
    assert decl.expr.pos == p(1, 14)
    assert decl.expr.parts[0].pos == p(1, 14)
    assert decl.expr.parts[1].pos == p(1, 22)  # the '{'
    assert decl.expr.parts[1].items[0].pos == p(1, 23)  # type: ignore[union-attr]


def test_fluent_declarations() -> None:
    assert one("fluent pressed(button).") == FluentDecl("pressed", (SortName("button"),))
    assert one("fluent locked.") == FluentDecl("locked", ())
    assert one("fluent floor : level.") == FluentDecl("floor", (), SortName("level"))
    assert one("fluent holder(thing) : {hand, table}.") == FluentDecl(
        "holder", (SortName("thing"),), SetLit((a("hand"), a("table")))
    )
    assert one("fluent next : 1..3.") == FluentDecl("next", (), RangeLit(1, 3))
    assert one("fluent on(block, block + {table}).") == FluentDecl(
        "on", (SortName("block"), UnionSort((SortName("block"), SetLit((a("table"),)))))
    )


def test_shared_rigid_action_declarations() -> None:
    shared = one("shared touching(button).")
    assert shared == FluentDecl("touching", (SortName("button"),), None, shared=True)
    assert isinstance(shared, FluentDecl) and shared.shared
    assert one("shared where : {here, there}.") == FluentDecl(
        "where", (), SetLit((a("here"), a("there"))), shared=True
    )
    assert one("rigid adjacent(room, room).") == RigidDecl(
        "adjacent", (SortName("room"), SortName("room"))
    )
    assert one("rigid special.") == RigidDecl("special", ())
    assert one("action push(button).") == ActionDecl("push", (SortName("button"),))
    assert one("action wait.") == ActionDecl("wait", ())
    assert one("action move(block, {table} + block).") == ActionDecl(
        "move", (SortName("block"), UnionSort((SetLit((a("table"),)), SortName("block"))))
    )


def test_declaration_positions() -> None:
    statements = parse_text(
        "sort s = {x}.\n  fluent f(s).\nshared g.\n\trigid r.\naction w(s)."
    ).statements
    assert [s.pos for s in statements] == [p(1, 1), p(2, 3), p(3, 1), p(4, 2), p(5, 1)]
    fluent = statements[1]
    assert isinstance(fluent, FluentDecl)
    assert fluent.args[0].pos == p(2, 12)


def test_include_statement_node(tmp_path: Path) -> None:
    (tmp_path / "common.sc").write_text("sort s = {x}.\n")
    theory = parse_text('include "common.sc".', "<string>", base_dir=str(tmp_path))
    assert theory.statements[0] == Include("common.sc")
    assert theory.statements[0].pos == p(1, 1)
    assert theory.statements[1] == SortDecl("s", SetLit((a("x"),)))


# --------------------------------------------------------------------------- atoms and terms


def test_atoms_with_and_without_situations() -> None:
    assert f("pressed(B)") == at("pressed", v("B"))
    assert f("pressed(B, S)") == at("pressed", v("B"), v("S"))
    assert f("pressed(key1, s0)") == at("pressed", a("key1"), S0())
    assert f("pressed(B, do(A, S))") == at("pressed", v("B"), Do((v("A"),), v("S")))
    assert f("locked") == at("locked")
    assert f("locked(s0)") == at("locked", S0())


def test_app_kind_is_unknown_and_situation_stays_in_args() -> None:
    atom = f("pressed(B, s0)")
    assert isinstance(atom, Atom)
    assert atom.term.kind is SymbolKind.UNKNOWN
    assert atom.term.sit is None
    assert atom.term.args == (v("B"), S0())


def test_do_terms() -> None:
    assert parse_term("do(push(k), s0)") == Do((a("push", a("k")),), S0())
    assert parse_term("do([push(k1), push(k2)], s0)") == Do(
        (a("push", a("k1")), a("push", a("k2"))), S0()
    )
    assert parse_term("do(b, do(a, S))") == Do((a("b"),), Do((a("a"),), v("S")))
    assert parse_term("do([], s0)") == S0()
    assert parse_term("do([a], S)") == Do((a("a"),), v("S"))
    do = parse_term("do([a, b], s0)")
    assert isinstance(do, Do) and do.pos == Pos("<term>", 1, 1)
    assert do.actions[1].pos == Pos("<term>", 1, 8)


def test_comparisons() -> None:
    for op in ("=", "!=", "<", "<=", ">", ">="):
        assert f(f"X {op} 2") == Compare(op, v("X"), Int(2)), op
    assert f("floor = 2") == Compare("=", a("floor"), Int(2))
    assert f("floor(S) = 2") == Compare("=", a("floor", v("S")), Int(2))
    assert f("holder(X) = hand") == Compare("=", a("holder", v("X")), a("hand"))
    assert f("A = push(B)") == Compare("=", v("A"), a("push", v("B")))
    assert f("X!=Y") == Compare("!=", v("X"), v("Y"))


def test_arithmetic_and_negative_integers() -> None:
    assert f("count = C + 1") == Compare("=", a("count"), Arith("+", v("C"), Int(1)))
    # '-' right after a term is subtraction; elsewhere '-1' is an integer
    assert f("X-1 = Y") == Compare("=", Arith("-", v("X"), Int(1)), v("Y"))
    assert f("X - -1 = Y") == Compare("=", Arith("-", v("X"), Int(-1)), v("Y"))
    assert f("X = -1") == Compare("=", v("X"), Int(-1))
    # left associative
    assert f("A - B + C > 0") == Compare(
        ">", Arith("+", Arith("-", v("A"), v("B")), v("C")), Int(0)
    )
    assert f("X = (Y - 1) + 2") == Compare(
        "=", v("X"), Arith("+", Arith("-", v("Y"), Int(1)), Int(2))
    )
    assert f("floor(S) + 1 <= 3") == Compare(
        "<=", Arith("+", a("floor", v("S")), Int(1)), Int(3)
    )


def test_membership() -> None:
    assert f("X in {a, b}") == Member(v("X"), SetLit((a("a"), a("b"))))
    assert f("X in button") == Member(v("X"), SortName("button"))
    # a range after 'in' is the set of its integers
    assert f("X in 1..3") == Member(v("X"), SetLit((Int(1), Int(2), Int(3))))
    assert f("~B in {key1}") == Not(Member(v("B"), SetLit((a("key1"),))))


def test_true_false() -> None:
    assert f("true") == BoolConst(True)
    assert f("false") == BoolConst(False)
    assert f("true & ~false") == And((BoolConst(True), Not(BoolConst(False))))


# --------------------------------------------------------------------------- connectives


def test_precedence_loosest_first() -> None:
    # <->  ->  |  &  ~
    assert f("p <-> q -> r | s & ~t") == Iff(
        at("p"), Implies(at("q"), Or((at("r"), And((at("s"), Not(at("t")))))))
    )
    assert f("~p & q | r") == Or((And((Not(at("p")), at("q"))), at("r")))
    assert f("p | q & r") == Or((at("p"), And((at("q"), at("r")))))
    assert f("p & q -> r") == Implies(And((at("p"), at("q"))), at("r"))
    assert f("(p | q) & r") == And((Or((at("p"), at("q"))), at("r")))
    assert f("~(p & q)") == Not(And((at("p"), at("q"))))
    assert f("~~p") == Not(Not(at("p")))
    assert f("~X = Y") == Not(Compare("=", v("X"), v("Y")))


def test_implication_and_equivalence_associate_right() -> None:
    assert f("p -> q -> r") == Implies(at("p"), Implies(at("q"), at("r")))
    assert f("(p -> q) -> r") == Implies(Implies(at("p"), at("q")), at("r"))
    assert f("p <-> q <-> r") == Iff(at("p"), Iff(at("q"), at("r")))


def test_chains_are_flattened() -> None:
    assert f("p & q & r & s") == And((at("p"), at("q"), at("r"), at("s")))
    assert f("p | q | r") == Or((at("p"), at("q"), at("r")))
    assert f("(p & q) & (r & s)") == And((at("p"), at("q"), at("r"), at("s")))
    assert f("p | (q | r)") == Or((at("p"), at("q"), at("r")))
    # different connectives are not merged
    assert f("(p | q) | (r & s)") == Or((at("p"), at("q"), And((at("r"), at("s")))))


def test_connective_positions() -> None:
    formula = parse_formula("(p | q) & ~r", "<g>")
    assert isinstance(formula, And)
    assert formula.pos == Pos("<g>", 1, 1)  # the '(' is its first token
    assert formula.parts[0].pos == Pos("<g>", 1, 2)
    assert formula.parts[1].pos == Pos("<g>", 1, 11)  # the '~'
    assert formula.parts[1].body.pos == Pos("<g>", 1, 12)  # type: ignore[union-attr]
    implies = parse_formula("p ->\n  q", "<g>")
    assert isinstance(implies, Implies)
    assert implies.right.pos == Pos("<g>", 2, 3)


def test_quantifiers() -> None:
    assert f("forall X: button. pressed(X)") == Quant(
        "forall", (VarDecl("X", SortName("button")),), at("pressed", v("X"))
    )
    assert f("exists X, Y: room. adjacent(X, Y)") == Quant(
        "exists",
        (VarDecl("X", SortName("room")), VarDecl("Y", SortName("room"))),
        at("adjacent", v("X"), v("Y")),
    )
    assert f("exists X: block, Z: place. on(X, Z)") == Quant(
        "exists",
        (VarDecl("X", SortName("block")), VarDecl("Z", SortName("place"))),
        at("on", v("X"), v("Z")),
    )
    assert f("exists Z. A = goto(Z)") == Quant(
        "exists", (VarDecl("Z", None),), Compare("=", v("A"), a("goto", v("Z")))
    )
    assert f("forall X: {a, b} + 1..2. p(X)") == Quant(
        "forall",
        (VarDecl("X", UnionSort((SetLit((a("a"), a("b"))), RangeLit(1, 2)))),),
        at("p", v("X")),
    )
    # a variable without a sort takes the sort of the next one that has one
    mixed = f("exists X, Y: room, Z. p(X, Y, Z)")
    assert isinstance(mixed, Quant)
    assert [(d.name, d.sort) for d in mixed.vars] == [
        ("X", SortName("room")),
        ("Y", SortName("room")),
        ("Z", None),
    ]


def test_quantifier_scope_reaches_as_far_right_as_possible() -> None:
    assert f("forall X: b. p(X) & q -> r") == Quant(
        "forall",
        (VarDecl("X", SortName("b")),),
        Implies(And((at("p", v("X")), at("q"))), at("r")),
    )
    assert f("p & exists X. q(X) | r") == And(
        (at("p"), Quant("exists", (VarDecl("X"),), Or((at("q", v("X")), at("r"))))),
    )
    assert f("~exists Z: block. on(Z, X) & q") == Not(
        Quant(
            "exists",
            (VarDecl("Z", SortName("block")),),
            And((at("on", v("Z"), v("X")), at("q"))),
        )
    )
    assert f("(exists X. q(X)) | r") == Or(
        (Quant("exists", (VarDecl("X"),), at("q", v("X"))), at("r"))
    )
    assert f("forall X. exists Y. r(X, Y)") == Quant(
        "forall", (VarDecl("X"),), Quant("exists", (VarDecl("Y"),), at("r", v("X"), v("Y")))
    )


def test_quantifier_positions() -> None:
    quant = parse_formula("p & forall X, Y: room. q", "<g>")
    assert isinstance(quant, And)
    inner = quant.parts[1]
    assert isinstance(inner, Quant)
    assert inner.pos == Pos("<g>", 1, 5)
    assert [d.pos for d in inner.vars] == [Pos("<g>", 1, 12), Pos("<g>", 1, 15)]
    assert inner.vars[0].sort is not None
    assert inner.vars[0].sort.pos == Pos("<g>", 1, 18)


# --------------------------------------------------------------------------- axioms


def test_precondition_axioms() -> None:
    axiom = one("poss(push(B), S) <-> ~locked(S) | B in {key1, key2, unlock}.")
    assert axiom == PossAxiom(
        a("push", v("B")),
        v("S"),
        Or(
            (
                Not(at("locked", v("S"))),
                Member(v("B"), SetLit((a("key1"), a("key2"), a("unlock")))),
            )
        ),
    )
    assert isinstance(axiom, PossAxiom)
    assert axiom.pos == p(1, 1)
    assert axiom.action.pos == p(1, 6)
    assert axiom.sit.pos == p(1, 15)
    assert axiom.body.pos == p(1, 22)
    assert one("poss(wait, S) <-> true.") == PossAxiom(a("wait"), v("S"), BoolConst(True))


def test_successor_state_axioms() -> None:
    axiom = one("locked(do(A, S)) <-> A = push(lock) | locked(S) & A != push(unlock).")
    assert axiom == SSAxiom(
        a("locked"),
        v("A"),
        v("S"),
        None,
        Or(
            (
                Compare("=", v("A"), a("push", a("lock"))),
                And((at("locked", v("S")), Compare("!=", v("A"), a("push", a("unlock"))))),
            )
        ),
    )
    assert isinstance(axiom, SSAxiom)
    assert axiom.pos == p(1, 1)
    assert axiom.fluent.pos == p(1, 1)
    assert axiom.action_var.pos == p(1, 11)
    assert axiom.sit.pos == p(1, 14)

    functional = one("floor(do(A, S)) = Y <-> A = goto(Y) | floor(S) = Y & ~exists Z. A = goto(Z).")
    assert functional == SSAxiom(
        a("floor"),
        v("A"),
        v("S"),
        v("Y"),
        Or(
            (
                Compare("=", v("A"), a("goto", v("Y"))),
                And(
                    (
                        Compare("=", a("floor", v("S")), v("Y")),
                        Not(
                            Quant(
                                "exists",
                                (VarDecl("Z"),),
                                Compare("=", v("A"), a("goto", v("Z"))),
                            )
                        ),
                    )
                ),
            )
        ),
    )
    # arguments before the situation are kept, the situation is split off
    with_args = one("pressed(B, do(A, S)) <-> A = push(B) | pressed(B, S).")
    assert isinstance(with_args, SSAxiom)
    assert with_args.fluent == a("pressed", v("B"))
    assert with_args.value is None


def test_effect_axioms() -> None:
    assert one("push(B) causes pressed(B).") == EffectAxiom(
        a("push", v("B")), (Effect(a("pressed", v("B"))),)
    )
    assert one("push(unlock) causes ~locked if pressed(key1) & pressed(key2).") == EffectAxiom(
        a("push", a("unlock")),
        (Effect(a("locked"), positive=False),),
        And((at("pressed", a("key1")), at("pressed", a("key2")))),
    )
    assert one("goto(Y) causes floor = Y.") == EffectAxiom(
        a("goto", v("Y")), (Effect(a("floor"), True, v("Y")),)
    )
    assert one("wait causes count = C + 1 & ~busy & seen(C) if count = C.") == EffectAxiom(
        a("wait"),
        (
            Effect(a("count"), True, Arith("+", v("C"), Int(1))),
            Effect(a("busy"), False),
            Effect(a("seen", v("C"))),
        ),
        Compare("=", a("count"), v("C")),
    )
    axiom = one("push(call) causes ~pressed(B) & (done & seen(x)).")
    assert isinstance(axiom, EffectAxiom)
    assert [e.fluent.name for e in axiom.effects] == ["pressed", "done", "seen"]
    assert axiom.condition is None


def test_effect_positions() -> None:
    axiom = one("push(B) causes pressed(B) & ~locked if q.")
    assert isinstance(axiom, EffectAxiom)
    assert axiom.pos == p(1, 1)
    assert axiom.effects[0].pos == p(1, 16)
    assert axiom.effects[1].pos == p(1, 29)  # the '~'
    assert axiom.effects[1].fluent.pos == p(1, 30)
    assert axiom.condition is not None and axiom.condition.pos == p(1, 40)


def test_initially_always_goal() -> None:
    assert one("initially locked & ~pressed(B).") == Initially(
        And((at("locked"), Not(at("pressed", v("B")))))
    )
    assert one("initially floor = 0.") == Initially(Compare("=", a("floor"), Int(0)))
    assert one("always ~(shower_on & door_open(d1)).") == Always(
        Not(And((at("shower_on"), at("door_open", a("d1")))))
    )
    assert one("goal called(num_a) & called(num_b).") == Goal(
        And((at("called", a("num_a")), at("called", a("num_b"))))
    )
    goal = one("  goal\n  forall N: number. called(N).")
    assert isinstance(goal, Goal)
    assert goal.pos == p(1, 3)
    assert goal.formula.pos == p(2, 3)


def test_facts() -> None:
    assert one("adjacent(r1, r2).") == Fact(at("adjacent", a("r1"), a("r2")))
    assert one("pressed(key1, s0).") == Fact(at("pressed", a("key1"), S0()))
    assert one("~locked(s0).") == Fact(Not(at("locked", S0())))
    assert one("floor(s0) = 2.") == Fact(Compare("=", a("floor", S0()), Int(2)))
    assert one("special.") == Fact(at("special"))
    fact = one("   adjacent(r1, r2).")
    assert fact.pos == p(1, 4)  # type: ignore[attr-defined]
    several = parse_text("adjacent(r1, r2).  adjacent(r2, r3).").statements
    assert [s.pos for s in several] == [p(1, 1), p(1, 20)]


def test_a_whole_theory_in_order() -> None:
    text = """
sort button = {key1, key2}.
fluent pressed(button).
action push(button).
poss(push(B), S) <-> true.
push(B) causes pressed(B).
initially ~pressed(B).
always true.
goal pressed(key1).
"""
    kinds = [type(s) for s in parse_text(text).statements]
    assert kinds == [
        SortDecl, FluentDecl, ActionDecl, PossAxiom, EffectAxiom, Initially, Always, Goal
    ]


# --------------------------------------------------------------------------- lexical rules


def test_comments() -> None:
    text = """% a line comment
sort s = {a, /* inline */ b}.   % trailing
/* a block comment
   over lines with . and % and "quotes" */
fluent f(s). /**/ action w.
% last line without newline"""
    statements = parse_text(text).statements
    assert statements == (
        SortDecl("s", SetLit((a("a"), a("b")))),
        FluentDecl("f", (SortName("s"),)),
        ActionDecl("w", ()),
    )
    assert statements[1].pos == p(5, 1)
    assert statements[2].pos == p(5, 19)
    assert parse_text("").statements == ()
    assert parse_text("% only a comment").statements == ()


def test_names_and_variables() -> None:
    assert f("p(numA, x_1, X, _y, Foo_2, _)") == at(
        "p", a("numA"), a("x_1"), v("X"), v("_y"), v("Foo_2"), v("_")
    )


def test_keywords_are_tokens_only_as_whole_words() -> None:
    # names that start with a keyword are ordinary names
    assert f("doing(s0x, sorted, include_me, iff)") == at(
        "doing", a("s0x"), a("sorted"), a("include_me"), a("iff")
    )
    assert one("fluent shared_flag.") == FluentDecl("shared_flag", ())


def test_windows_line_endings_and_tabs() -> None:
    statements = parse_text("sort s = {a}.\r\n\tfluent f(s).\r\n").statements
    assert statements[1].pos == p(2, 2)


# --------------------------------------------------------------------------- includes


def test_include_relative_to_including_file(tmp_path: Path) -> None:
    (tmp_path / "lib").mkdir()
    (tmp_path / "main.sc").write_text(
        'sort s = {a}.\ninclude "lib/decls.sc".\ngoal p.\n'
    )
    (tmp_path / "lib" / "decls.sc").write_text('fluent p.\ninclude "more.sc".\n')
    (tmp_path / "lib" / "more.sc").write_text("action w.\n")
    theory = parse_file(tmp_path / "main.sc")
    assert [type(s).__name__ for s in theory.statements] == [
        "SortDecl", "Include", "FluentDecl", "Include", "ActionDecl", "Goal"
    ]
    main = str(tmp_path / "main.sc")
    decls = str(tmp_path / "lib" / "decls.sc")
    more = str(tmp_path / "lib" / "more.sc")
    assert theory.path == main
    assert theory.statements[2].pos == Pos(decls, 1, 1)
    assert theory.statements[4].pos == Pos(more, 1, 1)
    assert theory.statements[5].pos == Pos(main, 3, 1)
    assert [path for path, _text in theory.sources] == [main, decls, more]
    assert theory.sources[2][1] == "action w.\n"


def test_include_once(tmp_path: Path) -> None:
    # a diamond: both branches include common.sc; it is spliced in the first time only
    (tmp_path / "main.sc").write_text('include "left.sc".\ninclude "right.sc".\n')
    (tmp_path / "left.sc").write_text('include "common.sc".\nfluent l.\n')
    (tmp_path / "right.sc").write_text('include "common.sc".\nfluent r.\n')
    (tmp_path / "common.sc").write_text("sort s = {a}.\n")
    names = [
        getattr(s, "name", getattr(s, "path", None))
        for s in parse_file(tmp_path / "main.sc").statements
    ]
    assert names == ["left.sc", "common.sc", "s", "l", "right.sc", "common.sc", "r"]


def test_include_cycle_is_reported_at_the_include(tmp_path: Path) -> None:
    (tmp_path / "a.sc").write_text('fluent p.\ninclude "b.sc".\n')
    (tmp_path / "b.sc").write_text('action w.\n  include "a.sc".\n')
    with pytest.raises(IncludeError) as info:
        parse_file(tmp_path / "a.sc")
    error = info.value
    assert error.pos == Pos(str(tmp_path / "b.sc"), 2, 3)
    assert error.message == (
        f"include cycle: {tmp_path / 'a.sc'} -> {tmp_path / 'b.sc'} -> {tmp_path / 'a.sc'}"
    )
    assert error.render().splitlines()[1:] == ['      include "a.sc".', "      ^"]


def test_self_include_is_a_cycle(tmp_path: Path) -> None:
    (tmp_path / "a.sc").write_text('include "./a.sc".\n')
    with pytest.raises(IncludeError, match="include cycle"):
        parse_file(tmp_path / "a.sc")


def test_missing_include(tmp_path: Path) -> None:
    (tmp_path / "main.sc").write_text('sort s = {a}.\n\ninclude "nothere.sc".\n')
    with pytest.raises(IncludeError) as info:
        parse_file(tmp_path / "main.sc")
    error = info.value
    assert error.pos == Pos(str(tmp_path / "main.sc"), 3, 1)
    assert "nothere.sc" in error.message and "not found" in error.message
    assert error.render().startswith(f"{tmp_path / 'main.sc'}:3:1: error: included file")


def test_syntax_error_in_included_file_names_that_file(tmp_path: Path) -> None:
    (tmp_path / "main.sc").write_text('include "sub/bad.sc".\n')
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "bad.sc").write_text("fluent p\n")
    with pytest.raises(ParseError) as info:
        parse_file(tmp_path / "main.sc")
    assert info.value.pos == Pos(str(tmp_path / "sub" / "bad.sc"), 1, 9)


def test_missing_theory_file(tmp_path: Path) -> None:
    with pytest.raises(CpmpError, match="cannot read theory file"):
        parse_file(tmp_path / "absent.sc")


def test_parse_text_base_dir(tmp_path: Path) -> None:
    (tmp_path / "c.sc").write_text("action w.\n")
    theory = parse_text('include "c.sc".', "<string>", base_dir=str(tmp_path))
    assert theory.statements[1] == ActionDecl("w", ())
    assert theory.sources[0] == ("<string>", 'include "c.sc".')
    # without base_dir a named file's includes resolve next to it
    named = tmp_path / "named.sc"
    theory = parse_text('include "c.sc".', str(named))
    assert theory.statements[1].pos == Pos(str(tmp_path / "c.sc"), 1, 1)


def test_parse_statements_for_the_repl(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert parse_statements("initially locked. push(B) causes pressed(B).") == (
        Initially(at("locked")),
        EffectAxiom(a("push", v("B")), (Effect(a("pressed", v("B"))),)),
    )
    statement = parse_statements("  goal p.")[0]
    assert statement.pos == Pos("<input>", 1, 3)
    (tmp_path / "x.sc").write_text("action w.\n")
    monkeypatch.chdir(tmp_path)
    assert parse_statements('include "x.sc".')[1] == ActionDecl("w", ())


# --------------------------------------------------------------------------- queries, goals, terms


@pytest.mark.parametrize(
    "text",
    [
        "?- holds(pressed(key1), do([push(key1)], s0)).",
        "holds(pressed(key1), do([push(key1)], s0))",
        "?- holds(pressed(key1), do([push(key1)], s0))",
        "holds(pressed(key1), do([push(key1)], s0)).",
        "  ?-holds(pressed(key1),do(push(key1),s0)) . ",
    ],
)
def test_holds_query_forms(text: str) -> None:
    assert parse_query(text) == HoldsQuery(at("pressed", a("key1")), (a("push", a("key1")),))


def test_holds_query_variants() -> None:
    assert parse_query("holds(locked, s0)") == HoldsQuery(at("locked"), ())
    query = parse_query("?- holds(pressed(key1) & ~locked, do([push(key1), push(unlock)], s0)).")
    assert query == HoldsQuery(
        And((at("pressed", a("key1")), Not(at("locked")))),
        (a("push", a("key1")), a("push", a("unlock"))),
    )
    nested = parse_query("holds(p, do(push(b), do(push(a), s0)))")
    assert isinstance(nested, HoldsQuery)
    assert nested.actions == (a("push", a("a")), a("push", a("b")))  # execution order
    assert nested.pos == Pos("<query>", 1, 1)
    quantified = parse_query("holds(exists B: button. pressed(B), s0)")
    assert isinstance(quantified, HoldsQuery)
    assert isinstance(quantified.formula, Quant)


@pytest.mark.parametrize(
    "text",
    [
        "?- legal(do([push(key1), push(unlock)], s0)).",
        "legal(do([push(key1), push(unlock)], s0))",
        "legal(do(push(unlock), do(push(key1), s0))).",
    ],
)
def test_legal_query_forms(text: str) -> None:
    assert parse_query(text) == LegalQuery((a("push", a("key1")), a("push", a("unlock"))))


def test_plan_queries() -> None:
    assert parse_query("?- called(num_a) & called(num_b).") == PlanQuery(
        And((at("called", a("num_a")), at("called", a("num_b"))))
    )
    assert parse_query("called(num_a)") == PlanQuery(at("called", a("num_a")))
    assert parse_query("legal(x)") == PlanQuery(at("legal", a("x")))
    assert parse_query("legal(s0)") == LegalQuery(())
    query = parse_query("  ?- p.")
    assert query.pos == Pos("<query>", 1, 3)


def test_query_errors() -> None:
    with pytest.raises(QueryError) as info:
        parse_query("holds(p, do(A, s0))")
    assert info.value.pos == Pos("<query>", 1, 13)
    with pytest.raises(QueryError) as info:
        parse_query("?- legal(do([a], S)).")
    assert info.value.pos == Pos("<query>", 1, 18)
    with pytest.raises(ParseError) as info:
        parse_query("?- holds(p & , s0).")
    assert info.value.pos == Pos("<query>", 1, 14)
    with pytest.raises(ParseError) as info:
        parse_query("?- f(p & q).")
    assert info.value.pos == Pos("<query>", 1, 6)
    assert "must be a term" in info.value.message


def test_parse_formula_and_term() -> None:
    assert parse_formula("called(num_a) & called(num_b).") == And(
        (at("called", a("num_a")), at("called", a("num_b")))
    )
    assert parse_formula("p") == at("p")
    assert parse_formula("p", "<goal>").pos == Pos("<goal>", 1, 1)
    assert parse_term("push(key1)") == a("push", a("key1"))
    assert parse_term("move(d, table).") == a("move", a("d"), a("table"))
    assert parse_term("wait") == a("wait")
    with pytest.raises(ParseError, match="expected a term"):
        parse_term("p & q")
    with pytest.raises(ParseError, match="expected a formula"):
        parse_formula("X")
    with pytest.raises(ParseError, match="unexpected end of input"):
        parse_formula("p &")


# --------------------------------------------------------------------------- syntax errors


def test_error_rendering_format() -> None:
    error = error_of("sort a = {x}.\nfluent f(a\naction w.", "t.sc")
    assert error.render() == (
        "t.sc:3:1: error: unexpected 'action', expected ')', '+' or ','\n"
        "    action w.\n"
        "    ^"
    )


@pytest.mark.parametrize(
    ("text", "where", "message"),
    [
        # a missing '.' is reported just after the statement's last token
        ("sort a = {x}\nsort b = {y}.", "1:13", "expected '.' at end of statement"),
        ("sort a = {x}", "1:13", "expected '.' at end of statement"),
        ("fluent f(s)   % no dot\n\n", "1:12", "expected '.' at end of statement"),
        ("goal p & q\ninitially r.", "1:11", "expected '.' at end of statement"),
        ("initially locked\npressed(key1, s0).", "1:17", "expected '.' at end of statement"),
        ("initially locked pressed(x).", "1:18", "unexpected 'pressed', expected '.' at end"),
        ("push(B) causes pressed(B) causes x.", "1:27", "unexpected 'causes'"),
        ("initially p causes q.", "1:13", "unexpected 'causes'"),
        ("initially p(X) /* never closed\n more", "1:16", "unterminated comment"),
        ('include "abc.sc.\n', "1:9", "unterminated string"),
        ("initially p # q.", "1:13", "unexpected character '#'"),
        ("fluent do(x).", "1:8", "'do' is reserved"),
        ("sort s0 = {a}.", "1:6", "'s0' is reserved"),
        ("action a(in).", "1:10", "'in' is reserved"),
        ("sort s = {a, causes}.", "1:14", "'causes' is reserved"),
        ("initially forall(X).", "1:17", "unexpected '('"),
        ("action Push(button).", "1:8", "expected a name starting with a lower-case letter"),
        ("initially forall x: b. p(x).", "1:18", "expected a variable"),
        ("initially forall X: b p(X).", "1:23", "unexpected 'p', expected '+', ',' or '.'"),
        ("initially (p & q.", "1:17", "unexpected '.', expected ')'"),
        ("initially p & .", "1:15", "unexpected '.', expected a formula"),
        ("initially 3 + .", "1:15", "unexpected '.', expected a term"),
        ("goal p(X", "1:9", "unexpected end of input, expected ')' or ','"),
        ("poss(a, S) -> true.", "1:12", "unexpected '->', expected '<->'"),
        ("initially a = b = c.", "1:17", "unexpected '='"),
        ("sort = {a}.", "1:6", "unexpected '=', expected a name"),
        ("fluent f : 1..", "1:15", "unexpected end of input, expected an integer"),
        ("?- p.", "1:1", "unexpected '?-'"),
        # terms and formulas in each other's places
        ("initially X.", "1:11", "expected a formula here, found the variable 'X'"),
        ("goal 3.", "1:6", "expected a formula here, found the integer 3"),
        ("initially p(a & b).", "1:13", "an argument of 'p' must be a term"),
        ("initially X = (p | q).", "1:15", "expected a term here, found a formula ('|')"),
        ("initially p + 1.", "1:11", "expected a formula here, found an arithmetic term"),
        ("initially do(a, s0) = 1 + p(q -> r).", "1:29", "an argument of 'p' must be a term"),
        # axiom shapes
        ("X causes p.", "1:1", "expected an action term before 'causes'"),
        ("a causes p | q.", "1:10", "an effect must be a fluent literal"),
        ("a causes p & ~~q.", "1:14", "an effect must be a fluent literal"),
        ("a causes f < 2.", "1:10", "an effect must be a fluent literal"),
        ("poss(A, S) <-> true.", "1:6", "a precondition axiom is written poss(a(X), S)"),
        ("poss(a, s0) <-> true.", "1:9", "must be a variable"),
        ("locked(do(push(a), S)) <-> true.", "1:8", "must be do(A, S) with variables"),
        ("locked(do([A, B], S)) <-> true.", "1:8", "must be do(A, S) with variables"),
        ("locked(do(A, s0)) <-> true.", "1:8", "must be do(A, S) with variables"),
        ("p(X) <-> q(X).", "1:1", "must be a successor state axiom"),
        ("p & q.", "1:1", "a statement without a keyword must be a fact"),
        ("p(X) -> q(X).", "1:1", "put 'initially', 'always' or 'goal' before a formula"),
        ("~~p(s0).", "1:1", "a statement without a keyword must be a fact"),
        ("initially p(do([a], 3)).", "1:21", "expected a situation"),
        ('include "".', "1:9", "the included file name is empty"),
    ],
)
def test_syntax_errors(text: str, where: str, message: str) -> None:
    error = error_of(text, "theory.sc")
    assert error.pos is not None and error.pos.file == "theory.sc"
    assert located(error) == where, error.render()
    assert message in error.message, error.render()
    # the rendering: position, the offending line, a caret under the column
    head, line, caret = error.render().split("\n")
    assert head == f"theory.sc:{where}: error: {error.message}"
    line_number = int(where.split(":")[0])
    assert line == "    " + text.split("\n")[line_number - 1].rstrip("\r").rstrip()
    assert caret == "    " + " " * (error.pos.column - 1) + "^"


def test_error_caret_with_tabs() -> None:
    error = error_of("\tinitially\tp #.")
    assert located(error) == "1:14"
    _head, line, caret = error.render().split("\n")
    assert line == "     initially p #."
    assert caret.index("^") - 4 == line.index("#") - 4


def test_errors_never_leak_lark_exceptions() -> None:
    for text in ["(", ")", "do", "s0.", "?-", ". .", "sort", "'", "f(,).", "{a}.", "1..2."]:
        with pytest.raises(ParseError):
            parse_text(text)


_PIECES = st.sampled_from(
    [
        "p", "q(X)", "X", "1", "-2", "s0", "do(", "[", "]", "(", ")", ",", ".", "..", "&", "|",
        "~", "->", "<->", "=", "!=", "<", "+", "-", "in", "{", "}", "forall", "exists", ":",
        "causes", "if", "poss(", "sort", "fluent", "initially", "goal", "true", "%", "/*",
        "*/", '"', "\n", " ", "?-", "#",
    ]
)


@settings(max_examples=300, deadline=None)
@given(st.lists(_PIECES, max_size=14))
def test_any_text_parses_or_raises_a_cpmp_error(pieces: list[str]) -> None:
    text = " ".join(pieces)
    for parse in (parse_text, parse_formula, parse_query, parse_statements):
        try:
            parse(text)
        except CpmpError as error:
            assert isinstance(error, SourceError)
            assert error.pos is not None
            rendered = error.render()
            assert re.match(r"^\S+:\d+:\d+: error: ", rendered), rendered


# --------------------------------------------------------------------------- examples


EXAMPLE_FILES = sorted(EXAMPLES.glob("**/*.sc"))


def test_the_example_files_exist() -> None:
    names = {path.relative_to(EXAMPLES).as_posix() for path in EXAMPLE_FILES}
    assert {
        "phone/phone.sc",
        "glasshouse/glasshouse.sc",
        "blocks/blocks_effects.sc",
        "blocks/blocks_ssa.sc",
    } <= names


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda path: path.name)
def test_every_example_parses(path: Path) -> None:
    theory = parse_file(path)
    assert theory.statements
    assert theory.sources[0] == (str(path), path.read_text(encoding="utf-8"))


def _kinds(path: Path) -> set[str]:
    return {type(s).__name__ for s in parse_file(path).statements}


def test_phone_example_shape() -> None:
    theory = parse_file(EXAMPLES / "phone" / "phone.sc")
    buttons = next(s for s in theory.statements if isinstance(s, SortDecl) and s.name == "button")
    assert isinstance(buttons.expr, SetLit)
    assert [item.name for item in buttons.expr.items] == [  # type: ignore[union-attr]
        "key1", "key2", "unlock", "lock", "num_a", "num_b", "num_c", "call"
    ]
    assert {"EffectAxiom", "PossAxiom", "Initially", "Always", "Goal"} <= _kinds(
        EXAMPLES / "phone" / "phone.sc"
    )
    assert "shortest plan: 9 actions" in (EXAMPLES / "phone" / "phone.sc").read_text()


def test_glasshouse_example_shape() -> None:
    path = EXAMPLES / "glasshouse" / "glasshouse.sc"
    theory = parse_file(path)
    constraints = [s for s in theory.statements if isinstance(s, Always)]
    assert len(constraints) == 1
    shared = [s.name for s in theory.statements if isinstance(s, FluentDecl) and s.shared]
    assert shared == ["hand_in"]
    assert "shortest plan (logic only): 6 actions" in path.read_text()


def test_blocks_examples_use_the_two_axiom_styles() -> None:
    effects = EXAMPLES / "blocks" / "blocks_effects.sc"
    ssa = EXAMPLES / "blocks" / "blocks_ssa.sc"
    assert "EffectAxiom" in _kinds(effects) and "SSAxiom" not in _kinds(effects)
    assert "SSAxiom" in _kinds(ssa) and "EffectAxiom" not in _kinds(ssa)
    for path in (effects, ssa):
        assert "shortest plan: 5 actions" in path.read_text()
        assert {"SortDecl", "FluentDecl", "ActionDecl", "PossAxiom", "Goal"} <= _kinds(path)


# --------------------------------------------------------------------------- speed


def _big_theory(lines: int) -> str:
    out = [
        "sort button = {key1, key2, unlock, lock, num_a, num_b, num_c, call}.",
        "fluent pressed(button).",
        "action push(button).",
    ]
    for i in range(lines):
        kind = i % 5
        if kind == 0:
            out.append(f"push(B) causes pressed(B) if ~pressed(key1) | B in {{key1, key2}}. % {i}")
        elif kind == 1:
            out.append(f"adjacent(r{i}, r{i + 1}).")
        elif kind == 2:
            out.append(f"f{i}(do(A, S)) <-> A = push(lock) | f{i}(S) & A != push(unlock).")
        elif kind == 3:
            out.append(f"initially forall B: button. ~pressed(B) & count = {i}.")
        else:
            out.append(f"pressed(key{i}, s0).")
    return "\n".join(out)


def test_parsing_time_grows_linearly_with_the_theory() -> None:
    """5 times the lines take about 5 times the CPU, not 25 (a quadratic parser): a ratio of
    two runs on the same machine, so its speed and load do not matter. The cyclic garbage
    collector is off while timing: its full collections walk every object the test session
    holds, so with it on the ratio measured the size of the session's heap, not the parser."""
    parse_text("sort warm = {up}.")  # the parser is built once, on first use

    def cpu(lines: int) -> float:
        text = _big_theory(lines)
        gc.collect()
        gc.disable()
        try:
            started = time.process_time()
            theory = parse_text(text)
            spent = time.process_time() - started
        finally:
            gc.enable()
        assert len(theory.statements) == lines + 3
        return spent

    small = min(cpu(1000) for _ in range(3))
    large = min(cpu(5000) for _ in range(3))
    assert large < 12 * small, f"{large:.3f} s of CPU for 5000 lines, {small:.3f} s for 1000"


# --------------------------------------------------------------------------- the grammar file


def test_grammar_lark_stands_alone_with_lark_s_own_lexer() -> None:
    """grammar.lark is the whole language: lark's contextual lexer and tree mode, with the
    same builder applied afterwards, give the same statements as the fast path."""
    from lark import Lark, Transformer, Tree

    from sitcalc.language.build import Builder
    from sitcalc.language.grammar import GRAMMAR

    class Apply(Transformer):  # type: ignore[type-arg]
        """The builder's method for each node of lark's parse tree, bottom-up."""

        def __init__(self, builder: Builder) -> None:
            super().__init__(visit_tokens=False)
            self.builder = builder

        def __default__(self, data: str, children: list[object], meta: object) -> object:
            method = getattr(self.builder, data, None)
            return Tree(data, children) if method is None else method(children)

    plain = Lark(GRAMMAR.read_text(), parser="lalr", maybe_placeholders=True)
    for path in EXAMPLE_FILES:
        text = path.read_text(encoding="utf-8")
        builder = Builder()
        builder.reset(str(path), text)
        statements = Apply(builder).transform(plain.parse(text))
        fast = parse_text(text, str(path)).statements
        ours = [s for s in fast if s.pos.file == str(path)]  # without included ones
        assert list(statements) == ours
        assert [s.pos for s in statements] == [s.pos for s in ours]


# --------------------------------------------------------------------------- the table cache


def _check_in_fresh_process(path: Path, cache: Path) -> tuple[int, str, str]:
    import os
    import subprocess
    import sys

    env = {**os.environ, "CPMP_CACHE_DIR": str(cache)}
    env.pop("CPMP_NO_PARSER_CACHE", None)
    proc = subprocess.run([sys.executable, "-m", "sitcalc", "check", str(path)], env=env,
                          capture_output=True, text=True, timeout=120)
    return proc.returncode, proc.stdout, proc.stderr


def test_parse_tables_are_cached_and_a_corrupt_cache_is_rebuilt_quietly(tmp_path: Path) -> None:
    theory = tmp_path / "t.sc"
    theory.write_text("fluent on.\naction flip.\nflip causes on.\ngoal on.\n")
    cache = tmp_path / "cache"
    code, out, err = _check_in_fresh_process(theory, cache)
    assert code == 0 and err == "", err
    # the tables parses run on (plain data) and lark's own parser (for syntax errors)
    tables = list(cache.glob("sc-tables-*.marshal"))
    files = list(cache.glob("sc-grammar-*.lark"))
    assert len(tables) == 1 and tables[0].stat().st_size > 1000
    assert len(files) == 1 and files[0].stat().st_size > 1000
    for path in (*tables, *files):
        path.write_bytes(b"not a pickle\n\x00garbage")
    code, out2, err = _check_in_fresh_process(theory, cache)
    assert code == 0 and err == "" and out2 == out  # rebuilt, nothing printed
    assert tables[0].stat().st_size > 1000 and files[0].stat().st_size > 1000  # written again


def test_a_parse_imports_no_lark_once_the_tables_are_cached(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    theory = tmp_path / "t.sc"
    theory.write_text("fluent on.\naction flip.\nflip causes on.\ngoal on.\n")
    bad = tmp_path / "bad.sc"
    bad.write_text("fluent on\naction flip.\n")
    env = {**os.environ, "CPMP_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("CPMP_NO_PARSER_CACHE", None)
    script = ("import sys\nfrom sitcalc.language.parse import parse_file\n"
              "from sitcalc.errors import ParseError\nparse_file(sys.argv[1])\n"
              "print('lark' in sys.modules)\n"
              "try:\n    parse_file(sys.argv[2])\nexcept ParseError as e:\n    print(e)\n")
    runs = [subprocess.run([sys.executable, "-c", script, str(theory), str(bad)], env=env,
                           capture_output=True, text=True, timeout=120) for _ in range(2)]
    assert [r.returncode for r in runs] == [0, 0], runs[0].stderr
    first, second = (r.stdout.splitlines() for r in runs)
    assert first[0] == "True"  # no cache yet: lark builds the tables
    assert second[0] == "False"  # cached: the parse ran without lark
    # a syntax error is still explained by lark's parser, the same way
    assert second[1:] == first[1:] and "expected '.' at end of statement" in second[1]


def test_a_lark_whose_internals_differ_still_parses(monkeypatch: pytest.MonkeyPatch) -> None:
    """If `lalr.build` cannot read lark's tables, lark's own parser parses everything."""
    from sitcalc.language import grammar as parse_module
    from sitcalc.language import lalr

    def unreadable(parser: object) -> lalr.Tables:
        raise lalr.Unparsable("lark's internals differ")

    text = "fluent on.\naction flip.\nflip causes on.\ngoal on.\n"
    expected = parse_text(text, "t.sc")  # on the tables
    monkeypatch.setenv("CPMP_NO_PARSER_CACHE", "1")
    monkeypatch.setattr(lalr, "build", unreadable)
    monkeypatch.setattr(parse_module, "_TABLES", None)
    monkeypatch.setattr(parse_module, "_NO_TABLES", False)
    assert parse_text(text, "t.sc") == expected
    assert parse_module._NO_TABLES
    with pytest.raises(ParseError, match="expected '.' at end of statement"):
        parse_text("fluent on\naction flip.\n", "bad.sc")
