"""The incremental solver and the decoder.

The first half drives `solve_program` with hand-written programs in the vocabulary of
docs/asp.md (a walk on a graph), so it does not depend on the compiler. The second half
solves real theories through parse -> check -> compile.
"""

from __future__ import annotations

import importlib.util
from dataclasses import replace

import clingo
import pytest

from sitcalc.check.theory import Signature, Theory
from sitcalc.compile.program import Program
from sitcalc.errors import SolveError
from sitcalc.language.ast import (
    And,
    App,
    Atom,
    BoolConst,
    Effect,
    EffectAxiom,
    Not,
    SymbolKind,
    TheoryFile,
)
from sitcalc.solving.decode import decode_plan, decode_state
from sitcalc.solving.result import Status, StepStats
from sitcalc.solving.solver import (
    IncrementalPlanner,
    changeable_fluents,
    solve_program,
    static_goal_fluents,
)

# --------------------------------------------------------------------------- a graph walk

WALK_BASE = """\
action(move(X,Y)) :- edge(X,Y).
fluent(at(X)) :- node(X).
holds(at(S),0) :- start(S).
"""
LOOPFREE = "#external loopfree.\n"
WALK_STEP = """\
{ occurs(A,t) : action(A) } = 1.
poss(move(X,Y),t) :- edge(X,Y), holds(at(X),t-1).
:- occurs(A,t), not poss(A,t).
holds(at(Y),t) :- occurs(move(X,Y),t).
holds(F,t) :- holds(F,t-1), fluent(F), not changed(F,t).
changed(at(X),t) :- occurs(move(X,Y),t).
diff(T,t) :- T = 0..t-1, fluent(F), holds(F,T), not holds(F,t).
diff(T,t) :- T = 0..t-1, fluent(F), holds(F,t), not holds(F,T).
:- loopfree, T = 0..t-1, not diff(T,t).
"""
WALK_CHECK = """\
#external query(t).
goal(t) :- holds(at(G),t), target(G).
:- query(t), not goal(t).
"""

CYCLE = "node(a;b;c;d). edge(a,b). edge(b,c). edge(c,a). start(a).\n"
GRID = """\
node((X,Y)) :- X = 0..2, Y = 0..2.
edge((X,Y),(X+1,Y)) :- node((X,Y)), X < 2.
edge((X,Y),(X,Y+1)) :- node((X,Y)), Y < 2.
start((0,0)). target((2,2)).
"""
# Pigeonhole 13 -> 12: hard for any CDCL solver, so every solve call runs into the time-out.
PIGEONHOLE = "p(1..13). h(1..12). 1 { in(P,H) : h(H) } 1 :- p(P). :- h(H), 2 { in(P,H) : p(P) }.\n"


def walk(facts: str, loopfree: bool = True) -> Program:
    base = (LOOPFREE if loopfree else "") + WALK_BASE + facts
    return Program().add("base", base).add("step", WALK_STEP).add("check", WALK_CHECK)


def test_shortest_plan_at_the_first_horizon_with_a_model() -> None:
    result = solve_program(walk(CYCLE + "target(c)."))
    assert result.status is Status.PLAN_FOUND
    assert result.horizon == 2
    assert result.plan == ("move(a,b)", "move(b,c)")
    assert [s.result for s in result.stats.steps] == ["UNSAT", "UNSAT", "SAT"]


def test_goal_true_in_s0_is_the_empty_plan() -> None:
    result = solve_program(walk(CYCLE + "target(a)."))
    assert result.status is Status.PLAN_FOUND
    assert result.horizon == 0
    assert result.plans == ((),)


def test_min_horizon_skips_shorter_plans() -> None:
    result = solve_program(walk(CYCLE + "target(a)."), min_horizon=2)
    assert result.status is Status.PLAN_FOUND
    assert result.horizon == 3
    assert result.plan == ("move(a,b)", "move(b,c)", "move(c,a)")
    assert [s.horizon for s in result.stats.steps] == [2, 3]  # nothing solved below 2


def test_min_horizon_equal_to_plan_length() -> None:
    result = solve_program(walk(CYCLE + "target(c)."), min_horizon=2, max_horizon=2)
    assert result.status is Status.PLAN_FOUND
    assert result.horizon == 2


def test_models_gives_distinct_plans_of_the_shortest_length() -> None:
    result = solve_program(walk(GRID), models=3)
    assert result.status is Status.PLAN_FOUND
    assert len(result.plans) == 3
    assert len(set(result.plans)) == 3
    assert all(len(plan) == 4 for plan in result.plans)


def test_models_returns_all_plans_when_fewer_exist() -> None:
    result = solve_program(walk(GRID), models=100)
    assert result.status is Status.PLAN_FOUND
    assert result.horizon == 4
    assert len(set(result.plans)) == len(result.plans) == 6  # C(4, 2) monotone paths


def test_models_projects_on_actions_when_callers_add_choices() -> None:
    # A caller's free choice in every step must not yield the same plan twice.
    program = walk(GRID).add("step", "{ noise(t) }.")
    result = solve_program(program, models=100)
    assert len(result.plans) == 6
    assert len(set(result.plans)) == 6


def test_timeout_on_a_hard_instance() -> None:
    result = solve_program(walk(CYCLE + "target(c)." + PIGEONHOLE), timeout=0.2)
    assert result.status is Status.TIMEOUT
    assert "time-out" in result.reason
    assert result.plans == ()


