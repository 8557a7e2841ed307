"""benchmarks/cpmp.py: its options, outcome checks and table (the runs themselves are whole
`cpmp plan` processes; one small case runs here)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest
from scripts import load_script

ROOT = Path(__file__).resolve().parent.parent


sys.path.insert(0, str(ROOT / "benchmarks"))
bench = load_script("bench_cpmp", ROOT / "benchmarks" / "cpmp.py")


def test_bad_options_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["--cases", "nope"], ["--repeat", "0"], ["--prev", str(ROOT / "docs")]):
        with pytest.raises(SystemExit) as exc:
            bench.main(argv)
        assert exc.value.code == 2
    assert "unknown case" in capsys.readouterr().err


def test_expected_outcomes() -> None:
    phone = next(c for c in bench.CASES if c.name == "phone")
    j2 = next(c for c in bench.CASES if c.name == "j2")
    ok = bench.Run("cpmp", "phone", 1.0, 0, 0.5, "PLAN_FOUND", 17)
    assert bench.expected(phone, ok)
    assert not bench.expected(phone, bench.Run("cpmp", "phone", 1.0, 0, 0.5, "PLAN_FOUND", 16))
    assert bench.expected(j2, bench.Run("cpmp", "j2", 1.0, 1, 0.5, "UNSOLVABLE"))
    assert not bench.expected(j2, bench.Run("cpmp", "j2", 1.0, 2, 0.5, "failed"))


def test_summary_is_the_median_and_the_table_gives_ratios() -> None:
    phone = next(c for c in bench.CASES if c.name == "phone")
    size = {"regions": 10, "transitions": 20, "exact": [4, 6], "clingo": [3, 4]}

    def run(checkout: str, wall: float, solve: float) -> Any:
        return bench.Run(checkout, "phone", wall, 0, wall / 2, "PLAN_FOUND", 17,
                         {"roadmap": 0.5, "solve": solve, "total": wall - 0.2}, "hit", size)

    rows = [bench.summarize(phone, [run("cpmp", w, s) for w, s in ((1, .1), (3, .3), (2, .2))],
                            None),
            bench.summarize(phone, [run("cpmp-prev", 4, .8)], None)]
    assert rows[0]["wall"] == 2 and rows[0]["solve"] == 0.2 and rows[0]["ok"]
    assert rows[0]["after_roadmap"] == pytest.approx(1.3)
    table = bench.format_table(rows)
    assert "PLAN_FOUND 17" in table and "10/20" in table and "3/4" in table
    assert bench.ratios(rows) == ["phone: this/prev wall 0.500x, cpu 0.500x, after_roadmap "
                                  "0.394x, solve 0.250x"]


def test_a_small_case_runs_as_a_process(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("CPMP_CACHE_DIR", str(tmp_path / "cache"))
    code = bench.main(["--cases", "glasshouse", "--vertices", "3000", "--repeat", "1",
                       "--no-record"])
    out = capsys.readouterr().out
    assert code == 0, out
    line = next(x for x in out.splitlines() if x.startswith("glasshouse"))
    assert "PLAN_FOUND 7" in line and "UNEXPECTED" not in line
