"""The REPL (`cpmp repl`): every command and query kind driven through piped input, the
multi-shot reuse of the grounded program by :step and :next, and one run in a real terminal
(a pty) with completion, Ctrl-C during a solve and Ctrl-D."""

from __future__ import annotations

import argparse
import io
import os
import re
import select
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from sample_theories import LIGHTS

import sitcalc
from sitcalc.language.ast import Formula
from sitcalc.solving.result import Result, Stats, Status
from sitcalc.tools.repl import (
    Repl,
    history_path,
    main,
    open_world_plugin,
    register,
    run,
)
from sitcalc.tools.repl_text import is_complete, ranges_text, strip_comments

ROOT = Path(__file__).resolve().parent.parent
PHONE = ROOT / "examples" / "phone" / "phone.sc"


STUCK = """\
fluent a.
fluent b.
action flip.
flip causes a.
goal b.
"""

# 11 pigeons, 10 holes, one put a step: no plan of length 11, and clingo needs far longer
# than this test waits to find that out.
PIGEONS = """\
sort pigeon = 1..11.
sort hole = 1..10.
fluent at(pigeon, hole).
action put(pigeon, hole).
poss(put(P, H), S) <-> ~exists G: hole. at(P, G, S).
put(P, H) causes at(P, H).
always forall H: hole. ~exists P, Q: pigeon. P != Q & at(P, H) & at(Q, H).
"""


@pytest.fixture
def lights(tmp_path: Path) -> Path:
    path = tmp_path / "lights.sc"
    path.write_text(LIGHTS)
    return path


def session(script: str, *argv: str | Path, **kw: Any) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main([str(a) for a in argv], stdin=io.StringIO(script), stdout=out, stderr=err,
                **kw)
    return code, out.getvalue(), err.getvalue()


def new_repl(theory: Path | None = None) -> Repl:
    repl = Repl(io.StringIO(), io.StringIO())
    if theory is not None:
        repl.load(str(theory))
    return repl


def feed(repl: Repl, line: str) -> tuple[bool, str, str]:
    """One line through the REPL; what it printed since the last call."""
    assert isinstance(repl.out, io.StringIO) and isinstance(repl.err, io.StringIO)
    repl.out.seek(0)
    repl.out.truncate()
    repl.err.seek(0)
    repl.err.truncate()
    ok = repl.execute(line, repl.read_line(line))
    return ok, repl.out.getvalue(), repl.err.getvalue()


def plans_in(out: str) -> list[list[str]]:
    """The plans printed, one list of actions each."""
    plans: list[list[str]] = []
    for line in out.splitlines():
        if line.startswith("PLAN_FOUND") or line.startswith("plan "):
            if line.startswith("plan ") or "plans" not in line:
                plans.append([])
        match = re.fullmatch(r"  \d+\. (.+)", line)
        if match:
            plans[-1].append(match.group(1))
    return plans


# --------------------------------------------------------------------------- queries


def test_plan_query_is_a_shortest_plan_like_solve(lights: Path) -> None:
    code, out, err = session("?- on(l1) & on(l2).\n", lights)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == "PLAN_FOUND (horizon 2)"
    assert sorted(lines[1:]) == ["  1. toggle(l1)", "  2. toggle(l2)"] or sorted(
        lines[1:]) == ["  1. toggle(l2)", "  2. toggle(l1)"]
    expected = sitcalc.solve(sitcalc.load(lights), "on(l1) & on(l2)")
    assert expected.horizon == 2


def test_plan_queries_agree_with_the_solver_on_the_phone() -> None:
    code, out, _ = session("?- called(num_a) & called(num_b).\n:solve\n", PHONE)
    assert code == 0
    heads = [line for line in out.splitlines() if line.startswith("PLAN_FOUND")]
    theory = sitcalc.load(PHONE)
    assert heads == [
        f"PLAN_FOUND (horizon {sitcalc.solve(theory, 'called(num_a) & called(num_b)').horizon})",
        f"PLAN_FOUND (horizon {sitcalc.solve(theory).horizon})",
    ]
    for plan in plans_in(out):
        text = ", ".join(plan)
        assert sitcalc.query(theory, f"legal(do([{text}], s0))").answer


