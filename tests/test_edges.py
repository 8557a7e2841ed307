"""Issue 25's edges of the input: integers at and past clingo's 32-bit range, literals with
thousands of digits, bytes a path or a file cannot hold. Each answer is either the right one
(checked against the plain-Python oracle) or a project error with `file:line:column`, never a
wrong status, a hang, or an exception of Python's own."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import sitcalc
from sitcalc.errors import CpmpError, SourceError
from sitcalc.progression.oracle import shortest_plan
from sitcalc.solving.result import Status

INT_MAX = 2**31 - 1
INT_MIN = -(2**31)


def located(error: CpmpError) -> list[SourceError]:
    """The located errors of `error` (one, or each of a CheckErrors)."""
    items = getattr(error, "errors", (error,))
    assert items, error
    for item in items:
        assert isinstance(item, SourceError) and item.pos is not None, repr(item)
        assert item.pos.line >= 1 and item.pos.column >= 1, item.pos
    return list(items)


def refused(text: str, tmp_path: Path, name: str = "t.sc") -> SourceError:
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(CpmpError) as caught:
        sitcalc.load(path)
    return located(caught.value)[0]


# ------------------------------------------------------------------- clingo's integers

COUNTER = """\
sort n = {lo}..{hi}.
fluent f : n.
action inc.
poss(inc, S) <-> f(S) < {hi}.
inc causes f = f + 1.
initially f = {lo}.
goal f > {goal}.
"""


def test_a_literal_past_clingos_integers_is_refused_where_it_stands(tmp_path: Path) -> None:
    """The issue's case: clingo read 2147483650 as -2147483646, the sort came out empty and
    the answer was UNSOLVABLE although a 6-step plan exists."""
    text = COUNTER.format(lo=2147483640, hi=2147483650, goal=2147483645)
    error = refused(text, tmp_path)
    assert (error.pos.line, error.pos.column) == (1, 22)
    assert "2147483650" in error.message and str(INT_MAX) in error.message


@pytest.mark.parametrize("literal, line", [("-2147483649", 1), ("99999999999", 7)])
def test_literals_past_either_end_are_refused(tmp_path: Path, literal: str, line: int) -> None:
    text = COUNTER.format(lo=0, hi=10, goal=5)
    text = text.replace("sort n = 0", f"sort n = {literal}") if line == 1 else \
        text.replace("goal f > 5", f"goal f > {literal}")
    assert refused(text, tmp_path).pos.line == line


def test_arithmetic_that_may_leave_clingos_integers_is_refused(tmp_path: Path) -> None:
    """`f + 1` with f up to 2147483647 may be 2147483648, which clingo wraps to -2147483648:
    refused at the `+`, with the values it may take."""
    text = COUNTER.format(lo=INT_MAX - 7, hi=INT_MAX, goal=INT_MAX - 2)
    error = refused(text, tmp_path)
    assert error.pos.line == 5
    assert "2147483648" in error.message


def test_subtraction_at_the_bottom_is_refused(tmp_path: Path) -> None:
    text = ("sort n = -2147483648..-2147483640.\nfluent f : n.\naction dec.\n"
            "dec causes f = f - 1.\ninitially f = -2147483640.\ngoal f = -2147483648.\n")
    error = refused(text, tmp_path)
    assert error.pos.line == 4
    assert "-2147483649" in error.message


EDGE = """\
sort n = {lo}..{hi}.
fluent f : n.
action set(n).
poss(set(X), S) <-> X > f(S).
set(X) causes f = X.
initially f = {lo}.
goal f >= {goal} & f != {hi}.
"""


@pytest.mark.parametrize("lo, hi", [(INT_MAX - 7, INT_MAX), (INT_MIN, INT_MIN + 7)])
def test_sorts_at_either_end_of_clingos_integers_solve_as_the_oracle(lo: int, hi: int) -> None:
    """A sort ending exactly at 2147483647 made clingo ground without end (its range loop
    wraps); the values at both ends must solve exactly, as the oracle says. Run in a child
    process so that a hang ends the test instead of the suite (the limit is only a guard)."""
    text = EDGE.format(lo=lo, hi=hi, goal=hi - 3)
    oracle = shortest_plan(sitcalc.loads(text))
    assert oracle.length == 1
    code = (
        "import sys, sitcalc\n"
        "r = sitcalc.solve(sitcalc.loads(sys.stdin.read()), max_horizon=4)\n"
        "print(r.status.name, r.horizon)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], input=text, capture_output=True,
                          text=True, timeout=300)
    assert done.stdout.split() == ["PLAN_FOUND", "1"], done.stderr[-2000:]


def test_no_plan_past_the_top_value() -> None:
    """`f > 2147483647` holds for no value: NO plan (proven), as the oracle says, not a plan
    read from a wrapped comparison."""
    text = EDGE.format(lo=INT_MAX - 3, hi=INT_MAX, goal=INT_MAX - 1).replace(
        "goal f >= 2147483646 & f != 2147483647", "goal f > 2147483646 & f != 2147483647")
    theory = sitcalc.loads(text)
    oracle = shortest_plan(theory)
    assert oracle.length is None and oracle.exhausted
    assert sitcalc.solve(theory, max_horizon=6).status is Status.UNSOLVABLE


# ------------------------------------------------------------------- huge literals


HUGE = "9" * 5000


@pytest.mark.parametrize("text, line", [
    (f"sort n = 0..{HUGE}.\n", 1),
    (f"sort n = 0..3.\nfluent f : n.\ninitially f = {HUGE}.\n", 3),
    (f"sort n = 0..3.\nfluent f : n.\ninitially f = 0.\ngoal f = -{HUGE}.\n", 4),
    (f"sort n = {{1, {HUGE}}}.\n", 1),
])
def test_literals_with_thousands_of_digits_are_located_errors(tmp_path: Path, text: str,
                                                              line: int) -> None:
    """Python's int-string limit (4300 digits) raised a plain ValueError out of load."""
    error = refused(text, tmp_path)
    assert error.pos.line == line
    assert len(error.render()) < 2000  # the message does not repeat the 5000 digits


