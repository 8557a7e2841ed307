"""Factored planning (Choi & Amir, Algorithms 2 and 4; Amir & Engelhardt 2003), logic level.

Two parts:

* `partition(theory)` -- PartitionKBtoTree. The theory is grounded (ground fluent atoms and
  ground actions; rigid facts and fluents no action changes are folded in, so
  `exists D: door. door_between(D, Q, R) & door_open(D)` mentions only the doors next to `R`).
  The interaction graph joins each ground action to the fluents of its precondition, effect
  conditions and effects, and the fluents of one ground state constraint (and of one ground
  goal conjunct) to each other. Its tree decomposition (networkx, min-fill or min-degree) is
  taken over the *primal* fluent graph, in which the fluents of one action are a clique, so
  every action is local to one node (the deepest bag holding all its fluents). The width
  printed is that of the fluent graph (bag size - 1). Each tree edge carries the fluents the
  child shares with its parent.

* `solve_factored(theory)` -- FactoredPlan. Nodes are solved from the leaves to the root,
  without backtracking. Each node's PartPlan is a ground propositional sub-theory (written as
  `.sc` text, checked and compiled by the ordinary pipeline, solved with clingo): the node's
  bag fluents, its local actions, its children's abstract actions, and `env` actions that
  set the fluents it shares with its parent to any other value, at most `depth` times (the
  parent's interference, the paper's `depth`). All the different *signatures* of the node's
  plans -- the shared values before and after each env step and at the end -- are enumerated
  (clingo projection), one plan each. A signature becomes a *behaviour* of the child: its
  segments (maximal runs of local actions) are abstract actions with pre/post conditions over
  the shared fluents, taken in order by the parent. A behaviour also carries what the parent
  must respect while the child waits (its state constraints with the child's private fluents
  fixed: "pause guards"), what must hold at the end (its goal), and the shared values the
  child passes through inside a segment (checked against the parent's constraints). The root
  plans over its own actions plus the abstract ones (shortest at the root level), and the plan
  is expanded back into ground actions and validated with `evaluate.execute` and the goal.

The factored plan is NOT necessarily a shortest plan, and the search is incomplete (depth
bound, a cap on behaviours per node, one plan per signature): when it finds no plan the
result is NO_PLAN_WITHIN_HORIZON with the reason (or, with `fallback=True`, the monolithic
solve's result, saying so in `stats.extra`). It is UNSOLVABLE only when the ground goal is
false given the rigid facts and the fluents no action can change. A theory the search cannot
take on at all (`GROUND_LIMIT`, `VALUATION_LIMIT`) is refused, not searched: without
`fallback` that is a `FactoredRefusal` error (`cpmp solve --factored` exits 2), since no
horizon would change it.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .ast import (
    And,
    App,
    Arith,
    Atom,
    BoolConst,
    Compare,
    EffectAxiom,
    Formula,
    Iff,
    Implies,
    Int,
    Member,
    Not,
    Or,
    Quant,
    SetLit,
    SortName,
    SymbolKind,
    Term,
    Var,
)
from .errors import CpmpError, FactoredRefusal, SolveError
from .evaluate import (
    State,
    atom_str,
    execute,
    free_vars,
    goal_holds,
    ground_actions,
    ground_atoms,
    initial_state,
    resolve_sort,
    term_vars,
)
from .frozen import frozen
from .result import Result, Stats, Status
from .theory import GroundAtom, Theory

__all__ = [
    "PartNode",
    "Partition",
    "partition",
    "solve_factored",
    "HEURISTICS",
]

HEURISTICS = ("min-fill", "min-degree")
GROUND_LIMIT = 200_000  # ground actions x ground fluents above which we refuse to ground
VALUATION_LIMIT = 64  # valuations of a node's shared fluents (env actions) we accept
BEHAVIOUR_LIMIT = 200  # behaviours (signatures) kept per node
STATE_LIMIT = 300_000  # (state, signature) pairs the explicit search visits, then gives up
SINK_BAGS = True  # re-hang bags as deep as their interface allows (`_sink`)
PAUSES = False  # True: an env step may also leave the shared fluents as they are (a sibling
# acts in between); measured: no shorter plans at depth 1, twice the behaviours (docs)
CHECK_TRANSIENTS = True  # a parent checks its constraints inside its children's segments

Key = tuple[str, tuple[Any, ...]]  # a ground fluent atom, or ("$ph", (c,)) / ("$bh", (c,))
# a ground formula: ("T",) ("F",) ("atom", k) ("eq", k, v) ("not", g) ("and", gs) ("or", gs)
GF = tuple[Any, ...]

TRUE: GF = ("T",)
FALSE: GF = ("F",)


class _GiveUp(Exception):
    """The factored planner cannot handle this theory or node (the reason, in words)."""


# --------------------------------------------------------------------------- ground formulas


def g_not(g: GF) -> GF:
    if g[0] == "T":
        return FALSE
    if g[0] == "F":
        return TRUE
    if g[0] == "not":
        return g[1]
    return ("not", g)


def _junction(kind: str, parts: Iterable[GF]) -> GF:
    unit, zero = (TRUE, FALSE) if kind == "and" else (FALSE, TRUE)
    out: list[GF] = []
    seen: set[GF] = set()
    for p in parts:
        if p == zero:
            return zero
        if p == unit:
            continue
        items = p[1] if p[0] == kind else (p,)
        for q in items:
            if q not in seen:
                seen.add(q)
                out.append(q)
    if not out:
        return unit
    if len(out) == 1:
        return out[0]
    return (kind, tuple(out))


def g_and(parts: Iterable[GF]) -> GF:
    return _junction("and", parts)


def g_or(parts: Iterable[GF]) -> GF:
    return _junction("or", parts)


def g_atoms(g: GF) -> set[Key]:
    out: set[Key] = set()
    stack = [g]
    while stack:
        x = stack.pop()
        if x[0] in ("atom", "eq"):
            out.add(x[1])
        elif x[0] == "not":
            stack.append(x[1])
        elif x[0] in ("and", "or"):
            stack.extend(x[1])
    return out


def g_subst(g: GF, known: Mapping[Key, Any]) -> GF:
    """`g` with the atoms in `known` replaced by their values (bool or functional value)."""
    tag = g[0]
    if tag == "atom":
        if g[1] in known:
            return TRUE if known[g[1]] else FALSE
        return g
    if tag == "eq":
        if g[1] in known:
            return TRUE if known[g[1]] == g[2] else FALSE
        return g
    if tag == "not":
        return g_not(g_subst(g[1], known))
    if tag == "and":
        return g_and(g_subst(p, known) for p in g[1])
    if tag == "or":
        return g_or(g_subst(p, known) for p in g[1])
    return g


def g_eval(g: GF, known: Mapping[Key, Any]) -> bool:
    r = g_subst(g, known)
    if r[0] == "T":
        return True
    if r[0] == "F":
        return False
    raise SolveError(f"internal error: formula not closed by the state: {r!r}")


def _value_text(v: Any) -> str:
    return str(v)


def g_text(g: GF, names: Mapping[Key, str]) -> str:
    tag = g[0]
    if tag == "T":
        return "true"
    if tag == "F":
        return "false"
    if tag == "atom":
        return names[g[1]]
    if tag == "eq":
        return f"{names[g[1]]} = {_value_text(g[2])}"
    if tag == "not":
        return f"~({g_text(g[1], names)})"
    sep = " & " if tag == "and" else " | "
    return "(" + sep.join(g_text(p, names) for p in g[1]) + ")"


def g_show(g: GF) -> str:
    """A ground formula in `.sc` syntax over the original atoms (for messages and docs)."""
    class _Names(dict[Key, str]):
        def __missing__(self, key: Key) -> str:
            return atom_str(key)
    return g_text(g, _Names())


# --------------------------------------------------------------------------- grounding


_Cases = list[tuple[tuple[tuple[Key, Any], ...], Any]]


def _merge(a: tuple[tuple[Key, Any], ...], b: tuple[tuple[Key, Any], ...]
           ) -> tuple[tuple[Key, Any], ...] | None:
    d = dict(a)
    for k, v in b:
        if k in d and d[k] != v:
            return None
        d[k] = v
    return tuple(d.items())


def _conds(conds: tuple[tuple[Key, Any], ...]) -> GF:
    return g_and(("eq", k, v) for k, v in conds)


class _Grounder:
    """Partial evaluation of checked formulas into ground formulas: rigid atoms, comparisons,
    membership and the fluents in `known` are decided; the other fluents stay."""

    def __init__(self, theory: Theory, known: Mapping[Key, Any] | None = None) -> None:
        self.theory = theory
        self.sigs = theory.symbol_map
        self.rigid = frozenset((n, tuple(a)) for n, a in theory.rigid_facts)
        self.known: Mapping[Key, Any] = known or {}
        self.actions = ground_actions(theory)

    def kind(self, app: App) -> SymbolKind:
        if app.kind != SymbolKind.UNKNOWN:
            return app.kind
        sig = self.sigs.get(app.name)
        return sig.kind if sig is not None else SymbolKind.CONSTANT

    def cases(self, term: Term, env: Mapping[str, Any]) -> _Cases:
        if isinstance(term, Int):
            return [((), term.value)]
        if isinstance(term, Var):
            if term.name not in env:
                raise SolveError(f"internal error: variable {term.name} unbound")
            return [((), env[term.name])]
        if isinstance(term, App):
            kind = self.kind(term)
            if kind == SymbolKind.CONSTANT and not term.args:
                return [((), term.name)]
            arg_cases = self.args_cases(term.args, env)
            if kind == SymbolKind.FUNCTIONAL:
                sig = self.sigs[term.name]
                out: _Cases = []
                for conds, args in arg_cases:
                    key = (term.name, args)
                    if key in self.known:
                        out.append((conds, self.known[key]))
                        continue
                    for v in sig.value or ():
                        merged = _merge(conds, ((key, v),))
                        if merged is not None:
                            out.append((merged, v))
                return out
            return [(conds, (term.name, args)) for conds, args in arg_cases]
        if isinstance(term, Arith):
            out = []
            for (c1, a), (c2, b) in itertools.product(self.cases(term.left, env),
                                                      self.cases(term.right, env)):
                merged = _merge(c1, c2)
                if merged is None or not isinstance(a, int) or not isinstance(b, int):
                    continue
                out.append((merged, a + b if term.op == "+" else a - b))
            return out
        raise SolveError(f"internal error: unexpected term {term!r}")

    def args_cases(self, args: Sequence[Term], env: Mapping[str, Any]
                   ) -> list[tuple[tuple[tuple[Key, Any], ...], tuple[Any, ...]]]:
        out: list[tuple[tuple[tuple[Key, Any], ...], tuple[Any, ...]]] = [((), ())]
        for arg in args:
            nxt = []
            for conds, vals in out:
                for c2, v in self.cases(arg, env):
                    merged = _merge(conds, c2)
                    if merged is not None:
                        nxt.append((merged, vals + (v,)))
            out = nxt
        return out

    def formula(self, phi: Formula, env: Mapping[str, Any]) -> GF:
        if isinstance(phi, BoolConst):
            return TRUE if phi.value else FALSE
        if isinstance(phi, Atom):
            app = phi.term
            kind = self.kind(app)
            parts = []
            for conds, args in self.args_cases(app.args, env):
                key = (app.name, args)
                if kind == SymbolKind.RIGID:
                    lit = TRUE if key in self.rigid else FALSE
                elif key in self.known:
                    lit = TRUE if self.known[key] else FALSE
                else:
                    lit = ("atom", key)
                parts.append(g_and([_conds(conds), lit]))
            return g_or(parts)
        if isinstance(phi, Compare):
            parts = []
            for (c1, a), (c2, b) in itertools.product(self.cases(phi.left, env),
                                                      self.cases(phi.right, env)):
                merged = _merge(c1, c2)
                if merged is not None and _compare(phi.op, a, b):
                    parts.append(_conds(merged))
            return g_or(parts)
        if isinstance(phi, Member):
            if isinstance(phi.collection, SortName):
                values: set[Any] = set(self.theory.sort_map.get(phi.collection.name, ()))
                item_conds: list[tuple[tuple[tuple[Key, Any], ...], Any]] = [
                    ((), v) for v in values]
            else:
                item_conds = []
                for item in phi.collection.items:
                    item_conds += self.cases(item, env)
            parts = []
            for c1, a in self.cases(phi.term, env):
                for c2, b in item_conds:
                    merged = _merge(c1, c2)
                    if merged is not None and a == b:
                        parts.append(_conds(merged))
            return g_or(parts)
        if isinstance(phi, Not):
            return g_not(self.formula(phi.body, env))
        if isinstance(phi, And):
            out: list[GF] = []
            for p in phi.parts:
                g = self.formula(p, env)
                if g == FALSE:
                    return FALSE
                out.append(g)
            return g_and(out)
        if isinstance(phi, Or):
            out = []
            for p in phi.parts:
                g = self.formula(p, env)
                if g == TRUE:
                    return TRUE
                out.append(g)
            return g_or(out)
        if isinstance(phi, Implies):
            return g_or([g_not(self.formula(phi.left, env)), self.formula(phi.right, env)])
        if isinstance(phi, Iff):
            left = self.formula(phi.left, env)
            right = self.formula(phi.right, env)
            return g_or([g_and([left, right]), g_and([g_not(left), g_not(right)])])
        if isinstance(phi, Quant):
            names = [d.name for d in phi.vars]
            domains = [self.quant_domain(phi, name) for name in names]
            parts = []
            for combo in itertools.product(*domains):
                local = dict(env)
                local.update(zip(names, combo, strict=True))
                g = self.formula(phi.body, local)
                if phi.kind == "exists" and g == TRUE:
                    return TRUE
                if phi.kind == "forall" and g == FALSE:
                    return FALSE
                parts.append(g)
            return g_or(parts) if phi.kind == "exists" else g_and(parts)
        raise SolveError(f"internal error: unexpected formula {phi!r}")

    def quant_domain(self, quant: Quant, name: str) -> tuple[Any, ...]:
        for var in _vars_named(quant.body, name):
            if var.kind == "action":
                return self.actions
            if var.domain is not None:
                return var.domain
        decl = next(d for d in quant.vars if d.name == name)
        if decl.sort is not None:
            return resolve_sort(self.theory, decl.sort)
        raise SolveError(f"internal error: variable {name} has no sort")

    def var_domain(self, var: Var) -> tuple[Any, ...]:
        if var.kind == "action":
            return self.actions
        if var.domain is None:
            raise SolveError(f"internal error: variable {var.name} has no domain")
        return var.domain

    def closed(self, phi: Formula, env: Mapping[str, Any]) -> GF:
        """`phi` with its free variables (not in env) universally quantified."""
        rest = [v for v in free_vars(phi) if v.name not in env]
        if not rest:
            return self.formula(phi, env)
        parts = []
        for combo in itertools.product(*(self.var_domain(v) for v in rest)):
            local = dict(env)
            local.update(zip((v.name for v in rest), combo, strict=True))
            g = self.formula(phi, local)
            if g == FALSE:
                return FALSE
            parts.append(g)
        return g_and(parts)

    def match(self, pattern: Sequence[Term], values: Sequence[Any], env: dict[str, Any]) -> bool:
        if len(pattern) != len(values):
            return False
        for term, value in zip(pattern, values, strict=True):
            if isinstance(term, Var):
                if term.domain is not None and term.kind == "object" and value not in term.domain:
                    return False
                if term.name in env and env[term.name] != value:
                    return False
                env[term.name] = value
            else:
                cases = self.cases(term, env)
                if len(cases) != 1 or cases[0][0] or cases[0][1] != value:
                    return False
        return True


def _compare(op: str, a: Any, b: Any) -> bool:
    if op == "=":
        return bool(a == b)
    if op == "!=":
        return bool(a != b)
    if not isinstance(a, int) or not isinstance(b, int):
        return False
    return {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b}.get(op, False)


def _vars_named(phi: Formula, name: str) -> Iterable[Var]:
    stack: list[Any] = [phi]
    while stack:
        x = stack.pop()
        if isinstance(x, Var):
            if x.name == name:
                yield x
        elif isinstance(x, App):
            stack.extend(x.args)
        elif isinstance(x, Arith):
            stack += [x.left, x.right]
        elif isinstance(x, Atom):
            stack.append(x.term)
        elif isinstance(x, Compare):
            stack += [x.left, x.right]
        elif isinstance(x, Member):
            stack.append(x.term)
            if isinstance(x.collection, SetLit):
                stack.extend(x.collection.items)
        elif isinstance(x, Not):
            stack.append(x.body)
        elif isinstance(x, And | Or):
            stack.extend(x.parts)
        elif isinstance(x, Implies | Iff):
            stack += [x.left, x.right]
        elif isinstance(x, Quant):
            if name not in {d.name for d in x.vars}:
                stack.append(x.body)


# --------------------------------------------------------------------------- the ground model


@dataclass
class _GAction:
    name: str  # .sc text of the ground action
    poss: GF
    effects: list[tuple[GF, Key, str, Any]]  # (condition, atom, "pos"|"neg"|"val", value)
    reads: set[Key] = field(default_factory=set)
    writes: set[Key] = field(default_factory=set)

    @property
    def fluents(self) -> set[Key]:
        return self.reads | self.writes


@dataclass
class _Model:
    theory: Theory
    atoms: list[Key]  # changeable ground fluent atoms
    domains: dict[Key, tuple[Any, ...]]  # functional atoms: their values (relational: absent)
    init: dict[Key, Any]  # initial value of every changeable atom (bool or value)
    actions: list[_GAction]
    constraints: list[GF]
    goal: list[GF]  # ground goal conjuncts
    mutex: list[frozenset[Key]] = field(default_factory=list)  # at most one true in each


def _effect_vars(axiom: EffectAxiom) -> list[Var]:
    seen: dict[str, Var] = {}
    parts: list[Var] = []
    if axiom.condition is not None:
        parts += free_vars(axiom.condition)
    for eff in axiom.effects:
        parts += term_vars(eff.fluent)
        if eff.value is not None:
            parts += term_vars(eff.value)
    for v in parts:
        if v.name not in seen or (seen[v.name].domain is None and v.domain is not None):
            seen[v.name] = v
    return list(seen.values())


def _ground_actions(gr: _Grounder) -> list[_GAction]:
    theory = gr.theory
    poss = {ax.action.name: ax for ax in theory.poss}
    effects: dict[str, list[EffectAxiom]] = {}
    for ax in theory.effects:
        effects.setdefault(ax.action.name, []).append(ax)
    ssas = list(theory.ssas)
    out: list[_GAction] = []
    for action in ground_actions(theory):
        name, args = action
        text = atom_str(action)
        ax = poss.get(name)
        if ax is None:
            pre = TRUE
        else:
            env: dict[str, Any] = {}
            pre = gr.closed(ax.body, env) if gr.match(ax.action.args, args, env) else FALSE
        if pre == FALSE:
            continue
        effs: list[tuple[GF, Key, str, Any]] = []
        blocked: list[GF] = []
        for eax in effects.get(name, ()):
            env0: dict[str, Any] = {}
            if not gr.match(eax.action.args, args, env0):
                continue
            rest = [v for v in _effect_vars(eax) if v.name not in env0]
            for combo in itertools.product(*(gr.var_domain(v) for v in rest)):
                env = dict(env0)
                env.update(zip((v.name for v in rest), combo, strict=True))
                cond = TRUE if eax.condition is None else gr.formula(eax.condition, env)
                if cond == FALSE:
                    continue
                for eff in eax.effects:
                    sig = gr.sigs[eff.fluent.name]
                    for c1, fargs in gr.args_cases(eff.fluent.args, env):
                        c = g_and([cond, _conds(c1)])
                        if c == FALSE:
                            continue
                        key = (eff.fluent.name, fargs)
                        if any(a not in dom for a, dom in zip(fargs, sig.args, strict=True)):
                            blocked.append(c)
                            continue
                        if eff.value is None:
                            effs.append((c, key, "pos" if eff.positive else "neg", None))
                            continue
                        for c2, value in gr.cases(eff.value, env):
                            cv = g_and([c, _conds(c2)])
                            if cv == FALSE:
                                continue
                            if value not in (sig.value or ()):
                                blocked.append(cv)
                            else:
                                effs.append((cv, key, "val", value))
        for sax in ssas:
            sig = gr.sigs[sax.fluent.name]
            for atom in ground_atoms(theory, sax.fluent.name):
                env = {sax.action_var.name: action}
                matched = gr.match(sax.fluent.args, atom[1], env)
                if sig.kind == SymbolKind.FLUENT:
                    body = gr.formula(sax.body, env) if matched else FALSE
                    if body == ("atom", atom):
                        continue
                    effs.append((body, atom, "pos", None))
                    effs.append((g_not(body), atom, "neg", None))
                    continue
                if not matched:
                    blocked.append(TRUE)
                    continue
                bodies = {}
                for v in sig.value or ():
                    local = dict(env)
                    if isinstance(sax.value, Var):
                        local[sax.value.name] = v
                        bodies[v] = gr.formula(sax.body, local)
                    else:
                        same = [c for c, val in gr.cases(sax.value, local) if val == v]
                        bodies[v] = g_and([g_or(_conds(c) for c in same),
                                           gr.formula(sax.body, local)])
                if all(b == ("eq", atom, v) for v, b in bodies.items()):
                    continue
                blocked.append(g_not(g_or(bodies.values())))
                for v, b in bodies.items():
                    if b != FALSE:
                        effs.append((b, atom, "val", v))
        pre = g_and([pre] + [g_not(b) for b in blocked])
        if pre == FALSE:
            continue
        ga = _GAction(text, pre, effs)
        ga.reads = g_atoms(pre)
        for cond, key, _, _ in effs:
            ga.reads |= g_atoms(cond)
            ga.writes.add(key)
        out.append(ga)
    return out


def _ground_model(theory: Theory, goal: Formula | None) -> _Model:
    from .solver import goal_formula

    n_actions = len(ground_actions(theory))
    n_atoms = sum(len(ground_atoms(theory, s.name)) for s in theory.fluents)
    if n_actions * max(n_atoms, 1) > GROUND_LIMIT:
        raise _GiveUp(f"the theory has {n_actions} ground actions and {n_atoms} ground fluent "
                      f"atoms; the ground interaction graph is limited to {GROUND_LIMIT} "
                      "action-fluent pairs")
    state = initial_state(theory)
    values = state.value_map()

    def init_of(key: Key) -> Any:
        sig = theory.symbol_map[key[0]]
        if sig.kind == SymbolKind.FUNCTIONAL:
            return values[key]
        return key in state.true

    first = _ground_actions(_Grounder(theory))
    written: set[Key] = set()
    for a in first:
        written |= a.writes
    static: dict[Key, Any] = {}
    atoms: list[Key] = []
    domains: dict[Key, tuple[Any, ...]] = {}
    for sig in theory.fluents:
        for atom in ground_atoms(theory, sig.name):
            if atom in written:
                atoms.append(atom)
                if sig.kind == SymbolKind.FUNCTIONAL:
                    domains[atom] = tuple(sig.value or ())
            else:
                static[atom] = init_of(atom)
    gr = _Grounder(theory, static)
    actions = _ground_actions(gr)
    constraints = []
    for c in theory.constraints:
        g = gr.closed(c.formula, {})
        if g[0] == "and":
            constraints += [p for p in g[1]]
        elif g != TRUE:
            constraints.append(g)
    gg = gr.closed(goal_formula(theory, goal), {})
    conjuncts = list(gg[1]) if gg[0] == "and" else [gg]
    model = _Model(theory, atoms, domains, {a: init_of(a) for a in atoms}, actions,
                   constraints, conjuncts)
    model.mutex = _mutex_groups(model)
    return model


def _satisfiable(phi: GF, group: set[Key], domains: Mapping[Key, tuple[Any, ...]],
                 limit: int = 14) -> bool:
    """Whether `phi` has a model with at most one atom of `group` true (brute force over
    its atoms; more than `limit` atoms: assumed satisfiable)."""
    atoms = sorted(g_atoms(phi), key=repr)
    if len(atoms) > limit:
        return True
    choices = [domains.get(a, (False, True)) for a in atoms]
    for combo in itertools.product(*choices):
        val = dict(zip(atoms, combo, strict=True))
        if sum(1 for a in atoms if a in group and val[a] is True) > 1:
            continue
        if g_eval(phi, val):
            return True
    return False


def _mutex_groups(model: _Model) -> list[frozenset[Key]]:
    """Invariants "at most one of these atoms is true" (for the atoms of one relational
    fluent symbol): true initially and kept by every ground action. They keep the env
    actions of the factored planner from putting the hand into two rooms at once."""
    by_symbol: dict[str, list[Key]] = {}
    for key in model.atoms:
        if key not in model.domains:
            by_symbol.setdefault(key[0], []).append(key)
    groups = []
    for atoms in by_symbol.values():
        group = set(atoms)
        if len(group) < 2 or sum(1 for a in atoms if model.init[a]) > 1:
            continue
        ok = True
        for action in model.actions:
            adds: dict[Key, GF] = {}
            dels: dict[Key, GF] = {}
            for cond, key, kind, _ in action.effects:
                if key in group and kind == "pos":
                    adds[key] = g_or([adds.get(key, FALSE), cond])
                elif key in group and kind == "neg":
                    dels[key] = g_or([dels.get(key, FALSE), cond])
            for x, cx in adds.items():
                for y in atoms:
                    if y == x:
                        continue
                    after = g_or([g_and([("atom", y), g_not(dels.get(y, FALSE))]),
                                  adds.get(y, FALSE)])
                    if _satisfiable(g_and([action.poss, cx, after]), group, model.domains):
                        ok = False
                        break
                if not ok:
                    break
            if not ok:
                break
        if ok:
            groups.append(frozenset(group))
    return groups


# --------------------------------------------------------------------------- partition


@frozen
class PartNode:
    """One node of the partition tree: its bag of fluents, its local actions, the fluents it
    shares with its parent, and the ground constraints and goal conjuncts it checks."""

    index: int
    parent: int | None
    children: tuple[int, ...]
    depth: int
    fluents: tuple[str, ...]
    actions: tuple[str, ...]
    shared: tuple[str, ...]
    constraints: tuple[str, ...]
    goals: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "parent": self.parent,
            "children": list(self.children),
            "fluents": list(self.fluents),
            "actions": list(self.actions),
            "shared_with_parent": list(self.shared),
            "constraints": list(self.constraints),
            "goals": list(self.goals),
        }


@frozen
class Partition:
    """PartitionKBtoTree's result (ground level)."""

    path: str
    heuristic: str
    width: int  # max bag size - 1, on the primal fluent graph
    root: int
    nodes: tuple[PartNode, ...]
    graph_fluents: int  # changeable ground fluent atoms (nodes of the interaction graph)
    graph_actions: int  # ground actions that relaxed grounding keeps
    graph_edges: int  # action-fluent and constraint fluent-fluent edges
    static_fluents: int  # ground atoms no action changes (folded in, not in the graph)
    level: str = "ground"
    extra_nodes: tuple[str, ...] = ()  # from the motion hook (regions, transitions)

    def to_json(self) -> dict[str, Any]:
        return {
            "theory": self.path,
            "level": self.level,
            "heuristic": self.heuristic,
            "width": self.width,
            "root": self.root,
            "graph": {"fluents": self.graph_fluents, "actions": self.graph_actions,
                      "edges": self.graph_edges, "static_fluents": self.static_fluents},
            "nodes": [n.to_json() for n in self.nodes],
            "edges": [{"child": n.index, "parent": n.parent, "shared": list(n.shared)}
                      for n in self.nodes if n.parent is not None],
        }

    def render(self) -> str:
        lines = [
            f"partition of {self.path} ({self.level} interaction graph, {self.heuristic})",
            f"graph: {self.graph_fluents} fluents, {self.graph_actions} actions, "
            f"{self.graph_edges} edges ({self.static_fluents} static fluents folded in)",
            f"tree: {len(self.nodes)} nodes, width {self.width}, root {self.root}",
        ]
        by_index = {n.index: n for n in self.nodes}

        def show(index: int, indent: str, edge: str) -> None:
            n = by_index[index]
            lines.append(f"{indent}{edge}node {n.index}: fluents {{{', '.join(n.fluents)}}}")
            pad = indent + ("    " if edge else "")
            if n.actions:
                lines.append(f"{pad}  actions: {', '.join(n.actions)}")
            if n.constraints:
                lines.append(f"{pad}  constraints: {'; '.join(n.constraints)}")
            if n.goals:
                lines.append(f"{pad}  goals: {'; '.join(n.goals)}")
            for c in n.children:
                shared = ", ".join(by_index[c].shared) or "nothing"
                show(c, pad, f"--[{shared}]-- ")

        show(self.root, "", "")
        return "\n".join(lines)


