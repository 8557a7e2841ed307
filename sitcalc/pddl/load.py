"""The translation entry points: `translate` and `translate_full` (the text), `load_pddl`
(the checked `Theory`), and the maps from a loaded theory back to PDDL names and plans."""

from __future__ import annotations

import re
import sys
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from sitcalc.errors import CheckErrors, CpmpError, SourceError, TranslationError
from sitcalc.frozen import frozen
from sitcalc.pddl.names import NameMap
from sitcalc.pddl.read import read_task
from sitcalc.pddl.relaxed import prepare
from sitcalc.pddl.write import Translation, Writer

if TYPE_CHECKING:
    from sitcalc.check.theory import Theory
    from sitcalc.pddl.relaxed import Prepared


def translate_full(domain_path: str | Path, problem_path: str | Path, *,
                   infer_sorts: bool = True, invariants: bool = True, symmetry: bool = False,
                   noops: bool = False, relevance: bool = False, reachable: bool = False,
                   warn: Callable[[str], None] | None = None) -> Translation:
    """Translate and return the text with its name map, warnings and notes.

    `infer_sorts=False` gives the literal translation (parameters range over their PDDL
    types; static guards stay in the preconditions). `noops=True` leaves out the instances
    of actions that change nothing (`noop_cases`), `relevance=True` those that cannot help
    reach the goal (`relevant_actions`): no shortest plan takes either. `reachable=True`
    lists the instances relaxed reachability allows for each action whose rules over its
    parameters' sorts would be larger than that list, and guards the action with it (no
    other instance is possible in a reachable state). Warnings go to `warn` (default:
    stderr).
    """
    task = read_task(domain_path, problem_path)
    prepared = prepare(task, infer_sorts)
    writer = Writer(prepared, str(domain_path), str(problem_path), invariants, symmetry,
                     noops, relevance, reachable)
    text, names = writer.write()
    sink = warn if warn is not None else (lambda line: sys.stderr.write(line + "\n"))
    for line in task.warnings:
        sink(line)
    static_read = tuple(p for p in task.predicates
                        if p in prepared.static_names and p in writer.read)
    predicates = tuple((p, writer.names.get("pred", p, "p_")) for p in task.predicates
                       if p in writer.read)
    return Translation(text, names, tuple(task.warnings), static_read, tuple(writer.notes),
                       predicates, prepared if infer_sorts else None,
                       tuple(writer.symmetric_pairs))


def translate(domain_path: str | Path, problem_path: str | Path, *,
              infer_sorts: bool = True, invariants: bool = True, symmetry: bool = False
              ) -> str:
    """The `.sc` theory of a PDDL domain + problem, as text."""
    return translate_full(domain_path, problem_path, infer_sorts=infer_sorts,
                          invariants=invariants, symmetry=symmetry).text


def sc_file_name(problem_path: str | Path) -> str:
    """The file name the translated text is parsed under: `cpmp translate D P -o P.pddl.sc`
    writes exactly the text positions in messages refer to."""
    return f"{problem_path}.sc"


@frozen
class _Loaded:
    """What `load_pddl` keeps of a theory it made: its name map and the prepared task (for
    LM-cut, with the files it was read from)."""

    theory: object
    names: NameMap
    prepared: Prepared | None = None
    files: tuple[str, str] = ("", "")
    predicates: tuple[tuple[str, str], ...] = ()  # PDDL predicate -> its .sc name
    symmetric: tuple[tuple[str, str], ...] = ()  # Translation.symmetric


# load_pddl's theories by id (the entry holds the theory, so the id stays its own)
_LOADED: dict[int, _Loaded] = {}


