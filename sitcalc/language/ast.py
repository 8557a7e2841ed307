"""The typed AST of `.sc` theories: frozen dataclasses with tuples, every node with its position.

The parser (`parse.py`) builds these nodes from the text and nothing else. The checker
(`check/`) returns a *checked* copy of the same nodes in which

* every `App` whose symbol is a fluent or rigid carries no situation among its `args`: the
  situation argument is moved to `App.sit` (`None` when it was suppressed);
* every `Var` carries `domain`, the tuple of values it ranges over (sorted, deterministic),
  and `kind` (`"object"`, `"action"` or `"situation"`);
* every `App` carries `kind`: one of `SymbolKind`'s values.

Values of sorts are `str` (constants) or `int` (integers).
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from dataclasses import field, fields, is_dataclass
from enum import StrEnum

from sitcalc.frozen import frozen

Value = str | int

# The types of the field values that are not nodes (names, numbers, flags, absent parts):
# what a walk over the AST (`parse._check_depth`, `compile.nodes.all_var_names`) does not enter.
LEAF_TYPES: tuple[type, ...] = (str, int, float, bool, type(None))


@frozen
class Pos:
    """A source position: file, 1-based line and column (printed `file:line:column`)."""

    file: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


NOPOS = Pos("<none>", 0, 0)


class SymbolKind(StrEnum):
    UNKNOWN = "unknown"  # set by the parser; the checker resolves it
    CONSTANT = "constant"
    FLUENT = "fluent"  # relational fluent
    FUNCTIONAL = "functional"  # functional fluent (has a value sort)
    RIGID = "rigid"
    ACTION = "action"


# --------------------------------------------------------------------------- terms


@frozen
class Var:
    """A variable (`X`, `S`). The checker fills `domain` (the values it ranges over) and `kind`."""

    name: str
    pos: Pos = field(default=NOPOS, compare=False)
    domain: tuple[Value, ...] | None = None  # filled by the checker
    kind: str = "object"  # "object" | "action" | "situation"


@frozen
class Int:
    """An integer literal."""

    value: int
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class App:
    """A name with arguments: constant, fluent, rigid or action term (`push(B)`, `locked`)."""

    name: str
    args: tuple[Term, ...] = ()
    pos: Pos = field(default=NOPOS, compare=False)
    sit: Sit | None = None  # situation argument of a fluent (checked AST only)
    kind: SymbolKind = SymbolKind.UNKNOWN


@frozen
class Arith:
    """Integer arithmetic `left op right` with op in `+ -`."""

    op: str
    left: Term
    right: Term
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class S0:
    """The initial situation `s0`."""

    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Do:
    """`do(A, S)`; also the list form `do([a1, ..., an], s0)` (`actions` holds all of them)."""

    actions: tuple[Term, ...]
    sit: Sit
    pos: Pos = field(default=NOPOS, compare=False)


Sit = S0 | Do | Var
Term = Var | Int | App | Arith | S0 | Do


# --------------------------------------------------------------------------- formulas


@frozen
class BoolConst:
    """`true` or `false`."""

    value: bool
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Atom:
    """A relational fluent or rigid atom, or a 0-ary one (`locked`, `pressed(B, S)`)."""

    term: App
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Compare:
    """`left op right` with op in `= != < <= > >=`."""

    op: str
    left: Term
    right: Term
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class SetLit:
    """An inline value set `{a, b, 3}`."""

    items: tuple[Term, ...]
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class SortName:
    """A reference to a declared sort by its name."""

    name: str
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Member:
    """`term in {a, b}` or `term in sortname`."""

    term: Term
    collection: SetLit | SortName
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Not:
    """`~body`."""

    body: Formula
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class And:
    """`p1 & p2 & ...` (two or more parts)."""

    parts: tuple[Formula, ...]
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Or:
    """`p1 | p2 | ...` (two or more parts)."""

    parts: tuple[Formula, ...]
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Implies:
    """`left -> right`."""

    left: Formula
    right: Formula
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Iff:
    """`left <-> right`."""

    left: Formula
    right: Formula
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class VarDecl:
    """A quantified variable, with its written sort (`X: button`) or `None`."""

    name: str
    sort: SortRef | None = None
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Quant:
    """`forall`/`exists` over `vars`. In the checked AST, body's `Var`s carry their domains."""

    kind: str  # "forall" | "exists"
    vars: tuple[VarDecl, ...]
    body: Formula
    pos: Pos = field(default=NOPOS, compare=False)


Formula = BoolConst | Atom | Compare | Member | Not | And | Or | Implies | Iff | Quant


