"""The `cpmp` command line: exit codes, JSON shape, error rendering, no tracebacks."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from sample_theories import LIGHTS

from sitcalc.cli import main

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
        "from sitcalc.cli import main\n"
        "try:\n"
        "    main(sys.argv[1:])\n"
        "finally:\n"
        "    print('LOADED', sorted(m for m in sys.modules if m.startswith(('motion', "
        "'sitcalc.partition_cli', 'sitcalc.repl'))))\n"
    )

    def loaded(*args: str) -> str:
        proc = subprocess.run([sys.executable, "-c", probe, *args], capture_output=True,
                              text=True, timeout=120)
        return [line for line in proc.stdout.splitlines() if line.startswith("LOADED")][0]

    assert loaded("check", str(theory)) == "LOADED []"
    only_partition = loaded("partition", str(theory))
    assert "sitcalc.partition_cli" in only_partition and "motion" not in only_partition
    everything = loaded("--help")
    assert "sitcalc.partition_cli" in everything and "sitcalc.repl" in everything


def test_an_internal_error_is_one_line_and_a_traceback_only_with_cpmp_debug(
        lights: Path, capsys, monkeypatch: pytest.MonkeyPatch) -> None:
    from sitcalc import cli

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

    from sitcalc import cli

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

    from sitcalc import cli

    before = gc.get_threshold()
    assert cli.main(["check", str(lights)]) == 0
    assert gc.get_threshold() == before
    probe = ("import gc, sys, sitcalc.cli as c\n"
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
