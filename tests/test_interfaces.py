"""The interfaces other tools call (issue 2, "Interfaces (exact)"), driven as they drive them:
the installed `cpmp` and `python -m sitcalc` in subprocesses, and the Python API.

Every bad input must give a clear error that says where and what, with exit 2 and no
traceback; with `--json`, stdout is one JSON object. Time-outs return within about a second
of the limit, also while clingo grounds a big step; Ctrl-C exits 130; a closed pipe is quiet.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from sample_theories import LIGHTS

import sitcalc
from sitcalc import CpmpError, Status
from sitcalc.tools.cli import main

ROOT = Path(__file__).resolve().parent.parent
PHONE = ROOT / "examples" / "phone" / "phone.sc"
_CPMP = shutil.which("cpmp")
CPMP = [_CPMP] if _CPMP else [sys.executable, "-m", "sitcalc"]
PY_M = [sys.executable, "-m", "sitcalc"]


# a plan of length 2 for on(b); 'flip' only changes a, so goal c is UNSOLVABLE (static goal)
STUCK = """\
fluent a.
fluent c.
action flip.
flip causes a.
goal c.
"""

# 11 pigeons, 10 holes, one put a step: the solver needs far longer than the tests wait.
PIGEONS = """\
sort pigeon = 1..11.
sort hole = 1..10.
fluent at(pigeon, hole).
action put(pigeon, hole).
poss(put(P, H), S) <-> ~exists G: hole. at(P, G, S).
put(P, H) causes at(P, H).
always forall H: hole. ~exists P, Q: pigeon. P != Q & at(P, H) & at(Q, H).
goal forall P: pigeon. exists H: hole. at(P, H).
"""

# Grounding its base part takes seconds (216,000 actions, relaxed reachability over them);
# clingo cannot interrupt a grounding.
BIG_GROUNDING = """\
sort n = 1..60.
fluent p(n, n).
action a(n, n, n).
poss(a(X, Y, Z), S) <-> exists W: n. p(W, Z, S) & ~p(X, Y, S).
a(X, Y, Z) causes p(X, Y).
initially p(1, 1).
goal forall X: n. forall Y: n. p(X, Y).
"""

# 8 independent switches: 8! shortest plans, thousands of output lines
MANY = """\
sort n = 1..8.
fluent p(n).
action a(n).
a(X) causes p(X).
goal forall X: n. p(X).
"""


def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def lights(tmp_path: Path) -> Path:
    return write(tmp_path, "lights.sc", LIGHTS)


def cpmp(*args: str | Path, command: list[str] = CPMP, timeout: float = 60,
         stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*command, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, input=stdin)


def no_traceback(proc: subprocess.CompletedProcess[str]) -> None:
    for stream in (proc.stdout, proc.stderr):
        assert "Traceback" not in stream, stream
        assert "Error:" not in stream.replace("error:", ""), stream  # no `FooError: ...`


def error_json(proc: subprocess.CompletedProcess[str]) -> dict[str, Any]:
    """An error run with --json: exit 2, stdout exactly one JSON object with status ERROR,
    the message on stderr too."""
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    no_traceback(proc)
    data = json.loads(proc.stdout)
    assert proc.stdout.count("\n") == 1
    assert data["status"] == "ERROR"
    assert data["error"]["message"]
    assert data["error"]["message"] in proc.stderr
    return data


# --------------------------------------------------------------------------- cpmp solve


def progress_only(stderr: str, command: str = "solve") -> bool:
    """stderr holds progress lines (sitcalc.tools.progress: plain lines off a terminal) and nothing
    else."""
    return all(line.startswith(f"cpmp {command}: ") for line in stderr.splitlines())


def test_solve_json_has_exactly_the_documented_keys(lights: Path) -> None:
    proc = cpmp("solve", lights, "--json")
    assert proc.returncode == 0 and progress_only(proc.stderr), proc.stderr
    data = json.loads(proc.stdout)
    assert set(data) == {"status", "horizon", "plan", "stats"}
    assert data["status"] == "PLAN_FOUND" and data["horizon"] == 2
    assert sorted(data["plan"]) == ["toggle(l1)", "toggle(l2)"]
    assert isinstance(data["stats"], dict) and data["stats"]["ground_rules"] > 0


def test_a_builtin_command_leaves_at_once_with_all_its_output(
        lights: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A built-in command ends the process with `os._exit` (no interpreter teardown): every
    byte written to a pipe still arrives, and the exit code is the command's."""
    from sitcalc.tools.cli import main

    for argv, code in [(["compile", str(lights)], 0), (["solve", str(lights), "--json"], 0),
                       (["solve", str(lights), "--max-horizon", "1"], 1)]:
        assert main(argv) == code
        expected = capsys.readouterr().out
        for command in (CPMP, PY_M):
            proc = cpmp(*argv, command=command)
            assert proc.returncode == code, proc.stderr
            if argv[0] == "compile":
                assert proc.stdout == expected and len(expected) > 1000
            elif "--json" in argv:  # the same object but for the timings
                got, want = json.loads(proc.stdout), json.loads(expected)
                assert (got["status"], sorted(got["plan"])) == (want["status"],
                                                                 sorted(want["plan"]))
                assert set(got["stats"]) == set(want["stats"])
            else:
                assert proc.stdout == expected


