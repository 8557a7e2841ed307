"""The `cpmp` command line: exit codes, JSON shape, error rendering, no tracebacks."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from sample_theories import LIGHTS

from sitcalc.tools.cli import main

STUCK = """\
fluent a.
fluent b.
action flip.
flip causes a.
goal b.
"""


@pytest.fixture
def lights(tmp_path: Path) -> Path:
    path = tmp_path / "lights.sc"
    path.write_text(LIGHTS)
    return path


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_solve_prints_status_horizon_and_plan(lights: Path, capsys) -> None:
    code, out, err = run(["solve", str(lights)], capsys)
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == "status: PLAN_FOUND"
    assert lines[1] == "horizon: 2"
    assert sorted(lines[2:]) == ["toggle(l1)", "toggle(l2)"]


def test_solve_json_is_one_object(lights: Path, capsys) -> None:
    code, out, _ = run(["solve", str(lights), "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["status"] == "PLAN_FOUND"
    assert data["horizon"] == 2
    assert sorted(data["plan"]) == ["toggle(l1)", "toggle(l2)"]
    assert data["stats"]["horizon"] == 2
    assert data["stats"]["ground_rules"] > 0
    assert len(data["stats"]["steps"]) >= 2


def test_goal_option_replaces_file_goals(lights: Path, capsys) -> None:
    code, out, _ = run(["solve", str(lights), "--goal", "on(l2)", "--json"], capsys)
    assert code == 0
    assert json.loads(out)["plan"] == ["toggle(l2)"]


def test_models_gives_several_plans_of_the_same_length(lights: Path, capsys) -> None:
    code, out, _ = run(["solve", str(lights), "--models", "5", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    plans = data["plans"]
    assert len(plans) == 2  # toggle l1 then l2, or l2 then l1: exactly two shortest plans
    assert len({tuple(p) for p in plans}) == 2
    assert all(len(p) == 2 for p in plans)


def test_no_plan_within_horizon_exits_1(lights: Path, capsys) -> None:
    code, out, _ = run(["solve", str(lights), "--max-horizon", "1", "--json"], capsys)
    assert code == 1
    data = json.loads(out)
    assert data["status"] == "NO_PLAN_WITHIN_HORIZON"
    assert data["horizon"] is None
    assert data["plan"] is None


def test_unsolvable_goal_on_unchangeable_fluent(tmp_path: Path, capsys) -> None:
    path = tmp_path / "stuck.sc"
    path.write_text(STUCK)
    code, out, _ = run(["solve", str(path), "--json"], capsys)
    assert code == 1
    assert json.loads(out)["status"] == "UNSOLVABLE"


def test_parse_error_is_located_and_exits_2(tmp_path: Path, capsys) -> None:
    path = tmp_path / "bad.sc"
    path.write_text("fluent on.\naction flip\nflip causes on.\n")
    code, out, err = run(["solve", str(path)], capsys)
    assert code == 2
    assert out == ""
    first = err.splitlines()[0]
    assert first.startswith(f"{path}:")
    assert ": error: " in first
    assert "Traceback" not in err
    assert "^" in err


def test_error_with_json_keeps_stdout_json(tmp_path: Path, capsys) -> None:
    path = tmp_path / "bad.sc"
    path.write_text("fluent on.\ngoal off.\n")
    code, out, err = run(["solve", str(path), "--json"], capsys)
    assert code == 2
    data = json.loads(out)
    assert data["status"] == "ERROR"
    assert data["error"]["file"] == str(path)
    assert data["error"]["line"] == 2
    assert "off" in err


def test_missing_file_and_bad_option_exit_2(lights: Path, capsys) -> None:
    code, _, err = run(["solve", "does-not-exist.sc"], capsys)
    assert code == 2 and "no such file" in err
    code, _, err = run(["solve", str(lights), "--max-horizon", "many"], capsys)
    assert code == 2 and "max-horizon" in err
    code, _, err = run(["solve", str(lights), "--min-horizon", "5", "--max-horizon", "2"], capsys)
    assert code == 2 and "min-horizon" in err
    code, _, err = run(["frobnicate"], capsys)
    assert code == 2 and "Traceback" not in err


def test_threads_option(lights: Path, capsys) -> None:
    code, out, err = run(["solve", str(lights), "--threads", "2", "--json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["horizon"] == 2 and data["stats"]["threads"] == 2
    for bad in ("0", "65", "two"):
        code, out, err = run(["solve", str(lights), "--threads", bad], capsys)
        assert code == 2 and out == ""
        assert "--threads" in err and "Traceback" not in err


def test_query_holds_and_legal(lights: Path, capsys) -> None:
    code, out, _ = run(["query", str(lights), "?- holds(on(l1), do([toggle(l1)], s0)).",
                        "--json"], capsys)
    assert code == 0
    assert json.loads(out)["answer"] is True
    code, out, _ = run(["query", str(lights), "holds(on(l1), do([toggle(l1), toggle(l1)], s0))",
                        "--json"], capsys)
    assert json.loads(out)["answer"] is False
    code, out, _ = run(["query", str(lights), "legal(do([toggle(l1), toggle(l2)], s0))",
                        "--json"], capsys)
    assert json.loads(out)["answer"] is True


def test_query_legal_names_the_failing_action(tmp_path: Path, capsys) -> None:
    path = tmp_path / "door.sc"
    path.write_text(
        "fluent open.\naction push.\naction enter.\n"
        "poss(enter, S) <-> open(S).\npush causes open.\n"
    )
    code, out, _ = run(["query", str(path), "legal(do([push, enter, enter], s0))", "--json"],
                       capsys)
    assert json.loads(out)["answer"] is True
    code, out, _ = run(["query", str(path), "legal(do([enter, push], s0))", "--json"], capsys)
    data = json.loads(out)
    assert data["answer"] is False
    assert data["index"] == 0
    assert data["action"] == "enter"
    assert "precondition" in data["reason"]


def test_query_with_unknown_action_is_an_error(lights: Path, capsys) -> None:
    code, _, err = run(["query", str(lights), "holds(on(l1), do([jump(l1)], s0))"], capsys)
    assert code == 2
    assert "jump" in err and "Traceback" not in err


def test_compile_prints_the_three_parts(lights: Path, capsys) -> None:
    code, out, _ = run(["compile", str(lights)], capsys)
    assert code == 0
    for part in ("#program base.", "#program step(t).", "#program check(t)."):
        assert part in out
    code2, out2, _ = run(["compile", str(lights)], capsys)
    assert out2 == out  # deterministic


def test_python_dash_m_sitcalc_behaves_as_cpmp(lights: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "sitcalc", "solve", str(lights), "--json"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["status"] == "PLAN_FOUND"


def test_solve_factored_returns_a_validated_plan(lights: Path, capsys) -> None:
    code, out, err = run(["solve", str(lights), "--factored", "--json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] == "PLAN_FOUND"
    assert sorted(data["plan"]) == ["toggle(l1)", "toggle(l2)"]
    assert data["stats"]["validated"] is True
    code, _, err = run(["solve", str(lights), "--factored", "--depth", "0"], capsys)
    assert code == 2 and "depth" in err


def test_a_builtin_command_loads_no_plugin_and_a_plugin_command_only_its_own() -> None:
    root = Path(__file__).resolve().parent.parent
    theory = root / "examples" / "blocks" / "blocks_effects.sc"
    probe = (
        "import sys\n"
        "from sitcalc.tools.cli import main\n"
        "try:\n"
        "    main(sys.argv[1:])\n"
        "finally:\n"
        "    print('LOADED', sorted(m for m in sys.modules if m.startswith(('motion', "
        "'sitcalc.tools.partition_cli', 'sitcalc.tools.repl'))))\n"
    )

    def loaded(*args: str) -> str:
        proc = subprocess.run([sys.executable, "-c", probe, *args], capture_output=True,
                              text=True, timeout=120)
        return [line for line in proc.stdout.splitlines() if line.startswith("LOADED")][0]

    assert loaded("check", str(theory)) == "LOADED []"
    only_partition = loaded("partition", str(theory))
    assert "sitcalc.tools.partition_cli" in only_partition and "motion" not in only_partition
    everything = loaded("--help")
    assert "sitcalc.tools.partition_cli" in everything and "sitcalc.tools.repl" in everything


def test_an_internal_error_is_one_line_and_a_traceback_only_with_cpmp_debug(
        lights: Path, capsys, monkeypatch: pytest.MonkeyPatch) -> None:
    from sitcalc.tools import cli

    def broken(args: object) -> int:
        raise RuntimeError("boom")

    monkeypatch.setattr(cli, "run_check", broken)
    monkeypatch.delenv("CPMP_DEBUG", raising=False)
    code, out, err = run(["check", str(lights)], capsys)
    assert code == 2 and "internal error: RuntimeError: boom" in err
    assert "Traceback" not in err
    monkeypatch.setenv("CPMP_DEBUG", "1")
    code, out, err = run(["check", str(lights)], capsys)
    assert code == 2 and "Traceback" in err and "internal error: RuntimeError: boom" in err


def test_builtin_commands_names_exactly_the_commands_cli_defines(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """`BUILTIN_COMMANDS` (the commands that leave with os._exit) is the list of commands
    `build_parser` defines itself, before any plugin."""
    import argparse

    from sitcalc.tools import cli

    monkeypatch.setattr(cli, "entry_points", lambda group: [])
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert tuple(sub.choices) == cli.BUILTIN_COMMANDS


def test_a_builtin_command_run_as_the_process_collects_garbage_less_often(
        lights: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The process itself (`python -m sitcalc solve ...`) freezes the objects of its imports
    and raises the young generation's threshold; `main(argv)` called from a program leaves
    the caller's collector alone."""
    import gc
    import subprocess
    import sys

    from sitcalc.tools import cli

    before = gc.get_threshold()
    assert cli.main(["check", str(lights)]) == 0
    assert gc.get_threshold() == before
    probe = ("import gc, sys, sitcalc.tools.cli as c\n"
             "sys.argv = ['cpmp', 'check', sys.argv[1]]\n"
             "real_exit = c.os._exit\n"
             "def report(code):\n"
             "    print(gc.get_threshold()[0], gc.get_freeze_count() > 0, code, flush=True)\n"
             "    real_exit(code)\n"
             "c.os._exit = report\n"
             "c.main()\n")
    done = subprocess.run([sys.executable, "-c", probe, str(lights)], capture_output=True,
                          text=True, timeout=60)
    assert done.stdout.split()[-3:] == [str(cli.GC_YOUNG), "True", "0"], done


