"""A plain-Python simulation of PDDL semantics, read with the `pddl` package (not cpmp's reader).

Used to validate plans independently of the translation to `.sc` and of the compiled ASP:
`validate(domain, problem, plan)` replays a plan (IPC lines such as `(pick-up a)`) and says
whether every action is applicable and the goal holds at the end; `shortest_plan_length`
is a breadth-first search for tiny tests.

Semantics: a state is the set of true ground atoms (closed world). An action's precondition
is evaluated in the state; its effects (conditional effects and `forall` included) are all
evaluated in the state before the action; the successor is `(state - deletes) | adds`
(delete before add). Equality is identity of objects. `(increase (total-cost) ...)` is
ignored.

The `pddl` package (0.5.1) needs eight work-arounds, applied here:
* keywords are case-sensitive (IPC blocks writes `(:INIT ...`): the text is lower-cased
  (PDDL is case-insensitive);
* requirements are checked strictly (`:adl` does not imply `:typing`, as PDDL says it does;
  a domain without `(:requirements ...)` may not have types, which Fast Downward allows) and
  a problem's goal knows no requirements at all: every requirement of the fragment cpmp
  supports is granted to both parsers and to every domain;
* the problem parser cannot read quantified goals (no `typed_list_variable` rule handler);
* a static cost function (`(road-length ?a ?b) - number` with `:action-costs`) is refused
  unless `:numeric-fluents` is declared: that check is turned off;
* the root type `object` is not "available" in a domain whose types all have it as their
  parent (IPC assembly), so an untyped quantified variable there is refused: it is added;
* a type declared twice (IPC storage: `area - object`, then `area crate - surface`) is
  refused, an action without `:precondition` fails with a TypeError, and an empty one,
  `:precondition ()` (IPC movie), is read as an empty disjunction (false): the domain text
  is rewritten before parsing (`_one_parent_each`, `_with_preconditions`).
"""

from __future__ import annotations

import itertools
import re
from collections import deque
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from pddl import _validation
from pddl.logic.base import And, ExistsCondition, ForallCondition, Imply, Not, Or
from pddl.logic.effects import Forall, When
from pddl.logic.functions import FunctionExpression
from pddl.logic.predicates import EqualTo, Predicate
from pddl.logic.terms import Constant, Variable
from pddl.parser.domain import DomainParser, DomainTransformer
from pddl.parser.problem import ProblemParser, ProblemTransformer
from pddl.requirements import Requirements as R

_GRANTED = {R.STRIPS, R.TYPING, R.NEG_PRECONDITION, R.DIS_PRECONDITION,
            R.UNIVERSAL_PRECONDITION, R.EXISTENTIAL_PRECONDITION, R.QUANTIFIED_PRECONDITION,
            R.EQUALITY, R.CONDITIONAL_EFFECTS, R.ADL, R.ACTION_COSTS}
_DOMAIN_GRANTED = _GRANTED - {R.ACTION_COSTS}  # what a domain's own checks are given
# The package asks for :numeric-fluents for any function but total-cost, even for the static
# cost functions :action-costs allows (IPC 2008 elevators, parking); costs are ignored here.
_validation.Functions._check_total_cost = classmethod(  # type: ignore[method-assign]
    lambda cls, functions, requirements: None)
# `object`, the root type, is not among the "available types" of a domain whose types all
# name it as their parent (IPC 2000 assembly: `(:types assembly resource - object)`), so a
# variable left untyped there, `(forall (?x) ...)`, is refused: it is always available.
_all_types = _validation.Types._get_all_types
_validation.Types._get_all_types = (  # type: ignore[method-assign]
    lambda self: _all_types(self) | {"object"})


