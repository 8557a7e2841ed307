"""sitcalc: Situation Calculus Basic Action Theories, compiled to ASP and solved with clingo.

The pipeline, one module or package a stage::

    parse (grammar.lark, parse.py) -> AST (ast.py) -> check (check/) -> Theory (theory.py)
    -> compile (compile/, encodings/sitcalc.lp) -> Program (program.py)
    -> solve (solving/: solver.py, planner.py) -> decode (decode.py) -> Result (result.py)

Quick use::

    import sitcalc
    theory = sitcalc.load("examples/phone/phone.sc")
    result = sitcalc.solve(theory)                      # shortest plan for the file's goals
    print(result.status, result.plan)
    sitcalc.query(theory, "holds(pressed(key1), do([push(key1)], s0))").answer

Grounding API (the motion layer adds roadmap facts this way)::

    program = sitcalc.compile_program(theory)
    program = program.add("base", "region(r1).")
    result = sitcalc.solve_program(program, theory=theory)
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any

from sitcalc.check.theory import Theory
from sitcalc.compile.program import Program
from sitcalc.errors import CpmpError, check_readable, decode_utf8
from sitcalc.language.ast import Formula, Query
from sitcalc.solving.result import QueryAnswer, Result, Stats, Status

__all__ = [
    "CpmpError",
    "Program",
    "QueryAnswer",
    "Result",
    "Stats",
    "Status",
    "Theory",
    "compile_program",
    "compile_text",
    "load",
    "loads",
    "query",
    "solve",
    "solve_program",
]

__version__ = "0.1.0"


def load(path: str | Path) -> Theory:
    """Parse and check a `.sc` theory file (includes resolved relative to it). A missing or
    unreadable path, a directory or a pipe is a `SourceError` naming it."""
    from sitcalc.check import check
    from sitcalc.language.parse import parse_file

    if not isinstance(path, str | PathLike):
        raise TypeError(f"sitcalc.load expects a file path, not {path!r}")
    check_readable(path)
    _check_utf8(path)
    return check(parse_file(path))


def _check_utf8(path: str | PathLike[str]) -> None:
    """A located error for a theory file that is not UTF-8 text (binary garbage, Latin-1)."""
    try:
        data = Path(path).read_bytes()
    except OSError:
        return  # the parser reports it
    decode_utf8(data, str(path))


def loads(text: str, file: str = "<string>") -> Theory:
    """Parse and check a theory given as text."""
    from sitcalc.check import check
    from sitcalc.language.parse import parse_text

    return check(parse_text(text, file))


def compile_program(theory: Theory, goal: Formula | str | None = None) -> Program:
    """The theory compiled to ASP (parts base, step(t), check(t)), ready to extend."""
    from sitcalc.compile import compile_theory

    return compile_theory(theory, _goal(theory, goal))


def compile_text(theory: Theory, goal: Formula | str | None = None) -> str:
    """The compiled program as clingo reads it (what `cpmp compile` prints)."""
    return compile_program(theory, goal).text()


def solve(theory: Theory, goal: Formula | str | None = None, **options: Any) -> Result:
    """A shortest plan for `goal` (default: the theory's goals). Options: max_horizon,
    min_horizon, timeout, models, clingo_args, on_step."""
    from sitcalc.solving.solver import solve as _solve

    return _solve(theory, goal, **options)


def solve_program(program: Program, **options: Any) -> Result:
    """Solve an (extended) program with the incremental horizon loop."""
    from sitcalc.solving.solver import solve_program as _solve_program

    return _solve_program(program, **options)


def query(theory: Theory, text: str | Query, **options: Any) -> QueryAnswer | Result:
    """Answer `holds(PHI, do([...], s0))`, `legal(do([...], s0))` or plan for a goal."""
    from sitcalc.solving.queries import query as _query

    return _query(theory, text, **options)


def _goal(theory: Theory, goal: Formula | str | None) -> Formula | None:
    if goal is None or not isinstance(goal, str):
        return goal
    from sitcalc.check import check_formula
    from sitcalc.language.parse import parse_formula

    return check_formula(theory, parse_formula(goal), where="goal")
