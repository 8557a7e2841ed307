"""The program T(ATM, BAT) clingo solves: the theory compiled (without the actions motion can
never realize), the abstraction's facts, encodings/cpmp.lp and the `present/2` rules compiled
from every movable obstacle's `present_while` formula; those formulas are also evaluated in
Python, in states of the theory (`present_in`)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

from motion.errors import WorldError
from motion.extraction.abstraction import Abstraction
from motion.planning.problem import CpmpProblem
from sitcalc.check.theory import Theory
from sitcalc.compile.program import PARTS, Program
from sitcalc.compile.resources import encoding_parts
from sitcalc.errors import CpmpError
from sitcalc.language.ast import Formula

if TYPE_CHECKING:
    from motion.world import World


def check_condition(theory: Theory, world: World, name: str, text: str, parsed: Any) -> Formula:
    """An obstacle's present_while formula, checked against the theory's symbols."""
    from sitcalc.check import check_formula
    from sitcalc.language.parse import parse_formula

    obstacle = next((o for o in world.obstacles if o.name == name), None)
    where = getattr(obstacle, "pos", None)
    try:
        formula = parsed if parsed is not None else parse_formula(text, f"<present_while {name}>")
        return check_formula(theory, formula, where="a present_while formula", text=text)
    except CpmpError as error:
        message = getattr(error, "message", None) or str(error)
        raise WorldError(
            f"obstacle {name!r}: present_while = {text!r} does not fit the theory "
            f"{theory.path}: {message}",
            pos=where,
        ) from None


def present_rules(theory: Theory, world: World, compiler: Any) -> Program:
    """`present(O,0)` (base) and `present(O,t)` (step) rules for every movable obstacle,
    compiled from its present_while formula by `compiler` (the `sitcalc.compile.Compiler`
    that compiled the theory, so auxiliary predicates get fresh names).

    sitcalc.compile has no public formula-to-rules function; this uses the compiler's
    internal statement API the way `compile_constraint` does."""
    from motion.extraction.extract import asp_name
    from sitcalc.compile import ZERO, ASym, T, pos

    compiler.blocks = {part: [] for part in PARTS}
    for obstacle in world.movable_obstacles:
        text = obstacle.condition_text or ""
        formula = check_condition(theory, world, obstacle.name, text, obstacle.condition)
        name = asp_name(obstacle.name)
        st = compiler.stmt(formula)
        for body in compiler.bodies(st, formula, compiler.ctx(st, ZERO, "base"), True):
            compiler.add_rule(st, "base", pos("present", ASym(name), ZERO), body)
        for body in compiler.bodies(st, formula, compiler.ctx(st, T, "step"), True):
            compiler.add_rule(st, "step", pos("present", ASym(name), T), body)
        compiler.emit(f"% obstacle {obstacle.name} is present while {text}", st)
    program = Program()
    for part in PARTS:
        program = program.add(part, "\n".join(compiler.blocks[part]) + "\n")
    return program


def resolve_goal(theory: Theory, goal: Formula | str | None) -> Formula | None:
    """A goal given as text, parsed and checked against `theory`; a formula or None as is."""
    if isinstance(goal, str):
        from sitcalc.solving.solver import parse_goal

        return parse_goal(theory, goal)
    return goal


def motion_program(
    problem: CpmpProblem, goal: Formula | None = None, *, abstraction: Abstraction | None = None
) -> Program:
    """The compiled theory (without the actions motion can never realize) joined to the
    abstraction's facts (the compact one unless `abstraction` is given), present/2 rules and
    encodings/cpmp.lp."""
    from sitcalc.compile import Compiler

    theory = problem.analysis.theory
    compiler = Compiler(theory)
    program = compiler.compile(goal)
    program = program.merge(present_rules(theory, problem.world, compiler))
    program = (abstraction or problem.analysis.compact).add_to(program)
    for part, text in encoding_parts("cpmp.lp").items():
        program = program.add(part, text)
    return program


def initial_present(problem: CpmpProblem) -> frozenset[str]:
    """The movable obstacles present in s0 (their formulas evaluated by
    sitcalc.progression.evaluate)."""
    from sitcalc.progression.evaluate import initial_state

    return present_in(problem, [initial_state(problem.theory)])[0]


def present_in(problem: CpmpProblem, states: Iterable[Any]) -> list[frozenset[str]]:
    from sitcalc.progression.evaluate import holds

    conditions = [
        (
            o.name,
            check_condition(
                problem.theory, problem.world, o.name, o.condition_text or "", o.condition
            ),
        )
        for o in problem.world.movable_obstacles
    ]
    return [
        frozenset(name for name, phi in conditions if holds(problem.theory, phi, s)) for s in states
    ]
