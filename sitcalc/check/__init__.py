"""The checker: a parsed `TheoryFile` in, a checked `Theory` out (or every error found).

Public API (others call exactly these):

* `check(tf) -> Theory`, raising `CheckErrors` with every `CheckError` found;
* `check_formula(theory, formula, where="goal") -> Formula`: a goal or query formula;
* `check_action(theory, term) -> App`: a ground action term (from a query);
* `extend(theory, statements) -> Theory`: recheck the theory with statements appended.

The checked AST (see `ast.py`) differs from the parser's in these ways:

* every `App` has its `kind`; the situation argument of a fluent is moved out of `args`. In
  a `Theory` `App.sit` is always `None`: in precondition and successor state axioms the
  situation is the axiom's `S` (written or suppressed, the same), elsewhere no situation
  may be written, and initial statements (`s0`) become `Theory.init_true`/`init_values`;
* every `Var` has `kind` (`"object"`, `"action"`, `"situation"`) and, for objects, `domain`:
  the sorted tuple (integers ascending, then constants) of the values it ranges over, the
  intersection of the sorts of every position it fills and of its written sort. Action
  variables (`domain=None`) occur only in successor state axioms; situation variables only
  as `PossAxiom.sit` and `SSAxiom.sit`;
* every `VarDecl` of a `Quant` has as `sort` a `SetLit` of its variable's domain, whatever
  was written (`None` for a quantified action variable), and every `Member` collection is a
  `SetLit` of sorted values (a sort name is expanded). Their items carry no position.

Decisions where the language contract is silent:

* Names: constants, fluents, rigids and actions share one namespace (a constant may not be
  named like a symbol); sort names are a namespace of their own. `s0`, `do`, `poss` are
  reserved. Every use must come after its declaration (after includes are spliced in).
* Sorts of variables come only from argument positions, functional fluent values (also
  `f(..) = Y` and `Y = f(..)`) and written sorts: `X = c`, `X = Y` and `X in {..}` do not
  sort a variable. A variable in arithmetic or in `< <= > >=` must have integer values only.
  A functional fluent may be compared, used in arithmetic or be an effect's value, but not
  be an argument of another symbol.
* Free variables (the contract: universally quantified over the statement): in effect
  axioms, `initially`, `always`, facts with `s0`, goals and query formulas they are read
  universally (a goal `on(X, table)` asks for every X). In a precondition or successor state
  axiom, a variable of the body that is not an argument of the head is read existentially,
  `poss(a(X), S) <-> p(X, Y)` as `poss(a(X), S) <-> exists Y. p(X, Y)`: that is the universal
  closure of the "if" half of the axiom, as in Prolog and Golog, and the only reading under
  which the "iff" makes sense. The checked axiom carries that `exists` explicitly. A name may
  not be both free and quantified in one statement, nor be quantified again inside its own
  scope.
* Axiom heads: `poss(a(X1, ..), S)` and `f(X1, .., do(A, S)) (= Y)` take distinct variables.
  Effects may cause shared fluents; rigids never change and cannot be effects.
* Initial situation: `initially` takes a conjunction (optionally under `forall`) of
  relational literals and `f(..) = v` with `v` a constant, integer, variable or integer
  arithmetic; a fact is a ground rigid atom or such a literal with explicit `s0`. Rigid facts
  are positive (closed world). A shared fluent must be relational and needs no value.
* Orders in `Theory`: sorts and symbols in declaration order, ground atoms and values sorted,
  axioms in statement order, so the same text always gives the same theory.

The package: `messages` (names, values, located errors), `tables` (sorts and symbols),
`statement` (one statement's terms and formulas), `checker` (the theory).
"""

from __future__ import annotations

from sitcalc.check.checker import Checker
from sitcalc.check.messages import EVERYTHING
from sitcalc.check.statement import Stmt, all_vars
from sitcalc.check.tables import Tables
from sitcalc.check.theory import Theory
from sitcalc.language.ast import App, Formula, Statement, Term, TheoryFile
from sitcalc.language.unparse import show_term as show

__all__ = ["check", "check_action", "check_formula", "extend"]


# --------------------------------------------------------------------------- public API


def check(tf: TheoryFile, *, constraints_in_s0: bool = True) -> Theory:
    """Check a parsed theory; the checked `Theory`, or `CheckErrors` with every error.

    `constraints_in_s0=False` leaves out evaluating the state constraints (`always`) in the
    initial situation, for a producer that has proved them there: the PDDL translation's
    invariants are proved by induction, whose base is the initial state."""
    return Checker(tf).run(constraints_in_s0=constraints_in_s0)


def extend(theory: Theory, statements: tuple[Statement, ...], *,
           sources: tuple[tuple[str, str], ...] = ()) -> Theory:
    """The theory rechecked with `statements` appended (for a REPL that adds statements).

    `sources` are `(file, text)` pairs of the new statements' text, for error lines.
    """
    src = theory.source
    return check(TheoryFile(src.path, src.statements + tuple(statements),
                            src.sources + tuple(sources)))


def check_formula(theory: Theory, formula: Formula, *, where: str = "goal",
                  text: str | None = None, free_vars: bool | None = None) -> Formula:
    """Check a goal or query formula against a checked theory.

    No situation terms are allowed (the situation is implicit). Free variables are
    universally quantified over their inferred sorts, as in a theory's statements; the
    checked formula binds them with an explicit `forall`. With `free_vars=False` a free
    variable is an error instead. `text`, when given, is the source the formula was read
    from (for the line shown under an error).
    """
    ck = Checker(theory.source, Tables.of_theory(theory), text)
    sc = Stmt(ck, EVERYTHING, where, free="error" if free_vars is False else "universal")
    checked = sc.formula(formula)
    sc.resolve()
    ck.errors.raise_if_any()
    finished = sc.finish(checked)
    ck.errors.raise_if_any()  # arithmetic beyond clingo's integers
    return sc.quantify_free(finished, "forall")  # type: ignore[arg-type]


def check_action(theory: Theory, term: Term, *, text: str | None = None) -> App:
    """Check a ground action term (`push(key1)`) against a checked theory."""
    ck = Checker(theory.source, Tables.of_theory(theory), text)
    sc = Stmt(ck, EVERYTHING, "an action of a query", free="error")
    if not isinstance(term, App):
        ck.errors.add(f"{show(term)} is not an action", getattr(term, "pos", None))
        ck.errors.raise_if_any()
    assert isinstance(term, App)
    for v in all_vars(term):
        ck.errors.add(f"an action in a query must be ground; {v.name} is a variable", v.pos)
    ck.errors.raise_if_any()
    checked = sc.action_term(term)
    sc.resolve()
    ck.errors.raise_if_any()
    return sc.finish(checked)  # type: ignore[return-value]
