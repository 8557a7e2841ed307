"""PDDL front end: a domain and a problem file in, a readable `.sc` theory out.

    text = translate("domain.pddl", "problem.pddl")       # the .sc theory as text
    theory = load_pddl("domain.pddl", "problem.pddl")     # parsed and checked Theory
    plan_to_ipc(result.plan, theory)                      # ["(pick-up a)", "(stack a b)"]

Supported: `:strips :typing :negative-preconditions :equality :disjunctive-preconditions
:existential-preconditions :universal-preconditions :quantified-preconditions
:conditional-effects :adl` and domain constants. `:action-costs` is read and ignored with a
warning (plans are shortest by step count). Every other requirement, and every construct that
needs one (numeric fluents, durative actions, derived predicates, timed initial literals,
preferences, constraints, non-determinism), is refused before anything else is done, with
`file:line:column` and the requirement's name.

The reader is a small s-expression parser with positions (see docs/pddl.md for why the `pddl`
package is not used here: its objects carry no positions, its keywords are case-sensitive and
it cannot read quantified goals). The benchmark validates plans with the `pddl` package, an
independent reading of the same files.

Mapping (docs/pddl.md has the details):
* types -> sorts (a supertype is the union of its subtypes), objects and constants -> members;
* predicates no action changes (static) -> `rigid` with facts; the others -> relational fluents;
* a parameter guarded by a positive static atom (`(truck ?t)`, `(in-city ?l ?c)`) ranges only
  over the objects that can satisfy it (the untyped IPC domains use such "type predicates");
  a guard that this makes always true is dropped;
* argument sorts of fluents and rigids are the union of what actually fills the position, so
  a variable's range is never narrowed by the predicates it appears in;
* actions -> `action` + `poss` axiom + effect axioms (`when` -> `if`, `forall` -> free
  variables), init -> `initially`, goal -> `goal`.
"""

from __future__ import annotations

import dataclasses
import functools
import heapq
import itertools
import math
import re
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .ast import Pos
from .errors import CheckErrors, CpmpError, ParseError, SourceError, TranslationError

if TYPE_CHECKING:
    from .program import Program
    from .result import Result
    from .theory import Theory

__all__ = [
    "Landmarks",
    "NameMap",
    "Translation",
    "is_pddl",
    "landmark_facts",
    "landmark_program",
    "landmarks",
    "load_pddl",
    "lower_bound",
    "name_map_of",
    "named_cuts",
    "plan_to_ipc",
    "solve_pddl",
    "translate",
    "translate_full",
]

SUPPORTED_REQUIREMENTS = (
    ":strips",
    ":typing",
    ":negative-preconditions",
    ":equality",
    ":disjunctive-preconditions",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":adl",
)
IGNORED_REQUIREMENTS = (":action-costs",)
KNOWN_UNSUPPORTED = (
    ":numeric-fluents",
    ":fluents",
    ":object-fluents",
    ":durative-actions",
    ":duration-inequalities",
    ":continuous-effects",
    ":derived-predicates",
    ":timed-initial-literals",
    ":timed-initial-fluents",
    ":preferences",
    ":constraints",
    ":non-deterministic",
    ":probabilistic-effects",
    ":rewards",
    ":time",
)

# Words that may not be used as `.sc` names (keywords, reserved situation symbols, and a few
# words the ASP back end or the query language treats specially).
RESERVED = frozenset(
    "sort fluent action rigid shared poss do initially always goal causes if in forall exists "
    "true false include s0 holds legal not".split()
)


# =========================================================================== s-expressions


@dataclass(frozen=True)
class Sym:
    """An atom of the s-expression: `text` lowercased (PDDL is case-insensitive)."""

    text: str
    pos: Pos


@dataclass(frozen=True)
class SList:
    """A parenthesised list of the PDDL text, with the position of its `(`."""

    items: tuple[SExpr, ...]
    pos: Pos

    def head(self) -> str | None:
        if self.items and isinstance(self.items[0], Sym):
            return self.items[0].text
        return None


SExpr = Sym | SList

_TOKEN = re.compile(r"\s+|;[^\n]*|\(|\)|[^\s();]+")


def read_sexprs(text: str, file: str) -> list[SExpr]:
    """All top-level s-expressions of `text` with 1-based line/column positions."""
    stack: list[tuple[Pos, list[SExpr]]] = [(Pos(file, 1, 1), [])]
    line, line_start = 1, 0
    for match in _TOKEN.finditer(text):
        token = match.group()
        start = match.start()
        pos = Pos(file, line, start - line_start + 1)
        if token[0].isspace() or token[0] == ";":
            newlines = token.count("\n")
            if newlines:
                line += newlines
                line_start = start + token.rindex("\n") + 1
            continue
        if token == "(":
            stack.append((pos, []))
        elif token == ")":
            if len(stack) == 1:
                raise ParseError("unbalanced ')': no '(' to close", pos)
            open_pos, items = stack.pop()
            stack[-1][1].append(SList(tuple(items), open_pos))
        else:
            stack[-1][1].append(Sym(token.lower(), pos))
    if len(stack) > 1:
        raise ParseError("'(' is never closed", stack[-1][0])
    return stack[0][1]


# =========================================================================== the PDDL model

# Terms of formulas: ("?", name) is a variable, ("c", name) an object.
Term = tuple[str, str]


@dataclass(frozen=True)
class FTrue:
    """A condition that always holds (the empty `(and)`, a folded static atom)."""


@dataclass(frozen=True)
class FFalse:
    """A condition that cannot hold (a folded static atom, unequal constants)."""


@dataclass(frozen=True)
class FAtom:
    """`(pred arg ...)`, an argument being an object or a `?variable`."""

    pred: str
    args: tuple[Term, ...]


@dataclass(frozen=True)
class FEq:
    """`(= left right)`."""

    left: Term
    right: Term


@dataclass(frozen=True)
class FNot:
    """`(not body)`."""

    body: Formula


@dataclass(frozen=True)
class FAnd:
    """`(and part ...)`."""

    parts: tuple[Formula, ...]


@dataclass(frozen=True)
class FOr:
    """`(or part ...)`."""

    parts: tuple[Formula, ...]


@dataclass(frozen=True)
class FImply:
    """`(imply left right)`."""

    left: Formula
    right: Formula


@dataclass(frozen=True)
class FQuant:
    """`(forall ...)` or `(exists ...)`, each variable with the objects of its type."""

    kind: str  # "forall" | "exists"
    vars: tuple[tuple[str, frozenset[str]], ...]  # variable -> its objects
    body: Formula


Formula = FTrue | FFalse | FAtom | FEq | FNot | FAnd | FOr | FImply | FQuant
TRUE = FTrue()
FALSE = FFalse()


@dataclass(frozen=True)
class Literal:
    """An effect literal: `(pred args)` added, or `(not (pred args))` deleted."""

    positive: bool
    pred: str
    args: tuple[Term, ...]


@dataclass(frozen=True)
class CondEffect:
    """`forall vars: when cond: literals` (vars empty and cond TRUE for plain effects)."""

    vars: tuple[tuple[str, frozenset[str]], ...]
    cond: Formula
    literals: tuple[Literal, ...]


@dataclass(frozen=True)
class ActionDef:
    """A PDDL action: typed parameters, precondition and effects."""

    name: str
    params: tuple[tuple[str, frozenset[str]], ...]
    pre: Formula
    effects: tuple[CondEffect, ...]
    pos: Pos


@dataclass(frozen=True)
class PredicateDef:
    """A declared PDDL predicate and its arity."""

    name: str
    arity: int
    pos: Pos


@dataclass
class Task:
    """A grounded-in-objects reading of a domain + problem (what the translation works on)."""

    domain_name: str
    problem_name: str
    types: list[str]  # declared types in order (without "object")
    type_parents: dict[str, set[str]]
    objects: list[str]  # constants then objects, in order of declaration
    object_types: dict[str, set[str]]  # directly declared types ("object" if untyped)
    predicates: dict[str, PredicateDef]
    actions: list[ActionDef]
    init: set[tuple[str, tuple[str, ...]]]
    goal: Formula
    warnings: list[str] = field(default_factory=list)
    constants: frozenset[str] = frozenset()  # the domain's constants

    def type_objects(self, type_name: str) -> frozenset[str]:
        if type_name == "object":
            return frozenset(self.objects)
        return self._type_sets()[type_name]

    def _type_sets(self) -> dict[str, frozenset[str]]:
        cache = getattr(self, "_cache_type_sets", None)
        if cache is not None:
            return cache
        members: dict[str, set[str]] = {t: set() for t in self.types}
        for obj, tags in self.object_types.items():
            for tag in tags:
                for anc in self.ancestors(tag):
                    if anc in members:
                        members[anc].add(obj)
        result = {t: frozenset(s) for t, s in members.items()}
        self._cache_type_sets = result
        return result

    def ancestors(self, type_name: str) -> set[str]:
        seen = {type_name}
        todo = [type_name]
        while todo:
            for parent in self.type_parents.get(todo.pop(), ()):
                if parent not in seen:
                    seen.add(parent)
                    todo.append(parent)
        return seen


# =========================================================================== reading PDDL


