"""The REPL's texts: where typed input ends (comments, strings, the final period), statements,
signatures, query answers and results as the session prints them, and `:show`'s lines
for the theory, a sort, a symbol or a constant.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

from sitcalc.check.theory import Signature, Theory
from sitcalc.errors import CpmpError
from sitcalc.language.ast import (
    ActionDecl,
    App,
    FluentDecl,
    Include,
    RigidDecl,
    SortDecl,
    SortName,
    Statement,
    SymbolKind,
    nodes,
)
from sitcalc.language.unparse import show_statement
from sitcalc.solving.result import QueryAnswer, Result, Status

# --------------------------------------------------------------------------- text helpers

def scan(text: str) -> tuple[str, bool]:
    """The text with comments blanked (strings kept), and whether it ends inside `/*`."""
    out: list[str] = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == '"':
            end = text.find('"', i + 1)
            newline = text.find("\n", i + 1)
            if end < 0 or (0 <= newline < end):
                end = (newline if newline >= 0 else n) - 1
            out.append(text[i:end + 1])
            i = end + 1
        elif c == "%":
            end = text.find("\n", i)
            i = n if end < 0 else end
            out.append(" ")
        elif text.startswith("/*", i):
            end = text.find("*/", i + 2)
            if end < 0:
                return "".join(out), True
            out.append(" " + "\n" * text.count("\n", i, end))
            i = end + 2
        else:
            out.append(c)
            i += 1
    return "".join(out), False


def strip_comments(text: str) -> str:
    """The text with comments blanked (strings kept)."""
    return scan(text)[0]


def is_complete(text: str) -> bool:
    """Whether typed input is a whole command, query or statement set (ends with '.')."""
    code, open_comment = scan(text)
    if open_comment:
        return False
    code = code.strip()
    return not code or code.startswith(":") or code.endswith(".")


def ranges_text(values: Iterable[int]) -> str:
    """`0..3, 5` for {0, 1, 2, 3, 5}."""
    items = sorted(set(values))
    out: list[str] = []
    i = 0
    while i < len(items):
        j = i
        while j + 1 < len(items) and items[j + 1] == items[j] + 1:
            j += 1
        out.append(str(items[i]) if i == j else f"{items[i]}..{items[j]}")
        i = j + 1
    return ", ".join(out)


def plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def values_text(values: Iterable[object]) -> str:
    return "{" + ", ".join(str(v) for v in values) + "}"


def mentions(node: object, name: str) -> bool:
    for sub in nodes(node):
        if isinstance(sub, App | SortName) and sub.name == name:
            return True
        if isinstance(sub, SortDecl | FluentDecl | RigidDecl | ActionDecl) and sub.name == name:
            return True
    return False


def statement_text(stmt: Statement) -> str:
    """A statement in `.sc` syntax, as written (situations included), with its period."""
    return show_statement(stmt) + "."


def signature_text(sig: Signature) -> str:
    """The declaration of a checked symbol."""
    args = "(" + ", ".join(sig.arg_sorts) + ")" if sig.arg_sorts else ""
    if sig.kind is SymbolKind.ACTION:
        return f"action {sig.name}{args}."
    if sig.kind is SymbolKind.RIGID:
        return f"rigid {sig.name}{args}."
    word = "shared" if sig.shared else "fluent"
    value = f" : {sig.value_sort}" if sig.kind is SymbolKind.FUNCTIONAL else ""
    return f"{word} {sig.name}{args}{value}."


def atom_text(atom: tuple[str, tuple[object, ...]]) -> str:
    name, args = atom
    return f"{name}({','.join(str(a) for a in args)})" if args else name


def source_note(stmt: Statement) -> str:
    pos = getattr(stmt, "pos", None)
    return f"   % {pos.file}:{pos.line}" if pos is not None and pos.line > 0 else ""


def answer_line(answer: QueryAnswer) -> str:
    """A projection/legality answer, in the words `cpmp query` prints."""
    line = "true" if answer.answer else "false"
    if answer.index is not None:
        line += f" (action {answer.index}, {answer.action}: {answer.reason})"
    elif answer.reason:
        line += f" ({answer.reason})"
    return line


def result_lines(result: Result) -> list[str]:
    """A plan result: the status and horizon, then each plan one action a line."""
    if result.status is not Status.PLAN_FOUND:
        return [f"{result.status.value}: {result.reason}" if result.reason
                else result.status.value]
    head = f"PLAN_FOUND (horizon {result.horizon})"
    plans = result.plans
    if len(plans) > 1:
        head += f", {len(plans)} plans"
    lines = [head]
    for number, plan in enumerate(plans, start=1):
        if len(plans) > 1:
            lines.append(f"plan {number}:")
        if not plan:
            lines.append("  (the empty plan: the goal holds in s0)")
        lines.extend(f"  {i}. {action}" for i, action in enumerate(plan, start=1))
    if result.reason:
        lines.append(f"note: {result.reason}")
    return lines


def theory_lines(theory: Theory) -> list[str]:
    """`:show`: the sorts and the symbols' declarations."""
    lines: list[str] = []
    written = {s.name: s for s in theory.source.statements if isinstance(s, SortDecl)}
    for name, values in theory.sorts:
        decl = written.get(name)
        lines.append(statement_text(decl) if decl is not None
                     else f"sort {name} = {values_text(values)}.")
    lines.extend(signature_text(sig) for sig in theory.symbols)
    if not lines:
        lines.append("(the theory is empty)")
    return lines