def test_solve_json_for_every_status_keeps_the_keys(tmp_path: Path, lights: Path) -> None:
    stuck = write(tmp_path, "stuck.sc", STUCK)
    for argv, status, code in [((lights, "--max-horizon", "1"), "NO_PLAN_WITHIN_HORIZON", 1),
                               ((stuck,), "UNSOLVABLE", 1)]:
        proc = cpmp("solve", *argv, "--json")
        assert proc.returncode == code, proc.stderr
        data = json.loads(proc.stdout)
        assert set(data) == {"status", "horizon", "plan", "stats"}
        assert data["status"] == status and data["horizon"] is None
        assert data["stats"]["reason"]  # why, in words


def test_solve_models_gives_plans_whenever_several_are_asked_for(lights: Path) -> None:
    data = json.loads(cpmp("solve", lights, "--models", "5", "--json").stdout)
    assert set(data) == {"status", "horizon", "plan", "stats", "plans"}
    assert sorted(map(tuple, data["plans"])) == [("toggle(l1)", "toggle(l2)"),
                                                 ("toggle(l2)", "toggle(l1)")]
    assert data["plan"] == data["plans"][0]
    one = json.loads(cpmp("solve", lights, "--goal", "on(l1)", "--models", "3", "--json").stdout)
    assert one["plans"] == [["toggle(l1)"]]


def test_solve_text_mode_prints_status_horizon_and_one_action_a_line(lights: Path) -> None:
    proc = cpmp("solve", lights)
    assert proc.returncode == 0 and progress_only(proc.stderr), proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[:2] == ["status: PLAN_FOUND", "horizon: 2"]
    assert sorted(lines[2:]) == ["toggle(l1)", "toggle(l2)"]
    proc = cpmp("solve", lights, "--max-horizon", "1")
    assert proc.returncode == 1
    assert proc.stdout.splitlines()[0] == "status: NO_PLAN_WITHIN_HORIZON"


def test_goal_option_replaces_the_goals_and_its_errors_are_located(lights: Path) -> None:
    assert json.loads(cpmp("solve", lights, "--goal", "on(l2)", "--json").stdout)["plan"] \
        == ["toggle(l2)"]
    proc = cpmp("solve", lights, "--goal", "?- on(l1) & on(l2", "--json")
    data = error_json(proc)
    assert (data["error"]["file"], data["error"]["line"], data["error"]["column"]) \
        == ("<goal>", 1, 18)
    # the caret line shows the goal as typed, `?-` included
    assert proc.stderr.splitlines()[1].strip() == "?- on(l1) & on(l2"
    assert proc.stderr.splitlines()[2] == "    " + " " * 17 + "^"
    data = error_json(cpmp("solve", lights, "--goal", "on(l1) & lamp9", "--json"))
    assert data["error"]["column"] == 10 and "lamp9" in data["error"]["message"]