@dataclass
class _Tree:
    model: _Model
    bags: list[frozenset[Key]]
    root: int
    parent: list[int | None]
    children: list[list[int]]
    depth: list[int]
    order: list[int]  # leaves to root
    actions: list[list[_GAction]]
    constraints: list[list[GF]]
    goals: list[list[GF]]
    shared: list[frozenset[Key]]
    width: int
    edges: int


def _decompose(model: _Model, heuristic: str,
               extra_cliques: Sequence[Iterable[Key]] = ()) -> _Tree:
    if heuristic not in HEURISTICS:
        raise SolveError(f"unknown heuristic {heuristic!r}; expected one of "
                         f"{', '.join(HEURISTICS)}")
    try:
        import networkx as nx
        from networkx.algorithms.approximation import (
            treewidth_min_degree,
            treewidth_min_fill_in,
        )
    except ImportError:  # pragma: no cover - networkx is installed with the motion extra
        raise SolveError("partitioning needs networkx (pip install networkx)") from None
    index = {a: i for i, a in enumerate(model.atoms)}
    graph = nx.Graph()
    graph.add_nodes_from(range(len(model.atoms)))
    edges = 0
    cliques: list[set[Key]] = [a.fluents for a in model.actions]
    edges += sum(len(a.fluents) for a in model.actions)
    for c in model.constraints:
        atoms = g_atoms(c)
        cliques.append(atoms)
        edges += len(atoms) * (len(atoms) - 1) // 2
    cliques += [g_atoms(g) for g in model.goal]
    cliques += [set(c) for c in extra_cliques]
    for clique in cliques:
        ids = sorted(index[a] for a in clique if a in index)
        graph.add_edges_from(itertools.combinations(ids, 2))
    if graph.number_of_nodes() == 0:
        bags: list[frozenset[Key]] = [frozenset()]
        tree_edges: list[tuple[int, int]] = []
    else:
        func = treewidth_min_fill_in if heuristic == "min-fill" else treewidth_min_degree
        _, decomposition = func(graph)
        raw = list(decomposition.nodes())
        pos = {b: i for i, b in enumerate(raw)}
        adj: dict[int, set[int]] = {i: set() for i in range(len(raw))}
        for u, v in decomposition.edges():
            adj[pos[u]].add(pos[v])
            adj[pos[v]].add(pos[u])
        sets = {i: set(b) for i, b in enumerate(raw)}
        changed = True
        while changed:  # contract a bag into a neighbour that contains it
            changed = False
            for i in list(sets):
                for j in sorted(adj[i]):
                    if sets[i] <= sets[j]:
                        for k in adj[i] - {j}:
                            adj[k].discard(i)
                            adj[k].add(j)
                            adj[j].add(k)
                        adj[j].discard(i)
                        del adj[i]
                        del sets[i]
                        changed = True
                        break
                if changed:
                    break
        keep = sorted(sets)
        renum = {old: new for new, old in enumerate(keep)}
        bags = [frozenset(model.atoms[x] for x in sets[old]) for old in keep]
        tree_edges = [(renum[i], renum[j]) for i in keep for j in adj[i] if i < j]
    n = len(bags)
    adjacency: list[set[int]] = [set() for _ in range(n)]
    for i, j in tree_edges:
        adjacency[i].add(j)
        adjacency[j].add(i)
    # root: the bag with the most initially true changeable atoms (where the agent starts)
    def score(i: int) -> tuple[int, int, int]:
        true_here = sum(1 for a in bags[i] if model.init.get(a) is True)
        return (true_here, len(bags[i]), -i)
    root = max(range(n), key=score)
    parent: list[int | None] = [None] * n
    depth = [0] * n
    children: list[list[int]] = [[] for _ in range(n)]
    order_down = [root]
    seen = {root}
    for i in order_down:
        for j in sorted(adjacency[i]):
            if j not in seen:
                seen.add(j)
                parent[j] = i
                depth[j] = depth[i] + 1
                children[i].append(j)
                order_down.append(j)
    if SINK_BAGS:
        _sink(bags, parent, root)
        depth = [0] * n
        children = [[] for _ in range(n)]
        for i, p in enumerate(parent):
            if p is not None:
                children[p].append(i)
        order_down = [root]
        for i in order_down:
            for j in sorted(children[i]):
                depth[j] = depth[i] + 1
                order_down.append(j)
    order = list(reversed(order_down))

    def deepest(atoms: set[Key]) -> int:
        best = [i for i in range(n) if atoms <= bags[i]]
        if not best:
            raise SolveError("internal error: no bag holds a clique of the interaction graph")
        return max(best, key=lambda i: (depth[i], -i))

    actions: list[list[_GAction]] = [[] for _ in range(n)]
    for a in model.actions:
        actions[deepest(a.fluents)].append(a)
    constraints: list[list[GF]] = [[] for _ in range(n)]
    for c in model.constraints:
        constraints[deepest(g_atoms(c))].append(c)
    goals: list[list[GF]] = [[] for _ in range(n)]
    for g in model.goal:
        goals[deepest(g_atoms(g))].append(g)
    shared = [frozenset() if parent[i] is None else bags[i] & bags[parent[i]]  # type: ignore[index]
              for i in range(n)]
    width = max((len(b) for b in bags), default=0) - 1
    return _Tree(model, bags, root, parent, children, depth, order, actions, constraints,
                 goals, shared, max(width, 0), edges)