def test_unsolvable_and_no_plan_statuses_agree_with_the_solver(tmp_path: Path,
                                                                lights: Path) -> None:
    stuck = tmp_path / "stuck.sc"
    stuck.write_text(STUCK)
    code, out, _ = session(":solve\n?- a.\n:horizon auto 0\n?- a.\n", stuck)
    assert code == 0
    lines = out.splitlines()
    relaxed = sitcalc.solve(sitcalc.load(stuck))
    assert relaxed.status is Status.UNSOLVABLE
    assert lines[0] == f"UNSOLVABLE: {relaxed.reason}"
    assert lines[1:4] == ["PLAN_FOUND (horizon 1)", "  1. flip", "horizon: auto (0..0)"]
    assert lines[4] == "NO_PLAN_WITHIN_HORIZON: no plan of length 0..0"

    # relaxed-reachable but never true: refuted by the loop-free test at horizon 4
    code, out, _ = session("?- on(l1) & ~on(l1).\n", lights)
    loopfree = sitcalc.solve(sitcalc.load(lights), "on(l1) & ~on(l1)")
    assert loopfree.status is Status.UNSOLVABLE and "loop-free" in loopfree.reason
    assert out == f"UNSOLVABLE: {loopfree.reason}\n"


def test_holds_and_legal_answer_with_the_reason_as_the_cli_does() -> None:
    script = (
        "?- holds(pressed(key1), do([push(key1)], s0)).\n"
        "?- holds(~locked, do([push(key1)], s0)).\n"
        "?- legal(do([push(key1), push(key2), push(unlock)], s0)).\n"
        "?- legal(do([push(key1), push(num_a)], s0)).\n"
        "?- holds(called(num_a), do([push(num_a)], s0)).\n"
    )
    code, out, err = session(script, PHONE)
    assert code == 0, err
    assert out.splitlines() == [
        "true",
        "false",
        "true",
        "false (action 1, push(num_a): precondition)",
        "false (action 0, push(num_a): not executable: precondition)",
    ]


def test_query_errors_point_at_the_typed_column() -> None:
    code, out, err = session(":time off\n?- holds(pressed(kee1), do([], s0)).\n", PHONE)
    assert code == 0
    lines = err.splitlines()
    assert lines[0].startswith("<input>:2:")
    column = int(lines[0].split(":")[2])
    assert lines[1] == "    ?- holds(pressed(kee1), do([], s0))."
    assert lines[2] == "    " + " " * (column - 1) + "^"
    assert lines[1][4 + column - 1:].startswith("kee1")


def test_multiline_query_and_statement(lights: Path) -> None:
    script = "?- on(l1)\n   & on(l2).\nfluent\n  broken.\n?- holds(broken,\n do([], s0)).\n"
    code, out, err = session(script, lights)
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == "PLAN_FOUND (horizon 2)"
    assert lines[3:] == ["ok", "false"]


# --------------------------------------------------------------------------- statements


def test_statements_extend_the_theory(lights: Path) -> None:
    script = (
        "sort lamp2 = {l3}.\n"
        "fluent lit(lamp2).\n"
        "action strike(lamp2).  strike(X) causes lit(X).\n"
        "?- lit(l3).\n"
        ":show strike\n"
    )
    code, out, err = session(script, lights)
    assert code == 0, err
    lines = out.splitlines()
    assert lines[:3] == ["ok", "ok", "ok"]
    assert lines[3:5] == ["PLAN_FOUND (horizon 1)", "  1. strike(l3)"]
    assert lines[5] == "action strike(lamp2).   % <input>:3"
    assert lines[6] == "strike(X) causes lit(X).   % <input>:3"


def test_statement_error_has_a_caret_and_leaves_the_theory_unchanged(lights: Path) -> None:
    script = (
        "fluent broken.\n"
        "toggle(L) causes brokn.\n"
        "fluent f(.\n"
        ":stats\n"
        "?- broken.\n"
    )
    code, out, err = session(script, lights)
    assert code == 0
    assert err.splitlines() == [
        "<input>:2:18: error: unknown symbol brokn; did you mean broken?",
        "    toggle(L) causes brokn.",
        "                     ^",
        "<input>:3:10: error: unexpected '.', expected '{', a name or an integer",
        "    fluent f(.",
        "             ^",
    ]
    assert "1 typed statement" in out
    assert "UNSOLVABLE" in out  # broken exists, but nothing causes it


