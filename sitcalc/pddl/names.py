"""`.sc` names for PDDL names (lower case, `_` for `-`, reserved words avoided), and the
`NameMap` that turns plans back into PDDL."""

from __future__ import annotations

import functools
import re
from collections.abc import Iterator, Sequence

from sitcalc.frozen import frozen

# Words that may not be used as `.sc` names (keywords, reserved situation symbols, and a few
# words the ASP back end or the query language treats specially).
RESERVED = frozenset(
    "sort fluent action rigid shared poss do initially always goal causes if in forall exists "
    "true false include s0 holds legal not".split()
)


def sc_name(name: str) -> str:
    text = name.lower().replace("-", "_")
    text = re.sub(r"[^a-z0-9_]", "_", text)
    return text


class Names:
    """One namespace of `.sc` names: deterministic, collision-free, keyword-free."""

    def __init__(self) -> None:
        self.taken: set[str] = set(RESERVED)
        self.by_key: dict[tuple[str, str], str] = {}

    def get(self, category: str, pddl: str, prefix: str, suffix: str | None = None) -> str:
        """The name for PDDL name `pddl` of `category` (the same for the same pair)."""
        key = (category, pddl)
        if key in self.by_key:
            return self.by_key[key]
        base = sc_name(pddl)
        if not base or not base[0].isalpha():
            base = prefix + base
        suffix = suffix or category
        candidate = base
        if candidate in self.taken:
            candidate = f"{base}_{suffix}"
        number = 2
        while candidate in self.taken:
            candidate = f"{base}_{suffix}{number}"
            number += 1
        self.taken.add(candidate)
        self.by_key[key] = candidate
        return candidate


def var_name(pddl: str, taken: set[str]) -> str:
    base = sc_name(pddl)
    base = base[0].upper() + base[1:] if base and base[0].isalpha() else "V" + base
    candidate = base
    number = 2
    while candidate in taken:
        candidate = f"{base}{number}"
        number += 1
    taken.add(candidate)
    return candidate


@frozen
class NameMap:
    """How `.sc` names map back to PDDL names (for printing plans)."""

    actions: tuple[tuple[str, str], ...] = ()  # sc -> pddl
    objects: tuple[tuple[str, str], ...] = ()  # sc -> pddl

    def action(self, sc: str) -> str:
        return dict(self.actions).get(sc, sc)

    def obj(self, sc: str) -> str:
        return dict(self.objects).get(sc, sc)

    def sc_action(self, name: str, args: Sequence[str]) -> str | None:
        """The `.sc` term of the ground PDDL action `name` with `args` (`move(a,b)`), the
        inverse of `action` and `obj`; None when the map has no such action."""
        actions, objects = self._to_sc
        sc = actions.get(name)
        if sc is None or not args:
            return sc
        return f"{sc}({','.join(objects.get(a, a) for a in args)})"

    def sc_actions(self, actions: Sequence[tuple[str, Sequence[str]]]
                   ) -> tuple[str, ...] | None:
        """`sc_action` of each ground PDDL action, or None if one has no `.sc` term."""
        terms = []
        for name, args in actions:
            term = self.sc_action(name, args)
            if term is None:
                return None
            terms.append(term)
        return tuple(terms)

    @functools.cached_property
    def _to_sc(self) -> tuple[dict[str, str], dict[str, str]]:
        """PDDL -> `.sc` names of the actions and of the objects."""
        return ({pddl: sc for sc, pddl in self.actions},
                {pddl: sc for sc, pddl in self.objects})

    def header_lines(self) -> list[str]:
        lines = [f"%@pddl action {sc} {pddl}" for sc, pddl in self.actions]
        lines += [f"%@pddl object {sc} {pddl}" for sc, pddl in self.objects if sc != pddl]
        return lines

    @staticmethod
    def from_text(text: str) -> NameMap | None:
        actions: list[tuple[str, str]] = []
        objects: list[tuple[str, str]] = []
        found = False
        for match in re.finditer(r"^%@pddl (action|object) (\S+) (\S+)\s*$", text, re.M):
            found = True
            (actions if match.group(1) == "action" else objects).append(
                (match.group(2), match.group(3)))
        return NameMap(tuple(actions), tuple(objects)) if found else None


def chunks(items: Sequence[str], size: int) -> Iterator[Sequence[str]]:
    """`items` in runs of `size` (facts written a few to a line)."""
    for i in range(0, len(items), size):
        yield items[i:i + size]