def test_python_dash_m_sitcalc_is_cpmp(lights: Path) -> None:
    for argv in [("solve", lights, "--json"), ("solve", lights, "--max-horizon", "1"),
                 ("query", lights, "legal(do([toggle(l1)], s0))", "--json"),
                 ("solve", "nowhere.sc", "--json")]:
        a, b = cpmp(*argv), cpmp(*argv, command=PY_M)
        assert a.returncode == b.returncode
        strip = re.compile(r'"[a-z_]*seconds": [0-9.e-]+')
        assert strip.sub("", a.stdout) == strip.sub("", b.stdout)


# --------------------------------------------------------------------------- time-outs


@pytest.mark.parametrize("text", [PIGEONS, BIG_GROUNDING], ids=["solving", "grounding"])
def test_timeout_ends_a_long_solve_or_grounding(tmp_path: Path, text: str) -> None:
    """Both take minutes; `--timeout 0.5` ends them (the subprocess limit guards a hang).
    Which phase the deadline meets depends on the machine's speed, so it is not asserted
    here (the API tests below pin it down); nor is the time taken."""
    path = write(tmp_path, "hard.sc", text)
    proc = cpmp("solve", path, "--timeout", "0.5", "--json")
    assert proc.returncode == 1, proc.stderr
    data = json.loads(proc.stdout)
    assert data["status"] == "TIMEOUT"
    assert data["stats"]["reason"].startswith("time-out after 0.5 s ")


def test_api_timeout_while_solving_says_so() -> None:
    """The pigeons ground to horizon 11 first, without a deadline; then only the solve can
    meet the time-out, however fast the machine."""
    from sitcalc.solving.solver import IncrementalPlanner

    theory = sitcalc.loads(PIGEONS)
    planner = IncrementalPlanner(sitcalc.compile_program(theory), theory)
    while planner.advance() < 11:
        pass
    result = planner.solve_at(11, timeout=0.3)
    assert result.status is Status.TIMEOUT
    assert result.reason == "time-out after 0.3 s at horizon 11 while solving"


def test_api_timeout_covers_a_big_step_grounding() -> None:
    theory = sitcalc.loads("fluent p.\naction a.\na causes p.\ngoal p.\n")
    program = sitcalc.compile_program(theory).add("base", "num(1..110).").add(
        "step", "heavy(X,Y,Z,t) :- num(X), num(Y), num(Z).")
    result = sitcalc.solve_program(program, theory=theory, timeout=0.3)
    assert result.status is Status.TIMEOUT
    assert "grounding horizon 1" in result.reason
    # the engine is still usable (a new control each call)
    assert sitcalc.solve(theory).status is Status.PLAN_FOUND


def test_api_timeout_counts_from_the_call() -> None:
    theory = sitcalc.loads(LIGHTS)
    assert sitcalc.solve(theory, timeout=1e-9).status is Status.TIMEOUT
    assert sitcalc.solve(theory, timeout=float("inf")).status is Status.PLAN_FOUND


# --------------------------------------------------------------------------- signals


