"""The state invariants of the planning translation as `always` statements: the mutex
groups proved by induction (invariants.py) and the h^2 mutex pairs beyond them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from sitcalc.pddl.invariants import find_invariants, group_positions, invariant_group_keys
from sitcalc.pddl.names import chunks

if TYPE_CHECKING:
    from sitcalc.pddl.invariants import Part
    from sitcalc.pddl.model import GAtom, Term
    from sitcalc.pddl.write import Writer

# The most h^2 mutex pairs the translation writes (`_mutex_lines`).
MAX_MUTEX_PAIRS = 10_000


def invariant_lines(w: Writer) -> list[str]:
    if not w.want_invariants:
        return []
    fluents = {p: w.task.predicates[p].arity for p in w.task.predicates
               if p in w.read and p not in w.static}
    ground = w.prepared.ground
    if ground is not None:  # None: too big to ground
        w.invariants = find_invariants(ground, w.task.init, fluents)
    lines: list[str] = []
    seen: set[str] = set()
    for inv in w.invariants:
        k = len(inv[0].params)
        params = ["X", "Y", "Z", "W"][:k] if k <= 4 else [f"X{i + 1}" for i in range(k)]

        def atom(part: Part, counted: str, params: list[str] = params) -> str:
            args: list[Term] = [("?", "")] * w.task.predicates[part.pred].arity
            for value, position in zip(params, part.params, strict=True):
                args[position] = ("?", value)
            if part.counted is not None:
                args[part.counted] = ("?", counted)
            return w.atom(part.pred, tuple(args), {v: v for v in params + ["C", "D"]})

        for i, first in enumerate(inv):
            for second in inv[i:]:
                if first is second:
                    if first.counted is None:
                        continue
                    text = f"always {atom(first, 'C')} & {atom(first, 'D')} -> C = D."
                elif any(not w.position_objects(first.pred, a)
                         & w.position_objects(second.pred, b)
                         for a, b in zip(first.params, second.params, strict=True)):
                    # no object fills both positions (driverlog: driving(X, C) of a
                    # driver and in(X, D) of a package): the pair says nothing
                    continue
                else:
                    text = f"always ~({atom(first, 'C')} & {atom(second, 'D')})."
                if text not in seen:
                    seen.add(text)
                    lines.append(text)
    lines += _mutex_lines(w, w.prepared.mutexes, fluents)
    return lines


def _mutex_lines(w: Writer, pairs: Sequence[tuple[GAtom, GAtom]],
                 fluents: Mapping[str, int]) -> list[str]:
    """The h^2 mutex pairs (`mutexes.h2_mutexes`) of fluents that no invariant above
    already makes exclusive, as a rigid of the pairs for each two predicates and an
    `always` that no listed pair holds together; none when there are more than
    `MAX_MUTEX_PAIRS` (each is a constraint at every step)."""
    if not pairs:
        return []
    groups: dict[GAtom, set[tuple[int, tuple[str, ...]]]] = {}
    positions = [group_positions(inv) for inv in w.invariants]

    def group_keys(atom: GAtom) -> set[tuple[int, tuple[str, ...]]]:
        if atom not in groups:
            groups[atom] = {(k, key) for k, pos in enumerate(positions)
                            for key in invariant_group_keys(pos, atom)}
        return groups[atom]

    objects: dict[tuple[str, int], frozenset[str]] = {}  # of each fluent position

    def fits(atom: GAtom) -> bool:
        pred, args = atom
        if pred not in fluents:
            return False
        for i, a in enumerate(args):
            if (pred, i) not in objects:
                objects[pred, i] = w.position_objects(pred, i)
            if a not in objects[pred, i]:
                return False
        return True

    by_preds: dict[tuple[str, str], list[tuple[GAtom, GAtom]]] = {}
    for p, q in pairs:
        if fits(p) and fits(q) and not group_keys(p) & group_keys(q):
            by_preds.setdefault((p[0], q[0]), []).append((p, q))
    total = sum(len(found) for found in by_preds.values())
    if not total:
        return []
    if total > MAX_MUTEX_PAIRS:
        return [f"% {total} pairs of atoms are never true together (h^2 reachability) "
                f"beyond the invariants above: more than {MAX_MUTEX_PAIRS}, so none is "
                "written"]
    lines = ["% pairs of atoms never true together in a reachable state (h^2 "
             "reachability), beyond the invariants above"]
    for (first, second), found in by_preds.items():
        xs = [f"X{i + 1}" for i in range(fluents[first])]
        ys = [f"Y{i + 1}" for i in range(fluents[second])]
        p_atom = w.atom(first, tuple(("?", v) for v in xs), {v: v for v in xs})
        q_atom = w.atom(second, tuple(("?", v) for v in ys), {v: v for v in ys})
        if not xs and not ys:
            lines.append(f"always ~({p_atom} & {q_atom}).")
            continue
        rigid = w.names.get("mutex", f"mutex_{first}_{second}", "p_", "pred")
        sorts = [w.position_sort(first, i) for i in range(len(xs))]
        sorts += [w.position_sort(second, i) for i in range(len(ys))]
        lines.append(f"rigid {rigid}({', '.join(sorts)}).")
        facts = [f"{rigid}({', '.join(w.obj(a) for a in p[1] + q[1])})."
                 for p, q in found]
        lines += ["  ".join(chunk) for chunk in chunks(facts, 4)]
        lines.append(f"always ~({rigid}({', '.join(xs + ys)}) & {p_atom} & {q_atom}).")
    return lines
