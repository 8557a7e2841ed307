"""The checked theory: what `check.check(TheoryFile)` returns and every later stage reads.

Axioms are kept as checked AST nodes (see `ast.py`: situations split off into `App.sit`,
variables carrying their domains). Symbol tables and the initial situation are ground and
plain (tuples of values), so the compiler, the oracle and the motion layer never re-derive
them.
"""

from __future__ import annotations

from dataclasses import field
from functools import cached_property

from sitcalc.frozen import frozen
from sitcalc.language.ast import (
    Always,
    EffectAxiom,
    Goal,
    Pos,
    PossAxiom,
    SSAxiom,
    SymbolKind,
    TheoryFile,
    Value,
)

GroundAtom = tuple[str, tuple[Value, ...]]  # ("pressed", ("key1",)), ("locked", ())


def value_key(value: object) -> tuple[int, int, str]:
    """The order of values everywhere (sorts, atoms, messages, the compiled program): integers
    ascending, then constants by name."""
    if isinstance(value, bool):  # pragma: no cover - never a sort value
        return (2, int(value), "")
    if isinstance(value, int):
        return (0, value, "")
    return (1, 0, str(value))


def atom_key(atom: GroundAtom) -> tuple[str, tuple[tuple[int, int, str], ...]]:
    """A total order on ground atoms whose arguments mix constants and integers."""
    return (atom[0], tuple(value_key(v) for v in atom[1]))


@frozen
class Signature:
    """A declared fluent, rigid or action symbol."""

    name: str
    kind: SymbolKind  # FLUENT, FUNCTIONAL, RIGID or ACTION
    args: tuple[tuple[Value, ...], ...]  # the domain of each argument position
    arg_sorts: tuple[str, ...]  # how each argument's sort was written, for messages
    value: tuple[Value, ...] | None = None  # FUNCTIONAL only: the value domain
    value_sort: str | None = None
    shared: bool = False
    pos: Pos | None = field(default=None, compare=False)

    @property
    def arity(self) -> int:
        return len(self.args)


@frozen
class Theory:
    """A checked Basic Action Theory: sorts, symbols, rigid facts, axioms, initial situation,
    state constraints and goals, with every formula in checked form (see `ast`)."""

    path: str
    source: TheoryFile
    sorts: tuple[tuple[str, tuple[Value, ...]], ...]  # name -> its values, sorted
    constants: tuple[str, ...]  # every constant of every sort, sorted
    symbols: tuple[Signature, ...]  # fluents, functional fluents, rigids, actions
    rigid_facts: tuple[GroundAtom, ...]
    poss: tuple[PossAxiom, ...]  # at most one per action
    ssas: tuple[SSAxiom, ...]  # at most one per fluent
    effects: tuple[EffectAxiom, ...]
    init_true: tuple[GroundAtom, ...]  # relational fluent atoms true in s0 (closed world)
    init_values: tuple[tuple[GroundAtom, Value], ...]  # functional atom -> value in s0
    constraints: tuple[Always, ...]
    goals: tuple[Goal, ...]

    @cached_property
    def sort_map(self) -> dict[str, tuple[Value, ...]]:
        return dict(self.sorts)

    @cached_property
    def symbol_map(self) -> dict[str, Signature]:
        return {s.name: s for s in self.symbols}

    def of_kind(self, *kinds: SymbolKind) -> tuple[Signature, ...]:
        return tuple(s for s in self.symbols if s.kind in kinds)

    @property
    def fluents(self) -> tuple[Signature, ...]:
        return self.of_kind(SymbolKind.FLUENT, SymbolKind.FUNCTIONAL)

    @property
    def actions(self) -> tuple[Signature, ...]:
        return self.of_kind(SymbolKind.ACTION)

    @property
    def shared(self) -> tuple[Signature, ...]:
        return tuple(s for s in self.fluents if s.shared)