def _sink(bags: Sequence[frozenset[Key]], parent: list[int | None], root: int) -> None:
    """Re-hang every bag below the deepest bag outside its own subtree that holds all it
    shares with its parent (a bag on the path to it holds them too, so the tree stays a tree
    decomposition). A room's switch then hangs below the node that walks the hand on from
    that room, which can switch it on the way instead of coming back for it."""
    n = len(bags)
    changed = True
    while changed:
        changed = False
        def depth_of(i: int) -> int:
            d = 0
            while parent[i] is not None:
                i = parent[i]  # type: ignore[assignment]
                d += 1
            return d

        for i in range(n):
            p = parent[i]
            if p is None:
                continue
            shared = bags[i] & bags[p]
            inside = {i}
            stack = [c for c in range(n) if parent[c] == i]
            while stack:
                c = stack.pop()
                inside.add(c)
                stack.extend(x for x in range(n) if parent[x] == c)
            best = p
            for j in range(n):
                if j in inside or not shared <= bags[j]:
                    continue
                if (depth_of(j), -j) > (depth_of(best), -best):
                    best = j
            if best != p:
                parent[i] = best
                changed = True
                break


def _atom_order(model: _Model) -> dict[Key, int]:
    return {a: i for i, a in enumerate(model.atoms)}