def test_no_plan_within_horizon() -> None:
    result = solve_program(walk(GRID), max_horizon=3)
    assert result.status is Status.NO_PLAN_WITHIN_HORIZON
    assert result.horizon is None
    assert result.stats.horizon == 3
    assert "0..3" in result.reason


def test_unsolvable_by_the_loop_free_test() -> None:
    # d is not reachable; the reachable states form a 3-cycle a -> b -> c -> a.
    result = solve_program(walk(CYCLE + "target(d)."), max_horizon=50)
    assert result.status is Status.UNSOLVABLE
    assert result.stats.horizon == 3  # 3 states: no loop-free execution of length 3
    assert dict(result.stats.extra)["loopfree_horizon"] == 3
    assert "loop-free" in result.reason


def test_without_loopfree_external_only_dead_ends_prove_unsolvability() -> None:
    cycle = solve_program(walk(CYCLE + "target(d).", loopfree=False), max_horizon=8)
    assert cycle.status is Status.NO_PLAN_WITHIN_HORIZON
    dead_end = "node(a;b;d). edge(a,b). start(a). target(d)."
    result = solve_program(walk(dead_end, loopfree=False))
    assert result.status is Status.UNSOLVABLE
    assert result.stats.horizon == 2  # no execution of length 2 at all


def test_loop_check_can_be_turned_off() -> None:
    result = solve_program(walk(CYCLE + "target(d)."), max_horizon=6, loop_check=False)
    assert result.status is Status.NO_PLAN_WITHIN_HORIZON
    assert dict(result.stats.extra)["loopfree_checks"] == 0


def test_loop_free_test_does_not_conclude_over_skipped_horizons() -> None:
    # The horizons below min_horizon were never solved; once later steps are ground they
    # cannot be refuted (every step must hold an action), so no UNSOLVABLE is claimed.
    result = solve_program(walk(CYCLE + "target(d)."), min_horizon=5, max_horizon=8)
    assert result.status is Status.NO_PLAN_WITHIN_HORIZON
    assert [s.horizon for s in result.stats.steps] == [5, 6, 7, 8]
    assert "revisits a state" in result.reason


def test_a_short_plan_into_a_dead_end_is_not_taken_for_a_refutation() -> None:
    # a -> b is a plan of length 1 and b is a dead end; a -> c -> c ... runs on. With steps
    # 1..2 ground, "no plan of length 1" would be concluded wrongly (a -> b cannot go on).
    dead_end = walk("node(a;b;c). edge(a,b). edge(a,c). edge(c,c). start(a). target(b).")
    assert solve_program(dead_end).horizon == 1
    result = solve_program(dead_end, min_horizon=2, max_horizon=4)
    assert result.status is Status.NO_PLAN_WITHIN_HORIZON
    assert "0..1" not in result.reason


def test_loop_free_test_with_min_horizon_and_a_shorter_plan_is_not_unsolvable() -> None:
    # plans of length 0 and 3, 6, ... exist; asked for >= 4: only plans with loops remain.
    result = solve_program(walk(CYCLE + "target(a)."), min_horizon=4, max_horizon=5)
    assert result.status is Status.NO_PLAN_WITHIN_HORIZON
    found = solve_program(walk(CYCLE + "target(a)."), min_horizon=4)
    assert found.status is Status.PLAN_FOUND
    assert found.horizon == 6


def test_stats_are_populated_and_on_step_sees_every_solved_horizon() -> None:
    seen: list[StepStats] = []
    result = solve_program(walk(GRID), on_step=seen.append)
    stats = result.stats
    assert stats.horizon == 4
    assert stats.ground_rules > 0 and stats.atoms > 0
    assert [s.horizon for s in stats.steps] == [0, 1, 2, 3, 4]
    assert list(stats.steps) == seen
    assert all(s.ground_seconds >= 0 and s.solve_seconds >= 0 for s in stats.steps)
    assert stats.total_seconds >= stats.ground_seconds
    assert stats.solve_seconds >= sum(s.solve_seconds for s in stats.steps)
    extra = dict(stats.extra)
    assert extra["loopfree_checks"] == 4 and extra["loopfree_external"] is True
    data = result.to_json()
    assert data["status"] == "PLAN_FOUND" and len(data["plan"]) == 4


def test_ground_size_grows_with_the_horizon() -> None:
    short = solve_program(walk(GRID), max_horizon=1).stats
    longer = solve_program(walk(GRID), max_horizon=3).stats
    assert longer.ground_rules > short.ground_rules
    assert longer.atoms > short.atoms


def test_clingo_args_pass_through() -> None:
    result = solve_program(walk(GRID), clingo_args=["--configuration=trendy", "--seed=3"])
    assert result.status is Status.PLAN_FOUND and result.horizon == 4
    with pytest.raises(SolveError, match="clingo rejected"):
        solve_program(walk(GRID), clingo_args=["--no-such-option"])


def test_threads_run_clingos_parallel_portfolio() -> None:
    one = solve_program(walk(GRID))
    two = solve_program(walk(GRID), threads=2)
    assert dict(one.stats.extra)["threads"] == 1
    assert dict(two.stats.extra)["threads"] == 2  # what clingo was configured with
    assert two.status is Status.PLAN_FOUND and two.horizon == one.horizon == 4
    with pytest.raises(SolveError, match="--parallel-mode"):
        solve_program(walk(GRID), threads=2, clingo_args=["-t", "2"])


