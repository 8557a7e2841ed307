"""Fuzzing the loaders: mutated copies of the example theories, worlds and PDDL tasks must each
end in a result or a project error that says where (`file:line:column`, or the world's key),
never in an exception of Python's own, an internal error or a hang.

The mutations (`mutate`) work on bytes: a token deleted, repeated or swapped with another,
the text cut short, random bytes written over it, a number replaced by a huge one, a piece
wrapped in deep nesting. `tests/test_fuzz_edges.py` drives them with hypothesis, a bounded
number of cases in the default suite; this script runs them for a given time and saves every
failing input:

    python tools/fuzz.py --minutes 10 --out /tmp/fuzz-failures [--seed N] [--solve]

Each failure is a folder under `--out` with the input files and `failure.txt`; the script
exits 1 if there was any. `--solve` also solves each theory that loads (horizon 3, a 2 s
time-out), in a child process per case so that an abandoned grounding cannot pile up.
"""

from __future__ import annotations

import argparse
import random
import re
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

TOKEN = re.compile(rb"[A-Za-z_?:][A-Za-z0-9_'\-]*|-?\d+(?:\.\d+)?(?:e-?\d+)?|<->|->|\.\.|\S")
NUMBER = re.compile(rb"-?\d+(?:\.\d+)?")
OPENERS = {"sc": (b"~(", b")"), "pddl": (b"(not ", b")"), "toml": (b"[", b"]")}
MUTATIONS = ("delete", "repeat", "swap", "cut", "bytes", "huge", "nest")


def mutate(data: bytes, kind: str, rng: random.Random, style: str = "sc") -> bytes:
    """One mutation of `data` (`kind` one of MUTATIONS; `style` sc, pddl or toml picks the
    nesting brackets)."""
    spans = [m.span() for m in TOKEN.finditer(data)] or [(0, 0)]
    start, end = spans[rng.randrange(len(spans))]
    if kind == "delete":
        return data[:start] + data[end:]
    if kind == "repeat":
        return data[:end] + b" " + data[start:end] + data[end:]
    if kind == "swap":
        (a, b), (c, d) = sorted([(start, end), spans[rng.randrange(len(spans))]])
        return data if b > c else data[:a] + data[c:d] + data[b:c] + data[a:b] + data[d:]
    if kind == "cut":
        return data[:rng.randrange(len(data) + 1)]
    if kind == "bytes":
        junk = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 9)))
        return data[:start] + junk + data[end:]
    if kind == "huge":
        numbers = [m.span() for m in NUMBER.finditer(data)]
        a, b = numbers[rng.randrange(len(numbers))] if numbers else (start, start)
        digits = rng.choice((10, 11, 20, 400, 5000))
        value = (b"-" if rng.random() < 0.3 else b"") + b"9" * digits
        if rng.random() < 0.3:
            value = rng.choice((b"1e-300", b"1e300", b"2147483647", b"2147483648",
                                b"-2147483648", b"-2147483649", b"inf", b"nan"))
        return data[:a] + value + data[b:]
    if kind == "nest":
        opener, closer = OPENERS[style]
        depth = rng.choice((50, 99, 101, 300, 3000))
        return data[:start] + opener * depth + data[start:end] + closer * depth + data[end:]
    raise ValueError(f"unknown mutation {kind!r}")


def mutated(data: bytes, rng: random.Random, style: str, count: int | None = None) -> bytes:
    for _ in range(count or rng.choice((1, 1, 2, 3))):
        data = mutate(data, rng.choice(MUTATIONS), rng, style)
    return data


# --------------------------------------------------------------------------- the inputs


def theories() -> list[Path]:
    found = sorted((ROOT / "examples").rglob("*.sc")) + sorted((ROOT / "tests").rglob("*.sc"))
    return [f for f in found if f.stat().st_size < 20_000 and b"include" not in f.read_bytes()]


def worlds() -> list[Path]:
    return sorted((ROOT / "examples").rglob("*.toml"))


def pddl_tasks() -> list[tuple[Path, Path]]:
    pairs = []
    for domain in sorted((ROOT / "tests" / "pddl").rglob("domain.pddl")):
        problems = sorted(p for p in domain.parent.glob("*.pddl") if p.name != "domain.pddl")
        if problems:
            pairs.append((domain, problems[0]))
    return pairs


# --------------------------------------------------------------------------- the checks