def _interrupt(argv: list[str]) -> subprocess.CompletedProcess[str]:
    """Run `argv`, send it Ctrl-C (SIGINT) once clingo works, and collect it. clingo works in
    threads of its own (a grounding worker, the solve), so the process has more than one
    thread then: waiting for that, not for a fixed delay, keeps the Ctrl-C out of the
    interpreter's start-up on a loaded machine."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    tasks = Path(f"/proc/{proc.pid}/task")
    for _ in range(600):
        if proc.poll() is not None or (tasks.is_dir() and len(list(tasks.iterdir())) > 1):
            break
        time.sleep(0.1)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    return subprocess.CompletedProcess(argv, proc.returncode, out, err)


@pytest.mark.parametrize("text", [PIGEONS, BIG_GROUNDING], ids=["solving", "grounding"])
def test_ctrl_c_exits_130_at_once_without_a_traceback(tmp_path: Path, text: str) -> None:
    path = write(tmp_path, "hard.sc", text)
    proc = _interrupt([*CPMP, "solve", str(path), "--json"])
    assert proc.returncode == 130  # (communicate's limit guards a hang; no timing asserted)
    no_traceback(proc)
    assert "interrupted" in proc.stderr
    assert json.loads(proc.stdout)["status"] == "ERROR"  # --json: stdout is still JSON


def test_closed_pipe_is_quiet(tmp_path: Path) -> None:
    path = write(tmp_path, "many.sc", MANY)
    shell = f"{' '.join(CPMP)} solve {path} --models 3000 | head -1"
    proc = subprocess.run(["bash", "-o", "pipefail", "-c", shell], capture_output=True,
                          text=True, timeout=60)
    assert proc.stdout == "status: PLAN_FOUND\n"
    assert progress_only(proc.stderr), proc.stderr
    assert proc.returncode in (0, 141)


# --------------------------------------------------------------------------- bad input


def test_bad_files_are_named_errors(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.sc"
    os.mkfifo(fifo)
    cases = {
        tmp_path / "missing.sc": "no such file",
        tmp_path: "is a directory",
        fifo: "not a regular file",  # opening it would block for good
        write(tmp_path, "binary.sc", b"\x00\xff\xfe\x89PNG\r\n\x1a\n"): "not UTF-8",
        write(tmp_path, "latin1.sc", "fluent caf\xe9.\n".encode("latin-1")): "not UTF-8",
    }
    for path, words in cases.items():
        for command in (["solve"], ["check"], ["query"]):
            argv = [*command, path, *(["legal(do([], s0))"] if command == ["query"] else [])]
            data = error_json(cpmp(*argv, "--json", timeout=20))
            assert words in data["error"]["message"]
            assert str(path) in data["error"]["message"] or data["error"]["file"] == str(path)
    data = error_json(cpmp("solve", tmp_path / "latin1.sc", "--json"))
    assert (data["error"]["line"], data["error"]["column"]) == (1, 11)


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads files whatever their mode")
def test_unreadable_file(tmp_path: Path) -> None:  # pragma: no cover - not run as root
    path = write(tmp_path, "secret.sc", LIGHTS)
    path.chmod(0)
    assert "permission denied" in error_json(cpmp("solve", path, "--json"))["error"]["message"]


def test_empty_theory_plans_the_empty_plan(tmp_path: Path) -> None:
    data = json.loads(cpmp("solve", write(tmp_path, "empty.sc", ""), "--json").stdout)
    assert (data["status"], data["horizon"], data["plan"]) == ("PLAN_FOUND", 0, [])


@pytest.mark.parametrize("argv, words", [
    (["--max-horizon", "-1"], "max-horizon"),
    (["--max-horizon", "many"], "max-horizon"),
    (["--min-horizon", "-3"], "min-horizon"),
    (["--min-horizon", "99999999999"], "min-horizon"),
    (["--min-horizon", "5", "--max-horizon", "2"], "min-horizon"),
    (["--models", "-1"], "models"),
    (["--models", "99999999999"], "models"),
    (["--timeout", "0"], "timeout"),
    (["--timeout", "-1"], "timeout"),
    (["--timeout", "nan"], "timeout"),
    (["--bogus"], "unrecognized"),
    (["--goal"], "--goal"),
])
def test_bad_options_exit_2_with_json(lights: Path, argv: list[str], words: str) -> None:
    # in-process (fast); the console script is the same main (test_python_dash_m...)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["solve", str(lights), *argv, "--json"])
    assert code == 2, err.getvalue()
    data = json.loads(out.getvalue())
    assert data["status"] == "ERROR" and words in data["error"]["message"]
    assert "Traceback" not in err.getvalue()


def test_huge_numbers_are_bounds_or_clear_errors(lights: Path) -> None:
    proc = cpmp("solve", lights, "--max-horizon", "99999999999", "--json")
    assert proc.returncode == 0 and json.loads(proc.stdout)["horizon"] == 2
    for value in ("inf", "1e300"):
        proc = cpmp("solve", lights, "--timeout", value)
        assert proc.returncode == 0, proc.stderr


def test_missing_arguments_and_unknown_commands(lights: Path) -> None:
    for argv in [("solve",), ("query", lights), ("query",), ("frobnicate",), ()]:
        proc = cpmp(*argv)
        assert proc.returncode == 2 and proc.stdout == ""
        no_traceback(proc)
    error_json(cpmp("solve", "--json"))


def test_deeply_nested_input_is_a_clear_error(tmp_path: Path, lights: Path) -> None:
    deep = "~" * 5000 + "on(l1)"
    data = error_json(cpmp("solve", lights, "--goal", deep, "--json"))
    assert data["error"].get("file") == "<goal>" or "--goal" in data["error"]["message"]
    path = write(tmp_path, "deep.sc", LIGHTS.replace("goal on(l1)", "goal " + "(" * 3000
                                                     + "on(l1)" + ")" * 3000))
    proc = cpmp("solve", path, "--json")
    if proc.returncode != 0:  # allowed to be refused, but clearly and at the file
        data = error_json(proc)
        assert data["error"].get("file") == str(path) or str(path) in data["error"]["message"]
    arith = write(tmp_path, "arith.sc", "sort n = 0..5.\nfluent v : n.\naction a.\n"
                  "initially v = 0.\na causes v = 1.\ngoal v = " + " + ".join(["0"] * 5000)
                  + " + 1.\n")
    proc = cpmp("solve", arith, "--json")
    if proc.returncode != 0:
        data = error_json(proc)
        assert data["error"].get("file") == str(arith) or str(arith) in data["error"]["message"]


def test_recursion_and_memory_errors_name_the_input() -> None:
    from sitcalc.tools import cli

    with cli._stage("t.sc", "reading and checking the theory"):
        assert cli._where() + "x" + cli._doing() == \
            "t.sc: x while reading and checking the theory"


@pytest.mark.slow
def test_grounding_explosion_is_a_timeout_not_a_hang(tmp_path: Path) -> None:
    # a million values in a sort (the most a range may have, parse.MAX_RANGE; a larger one
    # is refused before anything is ground): checking and grounding take long, --timeout
    # bounds them
    from sitcalc.language.parse import MAX_RANGE

    path = write(tmp_path, "huge.sc", f"sort n = 1..{MAX_RANGE}.\nfluent p(n).\naction a(n).\n"
                 "a(X) causes p(X).\ngoal p(3).\n")
    proc = cpmp("solve", path, "--timeout", "1", "--json")
    assert proc.returncode == 1 and json.loads(proc.stdout)["status"] == "TIMEOUT"


# --------------------------------------------------------------------------- cpmp query


def test_query_holds_and_legal_with_optional_prefix_and_period(lights: Path) -> None:
    for text in ["holds(on(l1), do([toggle(l1)], s0))", "holds(on(l1), do([toggle(l1)], s0)).",
                 "?- holds(on(l1), do([toggle(l1)], s0))",
                 "  ?-holds(on(l1), do([toggle(l1)], s0)) .  "]:
        proc = cpmp("query", lights, text, "--json")
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout)["answer"] is True
    proc = cpmp("query", lights, "holds(on(l1), do([toggle(l1)], s0))")
    assert proc.stdout == "true\n"


def test_query_illegal_sequence_names_index_action_reason(tmp_path: Path) -> None:
    door = write(tmp_path, "door.sc", "fluent open.\naction push.\naction enter.\n"
                 "poss(enter, S) <-> open(S).\npush causes open.\n")
    data = json.loads(cpmp("query", door, "?- legal(do([push, enter, enter], s0)).",
                           "--json").stdout)
    assert data["answer"] is True
    proc = cpmp("query", door, "legal(do([enter, push], s0))", "--json")
    assert proc.returncode == 0
    data = json.loads(proc.stdout)
    assert data["answer"] is False
    assert (data["index"], data["action"]) == (0, "enter")
    assert "precondition" in data["reason"]


def test_query_plan_goal(lights: Path) -> None:
    data = json.loads(cpmp("query", lights, "?- on(l1).", "--json").stdout)
    assert set(data) == {"status", "horizon", "plan", "stats"}
    assert data["plan"] == ["toggle(l1)"]


def test_query_errors_are_located_in_the_query(lights: Path) -> None:
    data = error_json(cpmp("query", lights, "legal(do([toggle(l1), toggle(l3)], s0))", "--json"))
    assert (data["error"]["file"], data["error"]["column"]) == ("<query>", 30)
    data = error_json(cpmp("query", lights, "holds(on(l1), do([toggle(L)], s0))", "--json"))
    assert data["error"]["column"] == 26
    data = error_json(cpmp("query", lights, "", "--json"))
    assert data["error"]["file"] == "<query>"


# --------------------------------------------------------------------------- Python API


def test_api_load_errors(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.sc"
    os.mkfifo(fifo)
    for path in (tmp_path / "missing.sc", tmp_path, fifo):
        with pytest.raises(CpmpError, match=re.escape(str(path))):
            sitcalc.load(path)
    with pytest.raises(CpmpError, match="not UTF-8") as info:
        sitcalc.load(write(tmp_path, "bin.sc", b"fluent p.\n\xff\n"))
    assert "bin.sc:2:1: error:" in info.value.render()


def test_api_solve_is_repeatable_and_validates_options() -> None:
    theory = sitcalc.load(PHONE)
    first = sitcalc.solve(theory)
    again = sitcalc.solve(theory)
    assert first.status is again.status is Status.PLAN_FOUND
    assert first.horizon == again.horizon == 9
    assert sitcalc.solve(theory, "called(num_a)").horizon == 5
    for bad in [{"max_horizon": -1}, {"max_horizon": True}, {"min_horizon": 2**40},
                {"models": 0}, {"timeout": 0}, {"timeout": "1"}]:
        with pytest.raises(CpmpError):
            sitcalc.solve(theory, **bad)
    with pytest.raises(CpmpError, match="goal"):
        sitcalc.solve(theory, 42)  # type: ignore[arg-type]
    with pytest.raises(CpmpError) as info:
        sitcalc.solve(theory, "called(num_a")
    assert "<goal>:1:13" in str(info.value)


def test_api_query() -> None:
    theory = sitcalc.load(PHONE)
    answer = sitcalc.query(theory, "legal(do([push(num_a)], s0))")
    assert (answer.answer, answer.index, answer.action, answer.reason) == \
        (False, 0, "push(num_a)", "precondition")
    assert sitcalc.query(theory, "?- holds(pressed(key1), do([push(key1)], s0)).").answer
    plan = sitcalc.query(theory, "?- called(num_a).")
    assert plan.status is Status.PLAN_FOUND  # type: ignore[union-attr]


def test_docstring_grounding_example_runs() -> None:
    theory = sitcalc.load(PHONE)
    program = sitcalc.compile_program(theory)
    program = program.add("base", "region(r1).")
    result = sitcalc.solve_program(program, theory=theory)
    assert result.status is Status.PLAN_FOUND and result.horizon == 9


# --------------------------------------------------------------------------- the REPL


def test_repl_script_with_bad_lines_goes_on(lights: Path) -> None:
    script = (b"?- on(l1).\n"
              b"\xff\xfe garbage\n"  # not UTF-8: reported, the session goes on
              b"fluent q\n"  # no final '.': reported when the next command starts
              b":horizon 99999999999\n"
              b"?- on(l2).\n"
              b":horizon auto\n"
              b":models 0\n"
              b":frobnicate\n"
              b"?- legal(do([toggle(l1), toggle(l3)], s0)).\n"
              b"?- " + b"~" * 3000 + b"on(l1).\n"
              b"?- on(l2).\n")
    proc = subprocess.run([*CPMP, "repl", str(lights)], input=script, capture_output=True,
                          timeout=60)
    out, err = proc.stdout.decode(), proc.stderr.decode("utf-8", "replace")
    assert proc.returncode == 0
    assert "Traceback" not in err and "internal error" not in err
    assert out.count("PLAN_FOUND") == 2 and out.endswith("  1. toggle(l2)\n")
    assert "<input>:2:1: error: this line is not UTF-8 text" in err
    assert "<input>:3:9: error:" in err
    assert "clingo's integers" in err
    assert "<input>:9:" in err
    strict = subprocess.run([*CPMP, "repl", str(lights), "--strict"], input=script,
                            capture_output=True, timeout=60)
    assert strict.returncode == 2 and strict.stdout.decode().count("PLAN_FOUND") == 1