@pytest.mark.parametrize(
    "options",
    [
        {"max_horizon": -1},
        {"min_horizon": 3, "max_horizon": 2},
        {"timeout": 0},
        {"timeout": -1.0},
        {"models": 0},
        {"threads": 0},
        {"threads": 65},
        {"threads": True},
        {"threads": 1.5},
    ],
)
def test_bad_options_are_solve_errors(options: dict[str, object]) -> None:
    with pytest.raises(SolveError):
        solve_program(walk(GRID), **options)  # type: ignore[arg-type]


def test_invalid_program_is_a_solve_error() -> None:
    with pytest.raises(SolveError, match="not valid clingo input"):
        solve_program(walk(GRID).add("step", "this is not asp"))


def test_program_without_query_external_is_a_solve_error() -> None:
    program = Program().add("base", WALK_BASE + CYCLE).add("step", WALK_STEP)
    with pytest.raises(SolveError, match="query"):
        solve_program(program)


# --------------------------------------------------------------------------- static goals


def _fluent(name: str) -> Signature:
    return Signature(name, SymbolKind.FLUENT, (), ())


STUCK_THEORY = Theory(
    path="<stuck>",
    source=TheoryFile("<stuck>", ()),
    sorts=(),
    constants=(),
    symbols=(_fluent("a"), _fluent("b"), Signature("flip", SymbolKind.ACTION, (), ())),
    rigid_facts=(),
    poss=(),
    ssas=(),
    effects=(),
    init_true=(),
    init_values=(),
    constraints=(),
    goals=(),
)
# A counter 0..99 that `tick` advances (a long loop-free run) and the fluent b that nothing
# changes. The theory object above only tells the solver which fluents are static.
COUNTER_BASE = "#external loopfree.\naction(tick). fluent(b).\nval(c,0,0).\n"
COUNTER_STEP = """\
{ occurs(A,t) : action(A) } = 1.
val(c,(V+1)\\100,t) :- val(c,V,t-1), occurs(tick,t).
holds(b,t) :- holds(b,t-1).
"""
COUNTER_CHECK = "#external query(t).\ngoal(t) :- holds(b,t).\n:- query(t), not goal(t).\n"


def test_static_goal_false_in_s0_is_unsolvable_without_search() -> None:
    program = (Program().add("base", COUNTER_BASE).add("step", COUNTER_STEP)
               .add("check", COUNTER_CHECK))
    goal = Atom(App("b", kind=SymbolKind.FLUENT))
    result = solve_program(program, STUCK_THEORY, goal=goal, loop_check=False)
    assert result.status is Status.UNSOLVABLE
    assert result.stats.horizon == 0
    assert "no action can change (b)" in result.reason
    assert dict(result.stats.extra)["static_goal"] is True
    # Without the theory the solver cannot know: it searches up to the horizon.
    blind = solve_program(program, max_horizon=5, loop_check=False)
    assert blind.status is Status.NO_PLAN_WITHIN_HORIZON


def test_static_goal_with_min_horizon() -> None:
    program = (Program().add("base", COUNTER_BASE).add("step", COUNTER_STEP)
               .add("check", COUNTER_CHECK))
    goal = Atom(App("b", kind=SymbolKind.FLUENT))
    result = solve_program(program, STUCK_THEORY, goal=goal, min_horizon=3, loop_check=False)
    assert result.status is Status.UNSOLVABLE


def test_static_goal_true_in_s0_is_solvable() -> None:
    program = (Program().add("base", COUNTER_BASE + "holds(b,0).").add("step", COUNTER_STEP)
               .add("check", COUNTER_CHECK))
    goal = Atom(App("b", kind=SymbolKind.FLUENT))
    result = solve_program(program, STUCK_THEORY, goal=goal, min_horizon=3)
    assert result.status is Status.PLAN_FOUND
    assert result.plan == ("tick", "tick", "tick")


def test_static_goal_fluents() -> None:
    goal_b = Atom(App("b", kind=SymbolKind.FLUENT))
    goal_a = Atom(App("a", kind=SymbolKind.FLUENT))
    assert static_goal_fluents(STUCK_THEORY, goal_b) == ("b",)
    assert static_goal_fluents(STUCK_THEORY, BoolConst(False)) == ()
    assert changeable_fluents(STUCK_THEORY) == frozenset()
    flip = EffectAxiom(App("flip", kind=SymbolKind.ACTION), (Effect(App("a")),))
    theory = replace(STUCK_THEORY, effects=(flip,))
    assert changeable_fluents(theory) == frozenset({"a"})
    assert static_goal_fluents(theory, goal_a) is None
    assert static_goal_fluents(theory, Not(And((goal_b, goal_a)))) is None
    assert static_goal_fluents(theory, Not(goal_b)) == ("b",)


# --------------------------------------------------------------------------- decoder


def test_decode_plan_orders_by_step_and_prints_sc_syntax() -> None:
    symbols = [clingo.parse_term(s) for s in
               ("occurs(goto(-1),3)", "holds(p,1)", "occurs(move(d,table),1)", "occurs(wait,2)")]
    assert decode_plan(symbols) == ("move(d,table)", "wait", "goto(-1)")
    assert decode_plan([], 0) == ()


def test_decode_plan_rejects_gaps_and_double_actions() -> None:
    with pytest.raises(SolveError, match="step 2"):
        decode_plan([clingo.parse_term("occurs(a,1)"), clingo.parse_term("occurs(a,3)")])
    with pytest.raises(SolveError, match="several actions"):
        decode_plan([clingo.parse_term("occurs(a,1)"), clingo.parse_term("occurs(b,1)")])


