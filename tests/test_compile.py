"""The compiler: checked theories -> ASP, solved here directly with clingo.

Each test compiles a small theory, grounds `base`, `step(1..n)` and `check(n)` with
`query(n)` true (docs/asp.md) and asserts plans, plan lengths or the truth of formulas.
"""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import clingo
import pytest

from sitcalc.check import check, check_formula
from sitcalc.check.theory import Theory
from sitcalc.compile import compile_text, compile_theory, fixed_parts
from sitcalc.compile.program import Program
from sitcalc.language.ast import Always, BoolConst
from sitcalc.language.parse import parse_formula, parse_text
from sitcalc.progression.evaluate import State, holds

# --------------------------------------------------------------------------- helpers


def theory(text: str) -> Theory:
    return check(parse_text(text, "t.sc"))


def goal(th: Theory, text: str):  # noqa: ANN201 - a checked Formula
    return check_formula(th, parse_formula(text), where="formula")


def control(program: Program, n: int, *, query: bool = True, loopfree: bool = False,
            args: Sequence[str] = ()) -> clingo.Control:
    messages: list[str] = []
    ctl = clingo.Control(["0", "--project", *args],
                         logger=lambda code, msg: messages.append(msg), message_limit=20)
    ctl.add("base", [], program.part_text("base"))
    ctl.add("step", ["t"], program.part_text("step"))
    ctl.add("check", ["t"], program.part_text("check"))
    ctl.add("loop", ["t"], program.part_text("loop"))
    parts = [("base", [])] + [("step", [clingo.Number(t)]) for t in range(1, n + 1)]
    if loopfree:
        parts += [("loop", [clingo.Number(t)]) for t in range(1, n + 1)]
    parts.append(("check", [clingo.Number(n)]))
    ctl.ground(parts)
    ctl.assign_external(clingo.Function("query", [clingo.Number(n)]), query)
    ctl.assign_external(clingo.Function("loopfree"), loopfree)
    assert not [m for m in messages if "warning" in m or "info" in m], messages
    return ctl


def models(program: Program, n: int, **kw: object) -> list[list[clingo.Symbol]]:
    ctl = control(program, n, **kw)  # type: ignore[arg-type]
    found: list[list[clingo.Symbol]] = []
    ctl.solve(on_model=lambda m: found.append(list(m.symbols(atoms=True))))
    return found


def plans(program: Program, n: int, **kw: object) -> set[tuple[str, ...]]:
    """Every plan of exactly length n."""
    out: set[tuple[str, ...]] = set()
    for symbols in models(program, n, **kw):
        steps = {s.arguments[1].number: str(s.arguments[0])
                 for s in symbols if s.name == "occurs"}
        assert sorted(steps) == list(range(1, n + 1))
        out.add(tuple(steps[t] for t in range(1, n + 1)))
    return out


def shortest(program: Program, limit: int = 8) -> tuple[int, set[tuple[str, ...]]] | None:
    for n in range(limit + 1):
        found = plans(program, n)
        if found:
            return n, found
    return None


def base_atoms(program: Program) -> set[str]:
    """The atoms of the (unique) model of base and check(0), goal not required."""
    found = models(program, 0, query=False)
    assert len(found) == 1
    return {str(s) for s in found[0]}


# --------------------------------------------------------------------------- theories

SWITCH = """
fluent on.
action flip.
flip causes on if ~on.
flip causes ~on if on.
goal on.
"""

PHONE = """
sort button = {key1, key2, unlock, lock, num_a, num_b, call}.
sort key = {key1, key2}.
sort number = {num_a, num_b}.
fluent locked.
fluent pressed(key).
fluent selected : number + {none}.
fluent called(number).
action push(button).
poss(push(B), S) <-> ~locked(S) | B in {key1, key2, unlock, lock}.
push(K) causes pressed(K).
push(unlock) causes ~locked if pressed(key1) & pressed(key2).
push(lock) causes locked & selected = none.
push(N) causes selected = N.
push(call) causes called(N) if selected = N.
push(call) causes selected = none if selected != none.
always locked -> selected = none.
initially locked & selected = none.
goal forall N: number. called(N).
"""

