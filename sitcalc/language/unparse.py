"""AST -> `.sc` text: terms, sorts, formulas and statements as a theory author writes them.

Used for messages (checker), for the comments above compiled rules (compiler) and for the
REPL's `:show`. The output parses back to the same AST (up to positions and parentheses).
"""

from __future__ import annotations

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
    Iff,
    Implies,
    Include,
    Initially,
    Int,
    Member,
    Not,
    Or,
    PossAxiom,
    Quant,
    RangeLit,
    RigidDecl,
    SetLit,
    SortDecl,
    SortName,
    SortRef,
    SSAxiom,
    Term,
    Value,
    Var,
)

__all__ = ["SortNames", "show_effect", "show_formula", "show_grouped", "show_sort",
           "show_statement", "show_term"]



def show_term(term: Term | None) -> str:
    if term is None:
        return "?"
    if isinstance(term, Var):
        return term.name
    if isinstance(term, Int):
        return str(term.value)
    if isinstance(term, App):
        args = [show_term(a) for a in term.args]
        if term.sit is not None:
            args.append(show_term(term.sit))
        return f"{term.name}({', '.join(args)})" if args else term.name
    if isinstance(term, Arith):
        return f"{show_term(term.left)} {term.op} {show_term(term.right)}"
    if isinstance(term, S0):
        return "s0"
    if isinstance(term, Do):
        if len(term.actions) == 1:
            return f"do({show_term(term.actions[0])}, {show_term(term.sit)})"
        return f"do([{', '.join(show_term(a) for a in term.actions)}], {show_term(term.sit)})"
    return str(term)


SortNames = dict[frozenset[Value], str]


def show_sort(ref: SortRef | None, sorts: SortNames | None = None, *,
              whole: bool = False) -> str:
    """A sort as written; a value set that is a declared sort (`sorts`) by its name. A set of
    more than 8 items is shortened (`{a, b, c, ..., y, z}`) unless `whole`."""
    if ref is None:
        return "?"
    if isinstance(ref, SortName):
        return ref.name
    if isinstance(ref, SetLit):
        values = [i.value if isinstance(i, Int) else i.name for i in ref.items
                  if isinstance(i, Int | App)]
        if sorts is not None and len(values) == len(ref.items):
            name = sorts.get(frozenset(values))
            if name is not None:
                return name
        items = [show_term(i) for i in ref.items]
        if len(items) > 8 and not whole:
            items = items[:3] + ["..."] + items[-2:]
        return "{" + ", ".join(items) + "}"
    if isinstance(ref, RangeLit):
        return f"{ref.lo}..{ref.hi}"
    return " + ".join(show_sort(p, whole=whole) for p in ref.parts)


_PREC = {Iff: 1, Implies: 2, Or: 3, And: 4, Not: 5}


def show_formula(phi: Formula, prec: int = 0, sorts: SortNames | None = None) -> str:
    if isinstance(phi, BoolConst):
        return "true" if phi.value else "false"
    if isinstance(phi, Atom):
        return show_term(phi.term)
    if isinstance(phi, Compare):
        return f"{show_term(phi.left)} {phi.op} {show_term(phi.right)}"
    if isinstance(phi, Member):
        coll = phi.collection
        text = coll.name if isinstance(coll, SortName) else show_sort(coll, sorts)
        return f"{show_term(phi.term)} in {text}"
    if isinstance(phi, Quant):
        decls = ", ".join(d.name + (f": {show_sort(d.sort, sorts)}" if d.sort else "")
                          for d in phi.vars)
        text = f"{phi.kind} {decls}. {show_formula(phi.body, 0, sorts)}"
        return f"({text})" if prec > 0 else text
    mine = _PREC[type(phi)]
    if isinstance(phi, Not):
        text = "~" + show_formula(phi.body, mine + 1, sorts)
    elif isinstance(phi, And | Or):
        sep = " & " if isinstance(phi, And) else " | "
        text = sep.join(show_formula(p, mine + 1, sorts) for p in phi.parts)
    else:
        assert isinstance(phi, Implies | Iff)
        sep = " -> " if isinstance(phi, Implies) else " <-> "
        text = (show_formula(phi.left, mine + 1, sorts) + sep
                + show_formula(phi.right, mine, sorts))
    return f"({text})" if mine < prec else text


def show_grouped(phi: Formula) -> str:
    """A quantifier-free formula with every conjunction, disjunction and negated formula in
    parentheses (`(a & ~(b) & (c | d = 2))`): the text of ground formulas in the factored
    planner's partition and messages, whose reader need not know the precedences."""
    if isinstance(phi, Not):
        return f"~({show_grouped(phi.body)})"
    if isinstance(phi, And | Or):
        sep = " & " if isinstance(phi, And) else " | "
        return "(" + sep.join(show_grouped(p) for p in phi.parts) + ")"
    if isinstance(phi, Implies | Iff):
        sep = " -> " if isinstance(phi, Implies) else " <-> "
        return f"({show_grouped(phi.left)}{sep}{show_grouped(phi.right)})"
    return show_formula(phi)


def show_effect(effect: Effect) -> str:
    text = show_term(effect.fluent)
    if effect.value is not None:
        return f"{text} = {show_term(effect.value)}"
    return text if effect.positive else "~" + text


def show_statement(stmt: object, sorts: SortNames | None = None) -> str:
    def show(phi: Formula) -> str:
        return show_formula(phi, 0, sorts)

    if isinstance(stmt, PossAxiom):
        return f"poss({show_term(stmt.action)}, {stmt.sit.name}) <-> {show(stmt.body)}"
    if isinstance(stmt, SSAxiom):
        args = [show_term(a) for a in stmt.fluent.args]
        args.append(f"do({stmt.action_var.name}, {stmt.sit.name})")
        head = f"{stmt.fluent.name}({', '.join(args)})"
        if stmt.value is not None:
            head += f" = {show_term(stmt.value)}"
        return f"{head} <-> {show(stmt.body)}"
    if isinstance(stmt, EffectAxiom):
        text = f"{show_term(stmt.action)} causes {' & '.join(map(show_effect, stmt.effects))}"
        if stmt.condition is not None:
            text += f" if {show(stmt.condition)}"
        return text
    if isinstance(stmt, Always):
        return f"always {show(stmt.formula)}"
    if isinstance(stmt, Goal):
        return f"goal {show(stmt.formula)}"
    return _show_declaration(stmt, sorts)


def _show_declaration(stmt: object, sorts: SortNames | None) -> str:
    """Declarations, facts, `initially` and `include`, as written (no period)."""

    def args(refs: tuple[SortRef, ...]) -> str:
        return "(" + ", ".join(show_sort(r) for r in refs) + ")" if refs else ""

    if isinstance(stmt, SortDecl):
        return f"sort {stmt.name} = {show_sort(stmt.expr)}"
    if isinstance(stmt, FluentDecl):
        word = "shared" if stmt.shared else "fluent"
        value = f" : {show_sort(stmt.value)}" if stmt.value is not None else ""
        return f"{word} {stmt.name}{args(stmt.args)}{value}"
    if isinstance(stmt, RigidDecl | ActionDecl):
        word = "rigid" if isinstance(stmt, RigidDecl) else "action"
        return f"{word} {stmt.name}{args(stmt.args)}"
    if isinstance(stmt, Fact):
        return show_formula(stmt.formula, 0, sorts)
    if isinstance(stmt, Initially):
        return f"initially {show_formula(stmt.formula, 0, sorts)}"
    if isinstance(stmt, Include):
        return f'include "{stmt.path}"'
    return type(stmt).__name__
