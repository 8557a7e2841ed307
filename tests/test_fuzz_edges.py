"""Hypothesis-driven fuzzing of the loaders (issue 25): mutated copies of the example
theories, worlds and PDDL tasks -- tokens deleted, repeated or swapped, the text cut short,
random bytes, huge numbers, deep nesting (`tools/fuzz.py`) -- each end in a result or a
project error that says where, never in an exception of Python's own.

Bounded for the default suite (a fixed number of derandomized examples: the same cases in
every run); `python tools/fuzz.py --minutes N` runs the same mutations for longer and saves
what fails."""

from __future__ import annotations

import random
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

import fuzz  # noqa: E402

BOUNDED = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                   suppress_health_check=[HealthCheck.function_scoped_fixture,
                                          HealthCheck.too_slow])
KINDS = st.lists(st.sampled_from(fuzz.MUTATIONS), min_size=1, max_size=3)
THEORIES, WORLDS, TASKS = fuzz.theories(), fuzz.worlds(), fuzz.pddl_tasks()


def mutated(source: bytes, kinds: list[str], seed: int, style: str) -> bytes:
    rng = random.Random(seed)
    for kind in kinds:
        source = fuzz.mutate(source, kind, rng, style)
    return source


@BOUNDED
@given(source=st.sampled_from(THEORIES), kinds=KINDS, seed=st.integers(0, 2**32 - 1))
def test_mutated_theories_load_or_fail_located(tmp_path: Path, source: Path,
                                               kinds: list[str], seed: int) -> None:
    path = tmp_path / "theory.sc"
    path.write_bytes(mutated(source.read_bytes(), kinds, seed, "sc"))
    assert fuzz.check_theory(path) is None, (source, kinds, seed)


@BOUNDED
@given(source=st.sampled_from(WORLDS), kinds=KINDS, seed=st.integers(0, 2**32 - 1))
def test_mutated_worlds_load_or_fail_located(tmp_path: Path, source: Path,
                                             kinds: list[str], seed: int) -> None:
    pytest.importorskip("numpy")
    path = tmp_path / "world.toml"
    path.write_bytes(mutated(source.read_bytes(), kinds, seed, "toml"))
    assert fuzz.check_world(path) is None, (source, kinds, seed)


@BOUNDED
@given(task=st.sampled_from(TASKS), which=st.integers(0, 1), kinds=KINDS,
       seed=st.integers(0, 2**32 - 1))
def test_mutated_pddl_tasks_load_or_fail_located(tmp_path: Path, task: tuple[Path, Path],
                                                 which: int, kinds: list[str],
                                                 seed: int) -> None:
    texts = [task[0].read_bytes(), task[1].read_bytes()]
    texts[which] = mutated(texts[which], kinds, seed, "pddl")
    domain, problem = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    domain.write_bytes(texts[0])
    problem.write_bytes(texts[1])
    assert fuzz.check_pddl(domain, problem) is None, (task, kinds, seed)


@pytest.mark.parametrize("kind", fuzz.MUTATIONS)
def test_every_mutation_changes_the_text(kind: str) -> None:
    """The tests above prove something only if the mutations change what is read."""
    text = (ROOT / "examples" / "phone" / "phone.sc").read_bytes()
    rng = random.Random(1)
    changed = sum(fuzz.mutate(text, kind, rng, "sc") != text for _ in range(20))
    assert changed >= 15