# --------------------------------------------------------------------------- the neighbours'
# conventions (issue 26): plan files, --models 0, clingo options, swapped arguments, help

FERRY = Path(__file__).resolve().parent / "pddl" / "ferry"
CPMP = [sys.executable, "-m", "sitcalc"]


def cpmp(*argv: object, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """`cpmp ARGV` as a user runs it: its own process, stdout and stderr to pipes (not a
    terminal)."""
    return subprocess.run([*CPMP, *map(str, argv)], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


def test_plan_format_ipc_prints_the_plan_and_nothing_else() -> None:
    proc = cpmp("solve", FERRY / "domain.pddl", FERRY / "p1.pddl", "--plan-format", "ipc")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines and all(line.startswith("(") and line.endswith(")") for line in lines), lines
    assert "status:" not in proc.stdout and "horizon:" not in proc.stdout


def test_plan_format_ipc_without_a_plan_says_why_on_stderr(tmp_path: Path) -> None:
    proc = cpmp("solve", FERRY / "domain.pddl", FERRY / "p1.pddl", "--plan-format", "ipc",
                "--max-horizon", "1", "-q")
    assert proc.returncode == 1
    assert proc.stdout == ""
    assert "NO_PLAN_WITHIN_HORIZON" in proc.stderr


def test_plan_file_holds_only_the_ipc_plan_as_fast_downward_writes_it(tmp_path: Path) -> None:
    plan = tmp_path / "deep" / "sas_plan"
    proc = cpmp("solve", FERRY / "domain.pddl", FERRY / "p1.pddl", "--plan-file", plan)
    assert proc.returncode == 0, proc.stderr
    lines = plan.read_text().splitlines()
    actions = [line for line in lines if not line.startswith(";")]
    assert lines[-1] == f"; cost = {len(actions)} (unit cost)"
    assert all(a.startswith("(") and a.endswith(")") for a in actions)
    # the same plan as stdout shows in .sc syntax, one action a line
    shown = proc.stdout.splitlines()[2:]
    assert len(shown) == len(actions)
    # a later run without a plan leaves no stale plan file behind
    again = cpmp("solve", FERRY / "domain.pddl", FERRY / "p1.pddl", "--plan-file", plan,
                 "--max-horizon", "1")
    assert again.returncode == 1
    assert not plan.exists()


def test_plan_file_of_a_theory_and_of_several_models(lights: Path, tmp_path: Path,
                                                     capsys) -> None:
    one = tmp_path / "plan.txt"
    code, out, err = run(["solve", str(lights), "--plan-file", str(one), "-q"], capsys)
    assert code == 0, err
    assert sorted(one.read_text().splitlines()) == ["toggle(l1)", "toggle(l2)"]
    code, out, err = run(["solve", str(lights), "--models", "2", "--plan-file", str(one), "-q"],
                         capsys)
    assert code == 0, err
    plans = {tuple(Path(f"{one}.{k}").read_text().splitlines()) for k in (1, 2)}
    assert plans == {("toggle(l1)", "toggle(l2)"), ("toggle(l2)", "toggle(l1)")}


def test_models_0_gives_every_shortest_plan(tmp_path: Path, capsys) -> None:
    path = tmp_path / "three.sc"
    path.write_text("sort light = {a, b, c}.\nfluent on(light).\naction toggle(light).\n"
                    "toggle(L) causes on(L) if ~on(L).\ngoal on(a) & on(b) & on(c).\n")
    code, out, err = run(["solve", str(path), "--models", "0", "--json", "-q"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert len({tuple(p) for p in data["plans"]}) == 6  # 3! orders
    assert data["stats"]["models_requested"] == 0


def test_clingo_options_pass_through_and_bad_ones_are_errors(lights: Path, capsys) -> None:
    code, out, err = run(["solve", str(lights), "--clingo-opt=--configuration=crafty",
                          "--clingo-opt=--seed=3", "-q"], capsys)
    assert code == 0, err
    code, out, err = run(["solve", str(lights), "-q", "--", "--configuration=jumpy"], capsys)
    assert code == 0, err
    assert out.startswith("status: PLAN_FOUND")
    code, out, err = run(["solve", str(lights), "-q", "--", "--no-such-option"], capsys)
    assert code == 2 and "clingo rejected" in err and "no-such-option" in err
    code, out, err = run(["solve", str(lights), "--clingo-opt=-n0"], capsys)
    assert code == 2 and "--models" in err
    code, out, err = run(["check", str(lights), "--", "--configuration=crafty"], capsys)
    assert code == 2 and "only solve and plan" in err


@pytest.mark.parametrize("argv, words", [
    (["plan", "examples/phone/world.toml", "examples/phone/phone_motion.sc"],
     "world.toml: a world file (.toml) was given where a theory (.sc) is expected: "
     "cpmp plan THEORY.sc WORLD.toml"),
    (["plan", "examples/phone/phone_motion.sc", "examples/phone/phone.sc"],
     "phone.sc: a theory (.sc) was given where a world file (.toml) is expected"),
    (["solve", "examples/phone/world.toml"],
     "world.toml: a world file (.toml) was given where a theory is expected"),
    (["solve", "tests/pddl/ferry/p1.pddl", "tests/pddl/ferry/domain.pddl"],
     "p1.pddl: the PDDL problem was given before its domain"),
    (["check", "examples/phone/phone.sc", "examples/phone/world.toml"],
     "world.toml: a world file (.toml) was given where a theory is expected"),
    (["roadmap", "examples/phone/phone.sc"],
     "phone.sc: a theory (.sc) was given where a world file (.toml) is expected"),
    (["partition", "examples/glasshouse/world.toml"],
     "world.toml: a world file (.toml) was given where a theory (.sc) is expected"),
    (["query", "examples/phone/world.toml", "legal(do([], s0))"],
     "world.toml: a world file (.toml) was given where a theory (.sc) is expected"),
])
def test_swapped_arguments_say_which_file_is_which(argv: list[str], words: str,
                                                   capsys) -> None:
    root = Path(__file__).resolve().parent.parent
    argv = [str(root / a) if a.startswith(("examples/", "tests/")) else a for a in argv]
    code, out, err = run(argv, capsys)
    assert code == 2
    assert words in err, err
    assert "unexpected character" not in err


def _help(command: str | None) -> str:
    proc = cpmp(*([command] if command else []), "--help")
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def _commands() -> list[str]:
    """The commands `cpmp --help` lists (four spaces in, under COMMAND)."""
    return [line.split()[0] for line in _help(None).splitlines()
            if line.startswith("    ") and not line.startswith("     ")]


def test_every_command_is_listed_with_the_plugins() -> None:
    assert {"check", "compile", "solve", "query", "translate", "plan", "roadmap",
            "partition", "view", "repl"} <= set(_commands())


@pytest.mark.parametrize("command", ["check", "compile", "solve", "query", "translate",
                                     "plan", "roadmap", "partition", "view", "repl"])
def test_every_option_has_a_description_and_the_help_ends_with_an_example(command: str) -> None:
    text = _help(command)
    # each entry of the argument lists: a line starting with two spaces and the name; its
    # description on the same line after two spaces or on the next, more indented line
    lines = text.splitlines()
    sections = False
    undescribed = []
    for k, line in enumerate(lines):
        if line.endswith(":") and not line.startswith(" "):
            sections = line in ("positional arguments:", "options:")
            continue
        if not sections or not line.startswith("  ") or line.startswith("   "):
            continue
        entry = line.strip()
        has_text = "  " in entry  # name, two spaces, description
        follows = k + 1 < len(lines) and lines[k + 1].startswith(" " * 6)
        if not (has_text or follows):
            undescribed.append(entry)
    assert not undescribed, f"cpmp {command}: options without a description: {undescribed}"
    tail = text.rstrip().splitlines()
    at = max(i for i, line in enumerate(tail) if line == "examples:")
    examples = tail[at + 1:]
    assert examples and examples[0].startswith(f"  cpmp {command} "), tail
    assert all(line.startswith("  cpmp ") for line in examples), tail


# --------------------------------------------------------------------------- progress


def test_progress_lines_go_to_stderr_when_it_is_redirected(lights: Path, tmp_path: Path) -> None:
    out, err = tmp_path / "out.txt", tmp_path / "err.txt"
    with out.open("w") as stdout, err.open("w") as stderr:  # files, as `> out 2> err`
        code = subprocess.run([*CPMP, "solve", str(lights)], stdout=stdout, stderr=stderr,
                              timeout=120).returncode
    assert code == 0
    assert out.read_text().splitlines()[0] == "status: PLAN_FOUND"  # stdout: the result only
    lines = err.read_text().splitlines()
    assert lines == [f"cpmp solve: horizon {h}: {r} ({lines[h].rsplit('(', 1)[1]}"
                     for h, r in enumerate(["UNSAT", "UNSAT", "SAT"])], lines


def test_quiet_silences_progress_and_progress_is_accepted_everywhere(lights: Path,
                                                                   capsys) -> None:
    code, out, err = run(["solve", str(lights), "--quiet"], capsys)
    assert code == 0 and err == ""
    code, out, err = run(["solve", str(lights), "-q", "--json"], capsys)
    assert code == 0 and err == ""
    code, out, err = run(["solve", str(lights), "--progress", "--quiet"], capsys)
    assert code == 2 and "not allowed with" in err
    for command in ("solve", "plan", "roadmap", "partition"):
        text = _help(command)
        assert "--progress" in text and "-q, --quiet" in text, command


def test_partition_announces_its_stages(capsys) -> None:
    root = Path(__file__).resolve().parent.parent
    code, out, err = run(["partition", str(root / "examples/glasshouse/glasshouse.sc")], capsys)
    assert code == 0, err
    assert err.splitlines()[0].startswith("cpmp partition: reading and checking ")
    code, out, err = run(["partition", "-q", str(root / "examples/glasshouse/glasshouse.sc")],
                         capsys)
    assert code == 0 and err == ""


def test_whole_number_options_share_one_type_and_its_messages() -> None:
    import argparse

    from sitcalc.tools.cli_options import count_argument, whole_number

    port = whole_number(1, 65535, "a port number")
    assert port("8080") == 8080
    for text, message in (("x", "expected a port number, got 'x'"),
                          ("0", "expected a port number from 1 to 65535, got 0"),
                          ("65536", "from 1 to 65535, got 65536")):
        with pytest.raises(argparse.ArgumentTypeError, match=message):
            port(text)
    assert count_argument("1") == 1
    with pytest.raises(argparse.ArgumentTypeError, match="expected a number >= 1, got 0"):
        count_argument("0")
    assert whole_number()("-7") == -7


@pytest.mark.parametrize("argv, words", [
    (["view", "plan.json", "--port", "70000"], "--port: expected a port number from 1 to 65535"),
    (["view", "plan.json", "--step", "-1"], "--step: expected a number >= 0, got -1"),
    (["roadmap", "world.toml", "--seed", "1.5"], "--seed: expected a whole number, got '1.5'"),
    (["repl", "--models", "0"], "--models: expected a number >= 1, got 0"),
])
def test_bad_whole_numbers_are_usage_errors(argv: list[str], words: str,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    assert words in capsys.readouterr().err


@pytest.mark.parametrize("argv, words", [
    (["plan", "t.sc", "w.toml", "--rate", "-1"], "--rate: expected a rate in Hz >= 0, got -1"),
    (["plan", "t.sc", "w.toml", "--rate", "inf"], "--rate: expected a rate in Hz >= 0, got inf"),
    (["roadmap", "w.toml", "--efspace", "0"], "--efspace: expected a cell size in metres > 0"),
    (["solve", "t.sc", "--timeout", "nan"], "--timeout: expected a number of seconds > 0"),
    (["view", "p.json", "--seconds", "x"], "--seconds: expected a number of seconds, got 'x'"),
])
def test_bad_numbers_are_usage_errors(argv: list[str], words: str,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    assert words in capsys.readouterr().err
