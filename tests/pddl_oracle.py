"""What the PDDL tests share: the small tasks of tests/pddl and the independent PDDL
semantics they are checked with (benchmarks/pddl_sim.py, loaded once as `pddl_sim`)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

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
