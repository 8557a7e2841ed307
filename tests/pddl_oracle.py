"""What the PDDL tests share: the small tasks of tests/pddl and the independent PDDL
semantics they are checked with (benchmarks/pddl_sim.py, loaded once as `pddl_sim`)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

from sitcalc import pddl
from sitcalc.solving.result import Status

HERE = Path(__file__).parent
DOMAINS = HERE / "pddl"


def _load_sim() -> ModuleType:
    if "pddl_sim" in sys.modules:
        return sys.modules["pddl_sim"]
    path = HERE.parent / "benchmarks" / "pddl_sim.py"
    spec = importlib.util.spec_from_file_location("pddl_sim", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["pddl_sim"] = module
    spec.loader.exec_module(module)
    return module


sim = _load_sim()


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
