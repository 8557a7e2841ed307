"""The compact abstraction: the extracted motion facts reduced to what a plan can tell apart.

`motion.extraction.extract.extract` contracts a roadmap into regions, links and transitions
(docs/motion-facts.md). On the 80,000-vertex phone that is 1,403 regions and 3,124
transitions, most of them small islands of one label (one touch of one button) that no plan
can distinguish. `abstract` turns an extraction into the abstraction the combination
encoding (encodings/cpmp.lp) is solved with, in four steps, none of which changes which
plans exist (docs/cpmp.md, "The compact abstraction"):

1. **Filters.** A region whose label holds an atom the theory does not share is never
   usable (that atom is false in every state); a transition whose label change no action of
   the theory can cause (`allowed`) is never used. Both go, with what only they reach.
2. **Moves: reachability outside ASP.** Within a state the robot moves through usable
   regions of one label and links whose obstacles are absent; then one transition crosses
   into the next state. For every *entry region* (the start region and every transition's
   target: the only regions the robot is in between two actions) the links are closed
   transitively, keeping for each region reached the minimal sets of movable obstacles that
   must be absent on the way. A *move* is then "from entry region R, through the links, over
   transition X": its target, the obstacles that must be absent in the state before
   (`before`: the way, the transition's source and the transition) and after (`after`: the
   transition). The solver reads moves instead of computing `reach/2` in every state.
3. **The quotient.** Entry regions are partitioned by label, blocked set and the moves they
   have, up to the partition (a bisimulation: partition refinement until stable). Two
   regions of one class have the same moves into the same classes under the same obstacle
   conditions, so a plan from one is a plan from the other. A move whose conditions are a
   superset of another's with the same source and target class is dropped (it is usable only
   where the other is too).
4. **Pruning.** Classes the start class does not reach through moves (conditions ignored)
   are dropped.

Each class keeps its regions (and so its roadmap vertices) for decoding: a plan's step into
class C is decoded by a roadmap search to any transition of the roadmap into one of C's
regions (motion/decoding/localplan.py).

Ids: classes `c0, c1, ...` ordered by their smallest region (so the start class is `c0`),
moves `m0, ...` by (source, target, conditions), labels `v0, ...` by their first class.
The same extraction and filters always give the same abstraction.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

from motion.extraction import facts as F
from motion.extraction.extract import Extraction, Region, Transition, asp_name
from sitcalc.compile.program import Program
from sitcalc.frozen import frozen

__all__ = [
    "Abstraction",
    "AbstractionStats",
    "Move",
    "RegionClass",
    "abstract",
    "simulation_reduce",
]

Needs = frozenset[str]
Allowed = Callable[[frozenset[str], frozenset[str]], bool]


@frozen
class RegionClass:
    """Entry regions that no plan can tell apart: one label, one blocked set, the same
    moves up to the partition."""

    id: str
    label: frozenset[str]
    blocked: frozenset[str]
    regions: tuple[str, ...]  # the extraction's region ids, ascending
    vertices: int  # roadmap vertices of those regions


@frozen
class Move:
    """From class `source`, within the state through links, over a transition into class
    `target`. `before`: movable obstacles that must be absent in the state before (on the
    way, the transition's source and the transition itself); `after`: absent in the state
    after (the transition)."""

    id: str
    source: str
    target: str
    on: frozenset[str]  # shared atoms false in source, true in target
    off: frozenset[str]
    before: frozenset[str]
    after: frozenset[str]
    tag: str = ""  # the tag of the transitions it crosses (`abstract`'s `tags`), or ""


@frozen
class AbstractionStats:
    regions_in: int  # the extraction's regions, links and transitions
    links_in: int
    transitions_in: int
    unusable_regions: int  # labels with an atom the theory does not share
    unexplained_transitions: int  # label changes no action can cause
    entry_regions: int  # the start region and the targets of the transitions kept
    classes: int
    moves: int
    labels: int
    rounds: int  # partition refinement rounds
    quotient: bool
    seconds: float

    def to_json(self) -> dict[str, object]:
        return {
            "regions_in": self.regions_in,
            "links_in": self.links_in,
            "transitions_in": self.transitions_in,
            "unusable_regions": self.unusable_regions,
            "unexplained_transitions": self.unexplained_transitions,
            "entry_regions": self.entry_regions,
            "classes": self.classes,
            "moves": self.moves,
            "labels": self.labels,
            "rounds": self.rounds,
            "quotient": self.quotient,
            "seconds": round(self.seconds, 4),
        }


@dataclass(frozen=True, eq=False)
class Abstraction:
    """What the combination encoding reads (`facts`), and the way back to the extraction."""

    classes: tuple[RegionClass, ...]
    moves: tuple[Move, ...]
    start: str  # the class of the start region
    atoms: tuple[str, ...]  # every shared atom the world labels (the extraction's atoms)
    labels: tuple[frozenset[str], ...]  # the distinct class labels, `v0, v1, ...`
    region_class: Mapping[str, str]  # entry region id -> class id
    transitions: frozenset[str]  # the extraction's transitions kept by the filters
    stats: AbstractionStats

    def class_by_id(self, class_id: str) -> RegionClass:
        return self.classes[int(class_id[1:])]

    def label_id(self, label: frozenset[str]) -> str:
        return f"v{self.labels.index(label)}"

    def facts(self) -> tuple[str, ...]:
        """The facts encodings/cpmp.lp reads (`motion.extraction.facts.COMPACT`, docs/cpmp.md),
        without final periods."""
        out = [F.LABELED.fact(atom) for atom in self.atoms]
        for k, label in enumerate(self.labels):
            out.append(F.LABEL.fact(f"v{k}"))
            out.extend(F.LABEL_ATOM.fact(f"v{k}", atom) for atom in sorted(label))
        for c in self.classes:
            out.append(F.CLASS.fact(c.id))
            out.append(F.CLASS_LABEL.fact(c.id, self.label_id(c.label)))
            out.extend(F.CLASS_BLOCKED.fact(c.id, asp_name(o)) for o in sorted(c.blocked))
        out.append(F.START_CLASS.fact(self.start))
        for m in self.moves:
            out.append(F.MOVE.fact(m.id, m.source, m.target))
            out.extend(F.MOVE_BEFORE.fact(m.id, asp_name(o)) for o in sorted(m.before))
            out.extend(F.MOVE_AFTER.fact(m.id, asp_name(o)) for o in sorted(m.after))
            if m.tag:
                out.append(F.MOVE_TAG.fact(m.id, m.tag))
        return tuple(out)

    def text(self) -> str:
        return _HEADER + "".join(f"{fact}.\n" for fact in self.facts())

    def add_to(self, program: Program, part: str = "base") -> Program:
        return program.add(part, self.text())

    def transitions_into(self, extraction: Extraction, class_id: str) -> tuple[Transition, ...]:
        """The extraction's kept transitions whose target is a region of the class."""
        regions = set(self.class_by_id(class_id).regions)
        return tuple(
            x for x in extraction.transitions if x.target in regions and x.id in self.transitions
        )


_HEADER = """\
% CPMP compact abstraction (motion/extraction/abstraction.py, docs/cpmp.md).
% class(C), class_label(C,L), label_atom(L,F), class_blocked(C,O), start_class(C).
% move(M,C1,C2) + move_before(M,O) / move_after(M,O): obstacles absent before / after.
"""


# --------------------------------------------------------------------------- algorithm


class _Conditions:
    """Interned (before, after) pairs of obstacle sets with the tag of the transition crossed
    (`abstract`'s `tags`; "" for most), with "below" (componentwise subset, the same tag)
    decided once per pair of ids."""

    def __init__(self) -> None:
        self.ids: dict[tuple[Needs, Needs, str], int] = {}
        self.pairs: list[tuple[Needs, Needs]] = []
        self.tags: list[str] = []
        self._below: dict[tuple[int, int], bool] = {}

    def id(self, before: Needs, after: Needs, tag: str = "") -> int:
        key = (before, after, tag)
        found = self.ids.get(key)
        if found is None:
            found = self.ids[key] = len(self.pairs)
            self.pairs.append((before, after))
            self.tags.append(tag)
        return found

    def below(self, i: int, j: int) -> bool:
        key = (i, j)
        found = self._below.get(key)
        if found is None:
            (a1, b1), (a2, b2) = self.pairs[i], self.pairs[j]
            found = self._below[key] = a1 <= a2 and b1 <= b2 and self.tags[i] == self.tags[j]
        return found

    def minimal(self, ids: set[int]) -> tuple[int, ...]:
        """The ids no other id is below: the prime conditions of "the obstacles of some pair
        are all absent", a canonical form."""
        if len(ids) == 1:
            return tuple(ids)
        return tuple(sorted(i for i in ids if not any(j != i and self.below(j, i) for j in ids)))


def _closure(
    start: int, blocked: list[Needs], links: list[list[tuple[int, Needs]]]
) -> dict[int, list[Needs]]:
    """Regions reachable from `start` through links, each with the minimal sets of movable
    obstacles that must be absent on the way (the regions' blocked sets and the links'
    obstacles, `start`'s own included)."""
    best: dict[int, list[Needs]] = {start: [blocked[start]]}
    queue: deque[tuple[int, Needs]] = deque([(start, blocked[start])])
    while queue:
        here, needs = queue.popleft()
        if needs not in best[here]:  # replaced by a smaller set meanwhile
            continue
        for other, clear in links[here]:
            new = needs | clear | blocked[other]
            known = best.setdefault(other, [])
            if any(k <= new for k in known):
                continue
            known[:] = [k for k in known if not new <= k] + [new]
            queue.append((other, new))
    return best


def _usable_graph(
    ex: Extraction,
    index: Mapping[str, int],
    usable: Sequence[bool],
    allowed: Allowed | None,
) -> tuple[list[list[tuple[int, Needs]]], list[list[Transition]], int, set[str]]:
    """The links and transitions between usable regions (by region number), those
    transitions `allowed` only; the number of transitions it does not allow, and the ids of
    the transitions kept."""
    links: list[list[tuple[int, Needs]]] = [[] for _ in ex.regions]
    for link in ex.links:
        a, b = index[link.a], index[link.b]
        if usable[a] and usable[b]:
            links[a].append((b, frozenset(link.needs_clear)))
            links[b].append((a, frozenset(link.needs_clear)))
    out_of: list[list[Transition]] = [[] for _ in ex.regions]
    explained: dict[tuple[frozenset[str], frozenset[str]], bool] = {}
    unexplained = 0
    kept: set[str] = set()
    for x in ex.transitions:
        s, d = index[x.source], index[x.target]
        if not (usable[s] and usable[d]):
            continue
        if allowed is not None:
            change = (frozenset(x.on), frozenset(x.off))
            if change not in explained:
                explained[change] = allowed(*change)
            if not explained[change]:
                unexplained += 1
                continue
        out_of[s].append(x)
        kept.add(x.id)
    return links, out_of, unexplained, kept


def _entry_moves(
    start: int,
    index: Mapping[str, int],
    blocked: list[frozenset[str]],
    links: list[list[tuple[int, Needs]]],
    out_of: list[list[Transition]],
    conditions: _Conditions,
    tags: Mapping[str, str],
) -> dict[int, list[tuple[int, int]]]:
    """The entry regions, reached from the start by moves (breadth first, conditions
    ignored), each with its moves: (target region, condition id, the tag of its transition
    included)."""
    raw: dict[int, list[tuple[int, int]]] = {}
    queue = deque([start])
    seen = {start}
    while queue:
        r = queue.popleft()
        moves: list[tuple[int, int]] = []
        for s, ways in sorted(_closure(r, blocked, links).items()):
            for x in out_of[s]:
                d = index[x.target]
                clear = frozenset(x.needs_clear)
                tag = tags.get(x.id, "")
                for way in ways:
                    moves.append((d, conditions.id(way | clear, clear, tag)))
                if d not in seen:
                    seen.add(d)
                    queue.append(d)
        raw[r] = moves
    return raw


def _signature(moves: list[tuple[int, int]], part: Mapping[int, int],
               conditions: _Conditions) -> tuple[tuple[int, tuple[int, ...]], ...]:
    """A region's moves up to the partition `part`: per target block, the minimal
    conditions."""
    by_target: dict[int, set[int]] = {}
    for d, cond in moves:
        by_target.setdefault(part[d], set()).add(cond)
    return tuple(sorted((c, conditions.minimal(ids)) for c, ids in by_target.items()))


def _refine(
    raw: Mapping[int, list[tuple[int, int]]],
    entries: list[int],
    regions: Sequence[Region],
    blocked: Sequence[frozenset[str]],
    conditions: _Conditions,
    quotient: bool,
) -> tuple[dict[int, int], int]:
    """Partition refinement of the entry regions: label and blocked set, then the moves up
    to the partition, to a fixpoint (each region its own block without `quotient`); the
    partition and the number of rounds."""

    def number(keys: Mapping[int, object]) -> dict[int, int]:
        ids: dict[object, int] = {}
        return {r: ids.setdefault(keys[r], len(ids)) for r in entries}  # entries ascending

    if not quotient:
        return {r: k for k, r in enumerate(entries)}, 0
    part = number({r: (regions[r].label, blocked[r]) for r in entries})
    rounds = 0
    while True:
        rounds += 1
        new = number({r: (part[r], _signature(raw[r], part, conditions)) for r in entries})
        if len(set(new.values())) == len(set(part.values())):
            return part, rounds
        part = new


def abstract(
    extraction: Extraction,
    *,
    usable_atoms: Iterable[str] | None = None,
    allowed: Allowed | None = None,
    quotient: bool = True,
    tags: Mapping[str, str] | None = None,
) -> Abstraction:
    """The compact abstraction of `extraction` (module docstring).

    `usable_atoms`: the labeled atoms the theory shares (a region whose label holds another
    is never usable); None: all. `allowed(on, off)`: whether some action can switch exactly
    these atoms on and off; None: every label change is allowed. `quotient=False` keeps every
    entry region as a class of its own (the same moves, no merging: for comparisons).
    `tags`: transition id -> an ASP term; moves over transitions of different tags are never
    merged (nor one dropped for the other), and each keeps its tag (`Move.tag`, the fact
    `move_tag(M, G)`): pick and place tags its grasps `grasp(B,P,pick|place)`, which the
    pose rules of encodings/pick.lp read."""
    t0 = time.perf_counter()
    ex = extraction
    regions = ex.regions
    index = {r.id: k for k, r in enumerate(regions)}
    usable_set = None if usable_atoms is None else frozenset(usable_atoms)
    usable = [usable_set is None or r.label <= usable_set for r in regions]
    blocked = [frozenset(r.blocked) for r in regions]

    links, out_of, unexplained, kept = _usable_graph(ex, index, usable, allowed)
    start = index[ex.start_region]
    conditions = _Conditions()
    raw = _entry_moves(start, index, blocked, links, out_of, conditions, tags or {})
    entries = sorted(raw)
    part, rounds = _refine(raw, entries, regions, blocked, conditions, quotient)

    def signature(r: int, part: Mapping[int, int]) -> tuple[tuple[int, tuple[int, ...]], ...]:
        return _signature(raw[r], part, conditions)

    # classes in the order of their smallest region; moves from each class's first region
    members: dict[int, list[int]] = {}
    for r in entries:
        members.setdefault(part[r], []).append(r)
    order = sorted(members, key=lambda c: members[c][0])
    class_id = {c: f"c{k}" for k, c in enumerate(order)}
    region_class = {regions[r].id: class_id[part[r]] for r in entries}
    classes = []
    for c in order:
        rs = members[c]
        first = regions[rs[0]]
        classes.append(
            RegionClass(
                id=class_id[c],
                label=frozenset(first.label),
                blocked=frozenset(first.blocked),
                regions=tuple(regions[r].id for r in rs),
                vertices=sum(regions[r].size for r in rs),
            )
        )
    label_of = {class_id[c]: classes[k].label for k, c in enumerate(order)}
    move_keys = []
    for c in order:
        for target, conds in signature(members[c][0], part):
            for cond in conds:
                before, after = conditions.pairs[cond]
                move_keys.append(
                    (
                        int(class_id[c][1:]),
                        int(class_id[target][1:]),
                        sorted(before),
                        sorted(after),
                        conditions.tags[cond],
                        before,
                        after,
                    )
                )
    move_keys.sort(key=lambda k: k[:5])
    class_moves: list[Move] = []
    for k, (s, d, _b, _a, tag, before, after) in enumerate(move_keys):
        src, dst = f"c{s}", f"c{d}"
        class_moves.append(
            Move(
                id=f"m{k}",
                source=src,
                target=dst,
                on=label_of[dst] - label_of[src],
                off=label_of[src] - label_of[dst],
                before=before,
                after=after,
                tag=tag,
            )
        )
    labels = tuple(dict.fromkeys(c.label for c in classes))
    stats = AbstractionStats(
        regions_in=len(regions),
        links_in=len(ex.links),
        transitions_in=len(ex.transitions),
        unusable_regions=sum(1 for u in usable if not u),
        unexplained_transitions=unexplained,
        entry_regions=len(entries),
        classes=len(classes),
        moves=len(class_moves),
        labels=len(labels),
        rounds=rounds,
        quotient=quotient,
        seconds=time.perf_counter() - t0,
    )
    return Abstraction(
        classes=tuple(classes),
        moves=tuple(class_moves),
        start=region_class[ex.start_region],
        atoms=ex.atoms,
        labels=labels,
        region_class=region_class,
        transitions=frozenset(kept),
        stats=stats,
    )


# --------------------------------------------------------------------------- simulation

SIMULATION_PAIRS = 4_000_000  # candidate pairs (same label) above which no reduction is tried


def _simulation(
    classes: tuple[RegionClass, ...], moves: Mapping[int, list[tuple[int, Needs, Needs]]]
) -> set[tuple[int, int]]:
    """The greatest simulation: `(c2, c1)` when class c1 can do whatever c2 can. c1 has c2's
    label, is usable wherever c2 is (its blocked set is a subset), and every move of c2 is
    matched by a move of c1 with weaker conditions into a class that simulates the target."""
    by_label: dict[frozenset[str], list[int]] = {}
    for k, c in enumerate(classes):
        by_label.setdefault(c.label, []).append(k)
    sim = {
        (c2, c1)
        for group in by_label.values()
        for c2 in group
        for c1 in group
        if classes[c1].blocked <= classes[c2].blocked
    }
    changed = True
    while changed:
        changed = False
        for c2, c1 in sorted(sim):
            if c2 == c1:
                continue
            theirs = moves[c1]
            if all(
                any((d2, d1) in sim and b1 <= b2 and a1 <= a2 for d1, b1, a1 in theirs)
                for d2, b2, a2 in moves[c2]
            ):
                continue
            sim.discard((c2, c1))
            changed = True
    return sim


def simulation_reduce(abstraction: Abstraction) -> Abstraction:
    """A smaller abstraction with the same plans (docs/cpmp.md, "The compact abstraction").

    The bisimulation quotient of `abstract` keeps classes apart that differ in moves no plan
    needs: an island of `touching(key1)` from which the robot can go back to the main free
    region and also into a small free pocket is not bisimilar to one without the pocket,
    though the pocket offers nothing the main region does not. With the greatest simulation
    preorder (`_simulation`: c1 simulates c2 when c1 can follow every run of c2, under
    weaker obstacle conditions):

    * simulation-equivalent classes are merged (they have the same runs), with the union of
      their moves;
    * a move is dropped when another move of the same class, under conditions that are
      subsets of its own, leads into a class that simulates its target (any run through it
      can go through the other instead: the "little brothers");
    * classes the start no longer reaches are dropped; repeated until nothing changes.

    A class of the result no longer promises that every one of its regions has each move,
    so the exact quotient stays the one a plan is decoded with (`motion.planning.cpmp.realize`).
    An abstraction with tagged moves (`abstract`'s `tags`) is returned as it is: the
    simulation does not know tags."""
    if any(m.tag for m in abstraction.moves):
        return abstraction
    t0 = time.perf_counter()
    a = abstraction
    rounds = 0
    while True:
        classes = a.classes
        if sum(n * n for n in _label_counts(classes)) > SIMULATION_PAIRS:
            break
        cindex = {c.id: k for k, c in enumerate(classes)}
        moves: dict[int, list[tuple[int, Needs, Needs]]] = {k: [] for k in range(len(classes))}
        for m in a.moves:
            moves[cindex[m.source]].append((cindex[m.target], m.before, m.after))
        sim = _simulation(classes, moves)
        # equivalence classes of the preorder, named by their first class
        group = {}
        for k in range(len(classes)):
            group[k] = min(j for j in range(len(classes)) if (k, j) in sim and (j, k) in sim)
        kept = _undominated_moves(moves, group, sim)
        reached = _reached(group[cindex[a.start]], kept)
        total_before = len(a.moves)
        total_after = sum(len(kept[g]) for g in reached)
        if len(reached) == len(classes) and total_after == total_before:
            break
        rounds += 1
        a = _rebuild(a, classes, group, reached, kept)
    stats = a.stats
    return Abstraction(
        classes=a.classes,
        moves=a.moves,
        start=a.start,
        atoms=a.atoms,
        labels=a.labels,
        region_class=a.region_class,
        transitions=a.transitions,
        stats=AbstractionStats(
            regions_in=stats.regions_in,
            links_in=stats.links_in,
            transitions_in=stats.transitions_in,
            unusable_regions=stats.unusable_regions,
            unexplained_transitions=stats.unexplained_transitions,
            entry_regions=stats.entry_regions,
            classes=len(a.classes),
            moves=len(a.moves),
            labels=len(a.labels),
            rounds=stats.rounds + rounds,
            quotient=stats.quotient,
            seconds=abstraction.stats.seconds + time.perf_counter() - t0,
        ),
    )


def _undominated_moves(
    moves: Mapping[int, list[tuple[int, Needs, Needs]]],
    group: Mapping[int, int],
    sim: set[tuple[int, int]],
) -> dict[int, list[tuple[int, Needs, Needs]]]:
    """The moves of each group of simulation-equivalent classes (the union of its classes'
    moves), without those another move of the group dominates (weaker conditions, into a
    class that simulates the target)."""
    merged: dict[int, set[tuple[int, Needs, Needs]]] = {}
    for k, ms in moves.items():
        merged.setdefault(group[k], set()).update((group[d], b, af) for d, b, af in ms)
    kept: dict[int, list[tuple[int, Needs, Needs]]] = {}
    for g, options in merged.items():
        kept[g] = [
            m
            for m in options
            if not any(
                o != m and (m[0], o[0]) in sim and o[1] <= m[1] and o[2] <= m[2]
                for o in options
            )
        ]
    return kept


def _reached(start: int, kept: Mapping[int, list[tuple[int, Needs, Needs]]]) -> set[int]:
    """The groups reached from `start` by the kept moves."""
    reached = {start}
    queue = deque([start])
    while queue:
        g = queue.popleft()
        for d, _b, _af in kept[g]:
            if d not in reached:
                reached.add(d)
                queue.append(d)
    return reached


def _label_counts(classes: Iterable[RegionClass]) -> list[int]:
    counts: dict[frozenset[str], int] = {}
    for c in classes:
        counts[c.label] = counts.get(c.label, 0) + 1
    return list(counts.values())


def _rebuild(
    a: Abstraction,
    classes: tuple[RegionClass, ...],
    group: Mapping[int, int],
    reached: set[int],
    kept: Mapping[int, list[tuple[int, Needs, Needs]]],
) -> Abstraction:
    """The abstraction of the merged groups `reached` with the moves `kept`, renumbered."""
    members: dict[int, list[int]] = {}
    for k in range(len(classes)):
        if group[k] in reached:
            members.setdefault(group[k], []).append(k)
    order = sorted(members, key=lambda g: min(int(classes[k].regions[0][1:]) for k in members[g]))
    new_id = {g: f"c{n}" for n, g in enumerate(order)}
    new_classes = []
    for g in order:
        regions = sorted(
            {r for k in members[g] for r in classes[k].regions}, key=lambda r: int(r[1:])
        )
        first = classes[g]
        new_classes.append(
            RegionClass(
                id=new_id[g],
                label=first.label,
                blocked=first.blocked,
                regions=tuple(regions),
                vertices=sum(classes[k].vertices for k in members[g]),
            )
        )
    label_of = {new_id[g]: classes[g].label for g in order}
    keys = sorted(
        (int(new_id[g][1:]), int(new_id[d][1:]), sorted(b), sorted(af), b, af)
        for g in order
        for d, b, af in kept[g]
    )
    moves = tuple(
        Move(
            id=f"m{k}",
            source=f"c{s}",
            target=f"c{d}",
            on=label_of[f"c{d}"] - label_of[f"c{s}"],
            off=label_of[f"c{s}"] - label_of[f"c{d}"],
            before=b,
            after=af,
        )
        for k, (s, d, _sb, _sa, b, af) in enumerate(keys)
    )
    region_class = {r: c.id for c in new_classes for r in c.regions}
    return Abstraction(
        classes=tuple(new_classes),
        moves=moves,
        start=new_id[group[_index(classes, a.start)]],
        atoms=a.atoms,
        labels=tuple(dict.fromkeys(c.label for c in new_classes)),
        region_class=region_class,
        transitions=a.transitions,
        stats=a.stats,
    )


def _index(classes: tuple[RegionClass, ...], class_id: str) -> int:
    return next(k for k, c in enumerate(classes) if c.id == class_id)