class _Domain(DomainTransformer):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._extended_requirements = set(_GRANTED)

    def requirements(self, args: Any) -> Any:
        result = super().requirements(args)
        self._extended_requirements |= _GRANTED
        # the domain checks its types against its own requirements: `:adl` implies `:typing`
        # in PDDL (IPC 2000 miconic full ADL declares only `:adl` and has types)
        return {"requirements": result["requirements"] | _DOMAIN_GRANTED}

    def domain(self, args: Any) -> Any:
        # a domain without (:requirements ...) that has types (accepted by Fast Downward and
        # cpmp): the same requirements, given first so that a declared section overrides them
        return super().domain([*args[:2], {"requirements": _DOMAIN_GRANTED}, *args[2:]])


class _Problem(ProblemTransformer):
    def __init__(self) -> None:
        super().__init__()
        self._domain_transformer = _Domain()

    def typed_list_variable(self, args: Any) -> Any:
        return self._domain_transformer.typed_list_variable(args)

    def type_def(self, args: Any) -> Any:
        return self._domain_transformer.type_def(args)


class _DomainParser(DomainParser):
    transformer_cls = _Domain


class _ProblemParser(ProblemParser):
    transformer_cls = _Problem


@cache
def _parsers() -> tuple[_DomainParser, _ProblemParser]:
    return _DomainParser(), _ProblemParser()


def _one_parent_each(text: str) -> str:
    """`text` with a type declared twice in `(:types ...)` declared once: IPC storage has
    `area - object` and then `area crate - surface`, which the package refuses ("duplicate
    name"). The parent `object` is dropped where the type has another one (every type is an
    object anyway); of two other parents the first is kept."""
    match = re.search(r"\(\s*:types\b", text)
    if match is None:
        return text
    depth, end = 0, match.start()
    for end in range(match.start(), len(text)):
        depth += {"(": 1, ")": -1}.get(text[end], 0)
        if depth == 0:
            break
    tokens = re.sub(r";[^\n]*", " ", text[match.end():end]).replace("(", " ( ") \
        .replace(")", " ) ").split()
    groups: list[tuple[list[str], str]] = []  # (names, parent expression)
    names: list[str] = []
    i = 0
    while i < len(tokens):
        if tokens[i] == "-":
            if i + 1 < len(tokens) and tokens[i + 1] == "(":  # (either ...)
                close = tokens.index(")", i + 1)
                groups.append((names, " ".join(tokens[i + 1:close + 1])))
                i = close + 1
            else:
                groups.append((names, tokens[i + 1] if i + 1 < len(tokens) else "object"))
                i += 2
            names = []
        else:
            names.append(tokens[i])
            i += 1
    if names:
        groups.append((names, "object"))
    parent: dict[str, str] = {}
    for group, of in groups:
        for name in group:
            if name not in parent or parent[name] == "object":
                parent[name] = of
    if len(parent) == sum(len(group) for group, _ in groups):
        return text  # no type declared twice: leave the text as it is
    body = " ".join(f"{name} - {of}" for name, of in parent.items())
    return text[:match.start()] + f"(:types {body}" + text[end:]


_EMPTY_PRECONDITION = re.compile(r":precondition\s*\(\s*\)")


def _with_preconditions(text: str) -> str:
    """`text` with `:precondition (and)` for each action that has none (legal PDDL, which
    the package fails on with a TypeError) or an empty one, `:precondition ()` (IPC movie;
    the package reads it as an empty disjunction, which is false)."""
    text = _EMPTY_PRECONDITION.sub(":precondition (and)", text)
    out, last = [], 0
    for match in re.finditer(r":action\b", text):
        following = text[match.end():]
        effect = following.find(":effect")
        precondition = following.find(":precondition")
        after = following.find(":action")
        if effect >= 0 and (precondition < 0 or precondition > effect) \
                and (after < 0 or effect < after):
            at = match.end() + effect
            out.append(text[last:at] + ":precondition (and) ")
            last = at
    return "".join(out) + text[last:]


GroundAtom = tuple[str, tuple[str, ...]]
State = frozenset[GroundAtom]


@dataclass(frozen=True)
class Verdict:
    valid: bool
    length: int
    message: str  # "" when valid