def test_decode_state_reads_holds_and_val_at_one_step() -> None:
    symbols = [clingo.parse_term(s) for s in
               ("holds(on(a,b),2)", "holds(locked,2)", "holds(on(b,c),1)",
                "val(floor,3,2)", "val(holder(b1),hand,2)", "val(floor,1,1)")]
    state = decode_state(symbols, 2)
    assert state.true == frozenset({("on", ("a", "b")), ("locked", ())})
    assert state.value_map() == {("floor", ()): 3, ("holder", ("b1",)): "hand"}
    with pytest.raises(SolveError, match="two values"):
        decode_state(symbols + [clingo.parse_term("val(floor,4,2)")], 2)


# --------------------------------------------------------------------------- real theories

HAVE_PIPELINE = all(
    importlib.util.find_spec(name) is not None
    for name in ("sitcalc.language.parse", "sitcalc.check", "sitcalc.compile")
)
needs_pipeline = pytest.mark.skipif(not HAVE_PIPELINE, reason="parser/checker/compiler absent")

LIGHTS = """\
sort lamp = {l1, l2, l3}.
fluent on(lamp).
action toggle(lamp).
toggle(L) causes on(L) if ~on(L).
toggle(L) causes ~on(L) if on(L).
initially ~on(L).
goal on(l1) & on(l2).
"""
# A counter to 3 and a lamp that `inc` switches off and that cannot be lit at 3. The
# relaxation (which never switches off) reaches the goal; the 7 reachable states do not.
COUNTER = """\
sort n = 0..3.
fluent count : n.
fluent lit.
action inc.
action light.
poss(inc, S) <-> count < 3.
poss(light, S) <-> count < 3 & ~lit.
inc causes count = count + 1 & ~lit.
light causes lit.
initially count = 0.
goal count = 3 & lit.
"""
LADDER = """\
sort n = 0..40.
fluent count : n.
action inc.
poss(inc, S) <-> count < 40.
inc causes count = count + 1.
initially count = 0.
goal count = 30.
"""
FRAME_ONLY = """\
fluent b.
fluent c.
action flip.
flip causes c if ~c.
flip causes ~c if c.
b(do(A, S)) <-> b(S).
fluent level : 0..2.
level(do(A, S)) = Y <-> level(S) = Y.
initially level = 0.
goal b | level = 2.
"""


def load(text: str, file: str = "test.sc") -> Theory:
    from sitcalc.check import check
    from sitcalc.language.parse import parse_text

    return check(parse_text(text, file))


@needs_pipeline
def test_theory_shortest_plan_and_goal_text() -> None:
    from sitcalc.solving.solver import solve

    theory = load(LIGHTS)
    result = solve(theory)
    assert result.status is Status.PLAN_FOUND and result.horizon == 2
    assert sorted(result.plan or ()) == ["toggle(l1)", "toggle(l2)"]
    other = solve(theory, "?- on(l3) & ~on(l1).")
    assert other.status is Status.PLAN_FOUND and other.plan == ("toggle(l3)",)


@needs_pipeline
def test_theory_models_and_min_horizon() -> None:
    from sitcalc.solving.solver import solve

    theory = load(LIGHTS)
    result = solve(theory, models=5)
    assert set(result.plans) == {("toggle(l1)", "toggle(l2)"), ("toggle(l2)", "toggle(l1)")}
    later = solve(theory, "on(l1) & on(l2) & ~on(l3)", min_horizon=3)
    assert later.status is Status.PLAN_FOUND
    assert later.horizon == 4  # two toggles, or four: parity forbids length 3
    assert [s.horizon for s in later.stats.steps] == [3, 4]


@needs_pipeline
def test_theory_unsolvable_by_the_loop_free_test() -> None:
    from sitcalc.solving.solver import solve

    result = solve(load(COUNTER))
    assert result.status is Status.UNSOLVABLE, result.reason
    assert result.stats.horizon == 7  # the longest execution has 6 actions
    assert "relaxed_unreachable" not in dict(result.stats.extra)
    within = solve(load(COUNTER), max_horizon=6)
    assert within.status is Status.NO_PLAN_WITHIN_HORIZON


@needs_pipeline
def test_theory_unsolvable_by_relaxed_reachability() -> None:
    from sitcalc.solving.solver import solve

    theory = load("fluent a. fluent b. action flip. flip causes a. goal b.\n")
    result = solve(theory)
    assert result.status is Status.UNSOLVABLE
    assert dict(result.stats.extra).get("relaxed_unreachable") is True
    assert result.stats.steps == ()  # decided before any solve call


@needs_pipeline
def test_theory_unsolvable_by_the_static_goal_test() -> None:
    from sitcalc.compile import compile_theory

    theory = load(FRAME_ONLY)
    assert changeable_fluents(theory) == frozenset({"c"})  # b's SSA is the frame axiom
    assert static_goal_fluents(theory, theory.goals[0].formula) == ("b", "level")
    program = compile_theory(theory)
    # Without the compiler's relaxed reachability the static-goal test must decide alone.
    base = "\n".join(line for line in program.part_text("base").splitlines()
                     if not line.startswith("goal_reachable"))
    bare = Program(base=(base,), step=program.step, check=program.check)
    goal = theory.goals[0].formula
    result = solve_program(bare, theory, goal=goal, loop_check=False)
    assert result.status is Status.UNSOLVABLE
    assert dict(result.stats.extra)["static_goal"] is True
    # Without the goal the program was compiled with, the test is not run.
    blind = solve_program(bare, theory, loop_check=False, max_horizon=3)
    assert blind.status is Status.NO_PLAN_WITHIN_HORIZON


