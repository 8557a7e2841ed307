"""The paper's experiment (examples/phone/experiment.py): one small arm end to end, the table,
the options, and a failing stage as a row rather than a crash."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from scripts import load_script

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "examples" / "phone" / "experiment.py"


experiment = load_script("phone_experiment", SCRIPT)

HEADER = [
    "joints",
    "vertices",
    "edges",
    "transitions",
    "clingo reads",
    "realized actions",
    "plan length",
    "roadmap s",
    "extract s",
    "solve s",
    "decode s",
    "validate s",
    "validated",
    "note",
]


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CPMP_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "cpmp-cache"))


def test_parse_joints() -> None:
    assert experiment.parse_joints("2-9") == tuple(range(2, 10))
    assert experiment.parse_joints("3,5-6") == (3, 5, 6)
    for bad in ("1-3", "10", "x", ""):
        with pytest.raises(argparse.ArgumentTypeError):
            experiment.parse_joints(bad)


def test_one_small_arm_runs_every_stage_and_validates(capsys: pytest.CaptureFixture[str]) -> None:
    # 4 joints and 1500 vertices (seed 1, deterministic) reach every button
    code = experiment.main(["--joints", "4", "--vertices", "1500"])
    out = capsys.readouterr().out
    lines = out.strip().splitlines()
    assert code == 0
    assert len(lines) == 2
    for column in HEADER:
        assert column in lines[0]
    cells = lines[1].split()
    assert cells[0] == "4"
    assert int(cells[1]) >= 1500  # vertices (the builder may split label edges)
    assert int(cells[2]) > 0 and int(cells[3]) > 0  # edges, transitions
    classes, moves = (int(x) for x in cells[4].split("/"))  # the compact abstraction
    assert 0 < classes <= moves < int(cells[3])
    assert cells[5] == "16/16"  # every push and release is realized
    assert cells[6] == "17"  # 9 pushes and 8 releases
    assert all(float(c) >= 0 for c in cells[7:12])
    assert cells[12] == "yes"


def test_markdown_table() -> None:
    row = experiment.Row(
        joints=4,
        world="world_j4.toml",
        vertices=1500,
        edges=9000,
        transitions=40,
        abstraction=(9, 16),
        realized=(16, 16),
        plan_length=17,
        seconds=(("roadmap", 1.0), ("solve", 2.5)),
        validated=True,
        status="validated",
    )
    lines = experiment.format_table([row], markdown=True).splitlines()
    assert lines[0] == "| " + " | ".join(HEADER) + " |"
    assert lines[1].startswith("|---:")
    assert lines[2] == ("| 4 | 1500 | 9000 | 40 | 9/16 | 16/16 | 17 | 1.00 | - | 2.50 | - | - "
                        "| yes |  |")


def test_a_failing_stage_is_a_row_not_a_crash(tmp_path: Path) -> None:
    broken = tmp_path / "broken.sc"
    broken.write_text("sort button = {key1}.\nfluent nonsense(\n", encoding="utf-8")
    row = experiment.run_arm(4, vertices=200, theory=broken)
    assert row.status == "error" and not row.validated
    assert row.note.startswith("roadmap: ")  # loading is part of the first stage
    table = experiment.format_table([row])
    assert "error" not in table.splitlines()[0]
    assert "no" in table.splitlines()[1].split()


def test_rows_without_a_plan_say_why() -> None:
    row = experiment.Row(
        joints=2,
        world="world_j2.toml",
        vertices=10,
        status="no plan",
        note="UNSOLVABLE: the motion side blocks it",
    )
    cells = experiment.format_table([row]).splitlines()[1]
    assert "UNSOLVABLE" in cells and " no " in cells


README_TEXT = """# A project

Some text.

<!-- experiment table: begin -->
an old table
| 1 | 2 |
<!-- experiment table: end -->

More text after.
"""


def test_replace_block_keeps_everything_outside_the_markers() -> None:
    out = experiment.replace_block(README_TEXT, "new line\n\n| 3 | 4 |\n")
    assert out == README_TEXT.replace("an old table\n| 1 | 2 |\n", "new line\n\n| 3 | 4 |\n")
    assert experiment.replace_block(out, "new line\n\n| 3 | 4 |") == out  # idempotent
    assert experiment.replace_block(README_TEXT, "") == README_TEXT.replace(
        "an old table\n| 1 | 2 |\n", "")
    for bad in ("no markers at all\n",
                README_TEXT + experiment.BEGIN + "\n",  # two begins
                README_TEXT.replace(experiment.END, "")):
        with pytest.raises(ValueError, match="exactly one line"):
            experiment.replace_block(bad, "x")
    swapped = f"a\n{experiment.END}\nb\n{experiment.BEGIN}\nc\n"
    with pytest.raises(ValueError, match="before"):
        experiment.replace_block(swapped, "x")


def test_write_readme_replaces_only_the_marked_block(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    def fake_arm(joints: int, **_: object) -> object:
        return experiment.Row(joints=joints, world=f"world_j{joints}.toml", vertices=100,
                              plan_length=17, seconds=(("solve", 0.5),), validated=True,
                              status="validated")

    monkeypatch.setattr(experiment, "run_arm", fake_arm)
    readme = tmp_path / "README.md"
    readme.write_text(README_TEXT, encoding="utf-8")
    code = experiment.main(["--joints", "3,5", "--write-readme", str(readme)])
    assert code == 0
    text = readme.read_text(encoding="utf-8")
    before, rest = text.split(experiment.BEGIN + "\n")
    inner, after = rest.split(experiment.END + "\n")
    assert before == README_TEXT.split(experiment.BEGIN)[0]
    assert after == README_TEXT.split(experiment.END + "\n")[1]
    made, blank, *table = inner.splitlines()
    assert made.startswith("Made by `python examples/phone/experiment.py --joints 3,5 ")
    assert "load average" in made and blank == ""
    assert table[0] == "| " + " | ".join(HEADER) + " |"
    assert [line.split(" | ")[0] for line in table[2:]] == ["| 3", "| 5"]
    assert "wrote the table" in capsys.readouterr().err
    # a file without the markers is refused before any arm runs
    other = tmp_path / "OTHER.md"
    other.write_text("no markers\n", encoding="utf-8")
    monkeypatch.setattr(experiment, "run_arm", lambda *a, **k: pytest.fail("ran an arm"))
    with pytest.raises(SystemExit) as exit_info:
        experiment.main(["--joints", "3", "--write-readme", str(other)])
    assert exit_info.value.code == 2
    assert other.read_text(encoding="utf-8") == "no markers\n"
    assert "--write-readme" in capsys.readouterr().err


def test_the_readme_has_the_markers() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert experiment.replace_block(text, "x") != text


@pytest.mark.slow
def test_every_arm_at_the_worlds_size(capsys: pytest.CaptureFixture[str]) -> None:
    code = experiment.main(["--joints", "2-9"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert code == 0
    assert len(lines) == 9
    # 3 to 9 joints reach every button (docs/world.md): those arms validate
    for line in lines[2:]:
        assert " yes" in line, line