class Task:
    """A PDDL domain + problem, read with the `pddl` package."""

    def __init__(self, domain_path: str | Path, problem_path: str | Path) -> None:
        dparser, pparser = _parsers()
        domain_text = _with_preconditions(
            _one_parent_each(Path(domain_path).read_text(encoding="utf-8").lower()))
        self.domain = dparser(domain_text)
        self.problem = pparser(Path(problem_path).read_text(encoding="utf-8").lower())
        self.parents: dict[str, set[str]] = {}
        for name, parent in (self.domain.types or {}).items():
            self.parents.setdefault(str(name), set())
            if parent is not None and str(parent) != "object":
                self.parents[str(name)].add(str(parent))
        self.objects: dict[str, set[str]] = {}
        for obj in itertools.chain(self.domain.constants, self.problem.objects):
            tags = {str(t) for t in obj.type_tags} or {"object"}
            self.objects.setdefault(str(obj.name), set()).update(tags)
        self.actions = {str(a.name): a for a in self.domain.actions}
        self.init: State = frozenset(
            (str(f.name), tuple(str(t.name) for t in f.terms))
            for f in self.problem.init if isinstance(f, Predicate))

    # ------------------------------------------------------------------ types

    def _ancestors(self, type_name: str) -> set[str]:
        seen = {type_name}
        todo = [type_name]
        while todo:
            for p in self.parents.get(todo.pop(), ()):
                if p not in seen:
                    seen.add(p)
                    todo.append(p)
        return seen

    def objects_of(self, type_tags: Iterable[Any]) -> list[str]:
        tags = {str(t) for t in type_tags}
        if not tags or "object" in tags:
            return sorted(self.objects)
        return sorted(o for o, own in self.objects.items()
                      if any(tags & self._ancestors(t) for t in own))

    # ------------------------------------------------------------------ evaluation

    def _term(self, term: Any, env: Mapping[str, str]) -> str:
        if isinstance(term, Variable):
            return env[str(term.name)]
        if isinstance(term, Constant):
            return str(term.name)
        raise ValueError(f"unexpected term {term!r}")

    def holds(self, f: Any, state: State, env: Mapping[str, str]) -> bool:
        if isinstance(f, Predicate):
            return (str(f.name), tuple(self._term(t, env) for t in f.terms)) in state
        if isinstance(f, EqualTo):
            return self._term(f.left, env) == self._term(f.right, env)
        if isinstance(f, Not):
            return not self.holds(f.argument, state, env)
        if isinstance(f, And):
            return all(self.holds(p, state, env) for p in f.operands)
        if isinstance(f, Or):
            return any(self.holds(p, state, env) for p in f.operands)
        if isinstance(f, Imply):
            left, right = f.operands  # (imply A B): the package keeps the two in order
            return not self.holds(left, state, env) or self.holds(right, state, env)
        if isinstance(f, ExistsCondition | ForallCondition):
            test = any if isinstance(f, ExistsCondition) else all
            return test(self.holds(f.condition, state, {**env, **b})
                        for b in self._bindings(f.variables))
        if f is None:
            return True
        raise ValueError(f"unsupported condition {f!r}")

    def _bindings(self, variables: Iterable[Variable]) -> Iterator[dict[str, str]]:
        vs = sorted(variables, key=lambda v: str(v.name))
        domains = [self.objects_of(v.type_tags) for v in vs]
        for values in itertools.product(*domains):
            yield {str(v.name): o for v, o in zip(vs, values, strict=True)}

    def _effects(self, e: Any, state: State, env: Mapping[str, str],
                 add: set[GroundAtom], delete: set[GroundAtom]) -> None:
        if e is None:
            return
        if isinstance(e, And):
            for p in e.operands:
                self._effects(p, state, env, add, delete)
        elif isinstance(e, Predicate):
            add.add((str(e.name), tuple(self._term(t, env) for t in e.terms)))
        elif isinstance(e, Not):
            atom = e.argument
            delete.add((str(atom.name), tuple(self._term(t, env) for t in atom.terms)))
        elif isinstance(e, When):
            if self.holds(e.condition, state, env):
                self._effects(e.effect, state, env, add, delete)
        elif isinstance(e, Forall):
            for b in self._bindings(e.variables):
                self._effects(e.effect, state, {**env, **b}, add, delete)
        elif isinstance(e, FunctionExpression) or type(e).__name__ in ("Increase",):
            return  # action costs
        else:
            raise ValueError(f"unsupported effect {e!r}")

    def applicable(self, name: str, args: Sequence[str], state: State) -> str | None:
        """None when applicable, else the reason."""
        action = self.actions.get(name)
        if action is None:
            return f"unknown action {name}"
        params = list(action.parameters)
        if len(params) != len(args):
            return f"{name} takes {len(params)} arguments, got {len(args)}"
        for p, a in zip(params, args, strict=True):
            if a not in self.objects:
                return f"unknown object {a}"
            if a not in self.objects_of(p.type_tags):
                return f"{a} is not of the type of ?{p.name}"
        env = {str(p.name): a for p, a in zip(params, args, strict=True)}
        # an action without :precondition is always applicable (the package gives None)
        if action.precondition is not None and not self.holds(action.precondition, state, env):
            return "precondition false"
        return None

    def apply(self, name: str, args: Sequence[str], state: State) -> State:
        action = self.actions[name]
        env = {str(p.name): a for p, a in zip(action.parameters, args, strict=True)}
        add: set[GroundAtom] = set()
        delete: set[GroundAtom] = set()
        self._effects(action.effect, state, env, add, delete)
        return frozenset((state - delete) | add)

    def goal_holds(self, state: State) -> bool:
        return self.holds(self.problem.goal, state, {})

    def ground_actions(self) -> Iterator[tuple[str, tuple[str, ...]]]:
        for name in sorted(self.actions):
            params = list(self.actions[name].parameters)
            domains = [self.objects_of(p.type_tags) for p in params]
            for values in itertools.product(*domains):
                yield name, tuple(values)


