"""The shipped example theories: clingo's plan length is the oracle's optimum, and every plan
clingo returns is executable by the reference interpreter and reaches the goal."""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path

import pytest

import sitcalc
from sitcalc.check.theory import GroundAtom, Theory
from sitcalc.progression.evaluate import (
    State,
    execute,
    goal_holds,
    ground_actions,
    initial_state,
    progress,
)
from sitcalc.progression.oracle import OracleResult, shortest_plan
from sitcalc.solving.result import Status
from sitcalc.solving.solver import solve

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
# the blocks theories with a goal (blocks_decls.sc only holds the shared declarations)
BLOCKS = sorted(p for p in (EXAMPLES / "blocks").glob("*.sc")
                if re.search(r"^\s*goal\b", p.read_text(encoding="utf-8"), re.M))
NAMED = [EXAMPLES / "phone" / "phone.sc", EXAMPLES / "glasshouse" / "glasshouse.sc"]
ALL = NAMED + BLOCKS


@cache
def loaded(path: Path) -> Theory:
    return sitcalc.load(path)


@cache
def optimum(path: Path) -> OracleResult:
    return shortest_plan(loaded(path), max_depth=40, max_states=300_000)


def _id(path: Path) -> str:
    return str(path.relative_to(EXAMPLES))


@pytest.mark.parametrize("path", ALL, ids=_id)
def test_example_plan_is_optimal_and_valid(path: Path) -> None:
    theory = loaded(path)
    oracle = optimum(path)
    assert oracle.found, f"the oracle finds no plan for {_id(path)} ({oracle})"
    assert oracle.length is not None
    result = solve(theory, max_horizon=oracle.length + 2, models=2)
    assert result.status == Status.PLAN_FOUND, result.reason
    assert result.horizon == oracle.length
    for plan in result.plans:
        assert len(plan) == oracle.length
        run = execute(theory, plan)
        assert run.ok, f"{plan} fails at step {run.index}: {run.failure}"
        assert goal_holds(theory, run.final)
    assert len(result.plans) == min(2, oracle.count)


def test_blocks_forms_agree() -> None:
    assert len(BLOCKS) == 2, BLOCKS
    lengths = {_id(path): optimum(path).length for path in BLOCKS}
    assert len(set(lengths.values())) == 1, lengths
    actions = {_id(path): {a[0] for a in ground_actions(loaded(path))}
               for path in BLOCKS}
    assert len({frozenset(a) for a in actions.values()}) == 1, actions



def _transitions(theory: Theory) -> dict[State, frozenset[tuple[GroundAtom, State]]]:
    """The reachable transition system from s0, by the reference interpreter."""
    start = initial_state(theory)
    edges: dict[State, frozenset[tuple[GroundAtom, State]]] = {}
    todo = [start]
    while todo:
        state = todo.pop()
        if state in edges:
            continue
        out = set()
        for action in ground_actions(theory):
            nxt = progress(theory, state, action)
            if isinstance(nxt, State):
                out.add((action, nxt))
                todo.append(nxt)
        edges[state] = frozenset(out)
    return edges


def test_blocks_forms_have_the_same_transition_system() -> None:
    assert len(BLOCKS) == 2, BLOCKS
    systems = [_transitions(loaded(path)) for path in BLOCKS]
    # four blocks on a table: 73 configurations, all reachable
    assert all(len(system) == 73 for system in systems), [len(s) for s in systems]
    assert all(system == systems[0] for system in systems[1:])
