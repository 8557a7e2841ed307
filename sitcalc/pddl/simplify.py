"""Simplifying the task before translation: static predicates become rigid, positive static
guards narrow parameter sorts, static atoms with constant arguments are evaluated, and
actions that can never apply are dropped (docs/pddl.md, "Grounding-oriented simplifications")."""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from sitcalc.pddl.model import (
    FALSE,
    TRUE,
    CondEffect,
    FAtom,
    FEq,
    FFalse,
    FImply,
    FNot,
    FQuant,
    FTrue,
    conjuncts,
    merge_effects,
    variables,
)

if TYPE_CHECKING:
    from sitcalc.pddl.model import Formula, Task


class _Simplifier:
    """Evaluates static atoms, narrows variable ranges by static guards, folds constants."""

    def __init__(self, static: Mapping[str, frozenset[tuple[str, ...]]], infer: bool) -> None:
        self.static = static
        self.infer = infer

    # a formula, with the ranges of the variables in scope
    def formula(self, f: Formula, env: Mapping[str, frozenset[str]]) -> Formula:
        return f.simplified(self, env)

    def atom(self, f: FAtom, env: Mapping[str, frozenset[str]]) -> Formula:
        facts = self.static.get(f.pred)
        if facts is None:
            return f
        if all(a[0] == "c" for a in f.args):
            return TRUE if tuple(a[1] for a in f.args) in facts else FALSE
        if not any(self._consistent(f, t, env) for t in facts):
            return FALSE
        if self._entailed(f, env):
            return TRUE
        return f

    def equality(self, f: FEq, env: Mapping[str, frozenset[str]]) -> Formula:
        left, right = f.left, f.right
        if left == right:
            return TRUE
        if left[0] == "c" and right[0] == "c":
            return FALSE  # unique names
        if left[0] == "c":
            left, right = right, left
        if right[0] == "c":
            return FEq(left, right) if right[1] in env[left[1]] else FALSE
        if not env[left[1]] & env[right[1]]:
            return FALSE
        return FEq(left, right)

    def _consistent(self, atom: FAtom, fact: tuple[str, ...],
                    env: Mapping[str, frozenset[str]]) -> bool:
        binding: dict[str, str] = {}
        for (kind, name), value in zip(atom.args, fact, strict=True):
            if kind == "c":
                if name != value:
                    return False
            else:
                if value not in env[name] or binding.setdefault(name, value) != value:
                    return False
        return True

    def _entailed(self, atom: FAtom, env: Mapping[str, frozenset[str]]) -> bool:
        """Every binding of the atom's variables makes it true."""
        facts = self.static[atom.pred]
        names = sorted({a[1] for a in atom.args if a[0] == "?"})
        size = 1
        for n in names:
            size *= len(env[n])
            if size > len(facts):
                return False
        for values in itertools.product(*(sorted(env[n]) for n in names)):
            binding = dict(zip(names, values, strict=True))
            key = tuple(binding[a[1]] if a[0] == "?" else a[1] for a in atom.args)
            if key not in facts:
                return False
        return True

    def narrow(self, names: Sequence[str], body: Formula, env: dict[str, frozenset[str]]
               ) -> None:
        """Shrink the ranges of `names` in `env` to the values that can satisfy the positive
        and negative static literals among the conjuncts of `body` (arc consistency)."""
        if not self.infer or not names:
            return
        targets = set(names)
        guards: list[tuple[bool, FAtom]] = []
        for c in conjuncts(body):
            if isinstance(c, FAtom) and c.pred in self.static:
                guards.append((True, c))
            elif isinstance(c, FNot) and isinstance(c.body, FAtom) \
                    and c.body.pred in self.static and len(c.body.args) == 1:
                guards.append((False, c.body))
        if not guards:
            return
        changed = True
        while changed:
            changed = False
            for positive, atom in guards:
                mine = [i for i, a in enumerate(atom.args) if a[0] == "?" and a[1] in targets]
                if not mine:
                    continue
                facts = self.static[atom.pred]
                if positive:
                    support = [t for t in facts if self._consistent(atom, t, env)]
                    for i in mine:
                        var = atom.args[i][1]
                        new = env[var] & {t[i] for t in support}
                        if new != env[var]:
                            env[var] = frozenset(new)
                            changed = True
                else:
                    var = atom.args[0][1]
                    new = env[var] - {t[0] for t in facts}
                    if new != env[var]:
                        env[var] = frozenset(new)
                        changed = True

    def quantifier(self, f: FQuant, env: Mapping[str, frozenset[str]]) -> Formula:
        inner = dict(env)
        inner.update(f.vars)
        names = [v for v, _ in f.vars]
        if f.kind == "exists":
            self.narrow(names, f.body, inner)
            body_for_narrow = None
        else:
            body_for_narrow = f.body.left if isinstance(f.body, FImply) else None
            if body_for_narrow is not None:
                self.narrow(names, body_for_narrow, inner)
        if any(not inner[v] for v in names):
            return FALSE if f.kind == "exists" else TRUE
        body = self.formula(f.body, inner)
        used = variables(body)
        kept = tuple((v, inner[v]) for v in names if v in used)
        if isinstance(body, FTrue | FFalse) or not kept:
            return body
        return FQuant(f.kind, kept, body)


@dataclass
class Action:
    """An action after simplification: ranges are object sets."""

    name: str
    params: list[tuple[str, frozenset[str]]]
    pre: Formula
    effects: list[CondEffect]


def _simplify_effect(simp: _Simplifier, eff: CondEffect,
                     env: dict[str, frozenset[str]]) -> CondEffect | None:
    """A (conditional) effect with its variables narrowed and its condition simplified;
    None when it can never fire."""
    inner = dict(env)
    inner.update(eff.vars)
    names = [v for v, _ in eff.vars]
    simp.narrow(names, eff.cond, inner)
    if any(not inner[v] for v in names):
        return None
    cond = simp.formula(eff.cond, inner)
    if isinstance(cond, FFalse):
        return None
    used = {a[1] for lit in eff.literals for a in lit.args if a[0] == "?"}
    used |= variables(cond)
    return CondEffect(tuple((v, inner[v]) for v in names if v in used), cond, eff.literals)


def simplify_task(task: Task, infer: bool) -> tuple[list[Action], Formula, set[str],
                                                      list[str]]:
    """Simplified actions, goal, the set of static predicates, notes for the header."""
    changed: set[str] = set()
    for action in task.actions:
        for eff in action.effects:
            for lit in eff.literals:
                changed.add(lit.pred)
    static_names = {p for p in task.predicates if p not in changed}
    static = {p: frozenset(args for name, args in task.init if name == p) for p in static_names}
    simp = _Simplifier(static, infer)
    notes: list[str] = []
    actions: list[Action] = []
    for action in task.actions:
        env = dict(action.params)
        simp.narrow([p for p, _ in action.params], action.pre, env)
        empty = [p for p, _ in action.params if not env[p]]
        if empty:
            notes.append(f"action {action.name} dropped: no object can fill ?{empty[0]}")
            continue
        pre = simp.formula(action.pre, env)
        if isinstance(pre, FFalse):
            notes.append(f"action {action.name} dropped: its precondition can never hold")
            continue
        effects = [e for e in (_simplify_effect(simp, eff, env) for eff in action.effects)
                   if e is not None]
        actions.append(Action(action.name, [(p, env[p]) for p, _ in action.params], pre,
                               merge_effects(effects)))
    goal = simp.formula(task.goal, {})
    return actions, goal, static_names, notes
