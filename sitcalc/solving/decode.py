"""Answer sets -> plans and states, in the vocabulary of docs/asp.md.

The solver copies the symbols it needs out of a clingo `Model` inside `on_model` (a model is
valid only there) and hands them here as plain sequences. Nothing in this module keeps a
reference to a clingo object beyond the call.

* A plan is a tuple of ground action terms in `.sc` syntax, ordered by step: clingo's own
  `str(Symbol)` form, which is the `.sc` form for the terms a theory can build
  (`move(d,table)`, `wait`, `goto(2)`, `goto(-1)`).
* A state (for queries) is read from `holds(F, T)` and `val(F, V, T)` at one `T` into
  `sitcalc.progression.evaluate.State`, the representation the reference interpreter uses, so the
  two can be compared directly.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

import clingo

from sitcalc.check.theory import GroundAtom
from sitcalc.errors import SolveError
from sitcalc.language.ast import Value

if TYPE_CHECKING:
    from sitcalc.progression.evaluate import State

__all__ = [
    "PLAN_ATOMS",
    "STATE_ATOMS",
    "decode_plan",
    "decode_state",
    "symbol_atom",
    "symbol_value",
]

PLAN_ATOMS = frozenset({"occurs"})
STATE_ATOMS = frozenset({"holds", "val"})


def symbol_value(symbol: clingo.Symbol) -> Value:
    """A sort value: an integer, or a constant's name (any other term: its text)."""
    if symbol.type == clingo.SymbolType.Number:
        return symbol.number
    if symbol.type == clingo.SymbolType.Function and not symbol.arguments and symbol.positive:
        return symbol.name
    return str(symbol)


def symbol_atom(symbol: clingo.Symbol) -> GroundAtom:
    """A ground fluent/action term as `(name, args)`: `push(key1)` -> `("push", ("key1",))`."""
    if symbol.type != clingo.SymbolType.Function or not symbol.positive:
        raise SolveError(f"not a ground atom or action term: {symbol}")
    return (symbol.name, tuple(symbol_value(arg) for arg in symbol.arguments))


def _step(symbol: clingo.Symbol, index: int) -> int | None:
    args = symbol.arguments
    if index >= len(args) or args[index].type != clingo.SymbolType.Number:
        return None
    return args[index].number


def decode_plan(symbols: Iterable[clingo.Symbol], horizon: int | None = None, *,
                idle_end: bool = False) -> tuple[str, ...]:
    """The plan in an answer set: the actions of `occurs(A, T)`, ordered by `T`.

    Exactly one action a step, for steps `1..n` (`n` is `horizon` when given, else the
    largest step present). Anything else means the program broke the vocabulary
    (SolveError). With `idle_end` (the solver's option: plans of at most `horizon` steps)
    the plan ends at the first step without an action; no action may follow it, and the
    steps after `horizon`, which belong to no plan, are ignored.
    """
    by_step: dict[int, list[str]] = {}
    for symbol in symbols:
        if symbol.type != clingo.SymbolType.Function or symbol.name != "occurs":
            continue
        if len(symbol.arguments) != 2:
            continue
        step = _step(symbol, 1)
        if step is None:
            continue
        by_step.setdefault(step, []).append(str(symbol.arguments[0]))
    last = horizon if horizon is not None else max(by_step, default=0)
    if idle_end:
        by_step = {step: acts for step, acts in by_step.items() if step <= last}
        end = next((step for step in range(1, last + 1) if step not in by_step), last + 1)
        if any(step >= end for step in by_step):
            raise SolveError(f"the answer set has an idle step {end} before an action; with "
                             "idle_end, idle steps come only at the end of a plan")
        last = end - 1
    plan: list[str] = []
    for step in range(1, last + 1):
        actions = by_step.get(step, [])
        if len(actions) != 1:
            what = "no action" if not actions else f"several actions ({', '.join(sorted(actions))})"
            raise SolveError(f"the answer set has {what} at step {step}; the program must "
                             f"choose exactly one occurs(A, {step})")
        plan.append(actions[0])
    extra = sorted(s for s in by_step if s < 1 or s > last)
    if extra:
        raise SolveError(f"the answer set has occurs/2 atoms at steps {extra} outside 1..{last}")
    return tuple(plan)


def decode_state(symbols: Iterable[clingo.Symbol], step: int) -> State:
    """The state at `step`: relational atoms from `holds(F, step)`, values from
    `val(F, V, step)` (a functional atom with several values is a SolveError)."""
    true: set[GroundAtom] = set()
    values: dict[GroundAtom, Value] = {}
    for symbol in symbols:
        if symbol.type != clingo.SymbolType.Function:
            continue
        if symbol.name == "holds" and len(symbol.arguments) == 2:
            if _step(symbol, 1) == step:
                true.add(symbol_atom(symbol.arguments[0]))
        elif symbol.name == "val" and len(symbol.arguments) == 3:
            if _step(symbol, 2) == step:
                atom = symbol_atom(symbol.arguments[0])
                value = symbol_value(symbol.arguments[1])
                if atom in values and values[atom] != value:
                    raise SolveError(f"the answer set gives {symbol.arguments[0]} two values "
                                     f"at step {step}: {values[atom]} and {value}")
                values[atom] = value
    from sitcalc.progression.evaluate import State  # the reference interpreter: only for queries

    return State.make(true, values)