BLOCKS_HEAD = """
sort block = {a, b, c}.
sort place = block + {table}.
fluent on(block, place).
action move(block, place).
poss(move(X, Y), S) <-> X != Y & ~on(X, Y, S) & ~(exists Z: block. on(Z, X, S))
    & (Y = table | ~(exists Z: block. on(Z, Y, S))).
initially on(a, table) & on(b, table) & on(c, a).
goal on(a, b) & on(b, c).
"""

BLOCKS_EFFECTS = BLOCKS_HEAD + """
move(X, Y) causes on(X, Y).
move(X, Y) causes ~on(X, Z) if Z != Y.
"""

BLOCKS_SSA = BLOCKS_HEAD + """
on(X, Y, do(A, S)) <-> A = move(X, Y) | on(X, Y, S) & ~(exists Z: place. A = move(X, Z)).
"""


# --------------------------------------------------------------------------- program shape


def test_program_has_three_parts_and_fixed_rules() -> None:
    th = theory(PHONE)
    program = compile_theory(th)
    text = compile_text(th)
    assert text == program.text()
    assert text.count("#program base.") == 1
    assert text.count("#program step(t).") == 1
    assert text.count("#program check(t).") == 1
    fixed = fixed_parts()
    assert "#external loopfree." in fixed["base"]
    assert "#external query(t)." in fixed["check"]
    assert "1 { occurs(A,t) : action(A) } 1 :- not idle_end." in fixed["step"]
    for part in ("base", "step", "check"):
        assert program.part_text(part).startswith(fixed[part].rstrip("\n").split("\n")[0])
    assert "goal(t) :- not aux_" in program.part_text("check")
    assert "poss(push(B),t) :- action(push(B)), not holds(locked,t-1)." in text


def test_compilation_is_deterministic() -> None:
    first = compile_text(theory(PHONE))
    second = compile_text(theory(PHONE))
    third = compile_text(check(parse_text(PHONE, "t.sc")))
    assert first == second == third


