"""What the PDDL tests share: the small tasks of tests/pddl and the independent PDDL
semantics they are checked with (benchmarks/pddl_sim.py, loaded once as `pddl_sim`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from scripts import load_script

from sitcalc import pddl
from sitcalc.solving.result import Status

HERE = Path(__file__).parent
DOMAINS = HERE / "pddl"


sim = load_script("pddl_sim", HERE.parent / "benchmarks" / "pddl_sim.py")


def files(name: str) -> tuple[Path, Path]:
    """The domain and problem of the small task `name` (tests/pddl/NAME/)."""
    return DOMAINS / name / "domain.pddl", DOMAINS / name / "p1.pddl"


def assert_shortest(result: Any, domain: Path, problem: Path) -> None:
    """`result` (of `solve_pddl`) holds a plan the independent semantics accepts, of the
    length its breadth-first search finds shortest."""
    assert result.status is Status.PLAN_FOUND, result.reason
    ipc = pddl.plan_to_ipc(result.plan or (), pddl.load_pddl(domain, problem))
    assert sim.validate(domain, problem, ipc).valid
    assert result.horizon == sim.shortest_plan_length(domain, problem)