class _Reader:
    """Builds a `Task` from the s-expressions of a domain and a problem file."""

    def __init__(self, domain_file: str, domain_text: str, problem_file: str,
                 problem_text: str) -> None:
        self.domain_file = domain_file
        self.problem_file = problem_file
        self.domain_sx = self._define(read_sexprs(domain_text, domain_file), domain_file,
                                      "domain")
        self.problem_sx = self._define(read_sexprs(problem_text, problem_file), problem_file,
                                       "problem")
        self.warnings: list[str] = []
        self.action_costs = False
        self.cost_functions: set[str] = set()  # numeric functions :action-costs allows
        self.types: list[str] = []
        self.type_parents: dict[str, set[str]] = {}
        self.typing = False
        self.objects: list[str] = []
        self.object_types: dict[str, set[str]] = {}
        self.object_pos: dict[str, Pos] = {}
        self.constants: set[str] = set()
        self.predicates: dict[str, PredicateDef] = {}
        self.pred_types: dict[str, tuple[frozenset[str], ...]] = {}

    # ----------------------------------------------------------------- helpers

    @staticmethod
    def _define(exprs: list[SExpr], file: str, kind: str) -> SList:
        if not exprs:
            raise ParseError(f"empty file: expected (define ({kind} NAME) ...)", Pos(file, 1, 1))
        top = exprs[0]
        if not isinstance(top, SList) or top.head() != "define":
            raise ParseError(f"expected (define ({kind} NAME) ...)", top.pos)
        if len(exprs) > 1:
            raise ParseError("text after the end of the definition", exprs[1].pos)
        if len(top.items) < 2 or not isinstance(top.items[1], SList) \
                or top.items[1].head() != kind or len(top.items[1].items) != 2 \
                or not isinstance(top.items[1].items[1], Sym):
            where = top.items[1].pos if len(top.items) > 1 else top.pos
            raise ParseError(f"expected ({kind} NAME) after define", where)
        return top

    @staticmethod
    def _name_of(define: SList) -> str:
        header = define.items[1]
        assert isinstance(header, SList)
        name = header.items[1]
        assert isinstance(name, Sym)
        return name.text

    @staticmethod
    def _sections(define: SList) -> list[SList]:
        out = []
        for item in define.items[2:]:
            if not isinstance(item, SList) or not item.head() or not item.head().startswith(":"):
                raise ParseError("expected a section such as (:action ...) or (:init ...)",
                                 item.pos)
            out.append(item)
        return out

    def _warn(self, pos: Pos | None, message: str) -> None:
        self.warnings.append(f"{pos}: warning: {message}" if pos else f"warning: {message}")

    @staticmethod
    def _refuse(requirement: str, pos: Pos, what: str) -> ParseError:
        return ParseError(f"{what} needs the PDDL requirement {requirement}, which cpmp does "
                          "not support (supported: " + " ".join(SUPPORTED_REQUIREMENTS)
                          + "; :action-costs is ignored)", pos)

    # ----------------------------------------------------------------- requirements

    def check_requirements(self) -> None:
        """Refuse unsupported requirements and constructs before reading anything else."""
        for define in (self.domain_sx, self.problem_sx):
            for section in self._sections(define):
                if section.head() == ":requirements":
                    for key in section.items[1:]:
                        if not isinstance(key, Sym):
                            raise ParseError("expected a requirement such as :strips", key.pos)
                        if key.text in SUPPORTED_REQUIREMENTS:
                            continue
                        if key.text in IGNORED_REQUIREMENTS:
                            self.action_costs = True
                            self._warn(key.pos, ":action-costs is read and ignored: action "
                                       "costs are dropped and plans are shortest by number "
                                       "of steps")
                            continue
                        if key.text in KNOWN_UNSUPPORTED:
                            raise ParseError(f"requirement {key.text} is not supported by cpmp "
                                             "(supported: " + " ".join(SUPPORTED_REQUIREMENTS)
                                             + "; :action-costs is ignored)", key.pos)
                        raise ParseError(f"unknown requirement {key.text}", key.pos)
        # constructs that need an unsupported requirement even when it is not declared
        for define in (self.domain_sx, self.problem_sx):
            for section in self._sections(define):
                head = section.head()
                if head in (":durative-action",):
                    raise self._refuse(":durative-actions", section.pos, "a durative action")
                if head == ":derived":
                    raise self._refuse(":derived-predicates", section.pos, "a derived predicate")
                if head == ":constraints":
                    raise self._refuse(":constraints", section.pos, "a constraints section")
                if head == ":functions":
                    self._check_functions(section)
        for sx in self._walk(self.domain_sx):
            self._check_construct(sx)
        for section in self._sections(self.problem_sx):
            if section.head() == ":init":
                for element in section.items[1:]:
                    self._check_init_element(element)
            elif section.head() in (":goal",):
                for sx in self._walk(section):
                    self._check_construct(sx)

    def _check_functions(self, section: SList) -> None:
        items = section.items[1:]
        i = 0
        while i < len(items):
            item = items[i]
            if isinstance(item, SList) and item.head() == "total-cost" and len(item.items) == 1:
                if not self.action_costs:
                    self._warn(item.pos, "(total-cost) without :action-costs: read and ignored")
                    self.action_costs = True
                i += 1
                continue
            if isinstance(item, Sym) and item.text == "-":
                i += 2  # "- number"
                continue
            name = item.head() if isinstance(item, SList) else None
            if self.action_costs and name is not None:
                # a static cost function, (road-length ?a ?b - place): :action-costs allows
                # it in (increase (total-cost) ...) and in the initial state, both ignored
                self.cost_functions.add(name)
                i += 1
                continue
            raise self._refuse(":numeric-fluents", item.pos, "a numeric function")

    def _walk(self, sx: SExpr) -> Iterator[SList]:
        if isinstance(sx, SList):
            yield sx
            for item in sx.items:
                yield from self._walk(item)

    def _check_construct(self, sx: SList) -> None:
        head = sx.head()
        if head in ("<", ">", "<=", ">="):
            raise self._refuse(":numeric-fluents", sx.pos, f"the numeric comparison ({head} ...)")
        if head in ("assign", "scale-up", "scale-down", "increase", "decrease"):
            if head == "increase" and len(sx.items) == 3 and isinstance(sx.items[1], SList) \
                    and sx.items[1].head() == "total-cost":
                if not self.action_costs:
                    self._warn(sx.pos, "(increase (total-cost) ...) without :action-costs: "
                               "read and ignored")
                    self.action_costs = True
                return
            raise self._refuse(":numeric-fluents", sx.pos, f"the numeric effect ({head} ...)")
        if head == "=" and any(isinstance(a, SList) for a in sx.items[1:]):
            raise self._refuse(":numeric-fluents", sx.pos, "a numeric comparison (= ...)")
        if head == "preference":
            raise self._refuse(":preferences", sx.pos, "a preference")
        if head == "oneof":
            raise self._refuse(":non-deterministic", sx.pos, "a (oneof ...) effect")
        if head == "probabilistic":
            raise self._refuse(":probabilistic-effects", sx.pos, "a probabilistic effect")
        if head in ("at", "over") and len(sx.items) == 3 and isinstance(sx.items[1], Sym) \
                and sx.items[1].text in ("start", "end", "all"):
            raise self._refuse(":durative-actions", sx.pos, f"a timed condition ({head} ...)")

    def _check_init_element(self, element: SExpr) -> None:
        if not isinstance(element, SList):
            return
        head = element.head()
        if head == "at" and len(element.items) == 3 and isinstance(element.items[1], Sym) \
                and _is_number(element.items[1].text) and isinstance(element.items[2], SList):
            raise self._refuse(":timed-initial-literals", element.pos, "a timed initial literal")
        if head == "=" and len(element.items) == 3 and isinstance(element.items[1], SList):
            fn = element.items[1]
            if fn.head() == "total-cost" and len(fn.items) == 1:
                return
            if fn.head() in self.cost_functions:  # (= (road-length a b) 7): a cost, ignored
                return
            raise self._refuse(":numeric-fluents", element.pos, "an initial numeric value")

    # ----------------------------------------------------------------- domain

    def read(self) -> Task:
        self.check_requirements()
        actions_sx: list[SList] = []
        for section in self._sections(self.domain_sx):
            head = section.head()
            if head == ":requirements":
                continue
            elif head == ":types":
                self._read_types(section)
            elif head == ":constants":
                self._read_objects(section, constant=True)
            elif head == ":predicates":
                self._read_predicates(section)
            elif head == ":functions":
                continue
            elif head == ":action":
                actions_sx.append(section)
            else:
                raise ParseError(f"unknown domain section {head}", section.pos)
        problem_domain = None
        init_sx: SList | None = None
        goal_sx: SList | None = None
        for section in self._sections(self.problem_sx):
            head = section.head()
            if head == ":domain":
                if len(section.items) != 2 or not isinstance(section.items[1], Sym):
                    raise ParseError("expected (:domain NAME)", section.pos)
                problem_domain = section.items[1]
            elif head == ":requirements":
                continue
            elif head == ":objects":
                self._read_objects(section, constant=False)
            elif head == ":init":
                init_sx = section
            elif head == ":goal":
                goal_sx = section
            elif head == ":metric":
                if not self.action_costs:
                    self._warn(section.pos, "the :metric is ignored: plans are shortest by "
                               "number of steps")
            else:
                raise ParseError(f"unknown problem section {head}", section.pos)
        domain_name = self._name_of(self.domain_sx)
        if problem_domain is not None and problem_domain.text != domain_name:
            self._warn(problem_domain.pos, f"the problem names domain {problem_domain.text!r}, "
                       f"the domain file defines {domain_name!r}")
        if goal_sx is None:
            raise ParseError("the problem has no (:goal ...)", self.problem_sx.pos)
        actions = [self._read_action(a) for a in actions_sx]
        names = [a.name for a in actions]
        for action, sx in zip(actions, actions_sx, strict=True):
            if names.count(action.name) > 1:
                raise ParseError(f"action {action.name} is defined twice", sx.pos)
        init = self._read_init(init_sx) if init_sx is not None else set()
        if len(goal_sx.items) != 2:
            raise ParseError("expected (:goal FORMULA)", goal_sx.pos)
        goal = self._formula(goal_sx.items[1], {}, in_problem=True)
        return Task(
            domain_name=domain_name,
            problem_name=self._name_of(self.problem_sx),
            types=list(self.types),
            type_parents=self.type_parents,
            objects=list(self.objects),
            object_types=self.object_types,
            predicates=self.predicates,
            actions=actions,
            init=init,
            goal=goal,
            warnings=self.warnings,
            constants=frozenset(self.constants),
        )

    def _typed_list(self, items: Sequence[SExpr], variables: bool
                    ) -> list[tuple[Sym, list[Sym]]]:
        """`a b - t c - (either t1 t2) d` -> [(a,[t]), (b,[t]), (c,[t1,t2]), (d,[])]."""
        out: list[tuple[Sym, list[Sym]]] = []
        pending: list[Sym] = []
        i = 0
        while i < len(items):
            item = items[i]
            if isinstance(item, Sym) and item.text == "-":
                if i + 1 >= len(items):
                    raise ParseError("expected a type after '-'", item.pos)
                if not pending:
                    raise ParseError("'-' with no names before it", item.pos)
                type_sx = items[i + 1]
                types = self._type_ref(type_sx)
                out.extend((name, types) for name in pending)
                pending = []
                i += 2
                continue
            if not isinstance(item, Sym):
                raise ParseError("expected a name" + (" such as ?x" if variables else ""),
                                 item.pos)
            if variables and not item.text.startswith("?"):
                raise ParseError(f"expected a variable such as ?x, got {item.text}", item.pos)
            if not variables and item.text.startswith("?"):
                raise ParseError(f"expected a name, got the variable {item.text}", item.pos)
            if variables and len(item.text) == 1:
                raise ParseError("a variable needs a name after '?'", item.pos)
            pending.append(item)
            i += 1
        out.extend((name, []) for name in pending)
        return out

    def _type_ref(self, sx: SExpr) -> list[Sym]:
        if isinstance(sx, Sym):
            return [sx]
        if sx.head() == "either" and len(sx.items) > 1 \
                and all(isinstance(t, Sym) for t in sx.items[1:]):
            return [t for t in sx.items[1:] if isinstance(t, Sym)]
        raise ParseError("expected a type name or (either TYPE ...)", sx.pos)

    def _read_types(self, section: SList) -> None:
        self.typing = True
        entries = self._typed_list(section.items[1:], variables=False)
        for name, parents in entries:
            if name.text == "object":
                continue
            if name.text not in self.type_parents:
                self.types.append(name.text)
                self.type_parents[name.text] = set()
            for parent in parents:
                if parent.text != "object":
                    self.type_parents[name.text].add(parent.text)
        for _name, parents in entries:
            for parent in parents:
                if parent.text != "object" and parent.text not in self.type_parents:
                    # a parent used but not declared on its own: declare it
                    self.types.append(parent.text)
                    self.type_parents[parent.text] = set()
        for t in self.types:
            if t in self._ancestors_strict(t):
                raise ParseError(f"type {t} is its own supertype (cycle in :types)",
                                 section.pos)

    def _ancestors_strict(self, type_name: str) -> set[str]:
        seen: set[str] = set()
        todo = list(self.type_parents.get(type_name, ()))
        while todo:
            t = todo.pop()
            if t not in seen:
                seen.add(t)
                todo.extend(self.type_parents.get(t, ()))
        return seen

    def _check_type(self, sym: Sym) -> str:
        if sym.text == "object" or sym.text in self.type_parents:
            return sym.text
        if not self.typing:
            raise ParseError(f"type {sym.text} is used but the domain declares no :types", sym.pos)
        raise ParseError(f"unknown type {sym.text}", sym.pos)

    def _read_objects(self, section: SList, constant: bool) -> None:
        for name, types in self._typed_list(section.items[1:], variables=False):
            tags = {self._check_type(t) for t in types} or {"object"}
            if name.text in self.object_types:
                self.object_types[name.text] |= tags
                continue
            self.objects.append(name.text)
            self.object_types[name.text] = tags
            self.object_pos[name.text] = name.pos
            if constant:
                self.constants.add(name.text)

    def _read_predicates(self, section: SList) -> None:
        for item in section.items[1:]:
            if not isinstance(item, SList) or not item.head() or item.head() == "=":
                raise ParseError("expected a predicate such as (on ?x ?y)", item.pos)
            name = item.items[0]
            assert isinstance(name, Sym)
            if name.text in self.predicates:
                raise ParseError(f"predicate {name.text} is declared twice", name.pos)
            params = self._typed_list(item.items[1:], variables=True)
            for _var, types in params:
                for t in types:
                    self._check_type(t)
            self.predicates[name.text] = PredicateDef(name.text, len(params), name.pos)

    def _var_domain(self, types: list[Sym]) -> frozenset[str]:
        if not types:
            return frozenset(self.objects)
        out: set[str] = set()
        for t in types:
            name = self._check_type(t)
            out |= self._objects_of_type(name)
        return frozenset(out)

    def _objects_of_type(self, type_name: str) -> set[str]:
        if type_name == "object":
            return set(self.objects)
        return {o for o, tags in self.object_types.items()
                if any(type_name in ({t} | self._ancestors_strict(t)) for t in tags)}

    def _read_action(self, sx: SList) -> ActionDef:
        items = sx.items
        if len(items) < 2 or not isinstance(items[1], Sym):
            raise ParseError("expected (:action NAME :parameters (...) ...)", sx.pos)
        name = items[1].text
        params: list[tuple[str, frozenset[str]]] = []
        pre_sx: SExpr | None = None
        eff_sx: SExpr | None = None
        i = 2
        while i < len(items):
            key = items[i]
            if not isinstance(key, Sym) or not key.text.startswith(":"):
                raise ParseError("expected :parameters, :precondition or :effect", key.pos)
            if i + 1 >= len(items):
                raise ParseError(f"{key.text} needs a value", key.pos)
            value = items[i + 1]
            if key.text == ":parameters":
                if not isinstance(value, SList):
                    raise ParseError("expected a parameter list such as (?x ?y)", value.pos)
                seen: set[str] = set()
                for var, types in self._typed_list(value.items, variables=True):
                    if var.text in seen:
                        raise ParseError(f"parameter {var.text} is declared twice", var.pos)
                    seen.add(var.text)
                    params.append((var.text[1:], self._var_domain(types)))
            elif key.text == ":precondition":
                pre_sx = value
            elif key.text == ":effect":
                eff_sx = value
            else:
                raise ParseError(f"unknown action key {key.text}", key.pos)
            i += 2
        scope = {p: d for p, d in params}
        pre = TRUE if pre_sx is None else self._formula(pre_sx, scope, in_problem=False)
        effects = [] if eff_sx is None else self._effects(eff_sx, scope, (), TRUE)
        return ActionDef(name, tuple(params), pre, tuple(effects), sx.pos)

    def _term(self, sym: SExpr, scope: Mapping[str, frozenset[str]], in_problem: bool) -> Term:
        if not isinstance(sym, Sym):
            raise ParseError("expected a variable or an object name", sym.pos)
        if sym.text.startswith("?"):
            if sym.text[1:] not in scope:
                raise ParseError(f"variable {sym.text} is not a parameter or bound by a "
                                 "quantifier here", sym.pos)
            return ("?", sym.text[1:])
        if sym.text not in self.object_types or (not in_problem
                                                 and sym.text not in self.constants):
            where = "object or constant" if in_problem else "domain constant"
            raise ParseError(f"unknown {where} {sym.text}", sym.pos)
        return ("c", sym.text)

    def _atom(self, sx: SList, scope: Mapping[str, frozenset[str]], in_problem: bool
              ) -> FAtom | FEq:
        head = sx.head()
        if head is None:
            raise ParseError("expected a predicate name", sx.pos)
        args = tuple(self._term(a, scope, in_problem) for a in sx.items[1:])
        if head == "=":
            if len(args) != 2:
                raise ParseError("(= ...) takes two terms", sx.pos)
            return FEq(args[0], args[1])
        pred = self.predicates.get(head)
        if pred is None:
            raise ParseError(f"unknown predicate {head}", sx.items[0].pos)
        if pred.arity != len(args):
            raise ParseError(f"predicate {head} takes {pred.arity} argument"
                             f"{'' if pred.arity == 1 else 's'}, got {len(args)}", sx.pos)
        return FAtom(head, args)

    def _quant_vars(self, sx: SExpr, scope: Mapping[str, frozenset[str]]
                    ) -> tuple[tuple[str, frozenset[str]], ...]:
        if not isinstance(sx, SList):
            raise ParseError("expected a variable list such as (?x - block)", sx.pos)
        out = []
        for var, types in self._typed_list(sx.items, variables=True):
            out.append((var.text[1:], self._var_domain(types)))
        return tuple(out)

    def _formula(self, sx: SExpr, scope: Mapping[str, frozenset[str]], in_problem: bool
                 ) -> Formula:
        if not isinstance(sx, SList):
            raise ParseError("expected a formula in parentheses", sx.pos)
        if not sx.items:
            return TRUE
        head = sx.head()
        rest = sx.items[1:]
        if head == "and":
            return FAnd(tuple(self._formula(p, scope, in_problem) for p in rest))
        if head == "or":
            return FOr(tuple(self._formula(p, scope, in_problem) for p in rest))
        if head == "not":
            if len(rest) != 1:
                raise ParseError("(not ...) takes one formula", sx.pos)
            return FNot(self._formula(rest[0], scope, in_problem))
        if head == "imply":
            if len(rest) != 2:
                raise ParseError("(imply ...) takes two formulas", sx.pos)
            return FImply(self._formula(rest[0], scope, in_problem),
                          self._formula(rest[1], scope, in_problem))
        if head in ("exists", "forall"):
            if len(rest) != 2:
                raise ParseError(f"({head} (VARS) FORMULA) takes a variable list and a "
                                 "formula", sx.pos)
            qvars = self._quant_vars(rest[0], scope)
            inner = dict(scope)
            inner.update(qvars)
            return FQuant(head, qvars, self._formula(rest[1], inner, in_problem))
        if head in ("when",):
            raise ParseError("(when ...) is an effect, not a condition", sx.pos)
        return self._atom(sx, scope, in_problem)

    def _effects(self, sx: SExpr, scope: Mapping[str, frozenset[str]],
                 qvars: tuple[tuple[str, frozenset[str]], ...], cond: Formula
                 ) -> list[CondEffect]:
        if not isinstance(sx, SList):
            raise ParseError("expected an effect in parentheses", sx.pos)
        if not sx.items:
            return []
        head = sx.head()
        rest = sx.items[1:]
        if head == "and":
            out: list[CondEffect] = []
            for part in rest:
                out.extend(self._effects(part, scope, qvars, cond))
            return _merge_effects(out)
        if head == "forall":
            if len(rest) != 2:
                raise ParseError("(forall (VARS) EFFECT) takes a variable list and an effect",
                                 sx.pos)
            new = self._quant_vars(rest[0], scope)
            inner = dict(scope)
            inner.update(new)
            return self._effects(rest[1], inner, qvars + new, cond)
        if head == "when":
            if len(rest) != 2:
                raise ParseError("(when CONDITION EFFECT) takes a condition and an effect",
                                 sx.pos)
            condition = self._formula(rest[0], scope, in_problem=False)
            both = condition if isinstance(cond, FTrue) else FAnd((cond, condition))
            return self._effects(rest[1], scope, qvars, both)
        if head == "increase":  # (increase (total-cost) ...), allowed by check_requirements
            return []
        if head == "not":
            if len(rest) != 1 or not isinstance(rest[0], SList):
                raise ParseError("(not ...) in an effect takes one atom", sx.pos)
            atom = self._atom(rest[0], scope, in_problem=False)
            positive = False
        else:
            atom = self._atom(sx, scope, in_problem=False)
            positive = True
        if isinstance(atom, FEq):
            raise ParseError("an effect cannot assert an equality", sx.pos)
        return [CondEffect(qvars, cond, (Literal(positive, atom.pred, atom.args),))]

    def _read_init(self, section: SList) -> set[tuple[str, tuple[str, ...]]]:
        out: set[tuple[str, tuple[str, ...]]] = set()
        for element in section.items[1:]:
            if not isinstance(element, SList):
                raise ParseError("expected a ground atom such as (on a b)", element.pos)
            head = element.head()
            if head == "=":  # (= (total-cost) 0) or a cost: allowed by check_requirements
                continue
            if head == "not":  # closed world: negative initial literals say nothing new
                if len(element.items) != 2 or not isinstance(element.items[1], SList):
                    raise ParseError("(not ...) takes one atom", element.pos)
                self._atom(element.items[1], {}, in_problem=True)
                continue
            atom = self._atom(element, {}, in_problem=True)
            assert isinstance(atom, FAtom)
            out.add((atom.pred, tuple(a[1] for a in atom.args)))
        return out