def _names(atoms: Iterable[Key], order: Mapping[Key, int]) -> tuple[str, ...]:
    return tuple(atom_str(a) for a in sorted(atoms, key=lambda a: order[a]))


def _partition_of(tree: _Tree, heuristic: str, extra: tuple[str, ...] = ()) -> Partition:
    model = tree.model
    order = _atom_order(model)
    nodes = []
    for i in range(len(tree.bags)):
        nodes.append(PartNode(
            index=i,
            parent=tree.parent[i],
            children=tuple(tree.children[i]),
            depth=tree.depth[i],
            fluents=_names(tree.bags[i], order),
            actions=tuple(a.name for a in tree.actions[i]),
            shared=_names(tree.shared[i], order),
            constraints=tuple(g_show(c) for c in tree.constraints[i]),
            goals=tuple(g_show(g) for g in tree.goals[i]),
        ))
    n_atoms = sum(len(ground_atoms(model.theory, s.name)) for s in model.theory.fluents)
    return Partition(
        path=model.theory.path,
        heuristic=heuristic,
        width=tree.width,
        root=tree.root,
        nodes=tuple(nodes),
        graph_fluents=len(model.atoms),
        graph_actions=len(model.actions),
        graph_edges=tree.edges,
        static_fluents=n_atoms - len(model.atoms),
        extra_nodes=extra,
    )


MotionHook = Callable[[Theory], Sequence[Iterable[GroundAtom]]]


def partition(theory: Theory, heuristic: str = "min-fill", goal: Formula | str | None = None,
              motion_hook: MotionHook | None = None) -> Partition:
    """PartitionKBtoTree at the ground level (see the module text).

    `motion_hook(theory)` may return extra cliques of ground fluent atoms (the fluents a
    roadmap region or transition ties together); the CPMP layer supplies it with a world.
    """
    formula = _goal(theory, goal)
    try:
        model = _ground_model(theory, formula)
    except _GiveUp as give_up:
        raise SolveError(f"cannot partition {theory.path}: {give_up}") from None
    extra = tuple(motion_hook(theory)) if motion_hook is not None else ()
    tree = _decompose(model, heuristic, extra)
    return _partition_of(tree, heuristic)


def _goal(theory: Theory, goal: Formula | str | None) -> Formula | None:
    if isinstance(goal, str):
        from .solver import parse_goal

        return parse_goal(theory, goal)
    return goal


# --------------------------------------------------------------------------- factored planning


@dataclass
class _Segment:
    pre: dict[Key, Any]
    post: dict[Key, Any]
    actions: tuple[str, ...]  # sub-theory action names
    trace: list[dict[Key, Any]]  # shared valuations visited, pre first, post last


@dataclass
class _Behaviour:
    segments: list[_Segment]
    guards: list[GF]  # pause 0..m: what the shared fluents must satisfy while waiting
    final: GF  # what the shared fluents must satisfy at the end of the whole plan