def name_lines(theory: Theory, name: str) -> list[str]:
    """`:show NAME`: a sort, a symbol or a constant."""
    sorts = theory.sort_map
    if name in sorts:
        return sort_lines(theory, name)
    sig = theory.symbol_map.get(name)
    if sig is not None:
        return symbol_lines(theory, sig)
    if name in theory.constants:
        member = [s for s, values in theory.sorts if name in values]
        return [f"constant {name}, in " + (", ".join(member) if member else "no sort")]
    candidates = list(sorts) + list(theory.symbol_map) + list(theory.constants)
    close = difflib.get_close_matches(name, candidates, n=1)
    hint = f"; did you mean {close[0]}?" if close else ""
    raise CpmpError(f"{name} is not a sort, symbol or constant of the theory{hint}")

def sort_lines(theory: Theory, name: str) -> list[str]:
    """A sort's declaration, its values and the statements that mention it."""
    statements = theory.source.statements
    values = theory.sort_map[name]
    decl = next((s for s in statements if isinstance(s, SortDecl) and s.name == name), None)
    lines = [statement_text(decl) if decl is not None
             else f"sort {name} = {values_text(values)}.",
             f"% values: {values_text(values)}"]
    users = [s for s in statements if not isinstance(s, SortDecl | Include)
             and mentions(s, name)]
    lines.extend(statement_text(s) + source_note(s) for s in users)
    return lines

def symbol_lines(theory: Theory, sig: Signature) -> list[str]:
    """A symbol's signature, the statements that mention it and what holds of it in s0."""
    name = sig.name
    lines = [signature_text(sig) + (f"   % {sig.pos.file}:{sig.pos.line}"
                                    if sig.pos is not None else "")]
    declarations = SortDecl | FluentDecl | RigidDecl | ActionDecl | Include
    lines.extend(statement_text(s) + source_note(s) for s in theory.source.statements
                 if not isinstance(s, declarations) and mentions(s, name))
    if sig.kind is SymbolKind.FLUENT:
        true = [atom_text(a) for a in theory.init_true if a[0] == name]
        lines.append("% true in s0: " + (", ".join(true) if true else "none"))
    elif sig.kind is SymbolKind.FUNCTIONAL:
        values = [f"{atom_text(a)} = {v}" for a, v in theory.init_values if a[0] == name]
        lines.append("% in s0: " + (", ".join(values) if values else "no value"))
    elif sig.kind is SymbolKind.RIGID:
        facts = [atom_text(a) for a in theory.rigid_facts if a[0] == name]
        lines.append("% facts: " + (", ".join(facts) if facts else "none"))
    return lines