def test_a_huge_goal_literal_is_located_in_the_goal_text() -> None:
    theory = sitcalc.loads("sort n = 0..3.\nfluent f : n.\ninitially f = 0.\n")
    with pytest.raises(CpmpError) as caught:
        sitcalc.solve(theory, f"f = {HUGE}")
    assert located(caught.value)[0].pos.file == "<goal>"


# ------------------------------------------------------------------- paths and bytes


def test_a_nul_byte_in_an_include_path_is_a_located_error(tmp_path: Path) -> None:
    error = refused('sort n = 0..1.\ninclude "a\x00b.sc".\n', tmp_path)
    assert error.pos.line == 2
    assert "NUL" in error.message


def test_a_nul_byte_in_a_theory_path_is_an_error() -> None:
    with pytest.raises(CpmpError, match="NUL"):
        sitcalc.load("a\x00b.sc")


# ------------------------------------------------------------------- worlds

PHONE = Path(__file__).resolve().parent.parent / "examples" / "phone" / "world.toml"


def world_error(text: str, tmp_path: Path) -> SourceError:
    from motion.errors import WorldError
    from motion.world import load_world

    path = tmp_path / "world.toml"
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    with pytest.raises(WorldError) as caught:
        load_world(path)
    return located(caught.value)[0]


def line_of(text: str, fragment: str) -> int:
    return next(n for n, line in enumerate(text.splitlines(), 1) if fragment in line)


@pytest.mark.parametrize("old, new", [
    ("vertices = 80000", "vertices = 99999999999999999999"),
    ("vertices = 80000", "vertices = 0"),
    ("resolution = 0.05", "resolution = 1e-300"),
    ("resolution = 0.05", "resolution = 1e300"),
    ("seed = 1", "seed = -1"),
    ("neighbours = 10", "neighbours = 100000"),
    ("hand_radius = 0.03", "hand_radius = 1e-300"),
    ("size = [3.0, 3.0, 0.1]", "size = [3.0, 3.0, 1e9]"),
    ("pos = [0.0, 0.0, -0.10]", "pos = [0.0, 0.0, -1e12]"),
    ("pos = [0.0, 0.0, -0.10]", "pos = [0.0, 0.0, 99999999999999999999999999]"),
])
def test_world_values_outside_their_range_are_refused_at_the_key(
        tmp_path: Path, old: str, new: str) -> None:
    """`vertices = 99999999999999999999` or `resolution = 1e-300` were accepted and the
    roadmap build then ran without end."""
    text = PHONE.read_text()
    assert old in text
    text = text.replace(old, new, 1)
    error = world_error(text, tmp_path)
    assert error.pos.line == line_of(text, new)
    assert "accepted range" in error.message or "finite" in error.message, error.message


