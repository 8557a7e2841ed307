"""The motion facts are defined once (motion/extraction/facts.py): every fact the extraction, the
compact abstraction and pick and place write is one of the definitions, with its arity, and the
documents' vocabulary tables are the definitions printed."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import sitcalc
from motion.extraction import facts as F
from motion.extraction.extract import extract
from motion.planning.cpmp import analyse
from tests.test_abstraction import ATOMS, THEORY, random_graph

ROOT = Path(__file__).resolve().parent.parent
_FACT = re.compile(r"^([a-z_]+)\((.*)\)$")


def _arity(arguments: str) -> int:
    """The number of top-level arguments of an ASP fact's argument text."""
    depth, count, quoted = 0, 1, False
    for ch in arguments:
        if ch == '"':
            quoted = not quoted
        elif not quoted and ch == "(":
            depth += 1
        elif not quoted and ch == ")":
            depth -= 1
        elif not quoted and ch == "," and depth == 0:
            count += 1
    return count


def _check(facts: tuple[str, ...] | list[str], vocabulary: tuple[F.Predicate, ...]) -> set[str]:
    known = {p.name: len(p.args) for p in vocabulary}
    seen = set()
    for fact in facts:
        match = _FACT.match(fact)
        assert match, fact
        name = match.group(1)
        assert name in known, f"{fact}: not a fact of motion/extraction/facts.py"
        assert _arity(match.group(2)) == known[name], fact
        seen.add(name)
    return seen


@pytest.mark.parametrize("seed", [1, 3, 8])
def test_extraction_and_abstraction_write_only_defined_facts(seed: int, tmp_path: Path) -> None:
    theory_file = tmp_path / "t.sc"
    theory_file.write_text(THEORY, encoding="utf-8")
    theory = sitcalc.load(str(theory_file))
    extraction = extract(random_graph(seed), [("gate", "~opened(d)")], ATOMS)
    seen = _check(extraction.facts(), F.EXTRACTION)
    assert {"region", "region_label", "transition", "trans_on", "obstacle_when"} <= seen
    compact = analyse(theory, extraction).compact
    seen = _check(compact.facts(), F.COMPACT)
    assert {"class", "class_label", "move", "start_class"} <= seen


def test_a_fact_has_its_arity() -> None:
    assert F.REGION_LABEL.fact("r3", "touching(key1)") == "region_label(r3,touching(key1))"
    assert F.REGION_LABEL.signature == "region_label(R, F)"
    with pytest.raises(TypeError, match="region_label/2 takes 2 arguments, not 1"):
        F.REGION_LABEL.fact("r3")


def test_the_documents_show_the_definitions() -> None:
    docs = ROOT / "docs"
    assert F.table(F.EXTRACTION) in (docs / "motion-facts.md").read_text(encoding="utf-8")
    assert F.table(F.COMPACT, paper=False) in (docs / "cpmp.md").read_text(encoding="utf-8")
    assert F.table(F.PICK, paper=False) in (docs / "pick.md").read_text(encoding="utf-8")
    printed = subprocess.run([sys.executable, "-m", "motion.extraction.facts"], capture_output=True,
                             text=True, check=True, cwd=ROOT).stdout
    assert F.table(F.COMPACT, paper=False) in printed


def test_every_defined_fact_is_read_by_an_encoding() -> None:
    """No definition is dead: each predicate appears in an encoding (cpmp.lp, pick.lp), but
    those that are there for the reader of the facts (motion.extraction.facts.UNREAD)."""
    text = "".join(p.read_text(encoding="utf-8") for p in (ROOT / "encodings").glob("*.lp"))
    unread = {p.name for p in {*F.EXTRACTION, *F.COMPACT, *F.PICK}
              if not re.search(rf"\b{p.name}\(", text)}
    assert unread == {p.name for p in F.UNREAD}
