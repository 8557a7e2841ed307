"""The generated k-room glasshouse worlds (benchmarks/gen_glasshouse.py) with the factored
planner: every shared atom is labelled, the BAT' width does not grow with k, and both
planners' plans realize, decode and validate by replay (as in `benchmarks/factored.py
--world`)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest

from sitcalc.solving.result import Status

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from gen_glasshouse import rooms_layout, write_world  # noqa: E402

pytestmark = pytest.mark.usefixtures("cache_dir")  # tests/conftest.py


def problem_of(tmp: Path, k: int, shape: str) -> Any:
    from motion.planning.cpmp import load_problem

    theory, world = write_world(k, shape, tmp, vertices=max(400, 60 * k))
    return load_problem(theory, world)


def test_layout_rooms_touch_only_their_parent_through_doors() -> None:
    from gen_glasshouse import _face, parent

    for shape, k in (("chain", 6), ("tree", 11)):
        rooms = rooms_layout(k, shape)
        assert sorted(rooms) == list(range(1, k + 1))
        for i in range(2, k + 1):
            assert _face(rooms[i], rooms[parent(i, shape)]) is not None
        # boxes do not overlap
        for i in rooms:
            for j in rooms:
                if i < j:
                    a, b = rooms[i], rooms[j]
                    assert a[1] <= b[0] or b[1] <= a[0] or a[3] <= b[2] or b[3] <= a[2]


@pytest.mark.parametrize(("shape", "k"), [("chain", 5), ("tree", 6)])
def test_generated_world_both_planners_validate(tmp_path: Path, shape: str, k: int) -> None:
    from motion.decoding.localplan import local_plan
    from motion.planning import factored as MF
    from motion.planning.cpmp import diagnose
    from motion.planning.cpmp import plan as mono_plan
    from motion.validation.validate import validate

    problem = problem_of(tmp_path, k, shape)
    diag = diagnose(problem)
    assert not diag.invalidated
    mono = mono_plan(problem, diagnostics=diag)
    fact = MF.plan(problem, diagnostics=diag, depth=1)
    for r in (mono, fact):
        assert r.status is Status.PLAN_FOUND and r.plan is not None
        traj, _ = local_plan(problem, r)
        assert validate(traj, problem.theory, problem.world).goal_reached
    assert len(fact.plan) >= len(mono.plan)
    # the direct realization agrees with the motion program on the monolithic plan
    blocked, atoms = MF.realize(problem, mono.plan)
    assert blocked is None and any(a.startswith("use(") for a in atoms)


def test_world_does_not_widen_the_tree(tmp_path: Path) -> None:
    from motion.planning.factored import partition_problem

    widths = {k: partition_problem(problem_of(tmp_path, k, "chain")).width for k in (6, 10)}
    assert widths[6] == widths[10] <= 6, widths