@needs_pipeline
def test_theory_timeout_and_no_plan_within_horizon() -> None:
    from sitcalc.solving.solver import solve

    theory = load(LADDER)
    assert solve(theory, max_horizon=10).status is Status.NO_PLAN_WITHIN_HORIZON
    assert solve(theory, timeout=1e-4).status is Status.TIMEOUT
    found = solve(theory)
    assert found.status is Status.PLAN_FOUND and found.horizon == 30
    assert found.plan == ("inc",) * 30


@needs_pipeline
def test_theory_stats() -> None:
    from sitcalc.solving.solver import solve

    result = solve(load(LIGHTS))
    stats = result.stats
    assert stats.horizon == 2 and len(stats.steps) == 3
    assert stats.ground_rules > 0 and stats.atoms > 0
    assert dict(stats.extra)["loopfree_external"] is True


# --------------------------------------------------------------------------- the planner object

# At horizon 2 only (the shortest plan's), a pigeonhole problem (13 -> 12) that clingo cannot
# refute in the tests' lifetime; every other horizon is easy.
HARD_AT_2 = """\
1 { in(P,H,t) : h(H) } 1 :- p(P), query(t), t = 2.
:- h(H), query(t), t = 2, 2 { in(P,H,t) : p(P) }.
"""


def hard_walk() -> Program:
    return walk(CYCLE + "target(c). p(1..13). h(1..12).").add("check", HARD_AT_2)


def test_planner_search_resumes_on_the_same_control() -> None:
    planner = IncrementalPlanner(walk(CYCLE + "target(d)."))
    first = planner.search(2)
    assert first.status is Status.NO_PLAN_WITHIN_HORIZON
    assert first.reason == "no plan of length 0..2"
    control = planner.session.ctl
    again = planner.search(50)  # from horizon 3 on; 0..2 stay refuted
    assert planner.session.ctl is control
    whole = solve_program(walk(CYCLE + "target(d)."))
    assert (again.status, again.reason, again.stats.horizon) == (
        whole.status, whole.reason, whole.stats.horizon)
    assert [s.horizon for s in again.stats.steps] == [0, 1, 2, 3]
    assert dict(again.stats.extra)["loopfree_horizon"] == 3
    assert planner.ground_log == ["base", "check(0)", "step(1)", "check(1)", "step(2)",
                                  "check(2)", "step(3)", "check(3)"]


def test_planner_step_after_a_plan_and_search_after_step() -> None:
    planner = IncrementalPlanner(walk(CYCLE + "target(c)."))
    found = planner.search()
    assert found.status is Status.PLAN_FOUND and found.horizon == 2
    assert planner.step().reason == "no plan of length 3"
    assert planner.active == 3 and planner.grounded_steps == 3
    assert planner.step().status is Status.NO_PLAN_WITHIN_HORIZON
    later = planner.step()
    assert later.status is Status.PLAN_FOUND and later.horizon == 5
    assert later.plan == ("move(a,b)", "move(b,c)", "move(c,a)", "move(a,b)", "move(b,c)")
    resumed = planner.search(20)  # the shortest plan longer than 5
    assert resumed.status is Status.PLAN_FOUND and resumed.horizon == 8
    assert len(set(planner.ground_log)) == len(planner.ground_log)  # nothing ground twice
    assert planner.grounded_checks == tuple(range(9))
    with pytest.raises(SolveError, match="behind"):
        planner.solve_at(4)


def test_planner_solve_at_grounds_only_what_the_horizon_needs() -> None:
    planner = IncrementalPlanner(walk(GRID))
    result = planner.solve_at(4, models=10)
    assert result.status is Status.PLAN_FOUND and len(result.plans) == 6
    assert planner.ground_log == ["base", "step(1)", "step(2)", "step(3)", "step(4)", "check(4)"]
    assert planner.advance() == 5
    assert planner.ground_log[-2:] == ["step(5)", "check(5)"]
    resumed = planner.search(5)  # 5 was ground, not solved; 0..3 were never searched
    assert resumed.status is Status.NO_PLAN_WITHIN_HORIZON
    assert resumed.reason == ("no plan of length 5..5; every execution of length 5 or more "
                              "revisits a state (a plan without loops would be shorter than 5)")


def test_planner_next_plan_until_exhausted_without_grounding() -> None:
    planner = IncrementalPlanner(walk(GRID))
    seen = list(planner.search().plans)
    log = list(planner.ground_log)
    while True:
        more = planner.next_plan(models=2)
        if more.status is not Status.PLAN_FOUND:
            break
        assert more.horizon == 4 and 1 <= len(more.plans) <= 2
        seen.extend(more.plans)
    assert len(seen) == len(set(seen)) == 6  # every monotone path once
    assert more.status is Status.NO_PLAN_WITHIN_HORIZON
    assert more.reason == "no more plans of length 4 (6 shown)"
    assert planner.next_plan().reason == "no more plans of length 4 (6 shown)"
    assert planner.ground_log == log  # blocking goes through the backend, no grounding
    assert sorted(planner.plans) == sorted(seen)


