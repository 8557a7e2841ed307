"""Bad input, many times over: mutated copies of the shipped PDDL tasks and `.sc` theories
(a token deleted, inserted, repeated or swapped, the text cut short, a name replaced by
another) must each end in a plan, no plan, or an error that names `file:line:column`, never
in an internal error, an escaped exception or an exit code outside 0-2.

The mutations are drawn from fixed seeds, so a failure reproduces; the case is written to
the failure message's folder."""

from __future__ import annotations

import contextlib
import io
import random
import re
from collections.abc import Callable
from pathlib import Path

import pytest
from sample_theories import pddl_tasks

from sitcalc.tools.cli import main

ROOT = Path(__file__).resolve().parent.parent
PDDL_TOKEN = re.compile(r"\(|\)|[^\s()]+")
SC_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_']*|\d+|<->|->|!=|<=|>=|\.\.|[^\sA-Za-z0-9_]")
PDDL_WORDS = ("(", ")", "?x", "and", "or", "not", "forall", "exists", "when", "either", "-",
              "object", ":parameters", ":precondition", ":effect", "=", "imply", ":types",
              ":constants", "increase", ":requirements", ":typing", ":adl", "(and)", "()",
              "?", "1", "-1", ":goal", ":init", ":objects")
SC_WORDS = ("(", ")", ".", ",", "&", "|", "~", "->", "<->", "forall", "exists", "X", "S", "s0",
            "do(", "poss(", "causes", "if", "sort", "fluent", "action", "rigid", "=", "{", "}",
            "..", "+", "-", "1", "99999999999", "goal", "always", "initially", "in", ":")
POSITIONED = re.compile(r"\S+:\d+:\d+: error: ")


def mutate(text: str, token: re.Pattern[str], words: tuple[str, ...],
           rng: random.Random) -> str:
    spans = [(m.start(), m.end()) for m in token.finditer(text)]
    if not spans:
        return text + " ("
    start, end = spans[rng.randrange(len(spans))]
    kind = rng.choice(("delete", "insert", "repeat", "swap", "cut", "rename"))
    if kind == "delete":
        return text[:start] + text[end:]
    if kind == "insert":
        return text[:start] + rng.choice(words) + " " + text[start:]
    if kind == "repeat":
        return text[:end] + " " + text[start:end] + text[end:]
    if kind == "cut":
        return text[:start]
    if kind == "swap":
        other = spans[rng.randrange(len(spans))]
        (a, b), (c, d) = sorted([(start, end), other])
        if b > c:
            return text
        return text[:a] + text[c:d] + text[b:c] + text[a:b] + text[d:]
    names = [text[a:b] for a, b in spans if text[a:b][0].isalpha()]
    return text[:start] + rng.choice(names or ["x"]) + text[end:]


def run(argv: list[str]) -> tuple[object, str]:
    err = io.StringIO()
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            code: object = main(argv)
    except BaseException as error:  # noqa: BLE001 - the test reports what escaped
        code = f"{type(error).__name__}: {error}"
    return code, err.getvalue()


def check_outcome(code: object, err: str, where: Path) -> None:
    first = err.strip().splitlines()[0] if err.strip() else ""
    assert code in (0, 1, 2), f"exit {code!r} ({where}): {err[-500:]}"
    assert "internal error" not in err and "Traceback" not in err, f"{where}: {err[-500:]}"
    if code == 2:
        assert POSITIONED.match(first), f"error without file:line:column ({where}): {first}"


def fuzz(cases: int, seed: int, make: Callable[[random.Random, Path], list[list[str]]],
         tmp: Path) -> int:
    rng = random.Random(seed)
    errors = 0
    for n in range(cases):
        case = tmp / f"case{n}"
        case.mkdir()
        for argv in make(rng, case):
            code, err = run(argv)
            check_outcome(code, err, case)
            errors += code == 2
    return errors


def test_mutated_pddl_tasks_end_in_a_plan_or_a_positioned_error(tmp_path: Path) -> None:
    pairs = pddl_tasks()
    assert len(pairs) > 30

    def make(rng: random.Random, case: Path) -> list[list[str]]:
        domain, problem = rng.choice(pairs)
        texts = [domain.read_text(), problem.read_text()]
        for _ in range(rng.choice((1, 1, 2, 3))):
            i = rng.randrange(2)
            texts[i] = mutate(texts[i], PDDL_TOKEN, PDDL_WORDS, rng)
        d, p = case / "domain.pddl", case / "problem.pddl"
        d.write_text(texts[0])
        p.write_text(texts[1])
        return [["translate", str(d), str(p)],
                ["solve", str(d), str(p), "--timeout", "3", "--max-horizon", "6"]]

    errors = fuzz(250, 20261213, make, tmp_path)
    assert errors > 100  # the mutations do break most files: the errors were exercised


def test_mutated_sc_theories_end_in_a_plan_or_a_positioned_error(tmp_path: Path) -> None:
    theories = [f for f in sorted((ROOT / "examples").rglob("*.sc"))
                + sorted((ROOT / "tests").rglob("*.sc"))
                if f.stat().st_size < 20_000 and "include" not in f.read_text()]
    assert len(theories) > 10

    def make(rng: random.Random, case: Path) -> list[list[str]]:
        text = rng.choice(theories).read_text()
        for _ in range(rng.choice((1, 1, 2))):
            text = mutate(text, SC_TOKEN, SC_WORDS, rng)
        path = case / "theory.sc"
        path.write_text(text)
        return [["check", str(path)],
                ["solve", str(path), "--timeout", "3", "--max-horizon", "4"]]

    errors = fuzz(250, 20261213, make, tmp_path)
    assert errors > 100


@pytest.mark.parametrize("kind", ["domain", "problem"])
def test_the_mutator_changes_the_text(kind: str) -> None:
    """The fuzz tests above prove something only if the mutations change what is read."""
    text = (ROOT / "tests" / "pddl" / "ferry" / f"{'domain' if kind == 'domain' else 'p1'}.pddl"
            ).read_text()
    rng = random.Random(1)
    changed = sum(mutate(text, PDDL_TOKEN, PDDL_WORDS, rng) != text for _ in range(50))
    assert changed >= 45
