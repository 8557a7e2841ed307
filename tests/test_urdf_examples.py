"""The URDF example worlds (examples/kuka, examples/panda) planned end to end with
`cpmp plan` on small roadmaps: a plan that opens the guard (the door) first, decoded and
validated by pybullet replay."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from plan_command import run_plan_command

pytestmark = pytest.mark.usefixtures("cache_dir")

ROOT = Path(__file__).resolve().parent.parent
CASES = [
    # theory, world, the guard's opening action, the guarded push, the goal's other pushes
    ("kuka/kuka.sc", "kuka/world.toml", "push(b5)", "push(b6)", ("push(b1)",)),
    ("panda/panda.sc", "panda/world.toml", "push(open)", "push(start)",
     ("push(red)", "push(green)")),
]


_cpmp = run_plan_command


@pytest.mark.parametrize(("theory", "world", "opener", "guarded", "others"), CASES,
                         ids=["kuka", "panda"])
def test_urdf_example_plans_and_validates(monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str], theory: str,
                                          world: str, opener: str, guarded: str,
                                          others: tuple[str, ...]) -> None:
    examples = ROOT / "examples"
    code, out, err = _cpmp(monkeypatch, capsys, "solve", str(examples / theory))
    assert code == 0, err
    assert opener not in out  # logic alone does not know the guard: it pushes straight away
    code, out, err = _cpmp(monkeypatch, capsys, "plan", str(examples / theory),
                           str(examples / world), "--vertices", "2000", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] == "PLAN_FOUND"
    assert data["validation"]["validated"] is True
    plan = data["plan"]
    assert opener in plan and guarded in plan and plan.index(opener) < plan.index(guarded)
    assert all(push in plan for push in others)
    assert data["roadmap"]["backend"] == "fast"
