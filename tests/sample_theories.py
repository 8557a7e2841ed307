"""Small theories and tasks that several test files solve (imported like `strategies.py`)."""

from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent


def pddl_tasks() -> list[tuple[Path, Path]]:
    """(domain, problem) for the first problem of every domain of tests/pddl and
    benchmarks/domains."""
    out = []
    for suite in (_ROOT / "tests" / "pddl", _ROOT / "benchmarks" / "domains"):
        for folder in sorted(p for p in suite.iterdir() if p.is_dir()):
            problems = sorted(p for p in folder.glob("*.pddl") if p.name != "domain.pddl")
            if (folder / "domain.pddl").is_file() and problems:
                out.append((folder / "domain.pddl", problems[0]))
    return out


# two lamps, each toggled on: exactly two shortest plans of length 2
LIGHTS = """\
sort lamp = {l1, l2}.
fluent on(lamp).
action toggle(lamp).
toggle(L) causes on(L) if ~on(L).
toggle(L) causes ~on(L) if on(L).
initially ~on(L).
goal on(l1) & on(l2).
"""