def unlocated(error: Exception) -> str | None:
    """Why `error` is not a located project error (None when it is one)."""
    from sitcalc.errors import CpmpError, SourceError

    if not isinstance(error, CpmpError):
        return f"escaped: {type(error).__name__}: {error}"[:2000]
    items = getattr(error, "errors", None) or (error,)
    for item in items:
        if "internal error" in item.message:
            return f"internal error: {item.message}"[:2000]
        if not isinstance(item, SourceError) or item.pos is None:
            return f"no location: {type(item).__name__}: {item.message}"[:2000]
    return None


def check_theory(path: Path, solve: bool = False) -> str | None:
    """None when loading (and, with `solve`, solving) `path` ends well."""
    import sitcalc

    try:
        sitcalc.load(path)
    except Exception as error:  # noqa: BLE001 - what escaped is the finding
        return unlocated(error)
    if not solve:
        return None
    code = ("import sys, sitcalc\n"
            "from sitcalc.errors import CpmpError\n"
            "try:\n"
            "    r = sitcalc.solve(sitcalc.load(sys.argv[1]), max_horizon=3, timeout=2)\n"
            "    print(r.status.name)\n"
            "except CpmpError as e:\n"
            "    print('ERROR', 'internal error' in e.message)\n")
    try:
        done = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                              text=True, timeout=120)
    except subprocess.TimeoutExpired:
        return "solving did not end within 120 s (time-out 2 s)"
    words = done.stdout.split()
    if done.returncode != 0 or not words or words == ["ERROR", "True"]:
        return f"solve: exit {done.returncode}: {done.stdout[-500:]} {done.stderr[-1500:]}"
    return None


def check_world(path: Path) -> str | None:
    from motion.world import load_world

    try:
        load_world(path)
    except Exception as error:  # noqa: BLE001
        return unlocated(error)
    return None


def check_pddl(domain: Path, problem: Path) -> str | None:
    from sitcalc.pddl import load_pddl

    try:
        load_pddl(domain, problem)
    except Exception as error:  # noqa: BLE001
        return unlocated(error)
    return None


# --------------------------------------------------------------------------- one case


def case(rng: random.Random, folder: Path, solve: bool = False) -> str | None:
    """Write one mutated input (a theory, a world or a PDDL task) into `folder`; the
    failure, or None."""
    folder.mkdir(parents=True, exist_ok=True)
    what = rng.choice(("theory", "world", "pddl"))
    if what == "theory":
        source = rng.choice(theories())
        path = folder / "theory.sc"
        path.write_bytes(mutated(source.read_bytes(), rng, "sc"))
        return _named(source, check_theory(path, solve))
    if what == "world":
        source = rng.choice(worlds())
        path = folder / "world.toml"
        path.write_bytes(mutated(source.read_bytes(), rng, "toml"))
        return _named(source, check_world(path))
    domain, problem = rng.choice(pddl_tasks())
    texts = [domain.read_bytes(), problem.read_bytes()]
    i = rng.randrange(2)
    texts[i] = mutated(texts[i], rng, "pddl")
    d, p = folder / "domain.pddl", folder / "problem.pddl"
    d.write_bytes(texts[0])
    p.write_bytes(texts[1])
    return _named(domain, check_pddl(d, p))


def _named(source: Path, failure: str | None) -> str | None:
    return None if failure is None else f"{failure}\n(mutated from {source})"


def run(minutes: float, out: Path, seed: int, solve: bool,
        report: Callable[[str], None] = print) -> int:
    import shutil
    import tempfile

    rng = random.Random(seed)
    end = time.monotonic() + minutes * 60
    cases = failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        while time.monotonic() < end:
            folder = Path(tmp) / f"case{cases}"
            failure = case(rng, folder, solve)
            if failure is not None:
                failures += 1
                saved = out / f"seed{seed}-case{cases}"
                shutil.copytree(folder, saved, dirs_exist_ok=True)
                (saved / "failure.txt").write_text(failure + "\n")
                report(f"FAIL {saved}: {failure.splitlines()[0]}")
            shutil.rmtree(folder, ignore_errors=True)
            cases += 1
    report(f"{cases} cases, {failures} failures (seed {seed})")
    return failures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=5.0)
    parser.add_argument("--out", type=Path, default=Path("fuzz-failures"))
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--solve", action="store_true", help="also solve theories that load")
    args = parser.parse_args(argv)
    seed = args.seed if args.seed is not None else random.SystemRandom().randrange(2**32)
    args.out.mkdir(parents=True, exist_ok=True)
    return 1 if run(args.minutes, args.out, seed, args.solve) else 0


if __name__ == "__main__":
    sys.exit(main())