_Eff = tuple[GF, Key, str, Any]  # (condition, atom, "pos" | "neg" | "val" | "inc", value)
ENVC: Key = ("$envc", ())  # a non-root node: how many env steps so far
LAST: Key = ("$last", ())  # a non-root node: the last step was an env step


@frozen
class _Act:
    """One action of a node's sub-theory, over keys: a local ground action, an abstract
    action (segment `seg` of a child whose shared atoms are `c_shared`) or an env action."""

    name: str
    poss: GF
    effects: list[_Eff]
    c_shared: Sequence[Key] = ()
    seg: _Segment | None = None
    cost: int = 1  # ground actions it stands for (env: 0, abstract: its segment's)


@dataclass
class _NodeModel:
    text: str  # the sub-theory as .sc text
    tokens: dict[str, tuple[Any, ...]]
    constraints: list[GF]
    phi: GF  # the node's goal before the shared fluents are projected out
    shared: list[Key]
    keys: dict[str, Key]  # sub-theory fluent name -> key
    state_keys: list[Key]
    init: dict[Key, Any]
    acts: list[_Act]
    goal: GF  # the sub-theory's goal (shared fluents projected out, no env step last)
    vals: list[dict[Key, Any]]  # the valuations of the shared fluents (env targets)


@dataclass
class _NodeResult:
    behaviours: list[_Behaviour]  # behaviour 0 may be the empty one (no segments)
    # sub-theory action name -> ("ground", text) | ("abs", c, b, j) | ("env", k)
    tokens: dict[str, tuple[Any, ...]]
    seconds: float
    rules: int
    atoms: int
    truncated: bool
    horizon: int


class _Namer:
    def __init__(self, theory: Theory) -> None:
        taken = set(theory.constants) | {s.name for s in theory.symbols}
        prefix = "zz"
        while any(name.startswith(prefix) for name in taken):
            prefix += "q"
        self.p = prefix

    def fluent(self, i: int) -> str:
        return f"{self.p}f{i}"


def _valuations(atoms: Sequence[Key], domains: Mapping[Key, tuple[Any, ...]],
                mutex: Sequence[frozenset[Key]] = ()) -> list[dict[Key, Any]]:
    choices = [domains.get(a, (False, True)) for a in atoms]
    total = 1
    for c in choices:
        total *= len(c)
    if total > VALUATION_LIMIT:
        raise _GiveUp(f"{len(atoms)} shared fluents have {total} valuations "
                      f"(limit {VALUATION_LIMIT})")
    out = []
    for combo in itertools.product(*choices):
        val = dict(zip(atoms, combo, strict=True))
        if all(sum(1 for a in group if val.get(a) is True) <= 1 for group in mutex):
            out.append(val)
    return out


def _val_gf(val: Mapping[Key, Any], domains: Mapping[Key, tuple[Any, ...]]) -> GF:
    parts = []
    for k, v in val.items():
        if k in domains:
            parts.append(("eq", k, v))
        else:
            parts.append(("atom", k) if v else g_not(("atom", k)))
    return g_and(parts)


def _py(g: GF, pos: Mapping[Key, int]) -> str:
    """A ground formula as a Python expression over the state tuple `s`."""
    tag = g[0]
    if tag == "T":
        return "True"
    if tag == "F":
        return "False"
    if tag == "atom":
        return f"s[{pos[g[1]]}]"
    if tag == "eq":
        return f"(s[{pos[g[1]]}] == {g[2]!r})"
    if tag == "not":
        return f"(not {_py(g[1], pos)})"
    sep = " and " if tag == "and" else " or "
    return "(" + sep.join(_py(p, pos) for p in g[1]) + ")"


def _compiled(g: GF, pos: Mapping[Key, int]) -> Callable[[tuple[Any, ...]], bool]:
    return eval(f"lambda s: {_py(g, pos)}")  # noqa: S307 - our own ground formula


_State = tuple[Any, ...]
_Sig = tuple[tuple[tuple[tuple[Any, ...], tuple[Any, ...]], ...], tuple[Any, ...]]


class _Explicit:
    """A node's sub-theory as an explicit transition system (states: tuples over its
    `state_keys`), with the semantics of `evaluate.progress`: causing and cancelling at once
    leaves the atom true, two values for a functional fluent make the action impossible,
    the constraints hold in every state. Width-bounded nodes have a few thousand states,
    so a breadth-first search over (state, signature so far) finds every signature and the
    length of its shortest plan: the horizon at which clingo's enumeration can stop."""

    def __init__(self, nm: _NodeModel) -> None:
        pos = {k: i for i, k in enumerate(nm.state_keys)}
        self.shared = [pos[k] for k in nm.shared]
        self.init: _State = tuple(nm.init[k] for k in nm.state_keys)
        self.ok = _compiled(g_and(nm.constraints), pos)
        self.goal = _compiled(nm.goal, pos)
        self.by_name: dict[str, int] = {}
        self.names = [act.name for act in nm.acts]
        self.costs = [act.cost for act in nm.acts]
        self.acts: list[tuple[Callable[[_State], bool],
                              list[tuple[Callable[[_State], bool], int, str, Any]], bool]] = []
        for act in nm.acts:
            self.by_name[act.name] = len(self.acts)
            effects = [(_compiled(c, pos), pos[k], kind, v) for c, k, kind, v in act.effects]
            self.acts.append((_compiled(act.poss, pos), effects,
                              nm.tokens[act.name][0] == "env"))

    def view(self, s: _State) -> tuple[Any, ...]:
        return tuple(s[i] for i in self.shared)

    def step(self, s: _State, index: int) -> _State | None:
        poss, effects, _ = self.acts[index]
        if not poss(s):
            return None
        new = list(s)
        values: dict[int, Any] = {}
        adds: list[int] = []
        for cond, i, kind, v in effects:
            if not cond(s):
                continue
            if kind == "neg":
                new[i] = False
            elif kind == "pos":
                adds.append(i)
            else:
                v = s[i] + 1 if kind == "inc" else v
                if values.setdefault(i, v) != v:
                    return None
        for i in adds:
            new[i] = True
        for i, v in values.items():
            new[i] = v
        t = tuple(new)
        return t if self.ok(t) else None

    def signature(self, plan: Sequence[str]) -> _Sig:
        s, sig = self.init, ()
        for name in plan:
            index = self.by_name[name]
            t = self.step(s, index)
            if t is None:
                raise SolveError(f"internal error: {name} is not executable in the explicit "
                                 "sub-theory")
            if self.acts[index][2]:
                sig += ((self.view(s), self.view(t)),)
            s = t
        return (sig, self.view(s))

    def cheapest(self, deadline: float | None, limit: int
                 ) -> dict[_Sig, tuple[int, tuple[str, ...]]] | None:
        """Every signature with a plan of fewest ground actions (an abstract action costs
        its segment's ground actions, an env step nothing; ties: fewer steps), by Dijkstra
        over (state, signature so far); None beyond `limit` product states."""
        import heapq

        found: dict[_Sig, tuple[int, tuple[str, ...]]] = {}
        if not self.ok(self.init):
            return found
        first: tuple[_State, Any] = (self.init, ())
        best: dict[tuple[_State, Any], tuple[int, int]] = {first: (0, 0)}
        back: dict[tuple[_State, Any], tuple[tuple[_State, Any], int] | None] = {first: None}
        heap: list[tuple[int, int, int, tuple[_State, Any]]] = [(0, 0, 0, first)]
        tick = 0
        done: set[tuple[_State, Any]] = set()
        while heap:
            cost, steps, _, node = heapq.heappop(heap)
            if node in done:
                continue
            done.add(node)
            if deadline is not None and not len(done) % 1024 and \
                    time.perf_counter() >= deadline:
                raise _Timeout("the explicit search")
            s, sig = node
            if self.goal(s):
                key = (sig, self.view(s))
                if key not in found:
                    plan: list[str] = []
                    at: tuple[_State, Any] | None = node
                    while at is not None and back[at] is not None:
                        prev, index = back[at]  # type: ignore[misc]
                        plan.append(self.names[index])
                        at = prev
                    found[key] = (cost, tuple(reversed(plan)))
            for index, (_, _, is_env) in enumerate(self.acts):
                t = self.step(s, index)
                if t is None:
                    continue
                nxt = (t, sig + ((self.view(s), self.view(t)),) if is_env else sig)
                score = (cost + self.costs[index], steps + 1)
                if nxt not in best or score < best[nxt]:
                    best[nxt] = score
                    back[nxt] = (node, index)
                    tick += 1
                    heapq.heappush(heap, (score[0], score[1], tick, nxt))
            if len(best) > limit:
                return None
        return found

    def explore(self, deadline: float | None, limit: int) -> dict[_Sig, int] | None:
        """Every signature with the length of its shortest plan; None beyond `limit`
        product states."""
        found: dict[_Sig, int] = {}
        if not self.ok(self.init):
            return found
        first = (self.init, ())
        seen = {first}
        frontier = [first]
        depth = 0
        while frontier:
            if deadline is not None and time.perf_counter() >= deadline:
                raise _Timeout(f"the explicit search at depth {depth}")
            nxt = []
            for s, sig in frontier:
                if self.goal(s):
                    found.setdefault((sig, self.view(s)), depth)
                for index, (_, _, is_env) in enumerate(self.acts):
                    t = self.step(s, index)
                    if t is None:
                        continue
                    node = (t, sig + ((self.view(s), self.view(t)),) if is_env else sig)
                    if node not in seen:
                        seen.add(node)
                        nxt.append(node)
            if len(seen) > limit:
                return None
            frontier = nxt
            depth += 1
        return found


