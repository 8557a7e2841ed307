"""The guards of the planning translation's actions: the reachable instances listed where
the rules over the parameters' sorts would be larger, and the relevance guards that leave
out the instances no shortest plan takes (docs/pddl.md)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from collections.abc import Set as AbstractSet
from typing import TYPE_CHECKING

from sitcalc.frozen import frozen
from sitcalc.pddl.names import chunks
from sitcalc.pddl.write_symmetry import symmetry_params

if TYPE_CHECKING:
    from sitcalc.pddl.simplify import Action
    from sitcalc.pddl.write import Writer


@frozen
class Guard:
    """An action's reachable-instance guard (`reachable_decls`): its rigid ("" when no
    instance is listed), how many instances it lists, and the size of each parameter's
    sort."""

    rigid: str
    count: int
    sizes: Mapping[str, int]

    def needed(self, variables: Iterable[str]) -> bool:
        """Whether rules over these parameters' sorts would be larger than the list."""
        return math.prod(self.sizes.get(v, 1) for v in set(variables)) > self.count

    def atom(self, a: Action, vmap: Mapping[str, str]) -> str:
        return f"{self.rigid}({', '.join(vmap[p] for p, _ in a.params)})"


def aux_params(w: Writer, a: Action) -> Iterator[set[str]]:
    """For each auxiliary predicate the compiler makes of the action's `poss` and effect
    axioms (a universal quantifier, or a negated existential one: the compiler collects
    their counterexamples), the action parameters it ranges over."""
    params = {p for p, _ in a.params}
    yield from a.pre.aux_quantifiers(params, True)
    for eff in a.effects:
        yield from eff.cond.aux_quantifiers(params, True)
    for i, dom in w.symmetry_plans.get(a.name, []):
        yield {a.params[j][0] for j in symmetry_params(w, a, i, dom)}


def reachable_decls(w: Writer, action_sorts: Mapping[str, list[str]],
               useful: AbstractSet[tuple[str, tuple[str, ...]]] | None) -> list[str]:
    """Declarations of the reachable-instance guards; fills `reach_guards`.

    The compiler turns a universal quantifier (or a negated existential) of a `poss` or
    effect axiom into an auxiliary predicate over the action parameters it mentions,
    each ranging over its whole sort: with many parameters (a symmetry clause over the
    earlier ones, an ADL `forall`) that is the product of their sorts, at every step,
    where relaxed reachability has already found the few instances that can ever occur.
    For an action where such a product exceeds the number of those instances, the
    instances are listed (those of the relaxed grounding no h^2 mutex pair rules out,
    and with `useful`, only those that can help reach the goal) as a rigid, which is
    the first conjunct of its `poss` and is repeated inside each such quantifier, so
    that every rule about the action is ground only for its listed instances. No other
    instance is possible in a reachable state (and with `useful`, no shortest plan has
    one), so no plan that matters is lost."""
    ground = w.prepared.ground
    if ground is None:  # too big to ground: the lifted rules it is
        return []
    instances: dict[str, list[tuple[str, ...]]] = {}
    for g in ground:
        if useful is None or g.name in useful:
            instances.setdefault(g.name[0], []).append(g.name[1])
    lines: list[str] = []
    for a in w.actions:
        sizes = {p: len(objs) for p, objs in a.params}
        found = instances.get(a.name, [])
        lifted = max((math.prod(sizes[p] for p in group)
                      for group in aux_params(w, a)), default=0)
        if lifted <= len(found):
            continue
        if not found:
            w.reach_guards[a.name] = Guard("", 0, sizes)
            continue
        rigid = w.names.get("reachable", f"reachable_{a.name}", "p_", "pred")
        lines.append(f"rigid {rigid}({', '.join(action_sorts[a.name])}).")
        facts = [f"{rigid}({', '.join(w.obj(x) for x in args)})." for args in found]
        lines += ["  ".join(chunk) for chunk in chunks(facts, 6)]
        w.reach_guards[a.name] = Guard(rigid, len(found), sizes)
    return lines


def relevance_decls(w: Writer, action_sorts: Mapping[str, list[str]],
               useful: AbstractSet[tuple[str, tuple[str, ...]]] | None) -> list[str]:
    """Declarations for the relevance guards; fills `relevance_guards`: per action with
    irrelevant instances, a rigid that lists its relevant instances (positive) or, when
    fewer, its irrelevant ones, or no rigid ("") when no instance is relevant. An action
    with a reachable-instance guard needs none: that list holds only relevant ones."""
    ground = w.prepared.relaxed  # with the instances no reachable state allows, which
    if useful is None or ground is None:  # are not useful: they are left out too
        return []
    instances: dict[str, list[tuple[str, ...]]] = {}
    for g in ground:
        instances.setdefault(g.name[0], []).append(g.name[1])
    lines: list[str] = []
    for a in w.actions:
        if a.name in w.reach_guards:
            continue
        found = instances.get(a.name, [])
        keep = [args for args in found if (a.name, args) in useful]
        drop = [args for args in found if (a.name, args) not in useful]
        if not drop:
            continue
        if not keep:
            w.relevance_guards[a.name] = ("", True)
            continue
        positive = len(keep) <= len(drop)
        word = "useful" if positive else "useless"
        rigid = w.names.get("relevance", f"{word}_{a.name}", "p_", "pred")
        lines.append(f"rigid {rigid}({', '.join(action_sorts[a.name])}).")
        facts = [f"{rigid}({', '.join(w.obj(x) for x in args)})."
                 for args in (keep if positive else drop)]
        lines += ["  ".join(chunk) for chunk in chunks(facts, 6)]
        w.relevance_guards[a.name] = (rigid, positive)
    return lines


def reach_guard(w: Writer, a: Action, vmap: dict[str, str], out: list[str]
                 ) -> tuple[list[str], tuple[Guard, str] | None]:
    """The reachable-instance guard of `a` as the precondition's first conjuncts and the
    guard its formula sits inside; its comment appended to `out`."""
    reach = w.reach_guards.get(a.name)
    if reach is None:
        return [], None
    first = [reach.atom(a, vmap)] if reach.rigid else ["false"]
    inside = (reach, first[0]) if reach.rigid else None
    out.append("% only the instances in " + (reach.rigid or "no list") + " (above): "
               + ("the rules over its parameters' sorts would be larger"
                  if reach.rigid else "relaxed reachability allows none that matters"))
    return first, inside


def relevance_guard(w: Writer, a: Action, vmap: dict[str, str], out: list[str]) -> str | None:
    """The relevance guard of `a` (None: all its instances may help); its comment
    appended to `out`."""
    relevance = w.relevance_guards.get(a.name)
    if relevance is None:
        return None
    rigid, positive = relevance
    args = ", ".join(vmap[p] for p, _ in a.params)
    out.append("% only the instances that can help reach the goal: "
               + ("none" if not rigid else
                  f"those {'in' if positive else 'not in'} {rigid}"))
    return "false" if not rigid else f"{'' if positive else '~'}{rigid}({args})"
