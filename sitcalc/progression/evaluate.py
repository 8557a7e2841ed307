"""A plain-Python progression interpreter over the checked AST (no clingo).

This module is the reference semantics of the `.sc` language (docs/language.md) for ground,
finite theories. The checker (constraints true in `s0`), the query module (projection and
legality) and the oracle (`oracle.py`, breadth-first planning) use it, and the differential
tests compare it with the ASP encoding.

Representation
--------------
* A ground fluent, rigid or action term is a `GroundAtom`: `(name, args)`, e.g.
  `("pressed", ("key1",))`, `("locked", ())`, `("push", ("key1",))`, `("goto", (2,))`.
  Ground *actions* use the same tuples; `action_str` prints them in `.sc` syntax.
* A `State` is the set of true relational atoms plus the value of every functional atom.
  It is hashable (breadth-first search keeps sets of states).

Semantics (Reiter, *Knowledge in Action*)
-----------------------------------------
`progress(theory, state, action)` returns the successor state or a `Failure`:

1. `poss`: the action's precondition axiom, evaluated in `state` (no axiom: always possible).
2. Fluents with a successor state axiom: `F(x)` is true afterwards iff the right-hand side
   holds in `state` with `A` bound to the action; a functional `f(x) = Y <-> phi` gives the
   unique `Y` for which `phi` holds (none or several: the action is not executable, kind
   `"conflict"`).

   Variables range over the intersection of the sorts of the positions they fill, so a
   head variable may range over fewer values than its argument position
   (`push(K) causes pressed(K)` with `pressed(key)` speaks of the keys only). A precondition
   or successor state axiom is a complete definition: for instances outside its head
   variables' ranges the right-hand side is false (the action is not possible; the
   relational fluent is false; the functional fluent has no value, a conflict).
3. Fluents defined by effect axioms (explanation closure): `F` is true afterwards iff some
   effect axiom causes `F` with its condition true in `state`, or `F` was true and no effect
   cancels it; causing and cancelling at once leaves `F` true (`γ+ ∨ (F ∧ ¬γ−)`).
   A functional fluent takes the value its effects assign, and keeps its value otherwise;
   two different values, or a value outside the fluent's sort, make the action not
   executable (kind `"conflict"`). An effect on an atom outside its fluent's argument sorts
   is a conflict too. Free variables of an effect axiom are universally quantified: the axiom
   applies once for each binding whose condition holds.
4. Every state constraint must hold in the successor (kind `"constraint"`).

Formulas are evaluated in one state: situation arguments (`App.sit`) are ignored, the
caller chooses the state. A variable free in a formula and not bound by `env` is universally
quantified over its domain (the contract's reading of free variables in a statement).
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal, cast

from sitcalc.check.theory import GroundAtom, Signature, Theory, atom_key, value_key
from sitcalc.errors import CheckError, QueryError
from sitcalc.frozen import frozen
from sitcalc.language.ast import (
    S0,
    App,
    Arith,
    Atom,
    Compare,
    Do,
    Effect,
    EffectAxiom,
    Formula,
    Int,
    Member,
    Pos,
    PossAxiom,
    Quant,
    RangeLit,
    SetLit,
    SortName,
    SortRef,
    SSAxiom,
    SymbolKind,
    Term,
    UnionSort,
    Value,
    Var,
)
from sitcalc.language.semantics import (
    NO_VALUE,
    Semantics,
    arith_value,
    bindings,
    compare_values,
    match_args,
    symbol_kind,
)
from sitcalc.language.variables import effect_vars, free_vars, occurrences

__all__ = [
    "Env",
    "Execution",
    "Failure",
    "FailureKind",
    "GroundAction",
    "State",
    "action_str",
    "atom_str",
    "execute",
    "goal_holds",
    "ground_actions",
    "ground_atoms",
    "holds",
    "initial_state",
    "parse_ground_action",
    "progress",
    "constraints_hold",
    "quant_domain",
    "var_domain",
    "violated_constraint",
]

GroundAction = GroundAtom  # ("push", ("key1",)), ("wait", ())
EnvValue = Value | GroundAtom  # an object value, or a ground action for an action variable
Env = Mapping[str, EnvValue]
FailureKind = Literal["precondition", "constraint", "conflict"]


def _fmt_value(value: object) -> str:
    if isinstance(value, tuple) and len(value) == 2 and isinstance(value[0], str):
        return atom_str(value)  # type: ignore[arg-type]
    return str(value)


def atom_str(atom: GroundAtom) -> str:
    """`.sc` syntax of a ground atom or action: `move(d,table)`, `wait`, `goto(2)`."""
    name, args = atom
    if not args:
        return name
    return f"{name}({','.join(_fmt_value(a) for a in args)})"


action_str = atom_str


# --------------------------------------------------------------------------- states


@frozen
class State:
    """A ground state: relational atoms that are true, and the value of each functional atom.

    `values` is sorted by atom (see `atom_key`), so equal states compare and hash equal.
    """

    true: frozenset[GroundAtom]
    values: tuple[tuple[GroundAtom, Value], ...] = ()

    @staticmethod
    def make(true: Iterable[GroundAtom], values: Mapping[GroundAtom, Value]) -> State:
        items = sorted(values.items(), key=lambda item: atom_key(item[0]))
        return State(frozenset(true), tuple(items))

    def value(self, atom: GroundAtom) -> Value:
        """The value of a functional atom (KeyError if it has none)."""
        for key, val in self.values:
            if key == atom:
                return val
        raise KeyError(atom_str(atom))

    def value_map(self) -> dict[GroundAtom, Value]:
        return dict(self.values)

    def __contains__(self, atom: object) -> bool:
        return atom in self.true

    def describe(self) -> str:
        """The state as `.sc`-like text: true atoms, then `f = v` equalities."""
        parts = [atom_str(a) for a in sorted(self.true, key=atom_key)]
        parts += [f"{atom_str(a)} = {v}" for a, v in self.values]
        return ", ".join(parts) if parts else "(nothing true)"


@frozen
class Failure:
    """Why an action is not executable in a state."""

    kind: FailureKind
    detail: str
    pos: Pos | None = None

    def __str__(self) -> str:
        where = f" ({self.pos})" if self.pos is not None else ""
        return f"{self.kind}: {self.detail}{where}"


@frozen
class Execution:
    """The result of `execute`: the states visited and, if an action failed, which and why.

    `states[0]` is the initial state; `states[i]` the state after the first `i` actions. When
    `failure` is set, `index` is the 0-based position of the first action that is not
    executable and `states` ends with the state in which it was attempted.
    """

    states: tuple[State, ...]
    index: int | None = None
    failure: Failure | None = None

    @property
    def ok(self) -> bool:
        return self.failure is None

    @property
    def final(self) -> State:
        return self.states[-1]


# --------------------------------------------------------------------------- per-theory data


@dataclass
class _Context:
    """A theory prepared for evaluation: signatures, rigid facts, ground actions and axioms by
    action or fluent."""

    theory: Theory
    sigs: dict[str, Signature]
    rigid: frozenset[GroundAtom]
    actions: tuple[GroundAction, ...]
    poss: dict[str, PossAxiom]
    ssa: dict[str, SSAxiom]
    effects_by_action: dict[str, tuple[EffectAxiom, ...]]
    action_set: frozenset[GroundAction] = frozenset()
    atoms: dict[str, tuple[GroundAtom, ...]] = field(default_factory=dict)
    free: dict[int, tuple[Var, ...]] = field(default_factory=dict)  # id(formula/axiom) -> vars
    owned: frozenset[int] = frozenset()  # ids of the theory's own formulas

    def free_vars(self, phi: Formula) -> tuple[Var, ...]:
        """`free_vars(phi)`, cached (the theory keeps its formulas alive, so ids are stable;
        formulas from elsewhere are not cached)."""
        key = id(phi)
        cached = self.free.get(key)
        if cached is None:
            cached = free_vars(phi)
            if key in self.owned:
                self.free[key] = cached
        return cached

    def effect_vars(self, axiom: EffectAxiom) -> tuple[Var, ...]:
        """Every variable of an effect axiom (condition, effects), first occurrence order."""
        key = id(axiom)
        cached = self.free.get(key)
        if cached is None:
            cached = effect_vars(axiom)
            self.free[key] = cached
        return cached


_CACHE: dict[int, _Context] = {}
_CACHE_LIMIT = 256


def _context(theory: Theory) -> _Context:
    ctx = _CACHE.get(id(theory))
    if ctx is not None and ctx.theory is theory:
        return ctx
    sigs = dict(theory.symbol_map)
    actions: list[GroundAction] = []
    for sig in theory.actions:
        for args in itertools.product(*sig.args):
            actions.append((sig.name, tuple(args)))
    poss = {ax.action.name: ax for ax in theory.poss}
    ssa = {ax.fluent.name: ax for ax in theory.ssas}
    by_action: dict[str, list[EffectAxiom]] = {}
    for ax in theory.effects:
        by_action.setdefault(ax.action.name, []).append(ax)
    ctx = _Context(
        theory=theory,
        sigs=sigs,
        rigid=frozenset((name, tuple(args)) for name, args in theory.rigid_facts),
        actions=tuple(actions),
        action_set=frozenset(actions),
        poss=poss,
        ssa=ssa,
        effects_by_action={k: tuple(v) for k, v in by_action.items()},
        owned=frozenset(
            [id(ax.body) for ax in theory.poss]
            + [id(ax.body) for ax in theory.ssas]
            + [id(c.formula) for c in theory.constraints]
            + [id(g.formula) for g in theory.goals]
        ),
    )
    if len(_CACHE) >= _CACHE_LIMIT:
        _CACHE.clear()
    _CACHE[id(theory)] = ctx
    return ctx


def ground_actions(theory: Theory) -> tuple[GroundAction, ...]:
    """Every ground action term: actions in declaration order, arguments in domain order."""
    return _context(theory).actions


def ground_atoms(theory: Theory, name: str) -> tuple[GroundAtom, ...]:
    """Every ground atom of a fluent, rigid or action symbol, in domain order."""
    ctx = _context(theory)
    cached = ctx.atoms.get(name)
    if cached is None:
        sig = ctx.sigs[name]
        cached = tuple((name, tuple(args)) for args in itertools.product(*sig.args))
        ctx.atoms[name] = cached
    return cached


def initial_state(theory: Theory) -> State:
    """The state of `s0`: `theory.init_true` (closed world) and `theory.init_values`."""
    true = [(name, tuple(args)) for name, args in theory.init_true]
    values = {(name, tuple(args)): value for (name, args), value in theory.init_values}
    return State.make(true, values)


# --------------------------------------------------------------------------- formulas


class Evaluator(Semantics[bool]):
    """Evaluates formulas (`semantics.Semantics`) and terms in one state."""

    __slots__ = ("ctx", "true", "values")

    def __init__(self, ctx: _Context, state: State) -> None:
        self.ctx = ctx
        self.true = state.true
        self.values = dict(state.values)

    # ----------------------------------------------------------------- terms
    def term(self, term: Term, env: Env) -> EnvValue:
        if isinstance(term, Int):
            return term.value
        if isinstance(term, Var):
            try:
                return env[term.name]
            except KeyError:
                raise CheckError(f"variable {term.name} is not bound", term.pos) from None
        if isinstance(term, App):
            kind = symbol_kind(term, self.ctx.sigs)
            if kind == SymbolKind.CONSTANT:
                if term.args:
                    raise CheckError(f"{term.name} is not a function symbol", term.pos)
                return term.name
            args = tuple(self.term(a, env) for a in term.args)
            if kind == SymbolKind.FUNCTIONAL:
                atom = (term.name, args)
                try:
                    return self.values[atom]  # type: ignore[index]
                except KeyError:
                    raise CheckError(
                        f"functional fluent {atom_str(atom)} has no value",  # type: ignore[arg-type]
                        term.pos,
                    ) from None
            if kind == SymbolKind.ACTION:
                return (term.name, args)  # type: ignore[return-value]
            raise CheckError(f"{term.name} is a {kind.value} and cannot be a term", term.pos)
        if isinstance(term, Arith):
            left = self.term(term.left, env)
            right = self.term(term.right, env)
            value = arith_value(term.op, left, right)
            if value is not None:
                return value
            if not isinstance(left, int) or not isinstance(right, int):
                raise CheckError(f"arithmetic on non-integers {left!r} {term.op} {right!r}",
                                 term.pos)
            raise CheckError(f"unknown arithmetic operator {term.op}", term.pos)
        if isinstance(term, S0 | Do):
            raise CheckError("a situation term cannot stand here", term.pos)
        raise CheckError(f"unexpected term {term!r}")  # pragma: no cover

    # ----------------------------------------------------------------- the algebra
    def constant(self, value: bool) -> bool:
        return value

    def negate(self, value: bool) -> bool:
        return not value

    def conj(self, values: Iterable[bool]) -> bool:
        return all(values)

    def disj(self, values: Iterable[bool]) -> bool:
        return any(values)

    def equiv(self, left: bool, right: bool) -> bool:
        return left == right

    # ----------------------------------------------------------------- the leaves
    def atom(self, phi: Atom, env: Env) -> bool:
        app = phi.term
        kind = symbol_kind(app, self.ctx.sigs)
        atom = (app.name, tuple(self.term(a, env) for a in app.args))
        if kind == SymbolKind.FLUENT:
            return atom in self.true
        if kind == SymbolKind.RIGID:
            return atom in self.ctx.rigid
        raise CheckError(f"{app.name} is not a relational fluent or rigid", app.pos)

    def compare(self, phi: Compare, env: Env) -> bool:
        left = self.term(phi.left, env)
        right = self.term(phi.right, env)
        value = compare_values(phi.op, left, right)
        if value is not None:
            return value
        if not isinstance(left, int) or not isinstance(right, int):
            raise CheckError(f"{phi.op} compares non-integers {left!r} and {right!r}", phi.pos)
        raise CheckError(f"unknown comparison {phi.op}", phi.pos)

    def member(self, phi: Member, env: Env) -> bool:
        value = self.term(phi.term, env)
        coll = phi.collection
        if isinstance(coll, SetLit):
            return any(value == self.term(item, env) for item in coll.items)
        return value in self.ctx.theory.sort_map.get(coll.name, ())

    # ----------------------------------------------------------------- domains
    def free_vars(self, phi: Formula) -> tuple[Var, ...]:
        return self.ctx.free_vars(phi)

    def var_domain(self, var: Var) -> tuple[EnvValue, ...]:
        return _var_domain(self.ctx, var)

    def quant_domain(self, quant: Quant, name: str) -> tuple[EnvValue, ...]:
        return _quant_domain(self.ctx, quant, name)


def _var_domain(ctx: _Context, var: Var) -> tuple[EnvValue, ...]:
    if var.kind == "action":
        return ctx.actions
    if var.domain is None:
        raise CheckError(f"variable {var.name} has no domain (unchecked theory?)", var.pos)
    return var.domain


def _quant_domain(ctx: _Context, quant: Quant, name: str) -> tuple[EnvValue, ...]:
    """The domain of a quantified variable: from its occurrences in the body (the checker
    puts the intersection of sorts there), else from its written sort."""
    for var in occurrences(quant.body, name):
        if var.kind == "action":
            return ctx.actions
        if var.domain is not None:
            return var.domain
    decl = next(d for d in quant.vars if d.name == name)
    if decl.sort is not None:
        return resolve_sort(ctx.theory, decl.sort)
    raise CheckError(f"variable {name} has no sort", decl.pos)


def var_domain(theory: Theory, var: Var) -> tuple[EnvValue, ...]:
    """The values a checked variable ranges over (an action variable: every ground action)."""
    return _var_domain(_context(theory), var)


def quant_domain(theory: Theory, quant: Quant, name: str) -> tuple[EnvValue, ...]:
    """The values the quantified variable `name` of `quant` ranges over."""
    return _quant_domain(_context(theory), quant, name)


def resolve_sort(theory: Theory, ref: SortRef) -> tuple[Value, ...]:
    """The values of a written sort (name, inline set, range or union), sorted."""
    values: set[Value] = set()
    if isinstance(ref, SortName):
        values.update(theory.sort_map.get(ref.name, ()))
    elif isinstance(ref, RangeLit):
        values.update(range(ref.lo, ref.hi + 1))
    elif isinstance(ref, SetLit):
        for item in ref.items:
            if isinstance(item, Int):
                values.add(item.value)
            elif isinstance(item, App):
                values.add(item.name)
    elif isinstance(ref, UnionSort):
        for part in ref.parts:
            values.update(resolve_sort(theory, part))
    return tuple(sorted(values, key=value_key))


# --------------------------------------------------------------------------- public evaluation


def holds(theory: Theory, formula: Formula, state: State, env: Env | None = None) -> bool:
    """Whether a checked formula holds in `state`.

    `env` binds variables to values; an action variable is bound to a ground action tuple
    (`{"A": ("push", ("key1",))}`). Free variables not in `env` are universally quantified
    over their domains. Situation arguments in the formula are ignored.
    """
    return Evaluator(_context(theory), state).closed(formula, dict(env or {}))


def goal_holds(theory: Theory, state: State, goal: Formula | None = None) -> bool:
    """`goal` (or the conjunction of the theory's goals; none means true) holds in `state`."""
    ev = Evaluator(_context(theory), state)
    if goal is not None:
        return ev.closed(goal, {})
    return all(ev.closed(g.formula, {}) for g in theory.goals)


def violated_constraint(theory: Theory, state: State) -> int | None:
    """The index in `theory.constraints` of the first constraint false in `state`, or None."""
    ev = Evaluator(_context(theory), state)
    for index, constraint in enumerate(theory.constraints):
        if not ev.closed(constraint.formula, {}):
            return index
    return None


def constraints_hold(theory: Theory, state: State) -> bool:
    return violated_constraint(theory, state) is None


# --------------------------------------------------------------------------- progression


def _match(pattern: Sequence[Term], values: Sequence[EnvValue], env: dict[str, EnvValue],
           ev: Evaluator) -> bool:
    """Bind the variables of argument patterns to ground values (`semantics.match_args`); an
    argument without a value in this state (an error evaluating it) does not match."""

    def value_of(term: Term, bound: Mapping[str, EnvValue]) -> object:
        try:
            return ev.term(term, bound)
        except CheckError:
            return NO_VALUE

    return match_args(pattern, values, env, value_of)


def _possible(ev: Evaluator, action: GroundAction) -> Failure | None:
    axiom = ev.ctx.poss.get(action[0])
    if axiom is None:
        return None
    env: dict[str, EnvValue] = {}
    if not _match(axiom.action.args, action[1], env, ev):
        # the axiom defines poss for the whole action symbol; outside the ranges of its
        # head variables its right-hand side cannot hold
        return Failure("precondition",
                       f"{atom_str(action)} is not possible: its arguments lie outside the "
                       "ranges of the precondition axiom's variables", axiom.pos)
    if ev.closed(axiom.body, env):
        return None
    return Failure("precondition",
                   f"{atom_str(action)} is not possible: its precondition is false",
                   axiom.pos)


def _ssa_successor(ev: Evaluator, action: GroundAction, true: set[GroundAtom],
                   values: dict[GroundAtom, Value]) -> Failure | None:
    ctx = ev.ctx
    for name, axiom in ctx.ssa.items():
        sig = ctx.sigs[name]
        action_var = axiom.action_var.name
        pattern = axiom.fluent.args
        body = axiom.body
        for atom in ground_atoms(ctx.theory, name):
            env: dict[str, EnvValue] = {action_var: action}
            matched = _match(pattern, atom[1], env, ev)
            if sig.kind == SymbolKind.FLUENT:
                true.discard(atom)
                if matched and ev.closed(body, env):
                    true.add(atom)
                continue
            value_term = axiom.value
            assert value_term is not None  # a functional fluent's axiom names its value
            if not matched:
                return Failure("conflict",
                               f"the successor state axiom of {name} gives {atom_str(atom)} "
                               f"no value: it lies outside the ranges of the axiom's variables",
                               axiom.pos)
            found: list[Value] = []
            for candidate in sig.value or ():
                local = dict(env)
                if isinstance(value_term, Var):
                    local[value_term.name] = candidate
                    if ev.closed(body, local):
                        found.append(candidate)
                elif ev.term(value_term, local) == candidate and ev.closed(body, local):
                    found.append(candidate)
            if len(found) != 1:
                what = "no value" if not found else f"several values {found}"
                return Failure("conflict",
                               f"the successor state axiom of {name} gives {atom_str(atom)} "
                               f"{what} after {atom_str(action)}", axiom.pos)
            values[atom] = found[0]
    return None


def _effect_successor(ev: Evaluator, action: GroundAction, true: set[GroundAtom],
                      values: dict[GroundAtom, Value]) -> Failure | None:
    ctx = ev.ctx
    adds: set[GroundAtom] = set()
    dels: set[GroundAtom] = set()
    assigned: dict[GroundAtom, tuple[Value, Pos]] = {}
    for axiom in ctx.effects_by_action.get(action[0], ()):
        env0: dict[str, EnvValue] = {}
        if not _match(axiom.action.args, action[1], env0, ev):
            continue
        rest = [v for v in ctx.effect_vars(axiom) if v.name not in env0]
        names = [v.name for v in rest]
        domains = [_var_domain(ctx, v) for v in rest]
        for env in bindings(env0, names, domains):
            cond = axiom.condition
            if cond is not None and not ev.formula(cond, env):
                continue
            for eff in axiom.effects:
                failure = _apply_effect(ev, action, eff, env, adds, dels, assigned)
                if failure is not None:
                    return failure
    for atom in dels:
        if atom[0] not in ctx.ssa:
            true.discard(atom)
    for atom in adds:
        if atom[0] not in ctx.ssa:
            true.add(atom)
    for atom, (value, _) in assigned.items():
        if atom[0] not in ctx.ssa:
            values[atom] = value
    return None


def _apply_effect(ev: Evaluator, action: GroundAction, eff: Effect, env: Env,
                  adds: set[GroundAtom], dels: set[GroundAtom],
                  assigned: dict[GroundAtom, tuple[Value, Pos]]) -> Failure | None:
    """Record one effect of `action` under `env` in `adds`, `dels` or `assigned`, or say why
    it conflicts."""
    sig = ev.ctx.sigs[eff.fluent.name]
    # a fluent's arguments are objects, never actions (checked against the sorts below)
    args = cast(tuple[Value, ...], tuple(ev.term(a, env) for a in eff.fluent.args))
    atom: GroundAtom = (eff.fluent.name, args)
    if any(a not in dom for a, dom in zip(args, sig.args, strict=True)):
        return Failure("conflict",
                       f"{atom_str(action)} affects {atom_str(atom)}, which is "
                       f"outside the sorts of {sig.name}", eff.pos)
    if eff.value is None:
        (adds if eff.positive else dels).add(atom)
        return None
    value = ev.term(eff.value, env)
    if value not in (sig.value or ()):
        return Failure("conflict",
                       f"{atom_str(action)} would set {atom_str(atom)} = {value}, "
                       f"outside its sort", eff.pos)
    previous = assigned.get(atom)
    if previous is not None and previous[0] != value:
        return Failure("conflict",
                       f"{atom_str(action)} assigns two values to {atom_str(atom)}: "
                       f"{previous[0]} and {value}", eff.pos)
    assigned[atom] = (cast(Value, value), eff.pos)  # in the fluent's value sort: an object
    return None


def progress(theory: Theory, state: State, action: GroundAction) -> State | Failure:
    """The successor of `state` under `action`, or why the action is not executable there."""
    ctx = _context(theory)
    action = (action[0], tuple(action[1]))
    ev = Evaluator(ctx, state)
    failure = _possible(ev, action)
    if failure is not None:
        return failure
    true = set(state.true)
    values = dict(state.values)
    failure = _ssa_successor(ev, action, true, values)
    if failure is not None:
        return failure
    failure = _effect_successor(ev, action, true, values)
    if failure is not None:
        return failure
    result = State.make(true, values)
    after = Evaluator(ctx, result)
    for constraint in theory.constraints:
        if not after.closed(constraint.formula, {}):
            return Failure("constraint",
                           f"after {atom_str(action)} the state constraint at "
                           f"{constraint.pos} is false", constraint.pos)
    return result


def execute(theory: Theory, actions: Iterable[GroundAction | str]) -> Execution:
    """Run actions from `s0`, stopping at the first one that is not executable.

    Actions are ground tuples or `.sc` text (`"push(key1)"`). The initial state is not
    tested against the state constraints (the checker rejects a constraint false in `s0`;
    use `violated_constraint` to test it).
    """
    state = initial_state(theory)
    states = [state]
    for index, action in enumerate(actions):
        ground = parse_ground_action(action, theory) if isinstance(action, str) else action
        nxt = progress(theory, state, ground)
        if isinstance(nxt, Failure):
            return Execution(tuple(states), index, nxt)
        state = nxt
        states.append(state)
    return Execution(tuple(states))


# --------------------------------------------------------------------------- ground action text

_NAME = re.compile(r"\s*([a-z][A-Za-z0-9_]*)\s*")
_INT = re.compile(r"-?[0-9]+")


def parse_ground_action(text: str, theory: Theory | None = None) -> GroundAction:
    """Read a ground action in `.sc` syntax: `move(d, table)`, `wait`, `goto(2)`.

    With `theory`, the action must be one of its ground actions (QueryError otherwise).
    """
    m = _NAME.match(text)
    if m is None:
        raise QueryError(f"not a ground action: {text!r}")
    name = m.group(1)
    rest = text[m.end():].strip()
    args: tuple[Value, ...] = ()
    if rest:
        if not (rest.startswith("(") and rest.endswith(")")):
            raise QueryError(f"not a ground action: {text!r}")
        inner = rest[1:-1].strip()
        items = [item.strip() for item in inner.split(",")] if inner else []
        parsed: list[Value] = []
        for item in items:
            if _INT.fullmatch(item):
                parsed.append(int(item))
            elif re.fullmatch(r"[a-z][A-Za-z0-9_]*", item):
                parsed.append(item)
            else:
                raise QueryError(f"not a ground action argument: {item!r} in {text!r}")
        args = tuple(parsed)
    action = (name, args)
    if theory is not None and action not in _context(theory).action_set:
        raise QueryError(f"{atom_str(action)} is not a ground action of the theory")
    return action