def load_pddl(domain_path: str | Path, problem_path: str | Path, *,
              infer_sorts: bool = True, invariants: bool = True, symmetry: bool = True,
              noops: bool = True, relevance: bool = True, reachable: bool = True) -> Theory:
    """Translate, parse and check: the `Theory` of a PDDL domain + problem, for planning.

    Unlike `translate`, three reductions are on by default, and all keep every shortest plan
    length: symmetry breaking (of plans that differ only by swapping interchangeable objects,
    one is kept; `models=N` then counts plans up to such swaps), and leaving out the action
    instances that change nothing (`noops`) or cannot help reach the goal (`relevance`): no
    shortest plan has such a step. `reachable` (on) lists an action's reachable instances
    where the lifted rules would be larger (`translate_full`): the same plans, a grounding
    no larger than the reachable task. A plan asked to be at least some length (`min_horizon`)
    may need such a step: load its theory with `noops=False, relevance=False` (`solve_pddl`
    and `cpmp solve --min-horizon` do). Symmetry breaking and relevance are read off the
    problem's goal: to plan for another goal, load with `symmetry=False, relevance=False`
    (`cpmp solve D P --goal G` and `cpmp compile D P --goal G` do)."""
    from sitcalc.check import check
    from sitcalc.language.parse import parse_text

    translation = translate_full(domain_path, problem_path, infer_sorts=infer_sorts,
                                 invariants=invariants, symmetry=symmetry, noops=noops,
                                 relevance=relevance, reachable=reachable)
    try:
        # the state invariants are proved by induction from the initial state (invariants.py),
        # so the checker need not evaluate them there again (tests/test_pddl.py does)
        theory = check(parse_text(translation.text, sc_file_name(problem_path)),
                       constraints_in_s0=False)
    except (SourceError, CheckErrors) as error:  # the translation's bug, not the user's
        raise TranslationError(str(domain_path), str(problem_path), error) from error
    _remember(_Loaded(theory, translation.names, translation.prepared,
                      _task_key(domain_path, problem_path), translation.predicates,
                      translation.symmetric))
    return theory


def _task_key(domain_path: str | Path, problem_path: str | Path) -> tuple[str, str]:
    return (str(Path(domain_path).resolve()), str(Path(problem_path).resolve()))


def _loaded(theory: object) -> _Loaded | None:
    entry = _LOADED.get(id(theory))
    return entry if entry is not None and entry.theory is theory else None


def prepared_for(theory: object, domain_path: str | Path, problem_path: str | Path
                  ) -> Prepared | None:
    """The prepared task `load_pddl` made `theory` from, if it was these very files."""
    entry = _loaded(theory)
    if entry is None or entry.files != _task_key(domain_path, problem_path):
        return None
    return entry.prepared


def symmetric_pairs_of(theory: object) -> tuple[tuple[str, str], ...]:
    """The interchangeable objects (PDDL names) whose order the symmetry breaking of a
    theory `load_pddl` made imposes (none for another theory)."""
    entry = _loaded(theory)
    return entry.symmetric if entry is not None else ()


def predicate_names(theory: object) -> dict[str, str]:
    """PDDL predicate -> `.sc` name, for a theory `load_pddl` made (else empty)."""
    entry = _loaded(theory)
    return dict(entry.predicates) if entry is not None else {}


def _remember(entry: _Loaded) -> None:
    if len(_LOADED) > 256:
        _LOADED.clear()
    _LOADED[id(entry.theory)] = entry


def name_map_of(source: NameMap | Theory | Mapping[str, str] | None) -> NameMap:
    """The name map of a theory made by `load_pddl` (or read from its `%@pddl` header)."""
    if source is None:
        return NameMap()
    if isinstance(source, NameMap):
        return source
    if isinstance(source, Mapping):
        return NameMap(tuple(source.items()), tuple(source.items()))
    entry = _loaded(source)
    if entry is not None:
        return entry.names
    tf = getattr(source, "source", None)
    for _path, text in getattr(tf, "sources", ()) or ():
        found = NameMap.from_text(text)
        if found is not None:
            return found
    return NameMap()


_ACTION_TERM = re.compile(r"\s*([A-Za-z0-9_]+)\s*(?:\((.*)\))?\s*$")


def plan_to_ipc(plan: Iterable[str], names: NameMap | Theory | Mapping[str, str] | None = None
                ) -> list[str]:
    """`["pick_up(a)", "stack(a,b)"]` -> `["(pick-up a)", "(stack a b)"]` in PDDL names."""
    mapping = name_map_of(names)
    out = []
    for step in plan:
        match = _ACTION_TERM.match(step)
        if match is None:
            raise CpmpError(f"not a ground action term: {step!r}")
        action = mapping.action(match.group(1))
        args = [mapping.obj(a.strip()) for a in (match.group(2) or "").split(",") if a.strip()]
        out.append("(" + " ".join([action, *args]) + ")")
    return out