def test_compilation_does_not_depend_on_hash_seeds(tmp_path: Path) -> None:
    source = tmp_path / "phone.sc"
    source.write_text(PHONE + "\n" + BLOCKS_SSA.replace("goal", "always true. %"))
    script = ("import sys; from sitcalc.language.parse import parse_file;"
              " from sitcalc.check import check;"
              " from sitcalc.compile import compile_text;"
              " sys.stdout.write(compile_text(check(parse_file(sys.argv[1]))))")
    outputs = set()
    for seed in ("1", "2", "3"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        done = subprocess.run([sys.executable, "-c", script, str(source)], env=env,
                              capture_output=True, text=True, check=True)
        outputs.add(done.stdout)
    assert len(outputs) == 1 and "#program check(t)." in outputs.pop()


def test_comments_name_file_and_line() -> None:
    text = compile_text(theory(PHONE))
    assert "% t.sc:10: poss(push(B), S) <-> ~locked | B in {key1, key2, lock, unlock}" in text
    assert "% t.sc:11: push(K) causes pressed(K)" in text


def test_no_goal_means_true_and_goal_argument_replaces() -> None:
    th = theory(SWITCH.replace("goal on.", ""))
    assert "goal(t)." in compile_text(th)
    assert shortest(compile_theory(th)) == (0, {()})
    th = theory(SWITCH)
    assert shortest(compile_theory(th))[0] == 1  # type: ignore[index]
    assert shortest(compile_theory(th, goal(th, "~on"))) == (0, {()})


# --------------------------------------------------------------------------- planning


def test_phone_shortest_plan() -> None:
    result = shortest(compile_theory(theory(PHONE)))
    assert result is not None
    n, found = result
    assert n == 7
    expected = {
        ("push(key1)", "push(key2)", "push(unlock)", "push(num_a)", "push(call)",
         "push(num_b)", "push(call)"),
        ("push(key2)", "push(key1)", "push(unlock)", "push(num_a)", "push(call)",
         "push(num_b)", "push(call)"),
        ("push(key1)", "push(key2)", "push(unlock)", "push(num_b)", "push(call)",
         "push(num_a)", "push(call)"),
        ("push(key2)", "push(key1)", "push(unlock)", "push(num_b)", "push(call)",
         "push(num_a)", "push(call)"),
    }
    assert found == expected


def test_effect_axioms_and_ssas_give_the_same_plans() -> None:
    effects = compile_theory(theory(BLOCKS_EFFECTS))
    ssa = compile_theory(theory(BLOCKS_SSA))
    result = shortest(effects)
    assert result is not None and result[0] == 3
    assert result[1] == {("move(c,table)", "move(b,c)", "move(a,b)")}
    for n in range(0, 5):
        assert plans(effects, n) == plans(ssa, n), n


def test_blocks_ssa_frame_rule() -> None:
    text = compile_text(theory(BLOCKS_SSA))
    assert "holds(on(X,Y),t) :- occurs(move(X,Y),t)." in text
    # the action of step t is unique: the frame rule does not range over the actions
    frame = [line for line in text.splitlines() if line.startswith("holds(on(X,Y),t) :- h")]
    assert len(frame) == 1 and "occurs" not in frame[0], frame
    aux = frame[0].split("not ")[1].split("(")[0]
    assert f"{aux}(X,t) :- occurs(move(X,Z),t)." in text


def test_causes_and_cancels_leaves_true() -> None:
    th = theory("""
        fluent p.
        fluent q.
        action a.
        action b.
        a causes p & ~p.
        b causes ~q & q.
        initially q.
        goal p & q.
    """)
    assert shortest(compile_theory(th)) == (1, {("a",)})


def test_two_values_make_an_action_not_executable() -> None:
    th = theory("""
        sort n = 0..3.
        fluent q.
        fluent f : n.
        action a.
        action setq.
        a causes f = 1.
        a causes f = 2 if q.
        setq causes q.
        initially f = 0.
    """)
    program = compile_theory(th, goal(th, "f = 1"))
    assert shortest(program) == (1, {("a",)})
    assert plans(program, 2) == {("a", "a"), ("a", "setq")}  # after setq: 1 and 2 at once
    program = compile_theory(th, goal(th, "f = 2"))
    assert shortest(program) is None


def test_value_outside_the_sort_is_not_executable() -> None:
    th = theory("""
        sort n = 0..2.
        fluent count : n.
        action inc.
        action dec.
        inc causes count = C + 1 if count = C.
        dec causes count = C - 1 if count = C.
        initially count = 0.
    """)
    program = compile_theory(th, goal(th, "count = 2"))
    assert shortest(program) == (2, {("inc", "inc")})
    assert plans(program, 3) == set()  # count = 3 is outside 0..2, and dec leaves 2
    program = compile_theory(th, goal(th, "count = 0"))
    assert plans(program, 1) == set()  # dec at 0 would give -1
    assert plans(program, 2) == {("inc", "dec")}


def test_functional_ssa_needs_exactly_one_value() -> None:
    th = theory("""
        sort level = 0..2.
        fluent floor : level.
        action goto(level).
        action stay.
        floor(do(A, S)) = Y <-> A = goto(Y) | floor(S) = Y & A = stay.
        initially floor = 0.
    """)
    program = compile_theory(th, goal(th, "floor = 2"))
    assert shortest(program) == (1, {("goto(2)",)})
    assert plans(program, 2) == {("goto(2)", "stay"), ("goto(0)", "goto(2)"),
                                 ("goto(1)", "goto(2)"), ("goto(2)", "goto(2)"),
                                 ("stay", "goto(2)")}
    th = theory("""
        sort level = 0..2.
        fluent floor : level.
        action up.
        action noop.
        floor(do(A, S)) = Y <-> A = up & Y = floor(S) + 1 | A = noop & floor(S) = Y.
        initially floor = 1.
    """)
    program = compile_theory(th, goal(th, "floor = 2"))
    assert plans(program, 1) == {("up",)}
    assert plans(program, 2) == {("up", "noop"), ("noop", "up")}  # up at 2: no value


def test_state_constraints_at_every_state() -> None:
    th = theory("""
        fluent p.
        fluent q.
        action setp.
        action setq.
        action clearp.
        setp causes p.
        setq causes q.
        clearp causes ~p.
        always ~(p & q).
        goal q.
    """)
    program = compile_theory(th)
    assert shortest(program) == (1, {("setq",)})
    program = compile_theory(th, goal(th, "p & q"))
    assert shortest(program) is None
    program = compile_theory(th, goal(th, "q & ~p"))
    assert plans(program, 3) == {("setp", "clearp", "setq"), ("setq", "clearp", "clearp"),
                                 ("clearp", "clearp", "setq"), ("clearp", "setq", "clearp"),
                                 ("setq", "setq", "clearp"), ("setq", "clearp", "setq"),
                                 ("clearp", "setq", "setq"), ("setq", "setq", "setq")}
    # at state 0: a theory whose initial state violates a constraint has no model
    bad = replace(th, constraints=th.constraints + (Always(BoolConst(False)),))
    assert models(compile_theory(bad), 0, query=False) == []


TOKENS = """
sort token = {%s}.
sort cell = {c1, c2, c3}.
fluent at(token, cell).
action move(token, cell, cell).
poss(move(T, X, Y), S) <-> at(T, X, S) & X != Y.
move(T, X, Y) causes at(T, Y) & ~at(T, X).
always at(C, X) & at(D, X) -> C = D.
initially at(k1, c1) & at(k2, c2).
goal at(k2, c1).
"""


@pytest.mark.parametrize("tokens", [3, 20])
def test_at_most_one_as_a_count_changes_no_plan(tokens: int,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    names = ", ".join(f"k{i}" for i in range(1, tokens + 1))
    th = theory(TOKENS % names)
    counted = compile_theory(th)
    # more values than AMO_PAIRWISE_MAX: one count per cell, not a rule per pair of tokens
    assert ("2 #count{" in counted.text()) == (tokens > 16)
    monkeypatch.setattr("sitcalc.compile.AMO_PAIRWISE_MAX", 1000)
    pairwise = compile_theory(th)
    assert "2 #count{" not in pairwise.text()
    expected = {("move(k1,c1,c3)", "move(k2,c2,c1)")}  # k1 may not go to c2: k2 is there
    assert shortest(counted) == shortest(pairwise) == (2, expected)
    for n in (2, 3):
        assert plans(counted, n) == plans(pairwise, n)


def test_a_symmetric_constraint_is_ground_for_each_unordered_pair_once(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # `at(C, X) & at(D, X) -> C = D` reads the same with C and D swapped: `C < D` forbids
    # what `C != D` does, with half the ground rules; a constraint that is not symmetric
    # (`at(C, X) & near(D, X)`) keeps `!=`
    th = theory(TOKENS % "k1, k2, k3" + """
        fluent near(token, cell).
        always at(C, X) & near(D, X) -> C = D.
    """)
    step = compile_theory(th).part_text("step")
    assert ":- holds(at(C,X),t), holds(at(D,X),t), C < D." in step, step
    (near,) = [line for line in step.splitlines() if "near(D,X)" in line]
    assert near.endswith("C != D."), step
    halved = compile_theory(th)
    monkeypatch.setattr("sitcalc.compile._halve_symmetric", lambda rule: rule)
    pairwise = compile_theory(th)
    assert "C < D" not in pairwise.text()
    assert shortest(halved) == shortest(pairwise)
    for n in (2, 3):
        assert plans(halved, n) == plans(pairwise, n)


def test_a_repeated_subformula_is_one_auxiliary_predicate() -> None:
    # the same `forall` in two statements (with other variable names) is defined once and
    # read by both: translated symmetry clauses repeat such formulas for every action
    th = theory("""
        sort obj = {a, b}.
        fluent p(obj).
        fluent done1.
        fluent done2.
        action mark(obj).
        action finish1.
        action finish2.
        mark(X) causes p(X).
        poss(finish1, S) <-> forall X: obj. p(X, S).
        poss(finish2, S) <-> (forall Y: obj. p(Y, S)) & done1(S).
        finish1 causes done1.
        finish2 causes done2.
        goal done2.
    """)
    program = compile_theory(th)
    step = program.part_text("step")
    heads = {line.split("(")[0] for line in step.splitlines()
             if line.startswith("aux_") and "forall" in line.split("(")[0]}
    assert len(heads) == 1, step
    (head,) = heads
    # both preconditions read it (inlined: a counterexample forbids the action)
    assert step.count(f":- occurs(finish1,t), {head}(t).") == 1
    assert step.count(f":- occurs(finish2,t), {head}(t).") == 1
    assert shortest(program) == (4, {("mark(a)", "mark(b)", "finish1", "finish2"),
                                     ("mark(b)", "mark(a)", "finish1", "finish2")})


def test_preconditions_and_actions_without_axiom() -> None:
    th = theory("""
        sort room = {r1, r2, r3}.
        rigid adjacent(room, room).
        adjacent(r1, r2). adjacent(r2, r3).
        fluent at(room).
        fluent rung.
        action go(room, room).
        action ring.
        poss(go(X, Y), S) <-> at(X, S) & adjacent(X, Y).
        go(X, Y) causes at(Y) & ~at(X).
        ring causes rung.
        initially at(r1).
        goal at(r3) & rung.
    """)
    program = compile_theory(th)
    n, found = shortest(program)  # type: ignore[misc]
    assert n == 3
    assert found == {("ring", "go(r1,r2)", "go(r2,r3)"), ("go(r1,r2)", "ring", "go(r2,r3)"),
                     ("go(r1,r2)", "go(r2,r3)", "ring")}
    # relaxed reachability: only actions that can ever be executed are actions
    actions = {a for a in base_atoms(program) if a.startswith("action(")}
    assert actions == {"action(go(r1,r2))", "action(go(r2,r3))", "action(ring)"}


def test_goal_reachable_is_a_sound_relaxation() -> None:
    th = theory("""
        fluent p.
        fluent q.
        action a.
        poss(a, S) <-> q(S).
        a causes p.
        goal p.
    """)
    atoms = base_atoms(compile_theory(th))
    assert "goal_reachable" not in atoms  # q never holds, so a never happens
    assert "action(a)" not in atoms
    atoms = base_atoms(compile_theory(theory(PHONE)))
    assert "goal_reachable" in atoms


def test_loopfree_external() -> None:
    th = theory(SWITCH.replace("goal on.", ""))
    program = compile_theory(th)
    # executions of length n without a goal: flip^n; loop-free only for n <= 1
    assert plans(program, 2, query=False) == {("flip", "flip")}
    assert plans(program, 1, query=False, loopfree=True) == {("flip",)}
    assert plans(program, 2, query=False, loopfree=True) == set()


def test_constant_named_t() -> None:
    th = theory("""
        sort thing = {t, u}.
        fluent got(thing).
        action take(thing).
        take(X) causes got(X).
        goal got(t).
    """)
    program = compile_theory(th)
    assert shortest(program) == (1, {("take(t)",)})


def test_effect_outside_the_argument_sort_is_not_executable() -> None:
    th = theory("""
        sort lvl = 0..2.
        fluent at(lvl).
        action up.
        up causes at(N + 1) & ~at(N) if at(N).
        initially at(0).
    """)
    program = compile_theory(th, goal(th, "at(2)"))
    assert shortest(program) == (2, {("up", "up")})
    assert plans(compile_theory(th, goal(th, "true")), 3) == set()


# --------------------------------------------------------------------------- formulas

FORMULA_THEORY = """
sort obj = {a, b, c}.
sort num = 0..2.
rigid r(obj, obj).
r(a, b). r(b, c). r(c, c).
fluent p(obj).
fluent q(obj, obj).
fluent n : num.
action noop.
"""

FORMULAS = [
    "p(a)",
    "~p(a) | p(b)",
    "p(a) -> p(b)",
    "p(a) <-> p(b)",
    "~(p(a) <-> ~p(c))",
    "exists X: obj. p(X)",
    "forall X: obj. p(X)",
    "~exists X: obj. p(X) & q(X, X)",
    "forall X: obj. p(X) -> exists Y: obj. q(X, Y) & p(Y)",
    "exists X: obj. forall Y: obj. q(X, Y) | r(X, Y)",
    "forall X, Y: obj. q(X, Y) -> q(Y, X)",
    "forall X: obj. (exists Y: obj. q(X, Y)) <-> p(X)",
    "~forall X: obj. r(X, X) -> p(X)",
    "(exists X: obj. p(X)) & (exists X: obj. ~p(X))",
    "forall X: obj. X in {a, b} -> p(X)",
    "exists X: obj. ~(X in {a}) & p(X) & ~q(X, a)",
    "n = 1",
    "n != 1 & p(a)",
    "n >= 1 -> p(c)",
    "~(n + 1 > 2) | q(a, a)",
    "exists X: num. X = n + 1 & X < 2",
    "forall X: num. X < n -> exists Y: obj. q(Y, Y)",
    "n in {0, 2} <-> p(b)",
    "(p(a) | p(b)) & (p(c) | q(a, b)) & (q(b, a) | n = 0)",
    "exists X: obj. exists Y: obj. X != Y & q(X, Y) & ~(exists Z: obj. q(Y, Z))",
    "true & ~false",
    "false | p(a) & (forall X: obj. ~q(X, X))",
]


def _states() -> list[tuple[frozenset[tuple[str, tuple[str, ...]]], int]]:
    objs = ("a", "b", "c")
    atoms = [("p", (x,)) for x in objs] + [("q", (x, y)) for x in objs for y in objs]
    chosen: list[tuple[frozenset[tuple[str, tuple[str, ...]]], int]] = []
    # a fixed, varied sample of states (every subset of p, a few of q)
    q_sets = [(), (("q", ("a", "a")),), (("q", ("a", "b")), ("q", ("b", "a"))),
              (("q", ("a", "b")), ("q", ("b", "c")), ("q", ("c", "c"))),
              tuple(a for a in atoms if a[0] == "q")]
    for bits in itertools.product((0, 1), repeat=3):
        p_set = tuple(("p", (x,)) for x, bit in zip(objs, bits, strict=True) if bit)
        for i, q_set in enumerate(q_sets):
            chosen.append((frozenset(p_set + q_set), (sum(bits) + i) % 3))
    return chosen


def _state_theory(true: frozenset[tuple[str, tuple[str, ...]]], n: int) -> Theory:
    lits = [f"{name}({', '.join(args)})" for name, args in sorted(true)]
    text = FORMULA_THEORY + f"initially n = {n}.\n"
    if lits:
        text += "initially " + " & ".join(lits) + ".\n"
    return theory(text)


@pytest.mark.parametrize("formula", FORMULAS)
def test_lloyd_topor_agrees_with_the_reference_semantics(formula: str) -> None:
    for true, n in _states():
        th = _state_theory(true, n)
        phi = goal(th, formula)
        atoms = base_atoms(compile_theory(th, phi))
        state = State.make(set(true), {("n", ()): n})
        expected = holds(th, phi, state)
        assert ("goal(0)" in atoms) == expected, (formula, sorted(true), n)
        if expected:  # the relaxation over-approximates
            assert "goal_reachable" in atoms


def test_lloyd_topor_hand_checked_cases() -> None:
    th = _state_theory(frozenset({("p", ("a",)), ("q", ("a", "b")), ("p", ("b",))}), 1)

    def true_at_0(text: str) -> bool:
        return "goal(0)" in base_atoms(compile_theory(th, goal(th, text)))

    assert true_at_0("forall X: obj. r(X, X) -> ~p(X)")  # only r(c, c); p(c) is false
    assert not true_at_0("forall X: obj. p(X)")
    assert true_at_0("exists X: obj. p(X) & q(X, b)")
    assert not true_at_0("exists X: obj. p(X) & q(b, X)")
    assert true_at_0("forall X: obj. p(X) -> exists Y: obj. r(X, Y)")
    assert true_at_0("n = 1 & n < 2 & n + 1 = 2")
    assert not true_at_0("exists X: num. X > n & X < 2")


def test_forall_becomes_not_aux_over_counterexamples() -> None:
    th = theory(FORMULA_THEORY + "noop causes ~p(X) & q(X, X) if p(X).\ninitially n = 0.")
    text = compile_theory(th, goal(th, "forall X: obj. p(X)")).part_text("check")
    assert "aux_2_forall(t) :- not holds(p(X),t), sort(obj,X)." in text
    assert "goal(t) :- not aux_2_forall(t)." in text
    text = compile_theory(th, goal(th, "~exists X: obj. p(X) & q(X, X)")).part_text("check")
    assert "aux_2_exists(t) :- holds(p(X),t), holds(q(X,X),t)." in text
    assert "goal(t) :- not aux_2_exists(t)." in text


def test_functional_effects_and_ssa_agree() -> None:
    head = """
        sort level = 0..3.
        fluent floor : level.
        fluent lit.
        action goto(level).
        action press.
        poss(goto(L), S) <-> L != floor(S).
        initially floor = 0.
        goal floor = 2 & lit.
    """
    effects = theory(head + """
        goto(L) causes floor = L.
        press causes lit if floor = 3.
    """)
    ssa = theory(head + """
        floor(do(A, S)) = Y <-> A = goto(Y) | floor(S) = Y & ~exists L: level. A = goto(L).
        lit(do(A, S)) <-> A = press & floor(S) = 3 | lit(S).
    """)
    first, second = compile_theory(effects), compile_theory(ssa)
    assert shortest(first) == (3, {("goto(3)", "press", "goto(2)")})
    for n in range(4):
        assert plans(first, n) == plans(second, n), n


def test_static_fluents_and_step_independent_auxiliaries() -> None:
    th = theory("""
        sort obj = {a, b, c}.
        fluent big(obj).
        fluent held(obj).
        action take(obj).
        poss(take(X), S) <-> big(X, S) & forall Y: obj. big(Y, S) -> Y = X | ~held(Y, S).
        take(X) causes held(X).
        initially big(a) & big(b).
        goal held(a) & held(b).
    """)
    program = compile_theory(th)
    step = program.part_text("step")
    # big is static (no axiom changes it): read in state 0, never at t-1
    assert "holds(big(X),0)" in step and "holds(big(X),t-1)" not in step
    # only big objects can be taken, so only those are actions
    assert {a for a in base_atoms(program) if a.startswith("action(")} == {
        "action(take(a))", "action(take(b))"}
    # take(a) needs ~held(b) and take(b) needs ~held(a): one of them, never both
    assert shortest(program) is None
    assert plans(compile_theory(th, goal(th, "held(a) | held(b)")), 1) == {
        ("take(a)",), ("take(b)",)}
    th2 = theory("""
        sort obj = {a, b, c}.
        rigid big(obj).
        big(a). big(b).
        fluent held(obj).
        action take(obj).
        poss(take(X), S) <-> forall Y: obj. big(Y) -> held(Y, S) | Y = X.
        take(X) causes held(X).
        goal held(c).
    """)
    program = compile_theory(th2)
    # forall over a rigid-only body with a fluent: the auxiliary needs the step
    assert "aux_" in program.part_text("step")
    assert shortest(program) is None  # take(c) needs a and b held; take(a) needs b held


def test_uncommon_variable_names() -> None:
    th = theory("""
        sort obj = {a, b}.
        fluent p(obj).
        action mk(obj).
        poss(mk(_x), S) <-> ~p(_x, S).
        mk(_x) causes p(_x).
        goal p(a) & p(b).
    """)
    program = compile_theory(th)
    rules = [line for line in program.text().splitlines() if not line.startswith("%")]
    assert not [line for line in rules if "_x" in line]
    assert shortest(program) == (2, {("mk(a)", "mk(b)"), ("mk(b)", "mk(a)")})


# --------------------------------------------------------------------------- inlined preconditions

INLINE = """
sort block = {a, b, c}.
fluent clear(block).
fluent on(block, block).
fluent holding(block).
action pick(block).
action put(block, block).
poss(pick(X), S) <-> clear(X) & ~holding(X).
poss(put(X, Y), S) <-> holding(X) & exists Z: block. on(Y, Z).
pick(X) causes holding(X).
initially clear(a) & on(b, c).
goal holding(a).
"""


def test_a_conjunctive_precondition_becomes_constraints_on_occurs() -> None:
    text = compile_text(theory(INLINE))
    assert "poss_inline(pick(X)) :- action(pick(X))." in text
    assert ":- occurs(pick(X),t), not holds(clear(X),0)." in text  # static: read in s0
    assert ":- occurs(pick(X),t), holds(holding(X),t-1)." in text
    assert "poss(pick(X),t)" not in text
    # an existential variable ties two literals together: the rule stays
    assert "poss(put(X,Y),t) :- action(put(X,Y))" in text
    assert "poss_inline(put(" not in text
    fixed = fixed_parts()
    assert ":- occurs(A,t), not poss(A,t), not poss_inline(A)." in fixed["step"]


def test_inlined_preconditions_give_the_same_plans_as_the_oracle() -> None:
    from sitcalc import solve
    from sitcalc.progression.evaluate import execute
    from sitcalc.progression.oracle import shortest_plan

    th = theory(INLINE.replace("goal holding(a).", "goal holding(a) & holding(b)."))
    result = solve(th, models=5, timeout=30)
    assert result.horizon == shortest_plan(th).length
    for plan in result.plans:
        assert execute(th, plan).failure is None


def test_a_ground_conjunctive_goal_is_also_required_literal_by_literal() -> None:
    text = compile_text(theory(INLINE))
    assert "goal(t) :- holds(holding(a),t)." in text  # the solver reads goal/1
    assert ":- query(t), not holds(holding(a),t)." in text
    # a goal with a variable keeps only the goal(t) rule
    quantified = compile_text(theory(INLINE.replace("goal holding(a).",
                                                    "goal exists X: block. holding(X).")))
    assert ":- query(t), not holds(" not in quantified
