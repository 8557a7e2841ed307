"""The ground model of a theory: changeable ground fluent atoms, ground actions with
ground preconditions and conditional effects, ground state constraints and goal conjuncts,
and the at-most-one invariants (`mutex_groups`).

Rigid facts and fluents no action changes are folded in (grounded once to find which
atoms the actions write, then again with the others known), so
`exists D: door. door_between(D, Q, R) & door_open(D)` mentions only the doors next to `R`.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from sitcalc.check.theory import Theory
from sitcalc.factored.formulas import (
    FALSE,
    GF,
    TRUE,
    GAnd,
    GAtom,
    GEq,
    Key,
    g_and,
    g_atoms,
    g_eval,
    g_not,
    g_or,
)
from sitcalc.factored.grounding import Grounder, conds_gf
from sitcalc.factored.options import DEFAULT, GiveUp, Options
from sitcalc.language.ast import Effect as AstEffect
from sitcalc.language.ast import EffectAxiom, Formula, SSAxiom, SymbolKind, Var
from sitcalc.language.variables import effect_vars
from sitcalc.progression.evaluate import atom_str, ground_actions, ground_atoms, initial_state
from sitcalc.solving.solver import goal_formula

__all__ = ["Effect", "GroundAction", "GroundModel", "ground_model", "mutex_groups"]

Effect = tuple[GF, Key, str, Any]  # (condition, atom, "pos" | "neg" | "val" | "inc", value)


@dataclass
class GroundAction:
    name: str  # .sc text of the ground action
    poss: GF
    effects: list[Effect]
    reads: set[Key] = field(default_factory=set)
    writes: set[Key] = field(default_factory=set)

    @property
    def fluents(self) -> set[Key]:
        return self.reads | self.writes


@dataclass
class GroundModel:
    theory: Theory
    atoms: list[Key]  # changeable ground fluent atoms
    domains: dict[Key, tuple[Any, ...]]  # functional atoms: their values (relational: absent)
    init: dict[Key, Any]  # initial value of every changeable atom (bool or value)
    actions: list[GroundAction]
    constraints: list[GF]
    goal: list[GF]  # ground goal conjuncts
    mutex: list[frozenset[Key]] = field(default_factory=list)  # at most one true in each


class _ActionGrounder:
    """The ground actions of a theory over a `Grounder` (its known fluents folded in)."""

    def __init__(self, gr: Grounder) -> None:
        theory = gr.theory
        self.gr = gr
        self.poss = {ax.action.name: ax for ax in theory.poss}
        self.effects: dict[str, list[EffectAxiom]] = {}
        for ax in theory.effects:
            self.effects.setdefault(ax.action.name, []).append(ax)
        self.ssas = list(theory.ssas)

    def all(self) -> list[GroundAction]:
        out = []
        for action in ground_actions(self.gr.theory):
            ga = self.one(action)
            if ga is not None:
                out.append(ga)
        return out

    def one(self, action: tuple[str, tuple[Any, ...]]) -> GroundAction | None:
        name, args = action
        ax = self.poss.get(name)
        pre: GF = TRUE
        if ax is not None:
            env: dict[str, Any] = {}
            pre = self.gr.closed(ax.body, env) if self.gr.match(ax.action.args, args, env) \
                else FALSE
        if pre == FALSE:
            return None
        effs: list[Effect] = []
        blocked: list[GF] = []
        for eax in self.effects.get(name, ()):
            self.effect_axiom(eax, args, effs, blocked)
        for sax in self.ssas:
            self.ssa(sax, action, effs, blocked)
        pre = g_and([pre] + [g_not(b) for b in blocked])
        if pre == FALSE:
            return None
        ga = GroundAction(atom_str(action), pre, effs)
        ga.reads = g_atoms(pre)
        for cond, key, _, _ in effs:
            ga.reads |= g_atoms(cond)
            ga.writes.add(key)
        return ga

    def _bindings(self, eax: EffectAxiom, args: tuple[Any, ...]) -> Iterator[dict[str, Any]]:
        env0: dict[str, Any] = {}
        if not self.gr.match(eax.action.args, args, env0):
            return
        rest = [v for v in effect_vars(eax) if v.name not in env0]
        for combo in itertools.product(*(self.gr.var_domain(v) for v in rest)):
            env = dict(env0)
            env.update(zip((v.name for v in rest), combo, strict=True))
            yield env

    def effect_axiom(self, eax: EffectAxiom, args: tuple[Any, ...], effs: list[Effect],
                     blocked: list[GF]) -> None:
        """The ground effects of an effect axiom on one ground action; the conditions under
        which an effect leaves its fluent's sorts go to `blocked` (the action is impossible
        then, as `evaluate.progress` says)."""
        gr = self.gr
        for env in self._bindings(eax, args):
            cond = TRUE if eax.condition is None else gr.formula(eax.condition, env)
            if cond == FALSE:
                continue
            for eff in eax.effects:
                for c1, fargs in gr.args_cases(eff.fluent.args, env):
                    c = g_and([cond, conds_gf(c1)])
                    if c != FALSE:
                        self.effect(eff, (eff.fluent.name, fargs), c, env, effs, blocked)

    def effect(self, eff: AstEffect, key: Key, c: GF, env: dict[str, Any],
               effs: list[Effect], blocked: list[GF]) -> None:
        """One effect literal on the ground atom `key`, under the condition `c`."""
        sig = self.gr.sigs[eff.fluent.name]
        if any(a not in dom for a, dom in zip(key[1], sig.args, strict=True)):
            blocked.append(c)
            return
        if eff.value is None:
            effs.append((c, key, "pos" if eff.positive else "neg", None))
            return
        for c2, value in self.gr.cases(eff.value, env):
            cv = g_and([c, conds_gf(c2)])
            if cv == FALSE:
                continue
            if value not in (sig.value or ()):
                blocked.append(cv)
            else:
                effs.append((cv, key, "val", value))

    def ssa(self, sax: SSAxiom, action: tuple[str, tuple[Any, ...]], effs: list[Effect],
            blocked: list[GF]) -> None:
        """The ground effects of a successor state axiom on one ground action."""
        gr = self.gr
        sig = gr.sigs[sax.fluent.name]
        for atom in ground_atoms(gr.theory, sax.fluent.name):
            env = {sax.action_var.name: action}
            matched = gr.match(sax.fluent.args, atom[1], env)
            if sig.kind == SymbolKind.FLUENT:
                body = gr.formula(sax.body, env) if matched else FALSE
                if body == GAtom(atom):
                    continue
                effs.append((body, atom, "pos", None))
                effs.append((g_not(body), atom, "neg", None))
            elif not matched:
                blocked.append(TRUE)
            else:
                self.functional_ssa(sax, atom, env, effs, blocked)

    def functional_ssa(self, sax: SSAxiom, atom: Key, env: dict[str, Any],
                       effs: list[Effect], blocked: list[GF]) -> None:
        gr = self.gr
        bodies = {}
        for v in gr.sigs[sax.fluent.name].value or ():
            local = dict(env)
            if isinstance(sax.value, Var):
                local[sax.value.name] = v
                bodies[v] = gr.formula(sax.body, local)
            else:
                assert sax.value is not None
                same = [c for c, val in gr.cases(sax.value, local) if val == v]
                bodies[v] = g_and([g_or(conds_gf(c) for c in same), gr.formula(sax.body, local)])
        if all(b == GEq(atom, v) for v, b in bodies.items()):
            return
        blocked.append(g_not(g_or(bodies.values())))
        for v, b in bodies.items():
            if b != FALSE:
                effs.append((b, atom, "val", v))


def _conjuncts(g: GF) -> list[GF]:
    return list(g.parts) if isinstance(g, GAnd) else [g]


def ground_model(theory: Theory, goal: Formula | None,
                 options: Options = DEFAULT) -> GroundModel:
    """The ground model of `theory` with `goal` (None: the theory's goals); `GiveUp` when
    it is too big to ground (`options.ground_limit`)."""
    n_actions = len(ground_actions(theory))
    n_atoms = sum(len(ground_atoms(theory, s.name)) for s in theory.fluents)
    if n_actions * max(n_atoms, 1) > options.ground_limit:
        raise GiveUp(f"the theory has {n_actions} ground actions and {n_atoms} ground fluent "
                     f"atoms; the ground interaction graph is limited to "
                     f"{options.ground_limit} action-fluent pairs")
    state = initial_state(theory)
    values = state.value_map()

    def init_of(key: Key) -> Any:
        if theory.symbol_map[key[0]].kind == SymbolKind.FUNCTIONAL:
            return values[key]
        return key in state.true

    written: set[Key] = set()
    for a in _ActionGrounder(Grounder(theory)).all():
        written |= a.writes
    static: dict[Key, Any] = {}
    atoms: list[Key] = []
    domains: dict[Key, tuple[Any, ...]] = {}
    for sig in theory.fluents:
        for atom in ground_atoms(theory, sig.name):
            if atom not in written:
                static[atom] = init_of(atom)
                continue
            atoms.append(atom)
            if sig.kind == SymbolKind.FUNCTIONAL:
                domains[atom] = tuple(sig.value or ())
    gr = Grounder(theory, static)
    actions = _ActionGrounder(gr).all()
    constraints: list[GF] = []
    for c in theory.constraints:
        g = gr.closed(c.formula, {})
        if g != TRUE:
            constraints += _conjuncts(g)
    conjuncts = _conjuncts(gr.closed(goal_formula(theory, goal), {}))
    model = GroundModel(theory, atoms, domains, {a: init_of(a) for a in atoms}, actions,
                        constraints, conjuncts)
    model.mutex = mutex_groups(model)
    return model


# --------------------------------------------------------------------------- invariants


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


def _keeps(action: GroundAction, atoms: list[Key], domains: Mapping[Key, tuple[Any, ...]]
           ) -> bool:
    """Whether `action` never makes two atoms of the group `atoms` true at once."""
    group = set(atoms)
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
            after = g_or([g_and([GAtom(y), g_not(dels.get(y, FALSE))]), adds.get(y, FALSE)])
            if _satisfiable(g_and([action.poss, cx, after]), group, domains):
                return False
    return True


def mutex_groups(model: GroundModel) -> list[frozenset[Key]]:
    """Invariants "at most one of these atoms is true" (for the atoms of one relational
    fluent symbol): true initially and kept by every ground action. They keep the env
    actions of the factored planner from putting the hand into two rooms at once."""
    by_symbol: dict[str, list[Key]] = {}
    for key in model.atoms:
        if key not in model.domains:
            by_symbol.setdefault(key[0], []).append(key)
    groups = []
    for atoms in by_symbol.values():
        if len(atoms) < 2 or sum(1 for a in atoms if model.init[a]) > 1:
            continue
        if all(_keeps(action, atoms, model.domains) for action in model.actions):
            groups.append(frozenset(atoms))
    return groups
