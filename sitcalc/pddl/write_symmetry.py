"""The symmetry breaking of the planning translation: interchangeable objects (swapping two
changes no static fact and not the goal), and the `poss` clauses that keep, in a state the
swap leaves unchanged, only the action with the first of them (docs/pddl.md)."""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from sitcalc.pddl.model import conjuncts
from sitcalc.pddl.names import chunks, var_name

if TYPE_CHECKING:
    from sitcalc.pddl.simplify import Action
    from sitcalc.pddl.write import Writer
    from sitcalc.pddl.write_guards import Guard


def symmetric_pairs(w: Writer, limit: int = 2000) -> list[tuple[str, str]]:
    """Pairs (o, o') of objects, o first in the problem's order, that the task cannot tell
    apart except by the initial state: same types, not domain constants, swapping them
    maps the static facts and the goal onto themselves."""
    task = w.task
    static_facts = {p: frozenset(args for name, args in task.init if name == p)
                    for p in w.static}
    mentions: dict[str, list[tuple[str, tuple[str, ...]]]] = {}
    for p, facts in static_facts.items():
        for args in facts:
            for o in set(args):
                mentions.setdefault(o, []).append((p, args))
    goal_parts = frozenset(conjuncts(w.goal))
    groups: dict[frozenset[str], list[str]] = {}
    for o in task.objects:
        if o not in task.constants:
            groups.setdefault(frozenset(task.object_types[o]), []).append(o)
    pairs: list[tuple[str, str]] = []
    for members in groups.values():
        for i, a in enumerate(members):
            for b in members[i + 1:]:
                swap = {a: b, b: a}
                ok = True
                for p, args in mentions.get(a, []) + mentions.get(b, []):
                    if tuple(swap.get(x, x) for x in args) not in static_facts[p]:
                        ok = False
                        break
                if ok and frozenset(conjuncts(w.goal.rename({a: b, b: a}))) \
                        != goal_parts:
                    ok = False
                if ok:
                    pairs.append((a, b))
                    if len(pairs) > limit:
                        return []
    return pairs


def symmetry_decls(w: Writer, pred_sorts: Mapping[str, list[str]]) -> list[str]:
    """Declarations for symmetry breaking; fills `symmetry_clauses` (poss conjuncts)."""
    pairs = symmetric_pairs(w)
    if not pairs:
        return []
    paired = {o for pair in pairs for o in pair}
    fluents = [p for p in w.task.predicates if p in w.read and p not in w.static]
    members = {p: [w.sort_members(s) for s in pred_sorts[p]] for p in fluents}
    plans: list[tuple[Action, int, frozenset[str]]] = []
    for a in w.actions:
        for i, (_p, dom) in enumerate(a.params):
            cls = dom & paired
            if not any(x in dom and y in dom for x, y in pairs):
                continue
            # every fluent position the clause mentions must hold the whole parameter
            # range, or the .sc reading (a variable ranges over the intersection of the
            # positions it fills) would narrow the action
            if all(not (m & cls) or dom <= m for p in fluents for m in members[p]):
                plans.append((a, i, dom))
    if not plans:
        return []
    w.symmetric_pairs = pairs
    sw_objs = frozenset().union(*(dom for _a, _i, dom in plans))
    sw_sort = w.sort_of(sw_objs, "swappable_objects")
    rigid = w.names.get("symmetry", "swappable", "p_", "pred")
    for a, i, dom in plans:
        w.symmetry_plans.setdefault(a.name, []).append((i, dom))
    facts = [f"{rigid}({w.obj(x)}, {w.obj(y)})." for x, y in pairs
             if x in sw_objs and y in sw_objs]
    lines = [f"rigid {rigid}({sw_sort}, {sw_sort})."]
    lines += ["  ".join(chunk) for chunk in chunks(facts, 6)]
    return lines


