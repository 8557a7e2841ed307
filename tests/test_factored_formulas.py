"""The factored planner's ground formulas and sub-theories: simplification, text, compiled
tests, and the sub-theory built as an AST equal to what the parser reads from its text."""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import pytest

import sitcalc
from sitcalc import factored as F
from sitcalc.check import check
from sitcalc.compile import compile_theory
from sitcalc.factored.formulas import GAnd, GAtom, GEq, GNot, GOr, g_eval, val_gf
from sitcalc.factored.search import Planner
from sitcalc.language.parse import parse_text

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
from gen_glasshouse import glasshouse  # noqa: E402

A, B, C = ("a", ()), ("b", ("x",)), ("f", ())


def test_junctions_simplify() -> None:
    a, b = GAtom(A), GAtom(B)
    assert F.g_and([F.TRUE, a]) == a
    assert F.g_and([a, F.FALSE, b]) == F.FALSE
    assert F.g_or([a, F.TRUE]) == F.TRUE
    assert F.g_or([]) == F.FALSE and F.g_and([]) == F.TRUE
    assert F.g_and([a, F.g_and([b, a])]) == GAnd((a, b))  # flattened, duplicates dropped
    assert F.g_not(F.g_not(a)) == a
    assert F.g_or([F.g_or([a, b]), F.g_and([a, b])]) == GOr((a, b, GAnd((a, b))))


def test_subst_and_atoms() -> None:
    g = F.g_and([GAtom(A), F.g_or([GEq(C, 2), F.g_not(GAtom(B))])])
    assert F.g_atoms(g) == {A, B, C}
    assert F.g_subst(g, {A: True}) == F.g_or([GEq(C, 2), GNot(GAtom(B))])
    assert F.g_subst(g, {A: False}) == F.FALSE
    assert F.g_subst(g, {A: True, C: 2}) == F.TRUE


def test_compiled_test_agrees_with_substitution() -> None:
    g = F.g_or([F.g_and([GAtom(A), GEq(C, 1)]), F.g_and([F.g_not(GAtom(A)), GAtom(B)])])
    pos = {A: 0, B: 1, C: 2}
    test = g.test(pos)
    for a, b, c in itertools.product((False, True), (False, True), (0, 1, 2)):
        assert test((a, b, c)) == g_eval(g, {A: a, B: b, C: c})


def test_show_groups_every_junction() -> None:
    g = F.g_and([GAtom(B), F.g_not(F.g_or([GAtom(A), GEq(C, 3)]))])
    assert F.g_show(g) == "(b(x) & ~((a | f = 3)))"
    assert F.g_show(val_gf({A: True, C: "r1"}, {C: (1,)})) == "(a & f = r1)"
    assert F.g_show(F.TRUE) == "true"


@pytest.mark.parametrize("shape", ["chain", "tree"])
def test_sub_theory_is_what_its_text_parses_to(tmp_path: Path, shape: str) -> None:
    # each node's sub-theory is built as statements; written as text and parsed back it is
    # the same theory file, and it compiles to the same program
    path = tmp_path / "g.sc"
    path.write_text(glasshouse(4, shape, closed=True), encoding="utf-8")
    theory = sitcalc.load(path)
    tree = F.decompose(F.ground_model(theory, None), "min-fill")
    planner = Planner(theory, tree, 1, 40, None, ())
    for n in tree.order:
        nm = planner.node_theory(n)
        parsed = parse_text(nm.text(), nm.file).statements
        assert parsed == nm.statements, n
        assert [s.pos.line for s in parsed] == [s.pos.line for s in nm.statements]
        assert compile_theory(check(parse_text(nm.text(), nm.file))).text() == \
            compile_theory(nm.theory()).text()
        if n != tree.root:
            planner.results[n] = planner.solve_node(n)
    assert len(planner.results) == len(tree.bags) - 1