def test_a_world_file_that_is_not_utf8_is_a_located_error(tmp_path: Path) -> None:
    """load_world raised UnicodeDecodeError."""
    text = PHONE.read_text().replace('name = "phone"', 'name = "t\udce9l\udce9phone"')
    error = world_error(text, tmp_path)
    assert error.pos.line == line_of(PHONE.read_text(), 'name = "phone"')
    assert "UTF-8" in error.message


def test_a_button_inside_a_wall_is_refused_naming_both(tmp_path: Path) -> None:
    """The issue's button inside the wall built a roadmap and ended in UNSOLVABLE with no
    word about the world. The wall spans x 0.55..0.60: key1 at x = 0.585 has its face
    (x = 0.575) inside it."""
    text = PHONE.read_text()
    old = "pos = [0.54, -0.33, 0.55]"
    text = text.replace(old, "pos = [0.585, -0.33, 0.55]", 1)
    error = world_error(text, tmp_path)
    assert "'key1'" in error.message and "'wall'" in error.message
    assert error.pos.line == line_of(text, 'name = "key1"') - 1  # its [[object]] header


def test_a_button_flush_with_a_wall_is_accepted(tmp_path: Path) -> None:
    """A face on the wall's surface (x = 0.55) is touchable: no error."""
    from motion.world import load_world

    text = PHONE.read_text().replace("pos = [0.54, -0.33, 0.55]", "pos = [0.56, -0.33, 0.55]", 1)
    path = tmp_path / "world.toml"
    path.write_text(text)
    assert load_world(path).object("key1").pose.xyz[0] == 0.56


# ------------------------------------------------------------------- PDDL


FERRY = Path(__file__).resolve().parent / "pddl" / "ferry"


def test_pddl_nested_past_the_recursion_limit_is_a_located_error(tmp_path: Path) -> None:
    """A precondition of 3000 nested `not`s gave 'nests too deeply' without file:line:column."""
    from sitcalc.pddl import load_pddl

    text = (FERRY / "domain.pddl").read_text()
    anchor = "(on ?car) (at-ferry ?loc))"
    deep = "(not " * 3000 + "(empty-ferry)" + ")" * 3000
    text = text.replace(anchor, f"(on ?car) (at-ferry ?loc) {deep})", 1)
    domain = tmp_path / "domain.pddl"
    domain.write_text(text)
    with pytest.raises(CpmpError) as caught:
        load_pddl(domain, FERRY / "p1.pddl")
    error = located(caught.value)[0]
    assert error.pos.file == str(domain)
    assert error.pos.line == line_of(text, deep[:50])


# ------------------------------------------------------------------- found by tools/fuzz.py


def test_a_syntax_error_inside_deep_negations_is_located(tmp_path: Path) -> None:
    """Explaining the error copied the parser's stack: RecursionError."""
    text = "sort b = {b1}.\naction push(b).\n" + "~(" * 3000 + "((x.\n"
    error = refused(text, tmp_path)
    assert error.pos.line >= 3


@pytest.mark.parametrize("old, new, what", [
    ("vertices = 80000", "vertices = " + "9" * 5000, "digits"),
    ("seed = 1", "seed = " + "[" * 3000 + "1" + "]" * 3000, "nested"),
])
def test_toml_that_python_cannot_read_is_a_located_world_error(
        tmp_path: Path, old: str, new: str, what: str) -> None:
    """tomllib raised ValueError (int-string limit) and RecursionError out of load_world."""
    text = PHONE.read_text().replace(old, new, 1)
    error = world_error(text, tmp_path)
    assert what in error.message


def test_a_world_file_name_too_long_is_a_located_error(tmp_path: Path) -> None:
    urdf = 'urdf = "' + "x" * 5000 + '.urdf"\nhand = "h"'
    text = PHONE.read_text().replace("joints = 5", urdf, 1)
    text = text.replace("link_lengths", "# link_lengths").replace("link_radius", "# link_radius")
    text = text.replace("hand_radius = 0.03", "")
    error = world_error(text, tmp_path)
    assert "not a usable file name" in error.message