def parse_plan_line(line: str) -> tuple[str, tuple[str, ...]]:
    text = line.strip()
    if not (text.startswith("(") and text.endswith(")")):
        raise ValueError(f"not an IPC plan step: {line!r}")
    words = text[1:-1].lower().split()
    if not words:
        raise ValueError(f"empty plan step: {line!r}")
    return words[0], tuple(words[1:])


def validate(domain: str | Path, problem: str | Path, plan: Sequence[str],
             task: Task | None = None) -> Verdict:
    """Replay IPC plan lines (`(move a b)`; `;` comment lines skipped)."""
    task = task or Task(domain, problem)
    steps = [parse_plan_line(s) for s in plan if s.strip() and not s.strip().startswith(";")]
    state = task.init
    for number, (name, args) in enumerate(steps, start=1):
        reason = task.applicable(name, args, state)
        if reason is not None:
            return Verdict(False, len(steps), f"step {number} ({name} {' '.join(args)}): "
                                              f"{reason}")
        state = task.apply(name, args, state)
    if not task.goal_holds(state):
        return Verdict(False, len(steps), "the goal does not hold at the end of the plan")
    return Verdict(True, len(steps), "")


def shortest_plan_length(domain: str | Path, problem: str | Path,
                         max_states: int = 200_000) -> int | None:
    """Breadth-first search over ground states (tiny tasks only): the optimal length, or None
    when the goal is unreachable. Raises RuntimeError past `max_states`."""
    task = Task(domain, problem)
    actions = list(task.ground_actions())
    start = task.init
    if task.goal_holds(start):
        return 0
    seen = {start}
    frontier: deque[tuple[State, int]] = deque([(start, 0)])
    while frontier:
        state, depth = frontier.popleft()
        for name, args in actions:
            if task.applicable(name, args, state) is not None:
                continue
            nxt = task.apply(name, args, state)
            if nxt in seen:
                continue
            if task.goal_holds(nxt):
                return depth + 1
            seen.add(nxt)
            if len(seen) > max_states:
                raise RuntimeError(f"more than {max_states} states")
            frontier.append((nxt, depth + 1))
    return None