def test_planner_blocked_plans_do_not_reach_other_horizons() -> None:
    planner = IncrementalPlanner(walk(CYCLE + "target(a)."))
    assert planner.search().plans == ((),)
    assert planner.next_plan().status is Status.NO_PLAN_WITHIN_HORIZON  # one empty plan
    for _ in range(2):
        assert planner.step().status is Status.NO_PLAN_WITHIN_HORIZON
    assert planner.step().plan == ("move(a,b)", "move(b,c)", "move(c,a)")


def test_planner_next_plan_needs_a_horizon_and_unsolvable_is_kept() -> None:
    planner = IncrementalPlanner(walk(CYCLE + "target(d)."))
    with pytest.raises(SolveError, match="no horizon solved yet"):
        planner.next_plan()
    assert planner.search().status is Status.UNSOLVABLE
    assert planner.step().status is Status.UNSOLVABLE  # proven: no horizon has a plan


def test_planner_ctrl_c_cancels_the_solve_and_the_planner_stays_usable() -> None:
    import _thread
    import threading
    import time

    planner = IncrementalPlanner(hard_walk())
    timer = threading.Timer(0.3, _thread.interrupt_main)  # Ctrl-C, as a terminal sends it
    start = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            planner.search()  # 0 and 1 refuted; horizon 2: the pigeonhole problem
    finally:
        timer.cancel()
    assert time.perf_counter() - start >= 0.3  # (the Ctrl-C came from the timer)
    assert planner.interrupted == 2 and planner.active == 2
    # query(2) is false again: horizon 3 is easy, on the same control, nothing ground twice
    assert planner.step(timeout=10).reason == "no plan of length 3"
    assert planner.interrupted is None
    assert planner.step(timeout=10).status is Status.NO_PLAN_WITHIN_HORIZON
    assert planner.step(timeout=10).plan == ("move(a,b)", "move(b,c)", "move(c,a)",
                                             "move(a,b)", "move(b,c)")
    assert len(set(planner.ground_log)) == len(planner.ground_log)


def test_planner_timeout_of_one_operation_and_of_the_planner() -> None:
    planner = IncrementalPlanner(hard_walk())
    result = planner.solve_at(2, timeout=0.2)
    assert result.status is Status.TIMEOUT
    assert result.reason == "time-out after 0.2 s at horizon 2 while solving"
    assert planner.step(timeout=10).status is Status.NO_PLAN_WITHIN_HORIZON  # usable again
    whole = IncrementalPlanner(hard_walk(), timeout=0.3)
    stopped = whole.search()  # the planner's own deadline, from construction
    assert stopped.status is Status.TIMEOUT and "time-out after 0.3 s" in stopped.reason
    assert whole.search(timeout=10).status is Status.TIMEOUT  # still bounded by the planner's
    with pytest.raises(SolveError, match="timeout"):
        planner.step(timeout=0)


def test_loop_free_tests_stay_within_their_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    """The budget counts clasp's conflicts and choices, not seconds: the same program gets
    the same tests and the same answer however loaded the machine (issue 25: one thread
    answered UNSOLVABLE at 47, at 48, or NO_PLAN_WITHIN_HORIZON)."""
    import sitcalc.solving.horizons as horizons
    import sitcalc.solving.solver as solver

    # the clock is not read for the budget: seconds that grow without end change nothing
    monkeypatch.setattr(solver.SolveOutcome, "seconds", property(lambda self: 1e9,
                                                                 lambda self, v: None))
    assert solve_program(walk(CYCLE + "target(d)."), max_horizon=6).status is Status.UNSOLVABLE

    monkeypatch.setattr(horizons, "LOOP_BUDGET", 0.0)
    monkeypatch.setattr(horizons, "LOOP_SLACK", -1)
    # no budget at all (below any effort, even none): only the test at horizon 0 runs
    result = solve_program(walk(CYCLE + "target(d)."), max_horizon=6)
    extra = dict(result.stats.extra)
    assert extra["loopfree_checks"] == 1
    assert extra["loopfree_skipped"] == 6  # horizons 1..6; horizon 0 is always tested
    assert result.status is Status.NO_PLAN_WITHIN_HORIZON  # sound: only the proof is lost
    monkeypatch.setattr(horizons, "LOOP_SLACK", 1e9)
    assert solve_program(walk(CYCLE + "target(d)."), max_horizon=6).status is Status.UNSOLVABLE


def test_keep_atoms_returns_the_plans_model_atoms() -> None:
    result = solve_program(walk(CYCLE + "target(c)."), keep_atoms=("holds",))
    assert result.plan == ("move(a,b)", "move(b,c)")
    (atoms,) = result.atoms
    assert set(atoms) == {"holds(at(a),0)", "holds(at(b),1)", "holds(at(c),2)"}
    assert solve_program(walk(CYCLE + "target(c).")).atoms == ()


# --------------------------------------------------------------------------- idle_end


def _idle_solve(text: str, **options: object) -> object:
    from sitcalc.compile import compile_theory
    from sitcalc.solving.solver import goal_formula, solve_program

    theory = load(text)
    return solve_program(compile_theory(theory), theory, goal=goal_formula(theory),
                         idle_end=True, **options)


@needs_pipeline
def test_idle_end_skips_ahead_and_then_proves_the_plan_shortest() -> None:
    result = _idle_solve(LADDER)
    assert result.status is Status.PLAN_FOUND
    assert result.horizon == 30 and result.plan == ("inc",) * 30
    # query(t) asks for at most t steps: every other horizon up to the plan, then 29, which
    # refutes all shorter ones at once
    assert [(s.horizon, s.result) for s in result.stats.steps] == \
        [(t, "UNSAT") for t in range(0, 30, 2)] + [(30, "SAT"), (29, "UNSAT")]


