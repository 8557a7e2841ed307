"""Reading PDDL: an s-expression reader with positions and a checker for the supported
fragment, which refuses every other requirement up front (`file:line:column` and its name).

The reader is small and our own; docs/pddl.md says why the `pddl` package is not used here
(no positions, case-sensitive keywords, no quantified goals). The benchmark validates plans
with the `pddl` package, an independent reading of the same files."""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from sitcalc.errors import CpmpError, ParseError
from sitcalc.frozen import frozen
from sitcalc.language.ast import Pos
from sitcalc.pddl.model import (
    TRUE,
    ActionDef,
    CondEffect,
    FAnd,
    FAtom,
    FEq,
    FImply,
    FNot,
    FOr,
    FQuant,
    FTrue,
    Literal,
    PredicateDef,
    Task,
    merge_effects,
)

if TYPE_CHECKING:
    from sitcalc.pddl.model import Formula, Term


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


@frozen
class Sym:
    """An atom of the s-expression: `text` lowercased (PDDL is case-insensitive)."""

    text: str
    pos: Pos


@frozen
class SList:
    """A parenthesised list of the PDDL text, with the position of its `(`."""

    items: tuple[SExpr, ...]
    pos: Pos

    def head(self) -> str | None:
        if self.items and isinstance(self.items[0], Sym):
            return self.items[0].text
        return None


SExpr = Sym | SList


# A `?` starts a variable wherever it stands, as in Fast Downward's reader: PDDL names have
# no `?`, and real files write `(aircraft?a)` (IPC 2002 zenotravel) for `(aircraft ?a)`.
_TOKEN = re.compile(r"\s+|;[^\n]*|\(|\)|\?[^\s();?]*|[^\s();?]+")
# Lists nested deeper than this are refused where the first too-deep `(` stands: every later
# stage (reader, simplifier, translation, checker) walks formulas recursively, and Python's
# recursion limit must leave room for them. IPC domains nest a few dozen levels at most.
MAX_NESTING = 100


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
            if len(stack) > MAX_NESTING:
                raise ParseError(f"lists nest deeper than {MAX_NESTING} levels here, more than "
                                 "any formula needs (and more than the translation can walk)",
                                 pos)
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
            if not isinstance(item, SList) or not (item.head() or "").startswith(":"):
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
        actions_sx = self._read_domain_sections()
        problem_domain, init_sx, goal_sx = self._read_problem_sections()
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

    def _read_domain_sections(self) -> list[SList]:
        """Read the domain's types, constants and predicates; its action sections."""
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
        return actions_sx

    def _read_problem_sections(self) -> tuple[Sym | None, SList | None, SList | None]:
        """Read the problem's objects; the domain name it gives, its init and goal sections."""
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
            elif head == ":length":  # PDDL 1.2: (:length (:serial N) (:parallel M)), a hint
                self._warn(section.pos, "the :length is ignored: plans are shortest by "
                           "number of steps, whatever length the problem suggests")
            else:
                raise ParseError(f"unknown problem section {head}", section.pos)
        return problem_domain, init_sx, goal_sx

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
            return merge_effects(out)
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


def _is_number(text: str) -> bool:
    return re.fullmatch(r"-?[0-9]+(\.[0-9]+)?", text) is not None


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