def _explicit(nm: _NodeModel) -> _Explicit | None:
    """The explicit system of a node, or None when its formulas are too deep for Python's
    parser (then clingo alone enumerates, with the loop-free test)."""
    try:
        return _Explicit(nm)
    except (SyntaxError, RecursionError, MemoryError):
        return None


@dataclass
class _Planner:
    theory: Theory
    tree: _Tree
    depth: int
    max_horizon: int
    deadline: float | None
    clingo_args: Sequence[str]
    results: dict[int, _NodeResult] = field(default_factory=dict)
    root_choice: str = ""  # "shortest" (clingo's root plan) or "cheapest" (explicit search)
    # off only in the tests that show why it is needed
    check_transients: bool = field(default_factory=lambda: CHECK_TRANSIENTS)
    state_limit: int = field(default_factory=lambda: STATE_LIMIT)

    def __post_init__(self) -> None:
        self.namer = _Namer(self.theory)
        self.order = _atom_order(self.tree.model)
        self.domains = dict(self.tree.model.domains)

    # ----------------------------------------------------------------- names
    def fname(self, key: Key) -> str:
        p = self.namer.p
        if key[0] == "$ph":
            return f"{p}ph{key[1][0]}"
        if key[0] == "$bh":
            return f"{p}bh{key[1][0]}"
        if key == ENVC:
            return f"{p}envc"
        if key == LAST:
            return f"{p}last"
        return self.namer.fluent(self.order[key])

    def expired(self) -> bool:
        return self.deadline is not None and time.perf_counter() >= self.deadline

    # ----------------------------------------------------------------- one node
    def node_theory(self, n: int) -> _NodeModel:
        """Node n's sub-theory: its `.sc` text and the same sub-theory as explicit ground
        actions over keys (for `explore`), its action tokens, its constraints, its goal Phi
        (before projecting out the shared fluents), the shared atoms, and the map from
        sub-theory fluent names to keys."""
        tree, p = self.tree, self.namer.p
        model = tree.model
        bag = sorted(tree.bags[n], key=lambda a: self.order[a])
        shared = sorted(tree.shared[n], key=lambda a: self.order[a])
        is_root = tree.parent[n] is None
        keys: dict[str, Key] = {}
        names: dict[Key, str] = {}
        state_keys: list[Key] = list(bag)
        init: dict[Key, Any] = {key: model.init[key] for key in bag}
        constraints: list[GF] = list(tree.constraints[n])
        goal_parts: list[GF] = list(tree.goals[n])
        tokens: dict[str, tuple[Any, ...]] = {}
        acts: list[_Act] = []
        not_last: list[_Eff] = [] if is_root else [(TRUE, LAST, "neg", None)]
        for c in tree.children[n]:
            res = self.results[c]
            ph, bh = ("$ph", (c,)), ("$bh", (c,))
            real = [b for b in res.behaviours if b.segments]
            m = max((len(b.segments) for b in real), default=0)
            nb = len(res.behaviours)
            self.domains[ph] = tuple(range(m + 1))
            self.domains[bh] = tuple(range(nb + 1))
            state_keys += [ph, bh]
            init[ph] = init[bh] = 0
            c_shared = sorted(tree.shared[c], key=lambda a: self.order[a])
            done: list[GF] = []
            for b, beh in enumerate(res.behaviours, start=1):
                mb = len(beh.segments)
                at_end = g_and([("eq", bh, b), ("eq", ph, mb)]) if mb else ("eq", ph, 0)
                done.append(at_end)
                goal_parts.append(g_or([g_not(at_end), beh.final]))
                for j, guard in enumerate(beh.guards):
                    if guard == TRUE:
                        continue
                    when = ("eq", ph, 0) if j == 0 else g_and([("eq", bh, b), ("eq", ph, j)])
                    constraints.append(g_or([g_not(when), guard]))
            goal_parts.append(g_or(done))
            # abstract actions: segment j of behaviour b
            for b, beh in enumerate(res.behaviours, start=1):
                for j, seg in enumerate(beh.segments, start=1):
                    name = f"{p}ab{c}_{b}_{j}"
                    tokens[name] = ("abs", c, b - 1, j - 1)
                    cond: list[GF] = [("eq", ph, j - 1), _val_gf(seg.pre, self.domains)]
                    if j > 1:
                        cond.append(("eq", bh, b))
                    effects: list[_Eff] = [(TRUE, ph, "val", j), (TRUE, bh, "val", b)]
                    for k in c_shared:
                        v = seg.post[k]
                        kind = "val" if k in self.domains else "pos" if v else "neg"
                        effects.append((TRUE, k, kind, v if kind == "val" else None))
                    cost = len(self.expand(c, seg.actions, res.tokens))
                    acts.append(_Act(name, g_and(cond), effects + not_last, c_shared, seg,
                                     cost))
        # the transient shared values of a child's segment (inside it, and inside its own
        # children's segments, recursively) must satisfy this node's constraints -- its own
        # and the pause guards of its other children -- with the rest of the bag as before
        # the segment: the parent sees a segment as one step, the real plan passes through
        # every one of these valuations.
        if self.check_transients:
            for i, act in enumerate(acts):
                if act.seg is None:
                    continue
                c_set = set(act.c_shared)
                relevant = g_and([g for g in constraints if g_atoms(g) & c_set])
                extra = [g_subst(relevant, v) for v in act.seg.trace[1:-1]]
                if extra:
                    acts[i] = _Act(act.name, g_and([act.poss, *extra]), act.effects,
                                   act.c_shared, act.seg, act.cost)
        for a in tree.actions[n]:
            name = f"{p}a{len(tokens)}"
            tokens[name] = ("ground", a.name)
            acts.append(_Act(name, a.poss, list(a.effects) + not_last))
        phi = g_and(goal_parts)
        vals: list[dict[Key, Any]] = []
        if not is_root:
            vals = _valuations(shared, self.domains, self.tree.model.mutex)
            self.domains[ENVC] = tuple(range(self.depth + 1))
            state_keys += [ENVC, LAST]
            init[ENVC], init[LAST] = 0, False
            env_conds = self.env_conditions(n, shared, vals)
            for k, val in enumerate(vals):
                if env_conds[k] == FALSE:
                    continue
                name = f"{p}e{k}"
                tokens[name] = ("env", k)
                sets: list[_Eff] = [(TRUE, a, "val" if a in self.domains else
                                     "pos" if v else "neg", v if a in self.domains else None)
                                    for a, v in val.items()]
                poss = g_and([g_not(("atom", LAST)), g_or([("eq", ENVC, e) for e in
                                                           range(self.depth)]), env_conds[k]])
                acts.append(_Act(name, poss, [(TRUE, LAST, "pos", None),
                                              (TRUE, ENVC, "inc", None)] + sets, cost=0))
        for key in state_keys:
            names[key] = self.fname(key)
            keys[names[key]] = key
        if is_root:
            goal = phi
        else:
            projected = g_or(g_subst(phi, v) for v in vals)
            goal = g_and([g_not(("atom", LAST)), projected])
        lines = [f"% factored sub-theory of node {n}"]
        for key in state_keys:
            if key in self.domains:
                dom = self.domains[key]
                if key[0] in ("$ph", "$bh", "$envc"):
                    lines.append(f"fluent {names[key]} : 0..{dom[-1]}.")
                else:
                    vals_text = ", ".join(_value_text(v) for v in dom)
                    lines.append(f"fluent {names[key]} : {{{vals_text}}}.")
            else:
                lines.append(f"fluent {names[key]}.")
        for act in acts:
            lines.append(f"action {act.name}.")
            lines.append(f"poss({act.name}, S) <-> {g_text(act.poss, names)}.")
            for cond, key, kind, value in act.effects:
                head = (names[key] if kind == "pos" else f"~{names[key]}" if kind == "neg"
                        else f"{names[key]} = {names[key]} + 1" if kind == "inc"
                        else f"{names[key]} = {_value_text(value)}")
                suffix = "" if cond == TRUE else f" if {g_text(cond, names)}"
                lines.append(f"{act.name} causes {head}{suffix}.")
        for g in constraints:
            lines.append(f"always {g_text(g, names)}.")
        init_text = []
        for key in state_keys:
            v = init[key]
            if key in self.domains:
                init_text.append(f"{names[key]} = {_value_text(v)}")
            elif v:
                init_text.append(names[key])
        if init_text:
            lines.append(f"initially {' & '.join(init_text)}.")
        lines.append(f"goal {g_text(goal, names)}.")
        return _NodeModel("\n".join(lines) + "\n", tokens, constraints, phi, shared, keys,
                          state_keys, init, acts, goal, vals)

    def subtree(self, n: int) -> set[int]:
        out, stack = set(), [n]
        while stack:
            m = stack.pop()
            out.add(m)
            stack.extend(self.tree.children[m])
        return out

    def env_conditions(self, n: int, shared: Sequence[Key],
                       vals: Sequence[dict[Key, Any]]) -> list[GF]:
        """For each valuation `vals[k]` of node n's shared fluents: the condition (over n's
        bag) under which the rest of the theory can move the shared fluents to it in one
        interaction. The rest of the theory is the ground actions outside n's subtree (they
        never touch n's private fluents); each is projected onto the shared fluents, the
        atoms it reads outside n's bag left free. An interaction is a nonempty sequence of
        such steps; every valuation on the way keeps the at-most-one invariants with n's
        private atoms (the hand cannot enter r1 from the outside while it is in r4, a
        private room of n). Sound: every real interleaving of outside actions is one of
        these moves."""
        tree, model = self.tree, self.tree.model
        shared_set = set(shared)
        index = {tuple(sorted(v.items(), key=lambda kv: self.order[kv[0]])): i
                 for i, v in enumerate(vals)}

        def key_of(v: Mapping[Key, Any]) -> tuple[tuple[Key, Any], ...]:
            return tuple(sorted(v.items(), key=lambda kv: self.order[kv[0]]))

        inside = self.subtree(n)
        moves: set[tuple[int, int]] = set()
        for m in range(len(tree.bags)):
            if m in inside:
                continue
            for a in tree.actions[m]:
                if not a.writes & shared_set:
                    continue
                free = sorted((a.fluents - shared_set), key=lambda k: self.order[k])
                choices = [model.domains.get(k, (False, True)) for k in free]
                total = 1
                for c in choices:
                    total *= len(c)
                for i, v in enumerate(vals):
                    if total > 4096:  # too many free atoms: it may set what it writes
                        targets = {j for j, w in enumerate(vals)
                                   if all(w[k] == v[k] for k in shared if k not in a.writes)}
                    else:
                        targets = set()
                        for combo in itertools.product(*choices):
                            state = dict(v)
                            state.update(zip(free, combo, strict=True))
                            if not g_eval(a.poss, state):
                                continue
                            after = dict(v)
                            for cond, key, kind, value in a.effects:
                                if key in shared_set and g_eval(cond, state):
                                    after[key] = (True if kind == "pos" else False
                                                  if kind == "neg" else value)
                            j = index.get(key_of(after))
                            if j is not None:
                                targets.add(j)
                    for j in targets:
                        if j != i:
                            moves.add((i, j))
        # contexts: which at-most-one groups have a private atom of n's bag true
        private = tree.bags[n] - shared_set
        groups = [(g & private, g & shared_set) for g in model.mutex
                  if g & private and g & shared_set]
        out: list[GF] = [FALSE] * len(vals)
        for ctx in itertools.product((False, True), repeat=len(groups)):
            allowed = [all(not (busy and any(v[k] is True for k in sh))
                           for (_, sh), busy in zip(groups, ctx, strict=True))
                       for v in vals]
            succ: dict[int, set[int]] = {}
            for i, j in moves:
                if allowed[i] and allowed[j]:
                    succ.setdefault(i, set()).add(j)
            ctx_gf = g_and(g_or(("atom", k) for k in priv) if busy
                           else g_and(g_not(("atom", k)) for k in priv)
                           for (priv, _), busy in zip(groups, ctx, strict=True))
            for i in range(len(vals)):
                if not allowed[i]:
                    continue
                seen, stack = set(), list(succ.get(i, ()))
                while stack:
                    j = stack.pop()
                    if j in seen:
                        continue
                    seen.add(j)
                    stack.extend(succ.get(j, ()))
                src = g_and([ctx_gf, _val_gf(vals[i], self.domains)])
                if PAUSES:
                    seen.add(i)
                for j in seen:
                    if j != i or PAUSES:
                        out[j] = g_or([out[j], src])
        return out

    def load(self, n: int, text: str) -> Theory:
        from .check import check
        from .parse import parse_text

        try:
            return check(parse_text(text, f"<factored node {n}>"))
        except CpmpError as error:
            raise SolveError(f"internal error: the sub-theory of node {n} does not check: "
                             f"{error}\n{text}") from None

    def solve_node(self, n: int) -> _NodeResult:
        from .compile import compile_theory
        from .decode import decode_plan
        from .solver import LOOPFREE, Session, query_atom

        start = time.perf_counter()
        nm = self.node_theory(n)
        tokens, shared = nm.tokens, nm.shared
        explicit = _explicit(nm)
        found = None if explicit is None else explicit.explore(self.deadline,
                                                               self.state_limit)
        if found is not None and not found:
            return _NodeResult([], tokens, time.perf_counter() - start, 0, 0, False, 0)
        # the horizon by which every signature has appeared (None: unknown, the loop-free
        # test decides when to stop)
        bound = max(found.values()) if found is not None else None
        sub = self.load(n, nm.text)
        program = compile_theory(sub)
        p = self.namer.p
        shared_rel = [self.fname(k) for k in shared if k not in self.domains]
        shared_fun = [self.fname(k) for k in shared if k in self.domains]
        envs = [name for name, tok in tokens.items() if tok[0] == "env"]
        base = [f"{p}env({e})." for e in envs] + [f"{p}s({f})." for f in shared_rel]
        base += [f"{p}sv({f})." for f in shared_fun]
        base += [f"{p}sig_dummy.", f"#project {p}sig_dummy/0.",
                 f"#defined {p}env/1.", f"#defined {p}s/1.", f"#defined {p}sv/1."]
        program = program.add("base", "\n".join(base))
        body = f"occurs(E,T), T = 1..t, {p}env(E), val({p}envc,N,T)"
        check = "\n".join([
            f"{p}sig_b(N,F,t) :- query(t), {body}, holds(F,T-1), {p}s(F).",
            f"{p}sig_a(N,F,t) :- query(t), {body}, holds(F,T), {p}s(F).",
            f"{p}sig_bv(N,F,V,t) :- query(t), {body}, val(F,V,T-1), {p}sv(F).",
            f"{p}sig_av(N,F,V,t) :- query(t), {body}, val(F,V,T), {p}sv(F).",
            f"{p}sig_n(N,t) :- query(t), {body}.",
            f"{p}sig_e(F,t) :- query(t), holds(F,t), {p}s(F).",
            f"{p}sig_ev(F,V,t) :- query(t), val(F,V,t), {p}sv(F).",
            f"#project {p}sig_b/3. #project {p}sig_a/3. #project {p}sig_bv/4. "
            f"#project {p}sig_av/4. #project {p}sig_e/2. #project {p}sig_ev/3. "
            f"#project {p}sig_n/2.",
        ])
        program = program.add("check", check)
        session = Session(program, self.clingo_args, extra_step="")
        session.ground([("base", []), ("check", [0])])
        keep = {"occurs", f"{p}sig_b", f"{p}sig_a", f"{p}sig_bv", f"{p}sig_av", f"{p}sig_e",
                f"{p}sig_ev", f"{p}sig_n"}
        seen: set[frozenset[str]] = set()
        plans: list[tuple[str, ...]] = []
        truncated = False
        horizon = 0
        last = self.max_horizon if bound is None else min(bound, self.max_horizon)
        for t in range(0, last + 1):
            horizon = t
            if self.expired():
                raise _Timeout(f"node {n} at horizon {t}")
            if t > 0:
                session.ground([("step", [t]), ("check", [t])])
                session.release(query_atom(t - 1))
            session.assign(query_atom(t), True)
            out = session.solve(models=0, keep=keep, deadline=self.deadline, project=True)
            session.assign(query_atom(t), False)
            if out.timed_out:
                raise _Timeout(f"node {n} at horizon {t}")
            for model in out.models:
                # the signature without the horizon (the last argument)
                sig = frozenset(f"{s.name}{[str(a) for a in s.arguments[:-1]]}"
                                for s in model if s.name != "occurs")
                if sig in seen:
                    continue
                seen.add(sig)
                plans.append(decode_plan(model, t))
            if len(plans) >= BEHAVIOUR_LIMIT:
                truncated = True
                break
            if bound is not None:
                continue
            if session.is_external(LOOPFREE):
                session.assign(LOOPFREE, True)
            probe = session.solve(models=1, keep=(), deadline=self.deadline)
            if session.is_external(LOOPFREE):
                session.assign(LOOPFREE, False)
            if probe.timed_out:
                raise _Timeout(f"node {n} at horizon {t} (loop-free test)")
            if probe.result == "UNSAT":
                break
        else:
            truncated = bound is None or bound > self.max_horizon
        if found is not None and not truncated:
            # clingo's signatures and the explicit search's must be the same set
            assert explicit is not None
            got = {explicit.signature(plan) for plan in plans}
            want = {sig for sig, length in found.items() if length <= last}
            if got != want:
                raise SolveError(f"internal error: node {n}: clingo found {len(got)} "
                                 f"signatures, the explicit search {len(want)}")
        if found is not None and not truncated:
            # the plan kept for each signature: the one of fewest ground actions (clingo's is
            # shortest in this node's steps, where a child's segment is one step)
            assert explicit is not None
            cheap = explicit.cheapest(self.deadline, self.state_limit)
            if cheap is not None and set(cheap) == set(found):
                plans = [cheap[sig][1] for sig in sorted(cheap, key=lambda s: cheap[s][0])]
        rules, atoms = session.size()
        behaviours = [self.behaviour(n, sub, plan, nm) for plan in plans]
        behaviours.sort(key=lambda b: len(b.segments))
        return _NodeResult(behaviours, tokens, time.perf_counter() - start, rules, atoms,
                           truncated, horizon)

    def behaviour(self, n: int, sub: Theory, plan: tuple[str, ...], nm: _NodeModel
                  ) -> _Behaviour:
        tokens, constraints, phi, shared, keys = (nm.tokens, nm.constraints, nm.phi,
                                                  nm.shared, nm.keys)
        run = execute(sub, plan)
        if not run.ok:
            raise SolveError(f"internal error: node {n}'s plan {plan} does not execute in its "
                             f"sub-theory: {run.failure}")
        shared_set = set(shared)

        def known(state: State) -> dict[Key, Any]:
            out: dict[Key, Any] = {}
            for name, key in keys.items():
                if key in self.domains:
                    out[key] = state.value((name, ()))
                else:
                    out[key] = (name, ()) in state.true
            return out

        def proj(full: Mapping[Key, Any]) -> dict[Key, Any]:
            return {k: full[k] for k in shared}

        def private(full: Mapping[Key, Any]) -> dict[Key, Any]:
            return {k: v for k, v in full.items() if k not in shared_set}

        everything = g_and(constraints)
        states = [known(s) for s in run.states]
        segments: list[_Segment] = []
        guards = [g_subst(everything, private(states[0]))]
        current: list[int] = []

        def close() -> None:
            if not current:
                return
            first, last = current[0], current[-1]
            trace = [proj(states[first])]
            for i in current:
                tok = tokens[plan[i]]
                if tok[0] == "abs":
                    _, c, b, j = tok
                    child_seg = self.results[c].behaviours[b].segments[j]
                    for v in child_seg.trace[1:-1]:
                        mid = dict(states[i])
                        mid.update(v)
                        trace.append(proj(mid))
                trace.append(proj(states[i + 1]))
            dedup = [trace[0]]
            for v in trace[1:]:
                if v != dedup[-1]:
                    dedup.append(v)
            segments.append(_Segment(proj(states[first]), proj(states[last + 1]),
                                     tuple(plan[i] for i in current), dedup))
            guards.append(g_subst(everything, private(states[last + 1])))
            current.clear()

        for i, action in enumerate(plan):
            if tokens[action][0] == "env":
                close()
            else:
                current.append(i)
        close()
        final = g_subst(g_and([everything, phi]), private(states[-1]))
        return _Behaviour(segments, guards, final)

    def solve_root(self, n: int) -> tuple[Result, dict[str, tuple[Any, ...]], Theory]:
        from .compile import compile_theory
        from .solver import goal_formula, solve_program

        nm = self.node_theory(n)
        tokens = nm.tokens
        sub = self.load(n, nm.text)
        program = compile_theory(sub)
        timeout = None
        if self.deadline is not None:
            timeout = max(self.deadline - time.perf_counter(), 0.001)
        result = solve_program(program, sub, goal=goal_formula(sub), max_horizon=self.max_horizon,
                               timeout=timeout, clingo_args=self.clingo_args)
        self.root_choice = "shortest"
        if result.status is Status.PLAN_FOUND and result.plan is not None:
            # clingo's root plan is shortest in root steps; the explicit search finds one of
            # fewest ground actions, which is kept when it is cheaper
            explicit = _explicit(nm)
            cheap = None if explicit is None else explicit.cheapest(self.deadline,
                                                                    self.state_limit)
            if cheap:
                cost, plan = min(cheap.values())
                if cost < len(self.expand(n, result.plan, tokens)):
                    self.root_choice = "cheapest"
                    result = Result(result.status, len(plan), (plan,), result.stats,
                                    result.reason)
        return result, tokens, sub

    def expand(self, n: int, plan: Sequence[str], tokens: Mapping[str, tuple[Any, ...]]
               ) -> list[str]:
        out: list[str] = []
        for name in plan:
            tok = tokens[name]
            if tok[0] == "ground":
                out.append(tok[1])
            elif tok[0] == "abs":
                _, c, b, j = tok
                res = self.results[c]
                seg = res.behaviours[b].segments[j]
                out += self.expand(c, seg.actions, res.tokens)
            else:
                raise SolveError(f"internal error: env action {name} in an expanded plan")
        return out