def test_a_rejected_statement_is_not_kept(lights: Path) -> None:
    repl = new_repl(lights)
    before = repl.theory
    ok, _, err = feed(repl, "initially on(l3).")
    assert not ok and "l3" in err
    assert repl.theory is before and repl.typed == []


# --------------------------------------------------------------------------- :step, :next


def test_step_grounds_only_the_next_step_on_the_same_control(lights: Path) -> None:
    repl = new_repl(lights)
    ok, out, _ = feed(repl, "?- on(l1) & on(l2).")
    assert ok and out.startswith("PLAN_FOUND (horizon 2)")
    planner = repl.planner
    assert planner is not None
    control = planner.session.ctl
    log = list(planner.ground_log)
    assert log == ["base", "check(0)", "step(1)", "check(1)", "step(2)", "check(2)"]
    assert planner.grounded_steps == 2

    ok, out, _ = feed(repl, ":step")
    assert ok and out.splitlines()[0] == "NO_PLAN_WITHIN_HORIZON: no plan of length 3"
    assert repl.planner is planner and planner.session.ctl is control
    assert planner.ground_log == log + ["step(3)", "check(3)"]
    assert planner.grounded_steps == 3
    ok, out, _ = feed(repl, ":step")
    assert out.startswith("PLAN_FOUND (horizon 4)")
    assert planner.ground_log == log + ["step(3)", "check(3)", "step(4)", "check(4)"]
    assert len(set(planner.ground_log)) == len(planner.ground_log)  # nothing ground twice

    ok, out, _ = feed(repl, ":stats")
    assert "grounded: base, step(1..4), check(0..4)" in out.splitlines()


def test_step_statistics_in_piped_output(lights: Path) -> None:
    code, out, _ = session("?- on(l1) & on(l2).\n:stats\n:step\n:stats\n", lights)
    assert code == 0
    grounded = [line for line in out.splitlines() if line.startswith("grounded:")]
    calls = [line for line in out.splitlines() if line.startswith("ground calls:")]
    assert grounded == ["grounded: base, step(1..2), check(0..2)",
                        "grounded: base, step(1..3), check(0..3)"]
    assert calls == ["ground calls: 4", "ground calls: 5"]  # one more, for step(3)+check(3)


def test_next_gives_another_plan_of_the_same_length_then_none(lights: Path) -> None:
    code, out, err = session("?- on(l1) & on(l2).\n:next\n:next\n:next\n", lights)
    assert code == 0, err
    plans = plans_in(out)
    assert len(plans) == 2
    assert plans[0] != plans[1] and len(plans[0]) == len(plans[1]) == 2
    assert sorted(plans[0]) == sorted(plans[1]) == ["toggle(l1)", "toggle(l2)"]
    tail = out.splitlines()[-2:]
    assert tail == ["NO_PLAN_WITHIN_HORIZON: no more plans of length 2 (2 shown)"] * 2


def test_next_after_step_and_models(lights: Path) -> None:
    repl = new_repl(lights)
    feed(repl, ":models 3")
    ok, out, _ = feed(repl, "?- on(l1) & on(l2).")
    assert out.splitlines()[0] == "PLAN_FOUND (horizon 2), 2 plans"
    assert len(plans_in(out)) == 2
    feed(repl, ":step")  # horizon 3: none (parity)
    ok, out, _ = feed(repl, ":step")
    first = plans_in(out)
    assert out.startswith("PLAN_FOUND (horizon 4), 3 plans") and len(first) == 3
    ok, out, _ = feed(repl, ":next")
    more = plans_in(out)
    assert more and not set(map(tuple, more)) & set(map(tuple, first))
    assert all(len(plan) == 4 for plan in more)


def test_the_repl_plans_on_the_solvers_incremental_planner(lights: Path) -> None:
    from sitcalc.solving.solver import IncrementalPlanner

    repl = new_repl(lights)
    feed(repl, "?- on(l1) & on(l2).")
    assert isinstance(repl.planner, IncrementalPlanner)
    assert repl.planner.static is None  # the static-goal test was asked and does not apply
    assert repl.last is not None and repl.last.stats.horizon == 2