def _merge_effects(effects: list[CondEffect]) -> list[CondEffect]:
    """Join effects with the same variables and condition (keeps first-seen order)."""
    out: list[CondEffect] = []
    index: dict[tuple[object, object], int] = {}
    for eff in effects:
        key = (eff.vars, eff.cond)
        if key in index:
            i = index[key]
            old = out[i]
            lits = old.literals + tuple(x for x in eff.literals if x not in old.literals)
            out[i] = CondEffect(old.vars, old.cond, lits)
        else:
            index[key] = len(out)
            out.append(eff)
    return out


def _is_number(text: str) -> bool:
    return re.fullmatch(r"-?[0-9]+(\.[0-9]+)?", text) is not None


# =========================================================================== analysis


def _variables(f: Formula) -> set[str]:
    """Free variables of a formula."""
    if isinstance(f, FAtom):
        return {a[1] for a in f.args if a[0] == "?"}
    if isinstance(f, FEq):
        return {a[1] for a in (f.left, f.right) if a[0] == "?"}
    if isinstance(f, FNot):
        return _variables(f.body)
    if isinstance(f, FAnd | FOr):
        out: set[str] = set()
        for p in f.parts:
            out |= _variables(p)
        return out
    if isinstance(f, FImply):
        return _variables(f.left) | _variables(f.right)
    if isinstance(f, FQuant):
        return _variables(f.body) - {v for v, _ in f.vars}
    return set()


def _conjuncts(f: Formula) -> list[Formula]:
    if isinstance(f, FAnd):
        out: list[Formula] = []
        for p in f.parts:
            out.extend(_conjuncts(p))
        return out
    if isinstance(f, FTrue):
        return []
    return [f]


def _mk_and(parts: Iterable[Formula]) -> Formula:
    flat: list[Formula] = []
    for p in parts:
        if isinstance(p, FFalse):
            return FALSE
        if isinstance(p, FTrue):
            continue
        for q in (p.parts if isinstance(p, FAnd) else (p,)):
            if q not in flat:
                flat.append(q)
    if not flat:
        return TRUE
    return flat[0] if len(flat) == 1 else FAnd(tuple(flat))


def _mk_or(parts: Iterable[Formula]) -> Formula:
    flat: list[Formula] = []
    for p in parts:
        if isinstance(p, FTrue):
            return TRUE
        if isinstance(p, FFalse):
            continue
        for q in (p.parts if isinstance(p, FOr) else (p,)):
            if q not in flat:
                flat.append(q)
    if not flat:
        return FALSE
    return flat[0] if len(flat) == 1 else FOr(tuple(flat))


def _mk_not(f: Formula) -> Formula:
    if isinstance(f, FTrue):
        return FALSE
    if isinstance(f, FFalse):
        return TRUE
    if isinstance(f, FNot):
        return f.body
    return FNot(f)


class _Simplifier:
    """Evaluates static atoms, narrows variable ranges by static guards, folds constants."""

    def __init__(self, static: Mapping[str, frozenset[tuple[str, ...]]], infer: bool) -> None:
        self.static = static
        self.infer = infer

    # a formula, with the ranges of the variables in scope
    def formula(self, f: Formula, env: Mapping[str, frozenset[str]]) -> Formula:
        if isinstance(f, FTrue | FFalse):
            return f
        if isinstance(f, FAtom):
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
        if isinstance(f, FEq):
            return self._equality(f, env)
        if isinstance(f, FNot):
            return _mk_not(self.formula(f.body, env))
        if isinstance(f, FAnd):
            return _mk_and(self.formula(p, env) for p in f.parts)
        if isinstance(f, FOr):
            return _mk_or(self.formula(p, env) for p in f.parts)
        if isinstance(f, FImply):
            left = self.formula(f.left, env)
            right = self.formula(f.right, env)
            if isinstance(left, FTrue):
                return right
            if isinstance(left, FFalse) or isinstance(right, FTrue):
                return TRUE
            if isinstance(right, FFalse):
                return _mk_not(left)
            return FImply(left, right)
        if isinstance(f, FQuant):
            return self._quant(f, env)
        raise AssertionError(f)

    def _equality(self, f: FEq, env: Mapping[str, frozenset[str]]) -> Formula:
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
        for c in _conjuncts(body):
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

    def _quant(self, f: FQuant, env: Mapping[str, frozenset[str]]) -> Formula:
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
        used = _variables(body)
        kept = tuple((v, inner[v]) for v in names if v in used)
        if isinstance(body, FTrue | FFalse) or not kept:
            return body
        return FQuant(f.kind, kept, body)


@dataclass
class _Action:
    """An action after simplification: ranges are object sets."""

    name: str
    params: list[tuple[str, frozenset[str]]]
    pre: Formula
    effects: list[CondEffect]


