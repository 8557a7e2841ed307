"""The AST builder (`Builder`): called for each grammar rule as the parser reduces it, it
makes the frozen AST nodes of `ast.py`, each with the position of its first token, and
refuses what the grammar lets through but the language does not (an integer beyond
clingo's, a range too large to ground, a formula where a term must stand).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sitcalc.errors import ParseError, QueryError, SourceError
from sitcalc.frozen import frozen
from sitcalc.language.ast import (
    S0,
    ActionDecl,
    Always,
    And,
    App,
    Arith,
    Atom,
    BoolConst,
    Compare,
    Do,
    Effect,
    EffectAxiom,
    Fact,
    FluentDecl,
    Formula,
    Goal,
    HoldsQuery,
    Iff,
    Implies,
    Include,
    Initially,
    Int,
    LegalQuery,
    Member,
    Not,
    Or,
    PlanQuery,
    Pos,
    PossAxiom,
    Quant,
    Query,
    RangeLit,
    RigidDecl,
    SetLit,
    Sit,
    SortDecl,
    SortName,
    SortRef,
    SSAxiom,
    Statement,
    Term,
    UnionSort,
    Var,
    VarDecl,
)
from sitcalc.language.lalr import Token

if TYPE_CHECKING:
    pass


from sitcalc.language.lexer import KEYWORDS

# --------------------------------------------------------------------------- helpers

FORMULA_TYPES = (BoolConst, Atom, Compare, Member, Not, And, Or, Implies, Iff, Quant)
TERM_TYPES = (Var, Int, App, Arith, S0, Do)


@frozen
class _RawApp:
    """`name(args)` where some argument is a formula: valid only as `holds(PHI, SIT)` in a
    query. Anywhere else it is reported at the first formula argument."""

    name: str
    args: tuple[Any, ...]
    pos: Pos


def source_lines(text: str) -> list[str]:
    return [line.rstrip("\r") for line in text.split("\n")]


def _describe(node: Any) -> str:
    if isinstance(node, Var):
        return f"the variable '{node.name}'"
    if isinstance(node, Int):
        return f"the integer {node.value}"
    if isinstance(node, Arith):
        return f"an arithmetic term ('{node.op}')"
    if isinstance(node, S0):
        return "the situation 's0'"
    if isinstance(node, Do):
        return "a situation 'do(...)'"
    if isinstance(node, App | _RawApp):
        return f"'{node.name}(...)'" if node.args else f"'{node.name}'"
    if isinstance(node, Quant):
        return f"a formula ('{node.kind}')"
    if isinstance(node, Not):
        return "a formula ('~')"
    if isinstance(node, And | Or | Implies | Iff):
        op = {And: "&", Or: "|", Implies: "->", Iff: "<->"}[type(node)]
        return f"a formula ('{op}')"
    if isinstance(node, Compare | Member):
        return "a comparison"
    if isinstance(node, BoolConst):
        return f"'{'true' if node.value else 'false'}'"
    return "a formula"


@frozen
class _Paren:
    """A parenthesised expression: its node and the position of the '('."""

    node: Any
    pos: Pos


def _bare(node: Any) -> Any:
    while isinstance(node, _Paren):
        node = node.node
    return node


class Builder:
    """Builds AST nodes bottom-up, called by the LALR parser as it reduces (no parse tree).

    Formulas and terms share one expression grammar: a node is converted to what its parent
    needs by `formula()` / `term()`, which report a mismatch at the node's position. Each
    node's position is that of its first token: a kept token (keyword, '(', '~', ...) or
    the position of the first child node.
    """

    def __init__(self) -> None:
        self.file = "<none>"
        self.text = ""
        self._line_cache: list[str] | None = None

    def reset(self, file: str, text: str) -> None:
        self.file = file
        self.text = text
        self._line_cache = None

    # ------------------------------------------------------------------ errors, positions

    def line(self, number: int) -> str | None:
        if self._line_cache is None:
            self._line_cache = source_lines(self.text)
        if 1 <= number <= len(self._line_cache):
            return self._line_cache[number - 1].expandtabs(1)
        return None

    def error(self, message: str, pos: Pos, cls: type[SourceError] = ParseError) -> SourceError:
        return cls(message, pos, self.line(pos.line))

    def at(self, first: Any) -> Pos:
        """The position of a token or of the first token of a node."""
        if isinstance(first, str):  # a token (ours, or lark's)
            return Pos(self.file, first.line or 1, first.column or 1)  # type: ignore[attr-defined]
        return first.pos  # type: ignore[no-any-return]

    def name(self, token: Token) -> str:
        value = str(token)
        if value in KEYWORDS:
            raise self.error(
                f"'{value}' is reserved and cannot be used as a name", self.at(token)
            )
        return value

    # ------------------------------------------------------------------ conversions

    def formula(self, written: Any) -> Formula:
        node = _bare(written)
        if isinstance(node, FORMULA_TYPES):
            return node
        if isinstance(node, App):
            return Atom(node, node.pos)
        if isinstance(node, _RawApp):
            raise self._raw_error(node)
        raise self.error(f"expected a formula here, found {_describe(node)}", written.pos)

    def term(self, written: Any) -> Term:
        node = _bare(written)
        if isinstance(node, TERM_TYPES):
            return node
        if isinstance(node, _RawApp):
            raise self._raw_error(node)
        raise self.error(f"expected a term here, found {_describe(node)}", written.pos)

    def _raw_error(self, node: _RawApp) -> SourceError:
        bad = next(arg for arg in node.args if not isinstance(arg, TERM_TYPES))
        if isinstance(bad, _RawApp):
            return self._raw_error(bad)
        return self.error(
            f"an argument of '{node.name}' must be a term, found {_describe(bad)}", bad.pos
        )

    # ------------------------------------------------------------------ entry points

    def start(self, children: list[Any]) -> tuple[Statement, ...]:
        return tuple(children)

    def formula_text(self, children: list[Any]) -> Formula:
        return self.formula(children[0])

    def term_text(self, children: list[Any]) -> Term:
        return self.term(children[0])

    def query_text(self, children: list[Any]) -> Query:
        prefix, raw = children
        node = _bare(raw)
        pos = self.at(prefix if prefix is not None else raw)
        if isinstance(node, App | _RawApp):
            if node.name == "holds" and len(node.args) == 2:
                sit = node.args[1]
                if isinstance(sit, S0 | Do | Var):
                    return HoldsQuery(self.formula(node.args[0]), self._query_actions(sit), pos)
            if node.name == "legal" and len(node.args) == 1:
                sit = node.args[0]
                if isinstance(sit, S0 | Do | Var):
                    return LegalQuery(self._query_actions(sit), pos)
        return PlanQuery(self.formula(node), pos)

    def _query_actions(self, sit: Sit) -> tuple[App, ...]:
        # iteratively: do(a1, do(a2, ...)) may nest as deeply as the action sequence is long
        layers: list[Do] = []
        while isinstance(sit, Do):
            layers.append(sit)
            sit = sit.sit
        if isinstance(sit, Var):
            raise self.error(
                f"the situation of a query must be s0 or do([...], s0), not the variable "
                f"'{sit.name}'",
                sit.pos,
                QueryError,
            )
        actions: list[App] = []
        for layer in reversed(layers):  # the innermost do(...) holds the first actions
            for action in layer.actions:
                if not isinstance(action, App):
                    raise self.error(
                        f"expected a ground action term such as push(key1), found "
                        f"{_describe(action)}",
                        action.pos,
                        QueryError,
                    )
                actions.append(action)
        return tuple(actions)

    # ------------------------------------------------------------------ sorts

    def sort_name(self, children: list[Token]) -> SortName:
        return SortName(self.name(children[0]), self.at(children[0]))

    def setlit(self, children: list[Any]) -> SetLit:
        brace, *items = children
        return SetLit(tuple(item for item in items if item is not None), self.at(brace))

    def const(self, children: list[Token]) -> App:
        return App(self.name(children[0]), (), self.at(children[0]))

    def integer(self, token: Token) -> int:
        """The value of an integer literal, refused (at the literal) outside clingo's
        integers, which are 32-bit: clingo would silently wrap it (2147483650 reads as
        -2147483646). Checked on the digits, so a literal of thousands of digits never
        reaches Python's int-string limit."""
        text = str(token)
        digits = text.lstrip("-").lstrip("0")
        if len(digits) <= len(str(INT_MAX)):
            value = int(text)
            if INT_MIN <= value <= INT_MAX:
                return value
        shown = text if len(text) <= 24 else f"{text[:12]}...{text[-6:]} ({len(digits)} digits)"
        raise self.error(f"the integer {shown} is outside the integers the solver (clingo) "
                         f"represents: {INT_MIN}..{INT_MAX}", self.at(token))

    def int(self, children: list[Token]) -> Int:
        return Int(self.integer(children[0]), self.at(children[0]))

    def range(self, children: list[Token]) -> RangeLit:
        return RangeLit(self.integer(children[0]), self.integer(children[1]),
                        self.at(children[0]))

    def union_sort(self, children: list[Any]) -> UnionSort:
        parts: list[SortRef] = []
        for child in children:
            if isinstance(child, str):  # the '+' token
                continue
            parts.extend(child.parts if isinstance(child, UnionSort) else (child,))
        return UnionSort(tuple(parts), self.at(children[0]))

    def sortargs(self, children: list[Any]) -> tuple[SortRef, ...]:
        return tuple(children[1:])

    # ------------------------------------------------------------------ declarations

    def sort_decl(self, children: list[Any]) -> SortDecl:
        keyword, name, _eq, expr = children
        return SortDecl(self.name(name), expr, self.at(keyword))

    def fluent_decl(self, children: list[Any]) -> FluentDecl:
        keyword, name, args, value = children
        return FluentDecl(
            self.name(name),
            args or (),
            value,
            shared=keyword.type == "SHARED",
            pos=self.at(keyword),
        )

    def rigid_decl(self, children: list[Any]) -> RigidDecl:
        keyword, name, args = children
        return RigidDecl(self.name(name), args or (), self.at(keyword))

    def action_decl(self, children: list[Any]) -> ActionDecl:
        keyword, name, args = children
        return ActionDecl(self.name(name), args or (), self.at(keyword))

    def include(self, children: list[Token]) -> Include:
        keyword, string = children
        path = str(string)[1:-1]
        if not path:
            raise self.error("the included file name is empty", self.at(string))
        if "\0" in path:
            raise self.error("the included file name holds a NUL byte, which no file name "
                             "can hold", self.at(string))
        return Include(path, self.at(keyword))

    # ------------------------------------------------------------------ axioms

    def initially(self, children: list[Any]) -> Initially:
        return Initially(self.formula(children[1]), self.at(children[0]))

    def always(self, children: list[Any]) -> Always:
        return Always(self.formula(children[1]), self.at(children[0]))

    def goal(self, children: list[Any]) -> Goal:
        return Goal(self.formula(children[1]), self.at(children[0]))

    def poss_axiom(self, children: list[Any]) -> PossAxiom:
        keyword, _lpar, action, sit, body = children
        action = self.term(action)
        if not isinstance(action, App):
            raise self.error(
                f"a precondition axiom is written poss(a(X), S) with an action term a(X), "
                f"found {_describe(action)}",
                action.pos,
            )
        sit = self.term(sit)
        if not isinstance(sit, Var):
            raise self.error(
                f"the situation of a precondition axiom must be a variable (poss(a, S)), "
                f"found {_describe(sit)}",
                sit.pos,
            )
        return PossAxiom(action, sit, self.formula(body), self.at(keyword))

    def effect_axiom(self, children: list[Any]) -> EffectAxiom:
        action, effects, condition = children
        pos = self.at(action)
        action = self.term(action)
        if not isinstance(action, App):
            raise self.error(
                f"expected an action term before 'causes', found {_describe(action)}",
                action.pos,
            )
        return EffectAxiom(
            action,
            self._effects(effects),
            None if condition is None else self.formula(condition),
            pos,
        )

    def _effects(self, node: Any) -> tuple[Effect, ...]:
        formula = self.formula(node)
        parts = formula.parts if isinstance(formula, And) else (formula,)
        effects = []
        for part in parts:
            if isinstance(part, Atom):
                effects.append(Effect(part.term, True, None, part.pos))
            elif isinstance(part, Not) and isinstance(part.body, Atom):
                effects.append(Effect(part.body.term, False, None, part.pos))
            elif isinstance(part, Compare) and part.op == "=" and isinstance(part.left, App):
                effects.append(Effect(part.left, True, part.right, part.pos))
            else:
                raise self.error(
                    "an effect must be a fluent literal f(X) or ~f(X), or an assignment "
                    f"f(X) = value (effects are joined by '&'), found {_describe(part)}",
                    part.pos,
                )
        return tuple(effects)

    def bare(self, children: list[Any]) -> Statement:
        pos = self.at(children[0])
        node = _bare(children[0])
        if isinstance(node, Iff):
            ssa = self._ssa(node, pos)
            if ssa is not None:
                return ssa
            raise self.error(
                "a statement 'F <-> G' must be a successor state axiom such as "
                "f(X, do(A, S)) <-> ... or f(do(A, S)) = Y <-> ...; precondition axioms "
                "are written poss(a(X), S) <-> ...",
                pos,
            )
        if isinstance(node, App | _RawApp):
            return Fact(self.formula(node), pos)
        if isinstance(node, Not) and isinstance(node.body, Atom):
            return Fact(node, pos)
        if isinstance(node, Compare) and node.op == "=" and isinstance(node.left, App):
            return Fact(node, pos)
        raise self.error(
            f"a statement without a keyword must be a fact such as adjacent(r1, r2). or "
            f"~locked(s0). or floor(s0) = 2., found {_describe(node)}; put 'initially', "
            f"'always' or 'goal' before a formula",
            pos,
        )

    def _ssa(self, node: Iff, pos: Pos) -> SSAxiom | None:
        head = node.left
        value: Term | None = None
        if isinstance(head, Atom):
            app = head.term
        elif isinstance(head, Compare) and head.op == "=" and isinstance(head.left, App):
            app, value = head.left, head.right
        else:
            return None
        if not app.args or not isinstance(app.args[-1], Do):
            return None
        do = app.args[-1]
        if (
            len(do.actions) != 1
            or not isinstance(do.actions[0], Var)
            or not isinstance(do.sit, Var)
        ):
            raise self.error(
                "the situation in the head of a successor state axiom must be do(A, S) with "
                "variables A and S",
                do.pos,
            )
        fluent = App(app.name, app.args[:-1], app.pos)
        return SSAxiom(fluent, do.actions[0], do.sit, value, node.right, pos)

    # ------------------------------------------------------------------ formulas

    def paren(self, children: list[Any]) -> _Paren:
        lpar, node = children
        return _Paren(node, self.at(lpar))

    def iff(self, children: list[Any]) -> Iff:
        left, right = children
        return Iff(self.formula(left), self.formula(right), self.at(left))

    def implies(self, children: list[Any]) -> Implies:
        left, right = children
        return Implies(self.formula(left), self.formula(right), self.at(left))

    def or_(self, children: list[Any]) -> Or:
        parts: list[Formula] = []
        for child in children:
            formula = self.formula(child)
            parts.extend(formula.parts if isinstance(formula, Or) else (formula,))
        return Or(tuple(parts), self.at(children[0]))

    def and_(self, children: list[Any]) -> And:
        parts: list[Formula] = []
        for child in children:
            formula = self.formula(child)
            parts.extend(formula.parts if isinstance(formula, And) else (formula,))
        return And(tuple(parts), self.at(children[0]))

    def not_(self, children: list[Any]) -> Not:
        tilde, body = children
        return Not(self.formula(body), self.at(tilde))

    def quant(self, children: list[Any]) -> Quant:
        keyword, *decls, body = children
        written: list[VarDecl] = decls
        sorted_decls: list[VarDecl] = []
        pending: SortRef | None = None
        for decl in reversed(written):
            if decl.sort is not None:
                pending = decl.sort
                sorted_decls.append(decl)
            else:
                sorted_decls.append(VarDecl(decl.name, pending, decl.pos))
        sorted_decls.reverse()
        return Quant(str(keyword), tuple(sorted_decls), self.formula(body), self.at(keyword))

    def vardecl(self, children: list[Any]) -> VarDecl:
        var, sort = children
        return VarDecl(str(var), sort, self.at(var))

    def compare(self, children: list[Any]) -> Compare:
        left, op, right = children
        return Compare(str(op), self.term(left), self.term(right), self.at(left))

    def member(self, children: list[Any]) -> Member:
        term, collection = children
        if isinstance(collection, RangeLit):
            check_range_size(collection)
            collection = SetLit(
                tuple(
                    Int(value, collection.pos)
                    for value in range(collection.lo, collection.hi + 1)
                ),
                collection.pos,
            )
        return Member(self.term(term), collection, self.at(term))

    def true(self, children: list[Token]) -> BoolConst:
        return BoolConst(True, self.at(children[0]))

    def false(self, children: list[Token]) -> BoolConst:
        return BoolConst(False, self.at(children[0]))

    # ------------------------------------------------------------------ terms

    def var(self, children: list[Token]) -> Var:
        return Var(str(children[0]), self.at(children[0]))

    def s0(self, children: list[Token]) -> S0:
        return S0(self.at(children[0]))

    def arith(self, children: list[Any]) -> Arith:
        left, op, right = children
        return Arith(str(op), self.term(left), self.term(right), self.at(left))

    def do_one(self, children: list[Any]) -> Do:
        keyword, _lpar, action, sit = children
        return Do((self.term(action),), self._sit(sit), self.at(keyword))

    def do_list(self, children: list[Any]) -> Sit:
        keyword, _lpar, *actions, sit = children
        terms = tuple(self.term(action) for action in actions if action is not None)
        situation = self._sit(sit)
        if not terms:
            return situation
        return Do(terms, situation, self.at(keyword))

    def _sit(self, node: Any) -> Sit:
        term = self.term(node)
        if not isinstance(term, S0 | Do | Var):
            raise self.error(
                f"expected a situation (s0, do(A, S) or a variable), found {_describe(term)}",
                term.pos,
            )
        return term

    def app(self, children: list[Any]) -> App | _RawApp:
        name_token = children[0]
        args = [_bare(arg) for arg in children[2:]]
        pos = self.at(name_token)
        name = self.name(name_token)
        if all(isinstance(arg, TERM_TYPES) for arg in args):
            return App(name, tuple(args), pos)
        return _RawApp(name, tuple(args), pos)


# around other connectives do.
MAX_RANGE = 1_000_000  # values in one integer range: every value is a ground constant
# clingo's integers are 32-bit: every integer of a theory, written or computed, lies here
INT_MIN, INT_MAX = -(2**31), 2**31 - 1


def check_range_size(rng: RangeLit) -> None:
    """Refuse an integer range too large to ground (it would exhaust memory silently)."""
    size = rng.hi - rng.lo + 1
    if size > MAX_RANGE:
        raise ParseError(f"the range {rng.lo}..{rng.hi} has {size:,} values; at most "
                         f"{MAX_RANGE:,} are supported (every value is grounded)", rng.pos)