class _Timeout(Exception):
    pass


def solve_factored(theory: Theory, goal: Formula | str | None = None, depth: int = 2, *,
                   heuristic: str = "min-fill", max_horizon: int = 50,
                   timeout: float | None = None, fallback: bool = False,
                   clingo_args: Sequence[str] = (), threads: int = 1,
                   **options: Any) -> Result:
    """FactoredPlan (module text). Returns the same `Result` as `sitcalc.solve`; the plan is
    validated by `evaluate.execute` and the goal, and is not necessarily shortest.

    `depth`: how many times the parent may change a node's shared fluents between the node's
    own actions. `max_horizon`: the longest plan tried at one node (sub-theory steps).
    `fallback=True`: when the factored search finds no plan (or cannot factor the theory),
    return the monolithic solve's result instead, with `stats.extra["factored_fallback"]`.
    `threads`: clingo's parallel portfolio for every sub-solve (`solver.with_threads`).
    Other options of `sitcalc.solve` (`min_horizon`, `models`, ...) are accepted and ignored
    (one plan is returned).
    """
    from .solver import goal_formula, with_threads
    from .solver import solve as solve_mono

    clingo_args = with_threads(clingo_args, threads)
    if not isinstance(depth, int) or depth < 0:
        raise SolveError(f"depth must be a non-negative integer, not {depth!r}")
    if not isinstance(max_horizon, int) or max_horizon < 0:
        raise SolveError(f"max_horizon must be a non-negative integer, not {max_horizon!r}")
    if timeout is not None and not timeout > 0:
        raise SolveError(f"timeout must be a positive number of seconds, not {timeout!r}")
    start = time.perf_counter()
    deadline = start + timeout if timeout is not None else None
    formula = _goal(theory, goal)
    extra: dict[str, Any] = {"factored": True, "depth": depth, "heuristic": heuristic,
                             "optimal": False}

    def stats(horizon: int | None, rules: int = 0, atoms: int = 0) -> Stats:
        return Stats(horizon=horizon, ground_rules=rules, atoms=atoms,
                     total_seconds=time.perf_counter() - start, extra=tuple(extra.items()))

    def refuse(give_up: _GiveUp, rules: int = 0, atoms: int = 0) -> Result:
        if fallback:
            return no_plan(f"not factored: {give_up}", rules=rules, atoms=atoms)
        raise FactoredRefusal(f"the factored search cannot take this theory on: {give_up}. "
                              "No horizon or depth changes that: solve it without --factored "
                              "(the monolithic planner)")

    def no_plan(reason: str, status: Status = Status.NO_PLAN_WITHIN_HORIZON,
                rules: int = 0, atoms: int = 0) -> Result:
        if fallback and status is not Status.TIMEOUT:
            remaining = None
            if deadline is not None:
                remaining = max(deadline - time.perf_counter(), 0.001)
            mono = solve_mono(theory, formula, max_horizon=max_horizon, timeout=remaining,
                              clingo_args=clingo_args)
            data = dict(mono.stats.extra)
            data.update(extra)
            data["factored_fallback"] = reason
            data["optimal"] = True
            st = Stats(mono.stats.horizon, mono.stats.ground_rules, mono.stats.atoms,
                       mono.stats.ground_seconds, mono.stats.solve_seconds,
                       time.perf_counter() - start, mono.stats.steps, tuple(data.items()))
            why = f"factored search failed ({reason}); monolithic solve"
            return Result(mono.status, mono.horizon, mono.plans, st,
                          f"{why}: {mono.reason}" if mono.reason else why)
        return Result(status, None, (), stats(None, rules, atoms), reason)

    try:
        model = _ground_model(theory, formula)
    except _GiveUp as give_up:
        return refuse(give_up)
    if any(g == FALSE for g in model.goal):
        extra["static_goal"] = True
        return Result(Status.UNSOLVABLE, None, (), stats(None),
                      "the goal is false given the rigid facts and the fluents no action "
                      "changes")
    tree = _decompose(model, heuristic)
    extra.update(treewidth=tree.width, nodes=len(tree.bags), root=tree.root)
    planner = _Planner(theory, tree, depth, max_horizon, deadline, clingo_args)
    node_seconds: dict[int, float] = {}
    behaviours: dict[int, int] = {}
    rules = atoms = 0
    truncated: list[int] = []
    try:
        for n in tree.order:
            if n == tree.root:
                continue
            res = planner.solve_node(n)
            planner.results[n] = res
            node_seconds[n] = round(res.seconds, 6)
            behaviours[n] = len(res.behaviours)
            rules += res.rules
            atoms += res.atoms
            if res.truncated:
                truncated.append(n)
            if not res.behaviours:
                extra.update(node_seconds=node_seconds, behaviours=behaviours)
                return no_plan(f"node {n} has no behaviour that reaches its part of the goal "
                               f"with at most {depth} interactions within horizon "
                               f"{max_horizon}", rules=rules, atoms=atoms)
        root_start = time.perf_counter()
        result, tokens, _sub = planner.solve_root(tree.root)
        node_seconds[tree.root] = round(time.perf_counter() - root_start, 6)
    except _Timeout as where:
        extra.update(node_seconds=node_seconds, behaviours=behaviours)
        return no_plan(f"time-out after {timeout:g} s in {where}", Status.TIMEOUT, rules, atoms)
    except _GiveUp as give_up:
        extra.update(node_seconds=node_seconds, behaviours=behaviours)
        return refuse(give_up, rules, atoms)
    rules += result.stats.ground_rules
    atoms += result.stats.atoms
    extra.update(node_seconds=node_seconds, behaviours=behaviours, truncated_nodes=truncated,
                 root_horizon=result.horizon, root_plan=planner.root_choice)
    if result.status is Status.TIMEOUT:
        return no_plan(f"time-out at the root: {result.reason}", Status.TIMEOUT, rules, atoms)
    if result.status is not Status.PLAN_FOUND or result.plan is None:
        return no_plan(f"the root finds no plan over its actions and its children's abstract "
                       f"actions ({result.status.value}: {result.reason}); the factored "
                       f"search is incomplete (depth {depth}, one plan per signature)",
                       rules=rules, atoms=atoms)
    plan = planner.expand(tree.root, result.plan, tokens)
    run = execute(theory, plan)
    if not run.ok or not goal_holds(theory, run.final, goal_formula(theory, formula)):
        why = str(run.failure) if not run.ok else "the goal does not hold at its end"
        raise SolveError(f"internal error: the factored plan failed validation ({why}): "
                         f"{' '.join(plan)}")
    extra["validated"] = True
    return Result(Status.PLAN_FOUND, len(plan), (tuple(plan),), stats(len(plan), rules, atoms),
                  "factored plan (validated; not necessarily shortest)")