@needs_pipeline
def test_idle_end_plan_shorter_than_the_horizon_that_found_it() -> None:
    three = LIGHTS.replace("goal on(l1) & on(l2).", "goal on(l1) & on(l2) & on(l3).")
    result = _idle_solve(three)
    assert result.status is Status.PLAN_FOUND and result.horizon == 3
    assert sorted(result.plan or ()) == ["toggle(l1)", "toggle(l2)", "toggle(l3)"]
    horizons = [s.horizon for s in result.stats.steps]
    assert horizons[:3] == [0, 2, 4]  # 4 overshoots the optimum; its model has 3 or 4 steps


@needs_pipeline
def test_idle_end_min_horizon_is_a_vouched_lower_bound() -> None:
    result = _idle_solve(LADDER, min_horizon=30)
    assert result.status is Status.PLAN_FOUND and result.horizon == 30
    assert [s.horizon for s in result.stats.steps] == [30]  # 29 is below the bound


@needs_pipeline
def test_idle_end_unsolvable_and_no_plan_within_horizon() -> None:
    result = _idle_solve(COUNTER)
    assert result.status is Status.UNSOLVABLE, result.reason
    assert "no loop-free execution of length" in result.reason
    within = _idle_solve(COUNTER, max_horizon=6)
    assert within.status is Status.NO_PLAN_WITHIN_HORIZON
    assert within.reason.startswith("no plan of length 0..6")