def test_ctrl_c_in_a_solve_keeps_the_query_and_in_grounding_drops_it(
        lights: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    repl = new_repl(lights)
    feed(repl, "?- on(l1) & on(l2).")
    planner = repl.planner
    assert planner is not None

    def cancelled_solve(**options: Any) -> Result:
        planner.interrupted = 3  # what the planner records when Ctrl-C cancels its solve
        raise KeyboardInterrupt

    monkeypatch.setattr(planner, "step", cancelled_solve)
    ok, out, _ = feed(repl, ":step")
    assert ok and out == "interrupted at horizon 3\n"
    assert repl.planner is planner  # kept: :next and :step go on

    def cut_grounding(**options: Any) -> Result:
        planner.interrupted = None
        raise KeyboardInterrupt

    monkeypatch.setattr(planner, "step", cut_grounding)
    ok, out, _ = feed(repl, ":step")
    assert ok and out == "interrupted (the current query was dropped)\n"
    assert repl.planner is None
    ok, _, err = feed(repl, ":next")
    assert not ok and "needs a current plan query" in err


def test_next_after_a_proof_of_unsolvability(tmp_path: Path) -> None:
    stuck = tmp_path / "stuck.sc"
    stuck.write_text(STUCK)
    code, out, err = session(":solve\n:step\n:next\n", stuck)
    lines = out.splitlines()
    assert lines[0].startswith("UNSOLVABLE: the goal is unreachable even in the delete")
    assert lines[1] == lines[0]  # :step: proven for every horizon
    assert err == "error: no horizon solved yet for this query\n"


def test_step_and_next_need_a_query() -> None:
    code, out, err = session(":step\n:next\n", PHONE)
    assert code == 0 and out == ""
    assert err.splitlines() == [
        "error: :step needs a current plan query: type ?- GOAL. first",
        "error: :next needs a current plan query: type ?- GOAL. first",
    ]


# --------------------------------------------------------------------------- settings


def test_fixed_horizon_plans_only_at_that_length(lights: Path) -> None:
    script = ":horizon 3\n?- on(l1) & on(l2).\n:horizon 4\n?- on(l1) & on(l2).\n:horizon\n"
    repl_out = session(script, lights)[1].splitlines()
    assert repl_out[0] == "horizon: 3 (fixed)"
    assert repl_out[1] == "NO_PLAN_WITHIN_HORIZON: no plan of length 3"
    assert repl_out[2] == "horizon: 4 (fixed)"
    assert repl_out[3] == "PLAN_FOUND (horizon 4)"
    assert repl_out[-1] == "horizon: 4 (fixed)"

    repl = new_repl(lights)
    feed(repl, ":horizon 4")
    feed(repl, "?- on(l1) & on(l2).")
    assert repl.planner is not None
    assert repl.planner.ground_log == ["base", "step(1)", "step(2)", "step(3)", "step(4)",
                                       "check(4)"]
    ok, out, _ = feed(repl, ":horizon auto")
    assert out == "horizon: auto (0..50)\n"


def test_models_and_bad_settings(lights: Path) -> None:
    code, out, err = session(":models 2\n:models 0\n:horizon x\n:models\n", lights)
    assert out.splitlines() == ["models: 2", "models: 2"]
    assert err.splitlines() == ["error: the number of models must be at least 1",
                                "error: the horizon must be a whole number, not 'x'"]


def test_timing_only_with_time(lights: Path) -> None:
    code, out, _ = session("?- on(l1).\n:stats\n:time\n?- on(l1).\n:stats\n:time\n?- on(l1).\n",
                           lights)
    assert code == 0
    lines = out.splitlines()
    first = lines[:lines.index("timing: on")]
    assert not any(line.startswith("time:") or "seconds:" in line for line in first)
    on = lines[lines.index("timing: on"):lines.index("timing: off")]
    assert sum(bool(re.fullmatch(r"time: \d+\.\d{3} s", line)) for line in on) == 2
    assert any(line.startswith("solve seconds: ") for line in on)
    off = lines[lines.index("timing: off") + 1:]
    assert off == ["PLAN_FOUND (horizon 1)", "  1. toggle(l1)"]


# --------------------------------------------------------------------------- inspection


def test_show_declarations_and_one_symbol() -> None:
    code, out, err = session(":show\n", PHONE)
    assert out.splitlines() == [
        "sort button = {key1, key2, unlock, lock, num_a, num_b, num_c, call}.",
        "sort key = {key1, key2}.",
        "sort number = {num_a, num_b, num_c}.",
        "fluent locked.",
        "fluent pressed(key).",
        "fluent selected : number + {none}.",
        "fluent called(number).",
        "action push(button).",
    ]
    code, out, err = session(":show locked\n:show key\n:show num_a\n:show presed\n", PHONE)
    lines = out.splitlines()
    assert lines[0].startswith("fluent locked.   % ")
    assert any(line.startswith("push(unlock) causes ~locked if") for line in lines)
    assert any(line.startswith("always locked -> selected = none.") for line in lines)
    assert "% true in s0: locked" in lines
    assert "sort key = {key1, key2}." in lines and "% values: {key1, key2}" in lines
    assert "constant num_a, in button, number" in lines
    assert err == "error: presed is not a sort, symbol or constant of the theory; did you " \
                  "mean pressed?\n"


def test_program_is_the_compiled_text(lights: Path) -> None:
    code, out, _ = session(":program\n", lights)
    assert out == sitcalc.compile_text(sitcalc.load(lights))
    code, out, _ = session("?- on(l1).\n:program\n", lights)
    program = out.split("  1. toggle(l1)\n", 1)[1]
    theory = sitcalc.load(lights)
    assert "% <input>:1: goal on(l1)" in program  # the query's goal, typed on line 1
    assert program.replace("<input>", "<goal>") == sitcalc.compile_text(theory, "on(l1)")
    assert program != sitcalc.compile_text(theory)


def test_help_quit_abbreviations_and_unknown_commands(lights: Path) -> None:
    code, out, err = session(":h\n:frob\n:s\n:q\n?- on(l1).\n", lights)
    assert code == 0
    assert ":step" in out and ":world [FILE|off]" in out
    assert "PLAN_FOUND" not in out  # :q stopped the session
    assert err.splitlines() == [
        "error: unknown command :frob; :help lists them",
        "error: ambiguous command :s: :show, :solve, :stats, :step",
    ]


# --------------------------------------------------------------------------- files


def test_load_and_reload_keep_typed_statements(tmp_path: Path, lights: Path) -> None:
    other = tmp_path / "other.sc"
    other.write_text("fluent x.\naction go.\ngo causes x.\n")
    repl = new_repl(lights)
    assert feed(repl, "fluent extra.")[0]
    ok, out, _ = feed(repl, ":reload")
    assert ok and out == f"reloaded {lights} and 1 typed statement: 1 sort, 2 fluents, 1 action\n"
    lights.write_text(LIGHTS.replace("{l1, l2}", "{l1, l2, l3}"))
    feed(repl, ":reload")
    assert repl.theory.sort_map["lamp"] == ("l1", "l2", "l3")
    assert "extra" in repl.theory.symbol_map

    ok, out, _ = feed(repl, f":load {other}")
    assert out == f"loaded {other}: 0 sorts, 1 fluent, 1 action\n"
    assert repl.typed == [] and "extra" not in repl.theory.symbol_map
    ok, _, err = feed(repl, f":load {tmp_path / 'missing.sc'}")
    assert not ok and "no such file" in err
    other.write_text("fluent x.\naction go.\ngo causes y.\n")
    ok, _, err = feed(repl, ":reload")
    assert not ok and f"{other}:3:11: error: unknown symbol y" in err
    assert "x" in repl.theory.symbol_map  # the old theory is kept


def test_bad_theory_on_the_command_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.sc"
    bad.write_text("fluent f(.\n")
    code, out, err = session("?- true.\n", bad)
    assert code == 0 and err.startswith(f"{bad}:1:10: error:")
    assert out == "PLAN_FOUND (horizon 0)\n  (the empty plan: the goal holds in s0)\n"
    code, out, err = session("?- true.\n", bad, "--strict")
    assert code == 2 and out == ""


def test_strict_stops_at_the_first_error(lights: Path) -> None:
    code, out, err = session("?- on(l1).\n?- on(l9).\n?- on(l2).\n", lights, "--strict")
    assert code == 2
    assert "toggle(l1)" in out and "toggle(l2)" not in out
    assert err.count("error:") == 1
    code, _, _ = session("?- on(l1).\n?- on(l9).\n?- on(l2).\n", lights)
    assert code == 0


# --------------------------------------------------------------------------- worlds


class FakeWorld:
    def __init__(self, theory: sitcalc.Theory, path: str) -> None:
        self.theory = theory
        self.path = path
        self.calls: list[tuple[Formula, dict[str, Any]]] = []

    def plan(self, goal: Formula, **options: Any) -> Result:
        self.calls.append((goal, options))
        return Result(Status.PLAN_FOUND, 1, (("toggle(l1)",),), Stats(), "")

    def describe(self) -> str:
        return f"fake world {Path(self.path).name}"


def test_world_without_the_plugin(lights: Path, tmp_path: Path,
                                  monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sitcalc.tools.repl.entry_points", lambda group: [])
    world = tmp_path / "world.toml"
    world.write_text("")
    code, out, err = session(f":world {world}\n:world\n", lights)
    assert err.startswith("error: the motion extra is not installed")
    assert out == "no world loaded\n"


def test_world_plugin_entry_point(monkeypatch: pytest.MonkeyPatch) -> None:
    class EntryPoint:
        name = "world"
        value = "fake:open_world"

        def load(self) -> Any:
            return FakeWorld

    seen: list[str] = []

    def fake_entry_points(group: str) -> list[EntryPoint]:
        seen.append(group)
        return [EntryPoint()]

    monkeypatch.setattr("sitcalc.tools.repl.entry_points", fake_entry_points)
    assert open_world_plugin() is FakeWorld and seen == ["cpmp.repl_world"]


def test_queries_plan_through_a_loaded_world(lights: Path, tmp_path: Path) -> None:
    worlds: list[FakeWorld] = []

    def opener(theory: sitcalc.Theory, path: str) -> FakeWorld:
        worlds.append(FakeWorld(theory, path))
        return worlds[-1]

    world = tmp_path / "world.toml"
    world.write_text("")
    script = ("?- on(l1).\n:step\n:horizon 3\n?- on(l2).\nfluent more.\n:world\n"
              ":world off\n?- on(l1) & on(l2).\n:step\n")
    code, out, err = session(script, lights, world, world_opener=opener)
    assert code == 0
    lines = out.splitlines()
    assert lines[:2] == ["PLAN_FOUND (horizon 1)", "  1. toggle(l1)"]
    assert err.splitlines()[0].startswith("error: :step works on the theory's grounded program")
    first = worlds[0].calls
    assert len(first) == 2
    goal, options = first[0]
    program = sitcalc.compile_text(worlds[0].theory, goal).replace("<input>", "<goal>")
    assert program == sitcalc.compile_text(sitcalc.load(lights), "on(l1)")
    assert options == {"max_horizon": 50, "min_horizon": 0, "models": 1}
    assert first[1][1] == {"max_horizon": 3, "min_horizon": 3, "models": 1}
    assert len(worlds) == 2 and "more" in worlds[1].theory.symbol_map  # reopened
    assert "fake world world.toml" in lines and "world unloaded" in lines
    assert lines[-6:-4] == ["NO_PLAN_WITHIN_HORIZON: no plan of length 3",
                            "PLAN_FOUND (horizon 4)"]  # on the theory, :step works again


# --------------------------------------------------------------------------- pieces


def test_input_completeness() -> None:
    assert is_complete("fluent f.")
    assert is_complete(":step")
    assert is_complete("   ")
    assert is_complete("% only a comment")
    assert not is_complete("fluent f")
    assert not is_complete("fluent f. % done.\nfluent g")
    assert is_complete("fluent f % not the end.\n.")
    assert not is_complete("fluent f. /* open")
    assert is_complete("fluent f. /* closed */")
    assert is_complete('include "a%b.sc".')
    assert strip_comments("a. % c\nb. /* x */") == "a.  \nb.  "
    assert ranges_text([0, 1, 2, 3, 5]) == "0..3, 5" and ranges_text([4]) == "4"


def test_completion_of_commands_and_symbols() -> None:
    repl = new_repl(PHONE)
    assert repl.completions(":st") == [":stats", ":step"]
    assert repl.completions(":show pre") == ["pressed"]
    assert repl.completions(":horizon a") == ["auto"]
    assert repl.completions("?- holds(pre") == ["pressed"]
    assert repl.completions("?- called(num_") == ["num_a", "num_b", "num_c"]
    assert "forall" in repl.completions("?- for")
    assert repl.completions("?- ") == []


def test_history_location(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("CPMP_HISTORY", str(tmp_path / "h"))
    assert history_path() == tmp_path / "h"
    monkeypatch.delenv("CPMP_HISTORY")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert history_path() == tmp_path / "cpmp" / "repl_history"


def test_register_adds_the_repl_command() -> None:
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["repl", "t.sc", "w.toml", "--strict", "--models", "2"])
    assert args.run is run
    assert (args.theory, args.world, args.strict, args.models) == ("t.sc", "w.toml", True, 2)
    args = parser.parse_args(["repl"])
    assert args.theory is None and args.world is None and args.max_horizon == 50


def test_piped_subprocess_has_no_prompt_or_escape_codes(lights: Path) -> None:
    code = "from sitcalc.tools.repl import main; raise SystemExit(main())"
    proc = subprocess.run([sys.executable, "-c", code, str(lights)], input="?- on(l2).\n",
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "PLAN_FOUND (horizon 1)\n  1. toggle(l2)\n"
    assert proc.stderr == ""


# --------------------------------------------------------------------------- a real terminal

_ANSI = re.compile(rb"\x1b\[[0-9;?]*[A-Za-z]|\x1b[()][A-Z0-9]|\r")


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs a pty")
def test_terminal_session_with_completion_and_ctrl_c(tmp_path: Path) -> None:
    import pty

    pigeons = tmp_path / "pigeons.sc"
    pigeons.write_text(PIGEONS)
    env = dict(os.environ, CPMP_HISTORY=str(tmp_path / "history"),
               PROMPT_TOOLKIT_NO_CPR="1", TERM="xterm", COLUMNS="100", LINES="40")
    code = "from sitcalc.tools.repl import main; raise SystemExit(main())"
    pid, fd = pty.fork()
    if pid == 0:  # the child: the REPL on the pty
        os.chdir(ROOT)
        os.execvpe(sys.executable, [sys.executable, "-c", code, str(PHONE)], env)
    seen = bytearray()
    mark = 0  # what the test has read up to (in the text without escape codes)

    def text() -> str:
        return _ANSI.sub(b"", bytes(seen)).decode(errors="replace")

    def pump(timeout: float) -> bool:
        """Read what the terminal has (never blocking beyond `timeout`); False at its end."""
        ready, _, _ = select.select([fd], [], [], timeout)
        if not ready:
            return True
        try:
            data = os.read(fd, 65536)
        except OSError:
            return False
        seen.extend(data)
        return bool(data)

    def wait_for(pattern: str, timeout: float = 20.0) -> str:
        """Wait until `pattern` appears after what was matched before."""
        nonlocal mark
        end = time.monotonic() + timeout
        while True:
            match = re.compile(pattern, re.DOTALL).search(text(), mark)
            if match:
                mark = match.end()
                return match.group()
            if time.monotonic() > end or not pump(0.05):
                raise AssertionError(f"no {pattern!r} in the terminal:\n{text()}")

    def type_(keys: bytes) -> None:
        wait_for(r"cpmp>")  # type only at a prompt (raw mode), as a user does
        os.write(fd, keys)

    try:
        type_(b"?- called(num_a).\r")
        wait_for(r"PLAN_FOUND \(horizon 5\)\n  1\. ")
        wait_for(r"  5\. push\(call\)\n")
        type_(b"?- holds(locke\t")  # tab completes the fluent
        wait_for(r"holds\(locked")
        os.write(fd, b", do([push(lock)], s0)).\r")
        wait_for(r"\ntrue\n")

        type_(b"\x03")  # Ctrl-C at the prompt: no exit
        type_(f":load {pigeons}\r".encode())
        wait_for(r"loaded .*pigeons.sc")
        type_(b":horizon 11\r")
        wait_for(r"horizon: 11 \(fixed\)")
        type_(b"?- forall P: pigeon. exists H: hole. at(P, H).\r")
        wait_for(r"at\(P, H\)\.\n")
        end = time.monotonic() + 1.0  # grounding takes ~0.2 s; the solve goes on for minutes
        while time.monotonic() < end:
            pump(0.05)
        assert "interrupted" not in text() and "NO_PLAN" not in text()
        os.write(fd, b"\x03")
        wait_for(r"interrupted at horizon 11", timeout=30)
        type_(b"?- legal(do([put(1, 1), put(2, 1)], s0)).\r")
        wait_for(r"false \(action 1, put\(2,1\): constraint")
        type_(b"\x04")  # Ctrl-D
        end = time.monotonic() + 20
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                break
            if time.monotonic() > end:
                raise AssertionError(f"the REPL did not exit on Ctrl-D:\n{text()}")
            pump(0.05)
        assert os.waitstatus_to_exitcode(status) == 0
        assert "called(num_a)" in (tmp_path / "history").read_text()  # history kept
    finally:
        try:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
        except (ProcessLookupError, ChildProcessError):
            pass
        os.close(fd)


def test_cpmp_repl_through_the_cli_plugin_mechanism(lights: Path, monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    import sitcalc.tools.cli as cli

    class EntryPoint:
        name = "repl"
        value = "sitcalc.tools.repl:register"

        def load(self) -> Any:
            return register

    monkeypatch.setattr(cli, "entry_points",
                        lambda group: [EntryPoint()] if group == "cpmp.commands" else [])
    monkeypatch.setattr(sys, "stdin", io.StringIO("?- on(l1).\n:quit\n"))
    assert cli.main(["repl", str(lights)]) == 0
    assert capsys.readouterr().out == "PLAN_FOUND (horizon 1)\n  1. toggle(l1)\n"
    monkeypatch.setattr(sys, "stdin", io.StringIO("?- on(l9).\n"))
    assert cli.main(["repl", str(lights), "--strict"]) == 2


# --------------------------------------------------------------------------- issue 25


def test_stats_after_an_interrupted_world_query_shows_no_earlier_result(
        lights: Path, tmp_path: Path) -> None:
    """`:stats` after a query cut by Ctrl-C showed the previous query's status."""
    class InterruptedWorld(FakeWorld):
        def plan(self, goal: Formula, **options: Any) -> Result:
            if len(self.calls) == 1:
                raise KeyboardInterrupt
            return super().plan(goal, **options)

    repl = Repl(io.StringIO(), io.StringIO(), world_opener=InterruptedWorld)
    repl.load(str(lights))
    world = tmp_path / "world.toml"
    world.write_text("")
    repl.open_world(str(world))
    assert "PLAN_FOUND" in feed(repl, "?- on(l1).")[1]
    ok, out, _ = feed(repl, "?- on(l1) & on(l2).")
    assert ok and out == "interrupted\n"
    _, out, _ = feed(repl, ":stats")
    assert "query: ?- on(l1) & on(l2)." in out
    assert "PLAN_FOUND" not in out and "status: none (the query was interrupted" in out


def test_horizon_auto_restores_the_default_maximum() -> None:
    repl = Repl(io.StringIO(), io.StringIO(), max_horizon=30)
    assert feed(repl, ":horizon auto 7")[1] == "horizon: auto (0..7)\n"
    assert feed(repl, ":horizon 4")[1] == "horizon: 4 (fixed)\n"
    assert feed(repl, ":horizon auto")[1] == "horizon: auto (0..30)\n"  # kept 7 before


def test_path_completion_ends_a_directory_with_a_slash(tmp_path: Path) -> None:
    (tmp_path / "worlds").mkdir()
    (tmp_path / "worlds" / "phone.toml").write_text("")
    (tmp_path / "work.sc").write_text("")
    (tmp_path / ".hidden").mkdir()
    base = f"{tmp_path}/w"
    assert Repl.path_completions(base) == [f"{tmp_path}/work.sc", f"{tmp_path}/worlds/"]
    assert Repl.path_completions(f"{tmp_path}/worlds/") == [f"{tmp_path}/worlds/phone.toml"]
    assert Repl.path_completions(f"{tmp_path}/.h") == [f"{tmp_path}/.hidden/"]
    assert Repl.path_completions(f"{tmp_path}/nowhere/x") == []