def _simplify_task(task: Task, infer: bool) -> tuple[list[_Action], Formula, set[str],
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
    actions: list[_Action] = []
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
        effects: list[CondEffect] = []
        for eff in action.effects:
            inner = dict(env)
            inner.update(eff.vars)
            names = [v for v, _ in eff.vars]
            simp.narrow(names, eff.cond, inner)
            if any(not inner[v] for v in names):
                continue
            cond = simp.formula(eff.cond, inner)
            if isinstance(cond, FFalse):
                continue
            used = {a[1] for lit in eff.literals for a in lit.args if a[0] == "?"}
            used |= _variables(cond)
            effects.append(CondEffect(tuple((v, inner[v]) for v in names if v in used), cond,
                                      eff.literals))
        actions.append(_Action(action.name, [(p, env[p]) for p, _ in action.params], pre,
                               _merge_effects(effects)))
    goal = simp.formula(task.goal, {})
    return actions, goal, static_names, notes


# =========================================================================== no-op instances
#
# An instance of an action whose every add effect is a precondition it requires and whose
# every delete effect it adds again (PDDL: delete before add) or requires false changes no
# state: a step with it can be left out, so no shortest plan has one. Logistics'
# `(drive-truck ?t ?l ?l ?c)` and gripper's `(move ?r ?r)` are such instances.

NOOP_CASE_LIMIT = 256  # combinations of matching atoms looked at, per action


def noop_cases(params: Sequence[tuple[str, frozenset[str]]], pre: Formula,
               effects: Sequence[CondEffect]) -> list[tuple[tuple[Term, Term], ...]]:
    """The equalities of parameters (with each other or with objects) under which the action
    is a no-op in every state where it is possible: each case a tuple of pairs whose terms
    must be equal, the list without cases that another one implies; an empty case means the
    action is always a no-op. Read from the precondition's top-level literals and
    unconditional effects only (an action with a conditional or quantified effect has no
    case), so it can miss a no-op but never names an instance that changes a state."""
    if any(eff.vars or not isinstance(eff.cond, FTrue) for eff in effects):
        return []
    lits = [lit for eff in effects for lit in eff.literals]
    adds = [(lit.pred, lit.args) for lit in lits if lit.positive]
    dels = [(lit.pred, lit.args) for lit in lits if not lit.positive]
    required: list[tuple[str, tuple[Term, ...]]] = []
    excluded: list[tuple[str, tuple[Term, ...]]] = []
    unequal: list[tuple[Term, Term]] = []  # a case that makes these equal is impossible
    for conj in _conjuncts(pre):
        if isinstance(conj, FAtom):
            required.append((conj.pred, conj.args))
        elif isinstance(conj, FNot) and isinstance(conj.body, FAtom):
            excluded.append((conj.body.pred, conj.body.args))
        elif isinstance(conj, FNot) and isinstance(conj.body, FEq):
            unequal.append((conj.body.left, conj.body.right))
    # each effect must meet an atom with the same predicate: an add a required one, a delete
    # an added or an excluded one
    options = [[m for m in required if m[0] == pred] for pred, _ in adds]
    options += [[m for m in adds + excluded if m[0] == pred] for pred, _ in dels]
    if any(not o for o in options) or math.prod(len(o) for o in options) > NOOP_CASE_LIMIT:
        return []
    ranges = dict(params)
    cases: list[dict[Term, Term]] = []
    for choice in itertools.product(*options):
        pairs = [(x, y) for (_, args), (_, other) in zip(adds + dels, choice, strict=True)
                 for x, y in zip(args, other, strict=True) if x != y]
        case = _equality_classes(pairs, ranges)
        if case is None or case in cases or any(case.get(x, x) == case.get(y, y)
                                                for x, y in unequal):
            continue
        cases.append(case)

    def implies(c: dict[Term, Term], d: dict[Term, Term]) -> bool:
        return all(c.get(x, x) == c.get(y, y) for x, y in d.items())

    minimal = [c for i, c in enumerate(cases)
               if not any(implies(c, d) and (not implies(d, c) or j < i)
                          for j, d in enumerate(cases) if j != i)]
    return [tuple(sorted((x, y) for x, y in c.items() if x != y)) for c in minimal]


def _equality_classes(pairs: Sequence[tuple[Term, Term]],
                      ranges: Mapping[str, frozenset[str]]) -> dict[Term, Term] | None:
    """Each term of `pairs` with the representative of its class when every pair is equal
    (an object if the class has one), or None when no binding of the parameters in their
    `ranges` makes them equal (two objects, or a parameter and an object outside its range,
    or parameters with disjoint ranges)."""
    parent: dict[Term, Term] = {}

    def find(t: Term) -> Term:
        while parent.get(t, t) != t:
            t = parent[t]
        return t

    def rank(t: Term) -> tuple[bool, Term]:  # an object is its class's representative
        return (t[0] != "c", t)

    for x, y in pairs:
        rx, ry = sorted((find(x), find(y)), key=rank)
        if rx != ry:
            parent[ry] = rx
    classes: dict[Term, set[Term]] = {}
    for t in set(parent) | set(parent.values()):
        classes.setdefault(find(t), set()).add(t)
    out: dict[Term, Term] = {}
    for root, members in classes.items():
        objects = {t[1] for t in members if t[0] == "c"}
        if len(objects) > 1:
            return None
        common = frozenset(objects) if objects else None
        for t in members:
            if t[0] == "?":
                common = ranges.get(t[1], frozenset()) if common is None \
                    else common & ranges.get(t[1], frozenset())
        if not common:
            return None
        out.update((t, root) for t in members)
    return out


# =========================================================================== state invariants
#
# "At most one atom of a group is true in every reachable state" (the mutex groups of Fast
# Downward's translator, Helmert 2009), found by generate-and-verify: lifted candidates
# (a predicate with one "counted" argument, extended by the predicates an unbalanced action
# deletes), each verified by induction over a relaxed-reachability grounding of the task.
# A verified invariant holds in every reachable state, so adding it as an `always` constraint
# changes no plan; it only lets the solver refute short horizons much faster.

GAtom = tuple[str, tuple[str, ...]]


@dataclass(frozen=True)
class _GroundEffect:
    """One effect of a relaxed-ground action: its certain condition, adds and deletes."""

    cond: frozenset[GAtom]  # fluent atoms certainly true when the effect fires
    adds: tuple[GAtom, ...]
    dels: tuple[GAtom, ...]
    conditional: bool


@dataclass(frozen=True)
class _GroundAction:
    """A relaxed-ground action: the atoms its precondition certainly needs, and its effects."""

    pre: frozenset[GAtom]  # fluent atoms the precondition certainly requires
    effects: tuple[_GroundEffect, ...]
    name: GAtom = ("", ())  # the PDDL action name and its arguments


@dataclass(frozen=True)
class _Part:
    """One predicate of an invariant group, with the argument positions of the group's
    parameters and the one it counts over."""

    pred: str
    params: tuple[int, ...]  # argument position of each invariant parameter
    counted: int | None  # the one argument position the group ranges over, if any


Invariant = tuple[_Part, ...]


class _TooBig(Exception):
    pass


def _term_value(term: Term, env: Mapping[str, str]) -> str:
    return env[term[1]] if term[0] == "?" else term[1]


def _static_truth(f: Formula, env: Mapping[str, str],
                  static: Mapping[str, frozenset[tuple[str, ...]]]) -> bool | None:
    """True/False when `f` is decided by static facts and equality alone, else None."""
    if isinstance(f, FTrue):
        return True
    if isinstance(f, FFalse):
        return False
    if isinstance(f, FAtom) and f.pred in static:
        return tuple(_term_value(a, env) for a in f.args) in static[f.pred]
    if isinstance(f, FEq):
        return _term_value(f.left, env) == _term_value(f.right, env)
    if isinstance(f, FNot):
        inner = _static_truth(f.body, env, static)
        return None if inner is None else not inner
    return None


def _required(f: Formula, env: Mapping[str, str],
              static: Mapping[str, frozenset[tuple[str, ...]]]
              ) -> tuple[bool, frozenset[GAtom]]:
    """(can be true, fluent atoms it certainly requires) of a ground formula. A universal
    quantifier in the top conjunction counts as the conjunction of its instances (up to
    `_FORALL_LIMIT` of them; a larger one requires nothing)."""
    atoms: set[GAtom] = set()
    for c in _conjuncts(f):
        if isinstance(c, FQuant) and c.kind == "forall":
            names = [v for v, _ in c.vars]
            domains = [sorted(d) for _, d in c.vars]
            if math.prod(len(d) for d in domains) > _FORALL_LIMIT:
                continue
            for values in itertools.product(*domains):
                inner = {**env, **dict(zip(names, values, strict=True))}
                possible, needed = _required(c.body, inner, static)
                if not possible:
                    return False, frozenset()
                atoms |= needed
            continue
        truth = _static_truth(c, env, static)
        if truth is False:
            return False, frozenset()
        if truth is None and isinstance(c, FAtom):
            atoms.add((c.pred, tuple(_term_value(a, env) for a in c.args)))
    return True, frozenset(atoms)


_FORALL_LIMIT = 10_000  # instances of a universal quantifier `_required` expands


def _ground_relaxed(actions: Sequence[_Action], static: Mapping[str, frozenset[tuple[str, ...]]],
                    init: Iterable[GAtom], limit: int = 20_000,
                    work: int = 1_000_000) -> list[_GroundAction]:
    """The ground actions relaxed reachability allows (positive fluent atoms of the
    precondition's top conjunction must be reachable; everything else is ignored, which
    over-approximates). Raises _TooBig past `limit` ground actions or `work` bindings
    enumerated (a count, not a time, so that the translation stays deterministic)."""
    budget = [work]
    reached: set[GAtom] = set(init)
    by_pred: dict[str, set[tuple[str, ...]]] = {}
    for pred, args in reached:
        by_pred.setdefault(pred, set()).add(args)
    done: dict[tuple[str, tuple[str, ...]], _GroundAction] = {}

    def bindings(action: _Action) -> Iterator[dict[str, str]]:
        domains = dict(action.params)
        atoms = [c for c in _conjuncts(action.pre) if isinstance(c, FAtom)]
        atoms.sort(key=lambda a: (a.pred not in static, -len(a.args)))

        def extend(i: int, env: dict[str, str]) -> Iterator[dict[str, str]]:
            if i == len(atoms):
                rest = [p for p, _ in action.params if p not in env]
                for values in itertools.product(*(sorted(domains[p]) for p in rest)):
                    yield {**env, **dict(zip(rest, values, strict=True))}
                return
            atom = atoms[i]
            pool = static[atom.pred] if atom.pred in static else by_pred.get(atom.pred, set())
            for fact in sorted(pool):
                new = dict(env)
                for (kind, name), value in zip(atom.args, fact, strict=True):
                    if kind == "c":
                        if name != value:
                            break
                    elif name in new:
                        if new[name] != value:
                            break
                    elif value in domains[name]:
                        new[name] = value
                    else:
                        break
                else:
                    yield from extend(i + 1, new)

        yield from extend(0, {})

    # semi-naive at the level of predicates: an action is enumerated again only when a
    # predicate it reads (in its precondition or an effect condition) got new atoms since
    version: dict[str, int] = {}
    reads = [sorted(_predicates_of(a.pre).union(*(_predicates_of(e.cond) for e in a.effects)))
             for a in actions]
    last: list[tuple[int, ...] | None] = [None] * len(actions)
    changed = True
    while changed:
        changed = False
        for number, action in enumerate(actions):
            now = tuple(version.get(pred, 0) for pred in reads[number])
            if now == last[number]:
                continue
            last[number] = now
            for env in bindings(action):
                budget[0] -= 1
                if budget[0] < 0:
                    raise _TooBig
                key = (action.name, tuple(env[p] for p, _ in action.params))
                ground = done.get(key)
                if ground is None:
                    possible, pre = _required(action.pre, env, static)
                    if not possible:
                        continue
                    effects = []
                    for eff in action.effects:
                        names = [v for v, _ in eff.vars]
                        for values in itertools.product(*(sorted(d) for _, d in eff.vars)):
                            inner = {**env, **dict(zip(names, values, strict=True))}
                            fires, cond = _required(eff.cond, inner, static)
                            if not fires:
                                continue
                            adds = tuple((x.pred, tuple(_term_value(a, inner) for a in x.args))
                                         for x in eff.literals if x.positive)
                            dels = tuple((x.pred, tuple(_term_value(a, inner) for a in x.args))
                                         for x in eff.literals if not x.positive)
                            conditional = bool(eff.vars) or not isinstance(eff.cond, FTrue)
                            effects.append(_GroundEffect(cond, adds, dels, conditional))
                    ground = _GroundAction(pre, tuple(effects), key)
                    done[key] = ground
                    if len(done) > limit:
                        raise _TooBig
                for eff in ground.effects:
                    if not eff.cond <= reached:
                        continue
                    for atom in eff.adds:
                        if atom not in reached:
                            reached.add(atom)
                            by_pred.setdefault(atom[0], set()).add(atom[1])
                            version[atom[0]] = version.get(atom[0], 0) + 1
                            changed = True
    return [done[key] for key in sorted(done)]


def _predicates_of(f: Formula) -> set[str]:
    """Every predicate an atom of `f` names, at any depth."""
    if isinstance(f, FAtom):
        return {f.pred}
    if isinstance(f, FNot | FQuant):
        return _predicates_of(f.body)
    if isinstance(f, FAnd | FOr):
        return set().union(*(_predicates_of(p) for p in f.parts))
    if isinstance(f, FImply):
        return _predicates_of(f.left) | _predicates_of(f.right)
    return set()


def _group_positions(inv: Invariant) -> dict[str, list[tuple[int, ...]]]:
    """The invariant's parameter positions in the atoms of each of its predicates (a part
    each, in the order of the parts)."""
    positions: dict[str, list[tuple[int, ...]]] = {}
    for part in inv:
        positions.setdefault(part.pred, []).append(part.params)
    return positions


def _group_keys(positions: Mapping[str, Sequence[tuple[int, ...]]], atom: GAtom
                ) -> list[tuple[str, ...]]:
    """The values `atom` gives the invariant's parameters, one per part it instantiates
    (`positions` from `_group_positions`)."""
    args = atom[1]
    return [tuple(args[i] for i in params) for params in positions.get(atom[0], ())]


def _check_invariant(inv: Invariant, ground: Sequence[_GroundAction], init: Iterable[GAtom],
                     adders: Mapping[str, Sequence[int]]
                     ) -> tuple[bool, list[tuple[_GroundAction, _GroundEffect, GAtom]]]:
    """(holds in init and is preserved by every action, the unbalanced adds). `adders`, the
    positions in `ground` of the actions that add an atom of each predicate, limits the
    check to the actions that can add an atom of the group (the others preserve it)."""
    positions = _group_positions(inv)

    def keys(atom: GAtom) -> list[tuple[str, ...]]:
        return _group_keys(positions, atom)

    count: dict[tuple[str, ...], int] = {}
    for atom in init:
        for key in keys(atom):
            count[key] = count.get(key, 0) + 1
            if count[key] > 1:
                return False, []
    unbalanced = []

    def heavy(atoms: Iterable[GAtom]) -> bool:
        # two atoms of one group required at once: by the induction hypothesis (at most one
        # is true) this never happens, so the action or effect never applies
        seen: set[tuple[str, ...]] = set()
        for atom in atoms:
            if atom[0] in positions:
                for key in keys(atom):
                    if key in seen:
                        return True
                    seen.add(key)
        return False

    actions = [ground[i] for i in sorted({i for p in positions for i in adders.get(p, ())})]
    for action in actions:
        if heavy(action.pre):
            continue
        effects = [e for e in action.effects if not heavy(action.pre | e.cond)]
        added: dict[tuple[str, ...], set[GAtom]] = {}
        for eff in effects:
            for atom in eff.adds:
                for key in keys(atom):
                    added.setdefault(key, set()).add(atom)
        if not added:
            continue
        all_adds = {a for eff in effects for a in eff.adds}
        certain_dels = {a for eff in effects if not eff.conditional for a in eff.dels}
        if any(len(atoms) > 1 for atoms in added.values()):
            return False, []
        for eff in effects:
            known = [r for r in action.pre | eff.cond if r[0] in positions]
            dels = certain_dels | set(eff.dels)
            for atom in eff.adds:
                if atom[0] not in positions:
                    continue
                for key in keys(atom):
                    if not any(key in keys(r) and (r == atom or (r in dels and r not in all_adds))
                               for r in known):
                        unbalanced.append((action, eff, atom))
    return not unbalanced, unbalanced


def _refinements(inv: Invariant, action: _GroundAction, eff: _GroundEffect, atom: GAtom,
                 fluents: Mapping[str, int]) -> list[Invariant]:
    """Candidates with one more part: a predicate the action requires and deletes, mapped so
    that it would balance the unbalanced add of `atom`."""
    key = _group_keys(_group_positions(inv), atom)[0]
    dels = {a for e in action.effects if not e.conditional for a in e.dels} | set(eff.dels)
    out = []
    have = {p.pred for p in inv}
    for r in sorted((action.pre | eff.cond) & dels):
        pred, args = r
        if pred in have or pred not in fluents:
            continue
        choices = [[j for j, a in enumerate(args) if a == value] for value in key]
        for params in itertools.product(*choices):
            if len(set(params)) != len(params):
                continue
            rest = [j for j in range(len(args)) if j not in params]
            if len(rest) > 1:
                continue
            part = _Part(pred, tuple(params), rest[0] if rest else None)
            out.append(tuple(sorted(inv + (part,), key=lambda p: (p.pred, p.params))))
    return out


def find_invariants(ground: Sequence[_GroundAction], init: Iterable[GAtom],
                    fluents: Mapping[str, int], max_candidates: int = 300,
                    work: int = 3_000_000) -> list[Invariant]:
    """Verified at-most-one invariants (each a tuple of parts), in a deterministic order, of
    the relaxed grounding `ground` (`_ground_relaxed`) from `init`. Candidates are checked
    while `work` (ground actions visited) lasts."""
    init = [a for a in init if a[0] in fluents]
    max_candidates = min(max_candidates, max(1, work // max(len(ground), 1)))
    queue: list[Invariant] = []
    for pred, arity in fluents.items():
        for counted in range(arity):
            params = tuple(j for j in range(arity) if j != counted)
            queue.append((_Part(pred, params, counted),))
    seen = set(queue)
    adders: dict[str, list[int]] = {}
    for i, action in enumerate(ground):
        for pred in sorted({atom[0] for eff in action.effects for atom in eff.adds}):
            adders.setdefault(pred, []).append(i)
    found: list[Invariant] = []
    explored = 0
    while queue and explored < max_candidates:
        inv = queue.pop(0)
        explored += 1
        ok, unbalanced = _check_invariant(inv, ground, init, adders)
        if ok:
            if not any(set(inv) <= set(other) for other in found):
                found = [f for f in found if not set(f) <= set(inv)]
                found.append(inv)
            continue
        if unbalanced and len(inv) < 4:
            # refine from the first few unbalanced adds (of different predicates or actions):
            # one of them may only be balanced by a part the others cannot give
            tried = 0
            for action, eff, atom in unbalanced:
                for new in _refinements(inv, action, eff, atom, fluents):
                    if new not in seen:
                        seen.add(new)
                        queue.append(new)
                tried += 1
                if tried >= 3:
                    break
    return found


# =========================================================================== lower bound


def _lmcut_cuts(init: frozenset[GAtom], goal: frozenset[GAtom],
                actions: Sequence[tuple[frozenset[GAtom], frozenset[GAtom]]],
                deadline: float | None = None, greatest: bool = True
                ) -> tuple[int | None, list[list[int]]]:
    """LM-cut (Helmert & Domshlak 2009) with unit costs for relaxed actions (pre, adds): its
    value (None when the goal is relaxed-unreachable) and its cuts: each cut is a list of
    indices into `actions`, and every
    plan applies at least one action of every cut (a disjunctive action landmark). With unit
    costs the cuts are pairwise disjoint, so their number is the value. Past `deadline` (a
    `time.perf_counter()` value) it stops with the cuts found so far: each is a landmark
    already, so their number is still an admissible bound. Of an action's preconditions of
    maximal h_max, the cut goes behind the greatest atom (`greatest`) or the least: either
    is LM-cut, and which gives the higher value depends on the task."""
    start: GAtom = ("@init", ())
    end: GAtom = ("@goal", ())
    index = [i for i, (_pre, adds) in enumerate(actions) if adds]
    acts = [(actions[i][0] | {start}, actions[i][1]) for i in index]
    acts.append((frozenset(goal) | {start}, frozenset({end})))
    # atoms as ints: an atom's number is its rank, ties between preconditions of equal h_max
    # going to the greatest (or least) atom
    pool: set[GAtom] = set(init) | {start}
    for pre_atoms, adds in acts:
        pool.update(pre_atoms)
        pool.update(adds)
    ids = {atom: r for r, atom in enumerate(sorted(pool, reverse=not greatest))}
    n = len(ids)
    pre = [[ids[a] for a in pre_atoms] for pre_atoms, _ in acts]
    add = [[ids[a] for a in adds] for _, adds in acts]
    by_pre: list[list[int]] = [[] for _ in range(n)]
    by_add: list[list[int]] = [[] for _ in range(n)]
    for i in range(len(acts)):
        for a in pre[i]:
            by_pre[a].append(i)
        for a in add[i]:
            by_add[a].append(i)
    sources = sorted({ids[start]} | {ids[a] for a in init})
    goal_id = ids[end]
    cost = [1] * (len(acts) - 1) + [0]
    unreached = 1 << 60
    cuts: list[list[int]] = []
    total = 0
    while True:
        if deadline is not None and total and time.perf_counter() > deadline:
            return total, cuts
        # h_max by a Dijkstra-like sweep: atoms leave the heap in order of their value, so
        # an action's h_max is the value of the last of its preconditions to leave it
        h = [unreached] * n
        for a in sources:
            h[a] = 0
        waiting = [len(p) for p in pre]
        heap = [(0, a) for a in sources]
        done = bytearray(n)
        while heap:
            value, atom = heapq.heappop(heap)
            if done[atom]:
                continue
            done[atom] = 1
            for i in by_pre[atom]:
                waiting[i] -= 1
                if waiting[i] == 0:
                    reach = value + cost[i]
                    for b in add[i]:
                        if reach < h[b]:
                            h[b] = reach
                            heapq.heappush(heap, (reach, b))
        if h[goal_id] == unreached:
            return (None if total == 0 else total), cuts
        if h[goal_id] == 0:
            return total, cuts
        # precondition choice: a precondition of maximal h_max (only applicable actions
        # have one that matters: the others are in no cut and move no atom into a zone; an
        # applicable action's preconditions all have a value); -1 for the others
        key = [(value << 30) + a for a, value in enumerate(h)]
        choice = [max(p, key=key.__getitem__) if w == 0 else -1
                  for p, w in zip(pre, waiting, strict=True)]
        # goal zone: atoms from which the goal is reached by zero-cost edges
        zone = bytearray(n)
        zone[goal_id] = 1
        todo = [goal_id]
        while todo:
            atom = todo.pop()
            for i in by_add[atom]:
                pick = choice[i]
                if pick >= 0 and cost[i] == 0 and not zone[pick]:
                    zone[pick] = 1
                    todo.append(pick)
        # atoms reachable from the start without entering the zone
        by_choice: list[list[int]] = [[] for _ in range(n)]
        for i, pick in enumerate(choice):
            if pick >= 0:
                by_choice[pick].append(i)
        before = bytearray(n)
        todo = [a for a in sources if not zone[a]]
        for a in todo:
            before[a] = 1
        while todo:
            atom = todo.pop()
            for i in by_choice[atom]:
                for b in add[i]:
                    if not zone[b] and not before[b]:
                        before[b] = 1
                        todo.append(b)
        cut = [i for i, pick in enumerate(choice)
               if pick >= 0 and before[pick] and any(zone[b] for b in add[i])]
        if not cut:
            return total, cuts
        m = min(cost[i] for i in cut)
        if m <= 0:
            return total, cuts
        total += m
        cuts.append([index[i] for i in cut if i < len(index)])
        for i in cut:
            cost[i] -= m


@dataclass(frozen=True)
class Landmarks:
    """LM-cut of the initial state: `value`, an admissible lower bound on every plan's
    length, and `cuts`, disjunctive action landmarks (every plan does at least one ground
    action of every cut), as PDDL (name, arguments) pairs. Empty when the task was too big to
    ground quickly."""

    value: int = 0
    cuts: tuple[tuple[GAtom, ...], ...] = ()


def landmarks(domain_path: str | Path, problem_path: str | Path, *,
              time_limit: float | None = None) -> Landmarks:
    """LM-cut on the delete relaxation of the task (see `Landmarks`). With `time_limit`
    (seconds), LM-cut stops after it with the cuts found so far (fewer, all valid)."""
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    prepared = _prepare(read_task(domain_path, problem_path), True)
    return _landmarks_of(prepared, deadline)


@dataclass
class _Prepared:
    """A task read and simplified, with its relaxed grounding (computed once): what the
    translation's invariants and LM-cut both start from."""

    task: Task
    actions: list[_Action]
    goal: Formula
    static_names: set[str]
    notes: list[str]
    static: dict[str, frozenset[tuple[str, ...]]]
    init: frozenset[GAtom]  # the atoms of the initial state that are not static

    @functools.cached_property
    def ground(self) -> list[_GroundAction] | None:
        """The relaxed grounding (`_ground_relaxed`), or None when it is too big."""
        try:
            return _ground_relaxed(self.actions, self.static, self.init)
        except _TooBig:
            return None


def _prepare(task: Task, infer_sorts: bool) -> _Prepared:
    actions, goal, static_names, notes = _simplify_task(task, infer_sorts)
    static = {p: frozenset(args for name, args in task.init if name == p) for p in static_names}
    init = frozenset(a for a in task.init if a[0] not in static)
    return _Prepared(task, actions, goal, static_names, notes, static, init)


def _landmarks_of(prepared: _Prepared, deadline: float | None) -> Landmarks:
    """`landmarks` of a prepared task (sort inference on: the actions `load_pddl` uses)."""
    goal, static, init = prepared.goal, prepared.static, prepared.init
    if isinstance(goal, FFalse):
        return Landmarks()
    ground = prepared.ground
    if ground is None:
        return Landmarks()
    relaxed: list[tuple[frozenset[GAtom], frozenset[GAtom]]] = []
    owner: list[GAtom] = []
    for g in ground:
        parts = [eff for eff in g.effects if eff.adds]
        if len(parts) == 1:
            relaxed.append((g.pre | parts[0].cond, frozenset(parts[0].adds)))
        elif parts:
            # one relaxed action for all effects, their conditions dropped: one application
            # pays for all of them (separate unit-cost parts would overcount, inadmissibly)
            relaxed.append((g.pre, frozenset(a for eff in parts for a in eff.adds)))
        else:
            continue
        owner.append(g.name)
    reachable, goal_atoms = _required(goal, {}, static)
    if not reachable:
        return Landmarks()
    # both tie-breakings, and the higher value: on the 128 tasks of the two benchmark
    # suites the least atom won on 25 and lost on 17 (visitall p04 15 against 6, logistics
    # 6-0 23 against 22; openstacks p04 7 against 11), at 2 ms a run on the IPC suite
    value, cuts = _lmcut_cuts(init, goal_atoms, relaxed, deadline)
    if value and (deadline is None or time.perf_counter() < deadline):
        other, other_cuts = _lmcut_cuts(init, goal_atoms, relaxed, deadline, greatest=False)
        if other is not None and other > value:
            value, cuts = other, other_cuts
    if not value:
        return Landmarks()
    # the counting constraint needs disjoint cuts; LM-cut's are (see `Landmarks`), and a
    # cut that shared an action with an earlier one would be left out rather than trusted
    kept: list[tuple[GAtom, ...]] = []
    seen: set[GAtom] = set()
    for cut in cuts:
        names = tuple(sorted({owner[i] for i in cut}))
        if not seen.intersection(names):
            kept.append(names)
            seen.update(names)
    return Landmarks(value, tuple(kept))


def lower_bound(domain_path: str | Path, problem_path: str | Path) -> int:
    """An admissible lower bound on the length of every plan (LM-cut of the initial state on
    the delete relaxation; 0 when the task is too large to ground quickly). Solving from
    `min_horizon=lower_bound(...)` skips horizons that cannot have a plan."""
    return landmarks(domain_path, problem_path).value


# =========================================================================== names


def _sc_name(name: str) -> str:
    text = name.lower().replace("-", "_")
    text = re.sub(r"[^a-z0-9_]", "_", text)
    return text


class _Names:
    """One namespace of `.sc` names: deterministic, collision-free, keyword-free."""

    def __init__(self) -> None:
        self.taken: set[str] = set(RESERVED)
        self.by_key: dict[tuple[str, str], str] = {}

    def get(self, category: str, pddl: str, prefix: str, suffix: str | None = None) -> str:
        """The name for PDDL name `pddl` of `category` (the same for the same pair)."""
        key = (category, pddl)
        if key in self.by_key:
            return self.by_key[key]
        base = _sc_name(pddl)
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


def _var_name(pddl: str, taken: set[str]) -> str:
    base = _sc_name(pddl)
    base = base[0].upper() + base[1:] if base and base[0].isalpha() else "V" + base
    candidate = base
    number = 2
    while candidate in taken:
        candidate = f"{base}{number}"
        number += 1
    taken.add(candidate)
    return candidate


@dataclass(frozen=True)
class NameMap:
    """How `.sc` names map back to PDDL names (for printing plans)."""

    actions: tuple[tuple[str, str], ...] = ()  # sc -> pddl
    objects: tuple[tuple[str, str], ...] = ()  # sc -> pddl

    def action(self, sc: str) -> str:
        return dict(self.actions).get(sc, sc)

    def obj(self, sc: str) -> str:
        return dict(self.objects).get(sc, sc)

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


# =========================================================================== writing .sc


@dataclass(frozen=True)
class Translation:
    """What `translate_full` returns: the `.sc` text, the name map back to PDDL, warnings,
    notes and the prepared task LM-cut reads."""

    text: str
    names: NameMap
    warnings: tuple[str, ...]
    static_predicates: tuple[str, ...]
    notes: tuple[str, ...]
    predicates: tuple[tuple[str, str], ...] = ()  # PDDL predicate -> its .sc fluent/rigid
    # the task read, simplified and relaxed-ground (with sort inference), for LM-cut
    prepared: _Prepared | None = field(default=None, repr=False, compare=False)


class _Writer:
    def __init__(self, prepared: _Prepared, domain_file: str, problem_file: str,
                 invariants: bool = True, symmetry: bool = False,
                 noops: bool = False) -> None:
        self.prepared = prepared  # its relaxed grounding is shared with LM-cut
        task, actions, goal = prepared.task, prepared.actions, prepared.goal
        static, notes = prepared.static_names, prepared.notes
        self.want_invariants = invariants
        self.want_symmetry = symmetry
        self.want_noops = noops  # leave out no-op instances (`noop_cases`)
        self.symmetry_clauses: dict[str, list[str]] = {}  # action -> poss conjuncts
        self.symmetric_pairs: list[tuple[str, str]] = []
        self.invariants: list[Invariant] = []
        self.task = task
        self.actions = actions
        self.goal = goal
        self.static = static
        self.notes = list(notes)
        self.domain_file = domain_file
        self.problem_file = problem_file
        self.names = _Names()
        # usage sets per predicate position
        self.usage: dict[str, list[list[frozenset[str]]]] = {}
        self.read: set[str] = set()
        self.set_names: dict[frozenset[str], str] = {}
        self.sort_decls: list[tuple[str, str]] = []  # (name, expression), in order
        self.declared_sorts: set[str] = set()
        self.type_sort: dict[str, str] = {}
        self.context = "goal"

    # ----------------------------------------------------------------- usages

    def _term_set(self, term: Term, env: Mapping[str, frozenset[str]]) -> frozenset[str]:
        return frozenset((term[1],)) if term[0] == "c" else env[term[1]]

    def _use_atom(self, pred: str, args: tuple[Term, ...], env: Mapping[str, frozenset[str]]
                  ) -> None:
        slots = self.usage.setdefault(pred, [[] for _ in args])
        for i, a in enumerate(args):
            s = self._term_set(a, env)
            if s not in slots[i]:
                slots[i].append(s)

    def _use_formula(self, f: Formula, env: Mapping[str, frozenset[str]]) -> None:
        if isinstance(f, FAtom):
            self.read.add(f.pred)
            self._use_atom(f.pred, f.args, env)
        elif isinstance(f, FNot):
            self._use_formula(f.body, env)
        elif isinstance(f, FAnd | FOr):
            for p in f.parts:
                self._use_formula(p, env)
        elif isinstance(f, FImply):
            self._use_formula(f.left, env)
            self._use_formula(f.right, env)
        elif isinstance(f, FQuant):
            inner = dict(env)
            inner.update(f.vars)
            self._use_formula(f.body, inner)

    def collect_usage(self) -> None:
        for a in self.actions:
            env = dict(a.params)
            self._use_formula(a.pre, env)
            for eff in a.effects:
                inner = dict(env)
                inner.update(eff.vars)
                self._use_formula(eff.cond, inner)
        self._use_formula(self.goal, {})
        # written predicates that something reads: their effect literals count too
        for a in self.actions:
            env = dict(a.params)
            for eff in a.effects:
                inner = dict(env)
                inner.update(eff.vars)
                for lit in eff.literals:
                    if lit.pred in self.read:
                        self._use_atom(lit.pred, lit.args, inner)
        for a in self.actions:
            kept = []
            for eff in a.effects:
                lits = tuple(x for x in eff.literals if x.pred in self.read)
                if lits:
                    kept.append(CondEffect(eff.vars, eff.cond, lits))
            a.effects = kept
        mentioned: set[str] = set()
        for action in self.task.actions:
            mentioned |= {pred for pred, _ in _atoms_of(action.pre)}
            for eff in action.effects:
                mentioned |= {pred for pred, _ in _atoms_of(eff.cond)}
        mentioned |= {pred for pred, _ in _atoms_of(self.task.goal)}
        for p in self.task.predicates:
            if p in self.read:
                continue
            if p in self.static and p in mentioned:
                self.notes.append(f"static predicate {p}: every use is decided by the "
                                  "parameter sorts or the initial state, so it is not declared")
            else:
                self.notes.append(f"predicate {p} is not declared: no precondition, effect "
                                  "condition or goal reads it")

    # ----------------------------------------------------------------- sorts

    def _assign_names(self) -> None:
        """Reserve names: predicates, actions, objects (in that order), and within each,
        first the PDDL names that are valid `.sc` names as they stand, so that a name that
        needs no change keeps it and a mapped name gives way on a clash."""
        entries = [("pred", p, "p_") for p in self.task.predicates if p in self.read]
        entries += [("act", a.name, "a_") for a in self.actions]
        entries += [("obj", o, "o_") for o in self.task.objects]
        for category, name, prefix in entries:
            if _sc_name(name) == name and name[0].isalpha() and name not in self.names.taken:
                self.names.get(category, name, prefix)
        for category, name, prefix in entries:
            self.names.get(category, name, prefix)

    def obj(self, o: str) -> str:
        return self.names.get("obj", o, "o_")

    def _declare(self, name: str, expr: str) -> str:
        if name not in self.declared_sorts:
            self.declared_sorts.add(name)
            self.sort_decls.append((name, expr))
        return name

    def _set_literal(self, objs: frozenset[str]) -> str:
        order = {o: i for i, o in enumerate(self.task.objects)}
        return "{" + ", ".join(self.obj(o) for o in sorted(objs, key=order.__getitem__)) + "}"

    def _type_name(self, t: str) -> str:
        """Declare the sort of PDDL type `t` (and the subtypes it is made of)."""
        if t in self.type_sort:
            return self.type_sort[t]
        name = self.names.get("sort", t, "t_")
        self.type_sort[t] = name
        if t == "object":
            parts_types = [u for u in self.task.types
                           if not (self.task.type_parents.get(u, set()) - {"object"})]
            direct = frozenset(o for o, tags in self.task.object_types.items()
                               if tags == {"object"})
        else:
            parts_types = [u for u in self.task.types if t in self.task.type_parents.get(u, ())]
            direct = frozenset(o for o, tags in self.task.object_types.items() if t in tags)
        parts: list[str] = []
        covered: set[str] = set()
        for u in parts_types:
            objs = self.task.type_objects(u)
            if objs and not objs <= covered:
                parts.append(self._type_name(u))
                covered |= objs
        rest = direct - covered
        if rest or not parts:
            parts.append(self._set_literal(rest))
        self._declare(name, " + ".join(parts))
        return name

    def sort_of(self, objs: frozenset[str], hint: str) -> str:
        """The name of a sort holding exactly `objs` (declaring it when needed)."""
        if objs in self.set_names:
            return self.set_names[objs]
        for t in self.task.types + ["object"]:
            if (t == "object" or t in self.task.type_parents) \
                    and self.task.type_objects(t) == objs:
                name = self._type_name(t)
                self.set_names[objs] = name
                return name
        for p in self.task.predicates:
            if p in self.static and self.task.predicates[p].arity == 1:
                facts = frozenset(args[0] for name, args in self.task.init if name == p)
                if facts == objs:
                    name = self.names.get("guard", p + "_objs" if p in self.read else p, "t_",
                                          "sort")
                    self.set_names[objs] = name
                    return self._declare(name, self._set_literal(objs))
        # a hint already names another set (two swappable parameters of one action, two
        # maximal usages of one predicate): number it, or both sets would get one name
        base, number = hint, 2
        while ("fresh", hint) in self.names.by_key:
            hint = f"{base}{number}"
            number += 1
        name = self.names.get("fresh", hint, "t_", "sort")
        self.set_names[objs] = name
        return self._declare(name, self._set_literal(objs))

    def position_sort(self, pred: str, index: int) -> str:
        usages = self.usage[pred][index]
        union = frozenset().union(*usages)
        if union in self.set_names:
            return self.set_names[union]
        for t in self.task.types + ["object"]:
            if self.task.type_objects(t) == union:
                return self.sort_of(union, pred)
        maximal = [s for s in usages if not any(s < other for other in usages)]
        maximal = list(dict.fromkeys(maximal))
        singletons = frozenset().union(*(s for s in maximal if len(s) == 1 and s not in
                                         self.set_names))
        named = [s for s in maximal if s in self.set_names or len(s) > 1]
        parts = [self.set_names[s] if s in self.set_names else self.sort_of(s, f"{pred}_set")
                 for s in named]
        rest = singletons - frozenset().union(*named) if named else singletons
        if rest:
            parts.append(self._set_literal(rest))
        if len(parts) == 1 and not rest:
            return parts[0]
        name = self.names.get("fresh", f"{pred}_arg{index + 1}", "t_", "sort")
        self.set_names[union] = name
        return self._declare(name, " + ".join(parts))

    # ----------------------------------------------------------------- formulas

    def term(self, t: Term, vmap: Mapping[str, str]) -> str:
        return vmap[t[1]] if t[0] == "?" else self.obj(t[1])

    def atom(self, pred: str, args: tuple[Term, ...], vmap: Mapping[str, str]) -> str:
        name = self.names.get("pred", pred, "p_")
        if not args:
            return name
        return f"{name}(" + ", ".join(self.term(a, vmap) for a in args) + ")"

    # precedence: 0 <->, 1 ->, 2 |, 3 &, 4 ~ and atoms
    def formula(self, f: Formula, vmap: dict[str, str], taken: set[str], ctx: int = 0) -> str:
        if isinstance(f, FTrue):
            return "true"
        if isinstance(f, FFalse):
            return "false"
        if isinstance(f, FAtom):
            return self.atom(f.pred, f.args, vmap)
        if isinstance(f, FEq):
            return f"{self.term(f.left, vmap)} = {self.term(f.right, vmap)}"
        if isinstance(f, FNot):
            if isinstance(f.body, FEq):
                return f"{self.term(f.body.left, vmap)} != {self.term(f.body.right, vmap)}"
            return "~" + self.formula(f.body, vmap, taken, 4)
        if isinstance(f, FAnd):
            text = " & ".join(self.formula(p, vmap, taken, 4) for p in f.parts)
            return f"({text})" if ctx > 3 else text
        if isinstance(f, FOr):
            text = " | ".join(self.formula(p, vmap, taken, 3) for p in f.parts)
            return f"({text})" if ctx > 2 else text
        if isinstance(f, FImply):
            text = (self.formula(f.left, vmap, taken, 2) + " -> "
                    + self.formula(f.right, vmap, taken, 2))
            return f"({text})" if ctx > 1 else text
        if isinstance(f, FQuant):
            inner = dict(vmap)
            decls = []
            for v, objs in f.vars:
                name = _var_name(v, taken)
                inner[v] = name
                decls.append(f"{name}: {self.sort_of(objs, f'{self.context}_{v}')}")
            text = f"{f.kind} {', '.join(decls)}. " + self.formula(f.body, inner, taken, 0)
            return f"({text})" if ctx > 0 else text
        raise AssertionError(f)

    # ----------------------------------------------------------------- the theory

    def write(self) -> tuple[str, NameMap]:
        self.collect_usage()
        self._assign_names()
        task = self.task
        # resolve every sort before writing anything (declarations come first in the text)
        action_sorts: dict[str, list[str]] = {}
        for a in self.actions:
            declared = []
            for p, objs in a.params:
                declared.append(self.sort_of(objs, f"{a.name}_{p}"))
            action_sorts[a.name] = declared
        read_preds = [p for p in task.predicates if p in self.read]
        pred_sorts: dict[str, list[str]] = {}
        for p in read_preds:
            pred_sorts[p] = [self.position_sort(p, i) for i in range(task.predicates[p].arity)]
        # quantifier and effect-variable sorts are declared while writing the axioms: write
        # them into a buffer first
        symmetry_decls = self._symmetry(pred_sorts) if self.want_symmetry else []
        body: list[str] = []
        for a in self.actions:
            body.extend(self._action_text(a, pred_sorts))
        self.context = "goal"
        goal_taken = {"S"}
        goal_lines = [f"goal {self.formula(c, {}, goal_taken)}."
                      for c in (_conjuncts(self.goal) or [TRUE])]

        out: list[str] = []
        out.append(f"% Translated by cpmp from {Path(self.domain_file).name} "
                   f"(domain {task.domain_name}) and {Path(self.problem_file).name} "
                   f"(problem {task.problem_name}).")
        out.append("% PDDL names of the actions and objects whose .sc name differs "
                   "(for IPC plans):")
        names = NameMap(
            tuple((self.names.get("act", a.name, "a_"), a.name) for a in self.actions),
            tuple((self.obj(o), o) for o in task.objects if self.obj(o) != o),
        )
        out.extend(names.header_lines())
        for note in self.notes:
            out.append(f"% {note}")
        out.append("")
        out.append("% ---- sorts (PDDL types, and the objects a parameter can take)")
        for name, expr in self.sort_decls:
            out.append(f"sort {name} = {expr}.")
        out.append("")
        static_read = [p for p in read_preds if p in self.static]
        if static_read:
            out.append("% ---- static predicates (no action changes them)")
            for p in static_read:
                out.append(self._decl("rigid", p, pred_sorts[p]))
                facts = self._facts(p, pred_sorts[p])
                for chunk in _chunks(facts, 6):
                    out.append("  ".join(f"{x}." for x in chunk))
            out.append("")
        if symmetry_decls:
            out.append("% ---- interchangeable objects (swapping two changes no static fact "
                       "and not the goal)")
            out.extend(symmetry_decls)
            out.append("")
        fluents = [p for p in read_preds if p not in self.static]
        if fluents:
            out.append("% ---- fluents")
            for p in fluents:
                out.append(self._decl("fluent", p, pred_sorts[p]))
            out.append("")
        out.append("% ---- actions")
        for a in self.actions:
            out.append(self._decl("action", a.name, action_sorts[a.name], "act"))
        out.append("")
        out.extend(body)
        out.append("% ---- initial situation (closed world: every other fluent is false)")
        for p in fluents:
            facts = self._facts(p, pred_sorts[p])
            if facts:
                out.append("initially " + " & ".join(facts) + ".")
        out.append("")
        inv_lines = self._invariant_lines()
        if inv_lines:
            out.append("% ---- state invariants: true in every reachable state (checked by "
                       "induction over the")
            out.append("% actions), so they change no plan; they let the solver refute short "
                       "horizons early")
            out.extend(inv_lines)
            out.append("")
        out.append("% ---- goal")
        out.extend(goal_lines)
        return "\n".join(out) + "\n", names

    # ----------------------------------------------------------------- symmetry

    def _swap_formula(self, f: Formula, a: str, b: str) -> Formula:
        def term(t: Term) -> Term:
            if t[0] == "c" and t[1] in (a, b):
                return ("c", b if t[1] == a else a)
            return t

        if isinstance(f, FAtom):
            return FAtom(f.pred, tuple(term(x) for x in f.args))
        if isinstance(f, FEq):
            return FEq(term(f.left), term(f.right))
        if isinstance(f, FNot):
            return FNot(self._swap_formula(f.body, a, b))
        if isinstance(f, FAnd):
            return FAnd(tuple(self._swap_formula(x, a, b) for x in f.parts))
        if isinstance(f, FOr):
            return FOr(tuple(self._swap_formula(x, a, b) for x in f.parts))
        if isinstance(f, FImply):
            return FImply(self._swap_formula(f.left, a, b), self._swap_formula(f.right, a, b))
        if isinstance(f, FQuant):
            return FQuant(f.kind, f.vars, self._swap_formula(f.body, a, b))
        return f

    def _symmetric_pairs(self, limit: int = 2000) -> list[tuple[str, str]]:
        """Pairs (o, o') of objects, o first in the problem's order, that the task cannot tell
        apart except by the initial state: same types, not domain constants, swapping them
        maps the static facts and the goal onto themselves."""
        task = self.task
        static_facts = {p: frozenset(args for name, args in task.init if name == p)
                        for p in self.static}
        mentions: dict[str, list[tuple[str, tuple[str, ...]]]] = {}
        for p, facts in static_facts.items():
            for args in facts:
                for o in set(args):
                    mentions.setdefault(o, []).append((p, args))
        goal_parts = frozenset(_conjuncts(self.goal))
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
                    if ok and frozenset(_conjuncts(self._swap_formula(self.goal, a, b))) \
                            != goal_parts:
                        ok = False
                    if ok:
                        pairs.append((a, b))
                        if len(pairs) > limit:
                            return []
        return pairs

    def _symmetry(self, pred_sorts: Mapping[str, list[str]]) -> list[str]:
        """Declarations for symmetry breaking; fills `symmetry_clauses` (poss conjuncts)."""
        pairs = self._symmetric_pairs()
        if not pairs:
            return []
        paired = {o for pair in pairs for o in pair}
        fluents = [p for p in self.task.predicates if p in self.read and p not in self.static]
        members = {p: [self._sort_members(s) for s in pred_sorts[p]] for p in fluents}
        plans: list[tuple[_Action, int, frozenset[str]]] = []
        for a in self.actions:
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
        self.symmetric_pairs = pairs
        sw_objs = frozenset().union(*(dom for _a, _i, dom in plans))
        sw_sort = self.sort_of(sw_objs, "swappable_objects")
        rigid = self.names.get("symmetry", "swappable", "p_", "pred")
        for a, i, dom in plans:
            self.symmetry_clauses.setdefault(a.name, []).append(
                self._symmetry_clause(a, i, dom, rigid, fluents, members, paired))
        facts = [f"{rigid}({self.obj(x)}, {self.obj(y)})." for x, y in pairs
                 if x in sw_objs and y in sw_objs]
        lines = [f"rigid {rigid}({sw_sort}, {sw_sort})."]
        lines += ["  ".join(chunk) for chunk in _chunks(facts, 6)]
        return lines

    def _symmetry_clause(self, a: _Action, index: int, dom: frozenset[str], rigid: str,
                         fluents: Sequence[str], members: Mapping[str, list[frozenset[str]]],
                         paired: frozenset[str] | set[str]) -> str:
        taken = {"S"}
        vmap = {p: _var_name(p, taken) for p, _ in a.params}
        x = vmap[a.params[index][0]]
        o = _var_name("o", taken)
        cls = dom & frozenset(paired)
        conds = [f"{rigid}({o}, {x})"]
        for j in range(index):
            if a.params[j][1] & cls:
                conds.append(f"{o} != {vmap[a.params[j][0]]}")
        for p in fluents:
            q = [k for k, m in enumerate(members[p]) if m & cls]
            if not q:
                continue
            patterns: list[tuple[str, ...]] = []
            for labels in itertools.product(("O", "X", "_"), repeat=len(q)):
                if "O" not in labels and "X" not in labels:
                    continue
                mirror = tuple({"O": "X", "X": "O"}.get(lab, lab) for lab in labels)
                if mirror in patterns or labels in patterns:
                    continue
                patterns.append(labels)
            for labels in patterns:
                names: list[str] = []
                decls: list[str] = []
                guards: list[str] = []
                left: list[str] = []
                right: list[str] = []
                for k in range(len(members[p])):
                    if k in q and labels[q.index(k)] != "_":
                        lab = labels[q.index(k)]
                        left.append(o if lab == "O" else x)
                        right.append(x if lab == "O" else o)
                        continue
                    v = _var_name("v", taken)
                    names.append(v)
                    decls.append(f"{v}: {self.sort_of(members[p][k], f'{p}_arg{k + 1}')}")
                    if k in q:
                        guards += [f"{v} != {o}", f"{v} != {x}"]
                    left.append(v)
                    right.append(v)
                pred = self.names.get("pred", p, "p_")
                body = f"({pred}({', '.join(left)}) <-> {pred}({', '.join(right)}))"
                if guards:
                    body = f"({' & '.join(guards)} -> {body})"
                if decls:
                    body = f"(forall {', '.join(decls)}. {body})"
                conds.append(body)
        return f"~(exists {o}: {self.sort_of(cls, f'{a.name}_swappable')}. {' & '.join(conds)})"

    def _invariant_lines(self) -> list[str]:
        if not self.want_invariants:
            return []
        fluents = {p: self.task.predicates[p].arity for p in self.task.predicates
                   if p in self.read and p not in self.static}
        ground = self.prepared.ground
        if ground is not None:  # None: too big to ground
            self.invariants = find_invariants(ground, self.task.init, fluents)
        lines: list[str] = []
        seen: set[str] = set()
        for inv in self.invariants:
            k = len(inv[0].params)
            params = ["X", "Y", "Z", "W"][:k] if k <= 4 else [f"X{i + 1}" for i in range(k)]

            def atom(part: _Part, counted: str, params: list[str] = params) -> str:
                args: list[Term] = [("?", "")] * self.task.predicates[part.pred].arity
                for value, position in zip(params, part.params, strict=True):
                    args[position] = ("?", value)
                if part.counted is not None:
                    args[part.counted] = ("?", counted)
                return self.atom(part.pred, tuple(args), {v: v for v in params + ["C", "D"]})

            for i, first in enumerate(inv):
                for second in inv[i:]:
                    if first is second:
                        if first.counted is None:
                            continue
                        text = f"always {atom(first, 'C')} & {atom(first, 'D')} -> C = D."
                    elif any(not self._position_objects(first.pred, a)
                             & self._position_objects(second.pred, b)
                             for a, b in zip(first.params, second.params, strict=True)):
                        # no object fills both positions (driverlog: driving(X, C) of a
                        # driver and in(X, D) of a package): the pair says nothing
                        continue
                    else:
                        text = f"always ~({atom(first, 'C')} & {atom(second, 'D')})."
                    if text not in seen:
                        seen.add(text)
                        lines.append(text)
        return lines

    def _position_objects(self, pred: str, index: int) -> frozenset[str]:
        """The objects argument `index` of fluent `pred` ranges over in the translation."""
        return self._sort_members(self.position_sort(pred, index))

    def _decl(self, keyword: str, pred: str, sorts: Sequence[str], category: str = "pred"
              ) -> str:
        name = self.names.get(category, pred, "p_" if category == "pred" else "a_")
        return f"{keyword} {name}({', '.join(sorts)})." if sorts else f"{keyword} {name}."

    def _facts(self, pred: str, sorts: Sequence[str]) -> list[str]:
        members = [self._sort_members(s) for s in sorts]
        order = {o: i for i, o in enumerate(self.task.objects)}
        rows = sorted((args for name, args in self.task.init if name == pred),
                      key=lambda args: [order[a] for a in args])
        out = []
        for args in rows:
            if all(a in m for a, m in zip(args, members, strict=True)):
                out.append(self.atom(pred, tuple(("c", a) for a in args), {}))
        return out

    def _sort_members(self, name: str) -> frozenset[str]:
        for objs, n in self.set_names.items():
            if n == name:
                return objs
        for t, n in self.type_sort.items():
            if n == name:
                return self.task.type_objects(t)
        raise AssertionError(name)

    def _action_text(self, a: _Action, pred_sorts: Mapping[str, list[str]]) -> list[str]:
        self.context = a.name
        out = [f"% {a.name}"]
        taken = {"S"}
        vmap = {p: _var_name(p, taken) for p, _ in a.params}
        name = self.names.get("act", a.name, "a_")
        head = f"{name}({', '.join(vmap[p] for p, _ in a.params)})" if a.params else name
        clauses = self.symmetry_clauses.get(a.name, [])
        cases = noop_cases(a.params, a.pre, a.effects) if self.want_noops else []
        noops = self._noop_guards(cases, vmap)
        if cases:
            where = " or ".join(" & ".join(f"{self.term(x, vmap)} = {self.term(y, vmap)}"
                                           for x, y in case) for case in cases)
            out.append(f"% no-op instances left out: {'always' if not where else 'with ' + where}"
                       " it changes nothing, and")
            out.append("% no shortest plan has a step that changes nothing")
        if clauses:
            out.append("% symmetry breaking: in a state that swapping two interchangeable "
                       "objects O < X leaves")
            out.append("% unchanged, only the action with O (not X) at the first place either "
                       "occurs is kept")
        if clauses or noops:
            parts = [] if isinstance(a.pre, FTrue) else [
                self.formula(a.pre, dict(vmap), set(taken), 3)]
            out.append(f"poss({head}, S) <-> {' & '.join(parts + noops + clauses)}.")
        elif not isinstance(a.pre, FTrue):
            out.append(f"poss({head}, S) <-> {self.formula(a.pre, dict(vmap), set(taken))}.")
        env = dict(a.params)
        for eff in a.effects:
            etaken = set(taken)
            emap = dict(vmap)
            inner = dict(env)
            inner.update(eff.vars)
            lit_vars = {x[1] for lit in eff.literals for x in lit.args if x[0] == "?"}
            free = [(v, objs) for v, objs in eff.vars if v in lit_vars]
            only_cond = tuple((v, objs) for v, objs in eff.vars if v not in lit_vars)
            cond = eff.cond
            if only_cond:
                cond = FQuant("exists", only_cond, cond)
            for v, _objs in free:
                emap[v] = _var_name(v, etaken)
            guards: list[str] = []
            for v, objs in free:
                implied = self._implied_range(v, eff, pred_sorts)
                if implied != objs:
                    guards.append(f"{emap[v]} in {self.sort_of(objs, f'{a.name}_{v}')}")
            lits = " & ".join(("" if lit.positive else "~") + self.atom(lit.pred, lit.args, emap)
                              for lit in eff.literals)
            cond_text = "" if isinstance(cond, FTrue) else self.formula(cond, emap, etaken, 4)
            conds = guards + ([cond_text] if cond_text else [])
            suffix = f" if {' & '.join(conds)}" if conds else ""
            out.append(f"{head} causes {lits}{suffix}.")
        out.append("")
        return out

    def _noop_guards(self, cases: Sequence[tuple[tuple[Term, Term], ...]],
                     vmap: Mapping[str, str]) -> list[str]:
        """Conjuncts of a precondition that leave out the no-op instances of `noop_cases`:
        `X != Y` for one equality, `~(X = Y & ...)` for more, `false` when every instance is
        a no-op."""
        guards: list[str] = []
        for case in cases:
            if not case:
                return ["false"]
            eqs = [FEq(x, y) for x, y in case]
            guard = FNot(eqs[0] if len(eqs) == 1 else FAnd(tuple(eqs)))
            guards.append(self.formula(guard, dict(vmap), set(), 4))
        return guards

    def _implied_range(self, var: str, eff: CondEffect, pred_sorts: Mapping[str, list[str]]
                       ) -> frozenset[str]:
        """What `.sc` lets a free effect variable range over: the intersection of the sorts
        of the argument positions it fills in the axiom."""
        result: frozenset[str] | None = None
        atoms: list[tuple[str, tuple[Term, ...]]] = [(x.pred, x.args) for x in eff.literals]
        atoms.extend(_atoms_of(eff.cond))
        for pred, args in atoms:
            for i, t in enumerate(args):
                if t == ("?", var):
                    objs = self._sort_members(pred_sorts[pred][i])
                    result = objs if result is None else result & objs
        return result if result is not None else frozenset(self.task.objects)


def _atoms_of(f: Formula) -> Iterator[tuple[str, tuple[Term, ...]]]:
    """Atoms in which the formula's free variables occur (not those under a quantifier that
    rebinds them; a conservative over-approximation is fine: it only adds `in` guards)."""
    if isinstance(f, FAtom):
        yield (f.pred, f.args)
    elif isinstance(f, FNot):
        yield from _atoms_of(f.body)
    elif isinstance(f, FAnd | FOr):
        for p in f.parts:
            yield from _atoms_of(p)
    elif isinstance(f, FImply):
        yield from _atoms_of(f.left)
        yield from _atoms_of(f.right)
    elif isinstance(f, FQuant):
        bound = {v for v, _ in f.vars}
        for pred, args in _atoms_of(f.body):
            yield (pred, tuple(("q", a[1]) if a[0] == "?" and a[1] in bound else a
                               for a in args))


def _chunks(items: Sequence[str], size: int) -> Iterator[Sequence[str]]:
    for i in range(0, len(items), size):
        yield items[i:i + size]


# =========================================================================== public API


def _read_text(path: str | Path) -> str:
    try:
        return Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError as error:
        raise CpmpError(f"{path}: {error.strerror or error}") from None


def read_task(domain_path: str | Path, problem_path: str | Path) -> Task:
    """Read and check a PDDL domain + problem (raises `ParseError` with positions)."""
    reader = _Reader(str(domain_path), _read_text(domain_path), str(problem_path),
                     _read_text(problem_path))
    return reader.read()


def translate_full(domain_path: str | Path, problem_path: str | Path, *,
                   infer_sorts: bool = True, invariants: bool = True, symmetry: bool = False,
                   noops: bool = False, warn: Callable[[str], None] | None = None
                   ) -> Translation:
    """Translate and return the text with its name map, warnings and notes.

    `infer_sorts=False` gives the literal translation (parameters range over their PDDL
    types; static guards stay in the preconditions). `noops=True` leaves out the instances
    of actions that change nothing (`noop_cases`), which no shortest plan takes. Warnings go
    to `warn` (default: stderr).
    """
    task = read_task(domain_path, problem_path)
    prepared = _prepare(task, infer_sorts)
    writer = _Writer(prepared, str(domain_path), str(problem_path), invariants, symmetry,
                     noops)
    text, names = writer.write()
    sink = warn if warn is not None else (lambda line: sys.stderr.write(line + "\n"))
    for line in task.warnings:
        sink(line)
    static_read = tuple(p for p in task.predicates
                        if p in prepared.static_names and p in writer.read)
    predicates = tuple((p, writer.names.get("pred", p, "p_")) for p in task.predicates
                       if p in writer.read)
    return Translation(text, names, tuple(task.warnings), static_read, tuple(writer.notes),
                       predicates, prepared if infer_sorts else None)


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


@dataclass(frozen=True)
class _Loaded:
    """What `load_pddl` keeps of a theory it made: its name map and the prepared task (for
    LM-cut, with the files it was read from)."""

    theory: object
    names: NameMap
    prepared: _Prepared | None = None
    files: tuple[str, str] = ("", "")


# load_pddl's theories by id (the entry holds the theory, so the id stays its own)
_LOADED: dict[int, _Loaded] = {}


def load_pddl(domain_path: str | Path, problem_path: str | Path, *,
              infer_sorts: bool = True, invariants: bool = True, symmetry: bool = True,
              noops: bool = True) -> Theory:
    """Translate, parse and check: the `Theory` of a PDDL domain + problem, for planning.

    Unlike `translate`, two reductions are on by default, and both keep every shortest plan
    length: symmetry breaking (of plans that differ only by swapping interchangeable objects,
    one is kept; `models=N` then counts plans up to such swaps), and leaving out the action
    instances that change nothing (`noops`; no shortest plan has such a step). A plan asked
    to be at least some length (`min_horizon`) may need a step that changes nothing: load
    its theory with `noops=False` (`solve_pddl` and `cpmp solve --min-horizon` do)."""
    from .check import check
    from .parse import parse_text

    translation = translate_full(domain_path, problem_path, infer_sorts=infer_sorts,
                                 invariants=invariants, symmetry=symmetry, noops=noops)
    try:
        theory = check(parse_text(translation.text, sc_file_name(problem_path)))
    except (SourceError, CheckErrors) as error:  # the translation's bug, not the user's
        raise TranslationError(str(domain_path), str(problem_path), error) from error
    _remember(_Loaded(theory, translation.names, translation.prepared,
                      _task_key(domain_path, problem_path)))
    return theory


def _task_key(domain_path: str | Path, problem_path: str | Path) -> tuple[str, str]:
    return (str(Path(domain_path).resolve()), str(Path(problem_path).resolve()))


def _loaded(theory: object) -> _Loaded | None:
    entry = _LOADED.get(id(theory))
    return entry if entry is not None and entry.theory is theory else None


def _prepared_for(theory: object, domain_path: str | Path, problem_path: str | Path
                  ) -> _Prepared | None:
    """The prepared task `load_pddl` made `theory` from, if it was these very files."""
    entry = _loaded(theory)
    if entry is None or entry.files != _task_key(domain_path, problem_path):
        return None
    return entry.prepared


# The landmark count is required at horizons with at most this many steps more than landmarks
# (encodings/landmarks.lp says why).
LANDMARK_SLACK = 4


def named_cuts(marks: Landmarks, names: NameMap | Theory | None) -> list[list[str]]:
    """The cuts of `marks` as ground `.sc` action terms, in the names of the translation
    (`names`: its name map, or the theory `load_pddl` made). A cut with an action the map
    cannot name is left out whole: fewer landmarks are still sound, a landmark missing one
    of its actions would not be."""
    mapping = name_map_of(names)
    action_of = {pddl_name: sc for sc, pddl_name in mapping.actions}
    object_of = {pddl_name: sc for sc, pddl_name in mapping.objects}
    cuts: list[list[str]] = []
    for cut in marks.cuts:
        terms = []
        for name, args in cut:
            sc = action_of.get(name)
            if sc is None:
                break
            objs = [object_of.get(a, a) for a in args]
            terms.append(f"{sc}({','.join(objs)})" if objs else sc)
        else:
            cuts.append(terms)
    return cuts


def landmark_facts(marks: Landmarks, names: NameMap | Theory | None) -> str:
    """The base facts of `encodings/landmarks.lp` for the `named_cuts` of `marks`."""
    return _facts_of_cuts(named_cuts(marks, names))


def _facts_of_cuts(cuts: Sequence[Sequence[str]]) -> str:
    lines = [f"lm({i}). " + " ".join(f"lm_act({i},{t})." for t in terms)
             for i, terms in enumerate(cuts)]
    if cuts:
        lines.append(f"lm_count({len(cuts)}). lm_max_slack({LANDMARK_SLACK}).")
    return "\n".join(lines)


def landmark_program(program: Program, marks: Landmarks,
                     names: NameMap | Theory | None) -> Program:
    """`program` with the landmark constraints of `encodings/landmarks.lp` for `marks`."""
    return _with_cuts(program, named_cuts(marks, names))


def _with_cuts(program: Program, cuts: Sequence[Sequence[str]]) -> Program:
    from .resources import encoding_parts

    facts = _facts_of_cuts(cuts)
    if not facts:
        return program
    parts = encoding_parts("landmarks.lp")
    program = program.add("base", parts["base"] + facts + "\n")
    return program.add("step", parts["step"]).add("check", parts["check"])


LANDMARK_SECONDS = 30.0
# The longest plan `solve_pddl` looks for by default with plans of at most t steps (the
# exact-horizon search keeps the solver's 50: it grounds the loop-freedom rules, which grow
# with the square of the horizon, at every step).
MAX_HORIZON = 200


def solve_pddl(domain_path: str | Path, problem_path: str | Path, *,
               theory: Theory | None = None, use_landmarks: bool = True,
               **options: Any) -> Result:
    """A shortest plan of a PDDL task, as `cpmp solve DOMAIN PROBLEM` finds it.

    The theory (`load_pddl`, or `theory` when already loaded) is compiled, and LM-cut of the
    initial state (`landmarks`) gives two things: the first horizon (`min_horizon`, unless
    given) and, with `use_landmarks`, the landmark constraints of `encodings/landmarks.lp`,
    which let clingo refute horizons shorter than the optimum by counting. Both hold for
    every plan, so the plan is as short as without them. The other options are those of
    `sitcalc.solve_program` (timeout counts from this call); `max_horizon` defaults to
    `MAX_HORIZON` (200) for the at-most-t search (no `min_horizon`, one model), else 50."""
    from .compile import compile_theory
    from .solver import goal_formula, solve_program

    started = options.pop("started", None) or time.perf_counter()
    if theory is None:
        theory = load_pddl(domain_path, problem_path, noops="min_horizon" not in options)
    timeout = options.get("timeout")
    # LM-cut gets a fifth of the time limit (at most LANDMARK_SECONDS): stopped early it
    # gives fewer landmarks and a lower bound that is still admissible
    budget = LANDMARK_SECONDS if timeout is None else min(LANDMARK_SECONDS, timeout / 5)
    prepared = _prepared_for(theory, domain_path, problem_path)
    if prepared is None:
        marks = landmarks(domain_path, problem_path, time_limit=budget)
    else:  # the task as the translation read and ground it (not read a second time)
        marks = _landmarks_of(prepared, time.perf_counter() + budget)
    if "min_horizon" not in options:
        # an idle step changes nothing in a translated task: plans may end before the
        # horizon and the search skips ahead (solver.IncrementalPlanner, idle_end); a given
        # min_horizon asks for plans at least that long, which only exact horizons can say
        options.setdefault("idle_end", options.get("models", 1) == 1)
        if options["idle_end"]:  # it grounds no loop-freedom rules unless it tests
            options.setdefault("max_horizon", MAX_HORIZON)
        options["min_horizon"] = min(marks.value, options.get("max_horizon", 50))
    program = compile_theory(theory)
    cuts = named_cuts(marks, theory) if use_landmarks else []
    program = _with_cuts(program, cuts)
    result = solve_program(program, theory, goal=goal_formula(theory), started=started,
                           **options)
    extra = result.stats.extra + (("lower_bound", marks.value), ("landmarks", len(cuts)))
    return dataclasses.replace(result, stats=dataclasses.replace(result.stats, extra=extra))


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


def is_pddl(path: str | Path) -> bool:
    """A `.pddl` file, or a file whose text starts with `(define` (after comments)."""
    p = Path(path)
    if p.suffix.lower() == ".pddl":
        return True
    try:
        with p.open(encoding="utf-8", errors="replace") as handle:
            head = handle.read(4096)
    except OSError:
        return False
    head = re.sub(r";[^\n]*", "", head)
    return re.match(r"\s*\(\s*define\b", head, re.I) is not None
