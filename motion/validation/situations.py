"""The situations a plan runs through: the theory's states, the shared valuation of each and
the movable obstacles present in it (what the replay and the viewer check and show)."""

from __future__ import annotations

from collections.abc import Sequence

from motion.errors import ValidationError
from motion.world import World
from sitcalc.check.theory import Theory
from sitcalc.errors import CpmpError
from sitcalc.frozen import frozen
from sitcalc.progression.evaluate import State, atom_str, execute, ground_atoms, holds

# --------------------------------------------------------------------------- the situations


@frozen
class _Situations:
    states: tuple[State, ...]
    valuations: tuple[frozenset[str], ...]  # shared labeled atoms true in s_k
    present: tuple[frozenset[str], ...]  # movable-state obstacles present in s_k


def shared_atoms(theory: Theory) -> tuple[str, ...]:
    """Every ground atom of the theory's shared fluents, in `.sc` syntax."""
    out: list[str] = []
    for sig in theory.shared:
        out.extend(atom_str(a) for a in ground_atoms(theory, sig.name))
    return tuple(out)


def valuation(theory: Theory, state: State, atoms: frozenset[str]) -> frozenset[str]:
    """The shared atoms among `atoms` that are true in `state`."""
    names = {sig.name for sig in theory.shared}
    return frozenset(s for s in (atom_str(a) for a in state.true if a[0] in names) if s in atoms)


def obstacle_conditions(theory: Theory, world: World) -> dict[str, object]:
    """Each movable-state obstacle's `present_while`, checked against `theory`."""
    from sitcalc.check import check_formula

    out: dict[str, object] = {}
    for obstacle in world.movable_obstacles:
        formula = obstacle.condition
        if formula is None:
            from sitcalc.language.parse import parse_formula

            formula = parse_formula(
                obstacle.condition_text or "", f"<present_while of {obstacle.name}>"
            )
        try:
            out[obstacle.name] = check_formula(
                theory, formula, where="obstacle", text=obstacle.condition_text, free_vars=True
            )
        except CpmpError as exc:
            raise ValidationError(
                f"the obstacle {obstacle.name!r} of the world: its present_while "
                f"{obstacle.condition_text!r} does not fit the theory: {exc}"
            ) from None
    return out


def situations(
    theory: Theory, world: World, plan: Sequence[str], labeled: frozenset[str]
) -> _Situations:
    try:
        run = execute(theory, list(plan))
    except CpmpError as exc:
        raise ValidationError(f"the plan cannot be read: {exc}") from None
    if not run.ok:
        assert run.index is not None
        raise ValidationError(
            f"plan step {run.index + 1} ({plan[run.index]}): the action is not executable "
            f"in its situation: {run.failure}"
        )
    conditions = obstacle_conditions(theory, world)
    present = tuple(
        frozenset(name for name, phi in conditions.items() if holds(theory, phi, state))  # type: ignore[arg-type]
        for state in run.states
    )
    values = tuple(valuation(theory, state, labeled) for state in run.states)
    return _Situations(run.states, values, present)