# --------------------------------------------------------------------------- sorts


@frozen
class RangeLit:
    """An integer range `lo..hi`."""

    lo: int
    hi: int
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class UnionSort:
    """`s1 + s2 + ...` where each part is a sort name, an inline set or a range."""

    parts: tuple[SortRef, ...]
    pos: Pos = field(default=NOPOS, compare=False)


SortRef = SortName | SetLit | RangeLit | UnionSort


# --------------------------------------------------------------------------- statements


@frozen
class SortDecl:
    """`sort name = expr.`"""

    name: str
    expr: SortRef
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class FluentDecl:
    """`fluent f(s1, s2).`, `fluent f : s.` (functional), `shared f(s).` (shared=True)."""

    name: str
    args: tuple[SortRef, ...]
    value: SortRef | None = None
    shared: bool = False
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class RigidDecl:
    """`rigid r(s1, s2).`: a situation-independent relation, given by facts."""

    name: str
    args: tuple[SortRef, ...]
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class ActionDecl:
    """`action a(s1, s2).`"""

    name: str
    args: tuple[SortRef, ...]
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Fact:
    """A bare literal statement: a rigid fact `adjacent(r1, r2).` or an initial-situation
    literal with explicit `s0` (`pressed(key1, s0).`, `~locked(s0).`, `floor(s0) = 2.`)."""

    formula: Formula
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class PossAxiom:
    """`poss(action, S) <-> body.`"""

    action: App
    sit: Var
    body: Formula
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class SSAxiom:
    """`f(args, do(A, S)) <-> body.` or `f(args, do(A, S)) = Y <-> body.` (value is Y)."""

    fluent: App  # args without the situation
    action_var: Var
    sit: Var
    value: Term | None
    body: Formula
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Effect:
    """One effect literal: `f(args)` (positive), `~f(args)`, or `f(args) = value`."""

    fluent: App
    positive: bool = True
    value: Term | None = None
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class EffectAxiom:
    """`action causes e1 & e2 if condition.`"""

    action: App
    effects: tuple[Effect, ...]
    condition: Formula | None = None
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Initially:
    """`initially formula.`: what holds in `s0`."""

    formula: Formula
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Always:
    """`always formula.`: a state constraint, required in every situation."""

    formula: Formula
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Goal:
    """`goal formula.`: a formula the plan's last situation must satisfy."""

    formula: Formula
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class Include:
    """`include "path".`: another theory file, read in its place."""

    path: str
    pos: Pos = field(default=NOPOS, compare=False)


Statement = (
    SortDecl
    | FluentDecl
    | RigidDecl
    | ActionDecl
    | Fact
    | PossAxiom
    | SSAxiom
    | EffectAxiom
    | Initially
    | Always
    | Goal
    | Include
)


@frozen
class TheoryFile:
    """The statements of a file with its includes resolved in place (in order).

    `Include` statements stay in the list (so positions of what they bring in are kept in
    the included statements themselves); `sources` maps each file read to its text, for
    error messages that show the line.
    """

    path: str
    statements: tuple[Statement, ...]
    sources: tuple[tuple[str, str], ...] = ()


# --------------------------------------------------------------------------- queries


@frozen
class PlanQuery:
    """`?- GOAL.`"""

    goal: Formula
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class HoldsQuery:
    """`?- holds(PHI, do([a1, ..., an], s0)).`"""

    formula: Formula
    actions: tuple[App, ...]
    pos: Pos = field(default=NOPOS, compare=False)


@frozen
class LegalQuery:
    """`?- legal(do([a1, ..., an], s0)).`"""

    actions: tuple[App, ...]
    pos: Pos = field(default=NOPOS, compare=False)


Query = PlanQuery | HoldsQuery | LegalQuery


# --------------------------------------------------------------------------- the walk


@functools.cache
def child_fields(cls: type) -> tuple[str, ...]:
    """The fields of a node class other than its position (computed once a class)."""
    return tuple(f.name for f in fields(cls) if f.name != "pos")


def nodes(node: object) -> Iterator[object]:
    """Every AST node under `node` (a node, or a tuple of nodes), `node` first, in the order
    of the fields: the one walk of the checker and the REPL. Positions, names and numbers are
    not nodes."""
    if isinstance(node, tuple):
        for item in node:
            yield from nodes(item)
        return
    if isinstance(node, LEAF_TYPES) or isinstance(node, Pos) or not is_dataclass(node) \
            or isinstance(node, type):
        return
    yield node
    for name in child_fields(type(node)):
        yield from nodes(getattr(node, name))