@needs_pipeline
def test_idle_end_time_out_after_a_plan_returns_it_unproven(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # the deadline falls while a plan found is being proven shortest: TIMEOUT, with that plan
    from sitcalc.solving.solver import IncrementalPlanner, SolveOutcome

    real = IncrementalPlanner._solve_query
    found: list[int] = []

    def solve_query(self: IncrementalPlanner, t: int, models: int,
                    deadline: float | None) -> SolveOutcome:
        if found:  # the search after the first plan never ends in time
            return SolveOutcome("UNKNOWN", timed_out=True)
        outcome = real(self, t, models, deadline)
        if outcome.result == "SAT":
            found.append(t)
        return outcome

    monkeypatch.setattr(IncrementalPlanner, "_solve_query", solve_query)
    result = _idle_solve(LADDER, min_horizon=20, timeout=60)
    assert found == [30]
    assert result.status is Status.TIMEOUT
    assert result.horizon == 30 and result.plan == ("inc",) * 30
    assert result.reason.endswith("the plan below has 30 steps and is not proven shortest "
                                  "(no plan has 28 steps or fewer)"), result.reason
    assert result.to_json()["plan"] == ["inc"] * 30


@needs_pipeline
def test_idle_end_refuses_what_it_cannot_do() -> None:
    from sitcalc.compile import compile_theory

    with pytest.raises(SolveError, match="idle_end needs a program"):
        IncrementalPlanner(walk(CYCLE), idle_end=True)
    planner = IncrementalPlanner(compile_theory(load(LIGHTS)), idle_end=True)
    with pytest.raises(SolveError, match="models must be 1"):
        planner.search(models=2)
    with pytest.raises(SolveError, match="solve_at is not available"):
        planner.solve_at(2)
    assert planner.search().horizon == 2
    with pytest.raises(SolveError, match="searches once"):
        planner.search()


@needs_pipeline
def test_loop_rules_are_ground_only_once_the_termination_test_runs() -> None:
    from sitcalc.compile import compile_theory
    from sitcalc.solving.solver import goal_formula

    theory = load(LADDER)
    program = compile_theory(theory)
    assert "differs(S,t)" in program.part_text("loop")
    assert "differs" not in program.part_text("step")
    # idle_end from a bound of 20: query(20), 22, ... refuted; the first termination test is
    # due at 40, and the plan (30) is found before, so loop(t) is never ground
    planner = IncrementalPlanner(program, theory, goal=goal_formula(theory), min_horizon=20,
                                 idle_end=True)
    result = planner.search()
    assert result.status is Status.PLAN_FOUND and result.horizon == 30
    assert not [part for part in planner.ground_log if part.startswith("loop")]
    extra = dict(result.stats.extra)
    assert extra["loopfree_checks"] == 0 and extra["loopfree_ground_seconds"] == 0
    # with a bound of 4 the plan (30) is beyond twice the bound: the test at 8 grounds
    # loop(1..8) at once, and every later step brings its own loop(t)
    planner = IncrementalPlanner(program, theory, goal=goal_formula(theory), min_horizon=4,
                                 idle_end=True)
    result = planner.search()
    assert result.status is Status.PLAN_FOUND and result.horizon == 30
    log = planner.ground_log
    first = log.index("loop(1)")
    assert log[first - 1] == "check(8)" and not [p for p in log[:first] if "loop" in p]
    assert log[first:first + 8] == [f"loop({k})" for k in range(1, 9)]
    assert sorted(int(p[5:-1]) for p in log if p.startswith("loop")) == \
        list(range(1, planner.grounded_steps + 1))
    extra = dict(result.stats.extra)
    assert extra["loopfree_checks"] == 2 and extra["loopfree_ground_seconds"] > 0  # 8 and 16
    # exact horizons test after every refuted horizon: loop(t) is ground as part of step(t)
    planner = IncrementalPlanner(program, min_horizon=3)
    result = planner.search(5)
    assert result.status is Status.NO_PLAN_WITHIN_HORIZON
    assert not [p for p in planner.ground_log if "loop" in p]
    assert dict(result.stats.extra)["loopfree_checks"] == 3


@needs_pipeline
def test_loop_rules_stop_at_their_limit_and_the_tests_with_them(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from sitcalc.solving import horizons

    # COUNTER has no plan; with idle_end the test at 2 proves it (below, unlimited)
    assert _idle_solve(COUNTER).status is Status.UNSOLVABLE
    # a limit below what loop(1..2) would have: no test runs, nothing of loop(t) is ground,
    # and the search ends at its horizon, unproven (skipping a test is sound)
    monkeypatch.setattr(horizons, "LOOP_RULES_LIMIT", 1)
    result = _idle_solve(COUNTER, max_horizon=12)
    assert result.status is Status.NO_PLAN_WITHIN_HORIZON
    extra = dict(result.stats.extra)
    assert extra["loopfree_checks"] == 1  # horizon 0 (no loop rules there)
    assert extra["loopfree_skipped"] > 0 and extra["loopfree_ground_seconds"] == 0
    # a limit reached after the first test: loop(t) stops growing, and no test follows
    theory = load(COUNTER)
    from sitcalc.compile import compile_theory

    planner = IncrementalPlanner(compile_theory(theory), idle_end=True)
    per_pair = planner._loop_rules(1)  # the estimate for one pair of states
    monkeypatch.setattr(horizons, "LOOP_RULES_LIMIT", 3 * per_pair)  # loop(1..2) only
    result = planner.search(12)
    loops = [part for part in planner.ground_log if part.startswith("loop")]
    assert loops == ["loop(1)", "loop(2)"]
    assert result.status is Status.NO_PLAN_WITHIN_HORIZON


@needs_pipeline
def test_a_deadline_while_grounding_the_loop_rules_is_a_timeout(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from sitcalc.compile import compile_theory
    from sitcalc.solving import solver

    theory = load(COUNTER)
    planner = IncrementalPlanner(compile_theory(theory), theory, goal=solver.goal_formula(theory),
                                 idle_end=True, timeout=60)
    ground = solver.Session.ground

    def slow_loops(self: solver.Session, parts: object, *, deadline: float | None = None
                   ) -> float:
        if any(name == "loop" for name, _ in parts):  # type: ignore[attr-defined]
            self.abandoned = "a grounding step ran out of time"  # as Session.ground does
            raise solver.GroundingTimeout("the deadline passed")
        return ground(self, parts, deadline=deadline)  # type: ignore[arg-type]

    monkeypatch.setattr(solver.Session, "ground", slow_loops)
    result = planner.search(10)
    assert result.status is Status.TIMEOUT
    assert "grounding the loop-freedom rules for the termination test" in result.reason
    with pytest.raises(SolveError, match="cannot be used"):
        planner.search(10)


def test_decode_plan_with_idle_end() -> None:
    symbols = [clingo.parse_term(s) for s in ("occurs(a,1)", "occurs(b,2)", "occurs(c,5)")]
    # step 5 is after the horizon: it belongs to no plan
    assert decode_plan(symbols, 3, idle_end=True) == ("a", "b")
    assert decode_plan([], 4, idle_end=True) == ()
    with pytest.raises(SolveError, match="idle step 2 before an action"):
        decode_plan([clingo.parse_term("occurs(a,1)"), clingo.parse_term("occurs(b,3)")], 3,
                    idle_end=True)


@needs_pipeline
def test_idle_end_static_goal_test_with_a_lower_bound() -> None:
    # the static-goal test reads horizon 0 even when the caller's bound is 3, and refuting 0
    # must not lower the bound
    from sitcalc.compile import compile_theory

    theory = load(FRAME_ONLY)
    program = compile_theory(theory)
    # without the compiler's relaxed reachability, which would decide first
    base = "\n".join(line for line in program.part_text("base").splitlines()
                     if not line.startswith("goal_reachable"))
    bare = Program(base=(base,), step=program.step, check=program.check)
    result = solve_program(bare, theory, goal=theory.goals[0].formula, idle_end=True,
                           min_horizon=3, loop_check=False)
    assert result.status is Status.UNSOLVABLE, result.reason
    assert dict(result.stats.extra)["static_goal"] is True
    assert [s.horizon for s in result.stats.steps] == [0]


def test_ctrl_c_inside_clingos_solve_call_leaves_a_usable_planner(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The issue's `RuntimeError: Program updates not supported!`: a Ctrl-C that lands
    inside `ctl.solve(async_=True)`, after clingo started solving but before the handle
    reached the caller, left the control solving, and releasing the query failed. Now the
    solve is cancelled and closed first, and the planner stays usable."""
    import signal

    import clingo.control

    wrap = clingo.control.SolveHandle

    def handle_then_ctrl_c(rep: object, data: object) -> object:
        signal.raise_signal(signal.SIGINT)  # Ctrl-C, as the terminal sends it
        return wrap(rep, data)

    planner = IncrementalPlanner(hard_walk())
    monkeypatch.setattr(clingo.control, "SolveHandle", handle_then_ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        planner.search()
    monkeypatch.setattr(clingo.control, "SolveHandle", wrap)
    assert planner.interrupted == 0
    assert planner.step(timeout=10).status is Status.NO_PLAN_WITHIN_HORIZON