def symmetry_texts(w: Writer, pred_sorts: Mapping[str, list[str]]) -> None:
    """The symmetry clauses of `symmetry_plans` (after `reachable_decls`, whose guards they
    take where their rules would be larger than the action's list)."""
    if not w.symmetry_plans:
        return
    paired = {o for pair in w.symmetric_pairs for o in pair}
    fluents = [p for p in w.task.predicates if p in w.read and p not in w.static]
    members = {p: [w.sort_members(s) for s in pred_sorts[p]] for p in fluents}
    rigid = w.names.get("symmetry", "swappable", "p_", "pred")
    for a in w.actions:
        for i, dom in w.symmetry_plans.get(a.name, []):
            w.symmetry_clauses.setdefault(a.name, []).append(
                _symmetry_clause(w, a, i, dom, rigid, fluents, members, paired,
                                      w.reach_guards.get(a.name)))


def symmetry_params(w: Writer, a: Action, index: int, dom: frozenset[str]) -> list[int]:
    """The parameters a symmetry clause mentions: the one it is for, and the earlier ones
    that can take an interchangeable object (`O != Y`)."""
    paired = {o for pair in w.symmetric_pairs for o in pair}
    cls = dom & frozenset(paired)
    return [j for j in range(index) if a.params[j][1] & cls] + [index]


def _symmetry_clause(w: Writer, a: Action, index: int, dom: frozenset[str], rigid: str,
                     fluents: Sequence[str], members: Mapping[str, list[frozenset[str]]],
                     paired: frozenset[str] | set[str], guard: Guard | None = None
                     ) -> str:
    taken = {"S"}
    vmap = {p: var_name(p, taken) for p, _ in a.params}
    x = vmap[a.params[index][0]]
    o = var_name("o", taken)
    cls = dom & frozenset(paired)
    conds = [f"{rigid}({o}, {x})"]
    mentioned = {a.params[j][0] for j in symmetry_params(w, a, index, dom)}
    if guard is not None and guard.rigid and guard.needed(mentioned):
        conds.insert(0, guard.atom(a, vmap))
    for j in range(index):
        if a.params[j][1] & cls:
            conds.append(f"{o} != {vmap[a.params[j][0]]}")
    for p in fluents:
        q = [k for k, m in enumerate(members[p]) if m & cls]
        if not q:
            continue
        for labels in _swap_patterns(len(q)):
            conds.append(_swap_condition(w, p, members[p], q, labels, o, x, taken))
    return f"~(exists {o}: {w.sort_of(cls, f'{a.name}_swappable')}. {' & '.join(conds)})"


def _swap_condition(w: Writer, p: str, members: list[frozenset[str]], q: list[int],
                    labels: tuple[str, ...], o: str, x: str, taken: set[str]) -> str:
    """Swapping `o` and `x` at the positions `q` of fluent `p` labelled O or X (the
    others range over their sort, different from both where in `q`) leaves `p`
    unchanged."""
    names: list[str] = []
    decls: list[str] = []
    guards: list[str] = []
    left: list[str] = []
    right: list[str] = []
    for k in range(len(members)):
        if k in q and labels[q.index(k)] != "_":
            lab = labels[q.index(k)]
            left.append(o if lab == "O" else x)
            right.append(x if lab == "O" else o)
            continue
        v = var_name("v", taken)
        names.append(v)
        decls.append(f"{v}: {w.sort_of(members[k], f'{p}_arg{k + 1}')}")
        if k in q:
            guards += [f"{v} != {o}", f"{v} != {x}"]
        left.append(v)
        right.append(v)
    pred = w.names.get("pred", p, "p_")
    body = f"({pred}({', '.join(left)}) <-> {pred}({', '.join(right)}))"
    if guards:
        body = f"({' & '.join(guards)} -> {body})"
    if decls:
        body = f"(forall {', '.join(decls)}. {body})"
    return body


def _swap_patterns(n: int) -> list[tuple[str, ...]]:
    """The labellings of `n` positions by O, X or _ (other) with an O or an X, one of each
    pair that swapping O and X maps into each other."""
    patterns: list[tuple[str, ...]] = []
    for labels in itertools.product(("O", "X", "_"), repeat=n):
        if "O" not in labels and "X" not in labels:
            continue
        mirror = tuple({"O": "X", "X": "O"}.get(lab, lab) for lab in labels)
        if mirror in patterns or labels in patterns:
            continue
        patterns.append(labels)
    return patterns
