"""Solve time, ground size and plan length of every shipped example theory, as a table.

    python benchmarks/solve.py [--repeat N] [THEORY.sc ...]

No assertions: numbers to read, and to compare between commits.
"""

from __future__ import annotations

import argparse
import re
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import sitcalc  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("theories", nargs="*", type=Path)
    parser.add_argument("--repeat", type=int, default=3, help="runs per theory (median shown)")
    parser.add_argument("--max-horizon", type=int, default=50)
    args = parser.parse_args()
    # by default every shipped theory with goals of its own (not the files only included)
    paths = args.theories or sorted(
        p for p in (ROOT / "examples").glob("*/*.sc")
        if re.search(r"^\s*goal\b", p.read_text(encoding="utf-8"), re.MULTILINE))
    header = (
        f"{'theory':<40} {'status':<24} {'len':>4} {'rules':>8} {'atoms':>8} "
        f"{'load s':>8} {'ground s':>9} {'solve s':>8} {'total s':>8}"
    )
    print(header)
    print("-" * len(header))
    for path in paths:
        loads, totals, grounds, solves = [], [], [], []
        result = None
        for _ in range(args.repeat):
            start = time.perf_counter()
            theory = sitcalc.load(path)
            loaded = time.perf_counter()
            result = sitcalc.solve(theory, max_horizon=args.max_horizon)
            done = time.perf_counter()
            loads.append(loaded - start)
            totals.append(done - start)
            grounds.append(result.stats.ground_seconds)
            solves.append(result.stats.solve_seconds)
        assert result is not None
        name = str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)
        length = "-" if result.plan is None else str(len(result.plan))
        print(
            f"{name:<40} {result.status.value:<24} {length:>4} {result.stats.ground_rules:>8} "
            f"{result.stats.atoms:>8} {statistics.median(loads):>8.3f} "
            f"{statistics.median(grounds):>9.3f} {statistics.median(solves):>8.3f} "
            f"{statistics.median(totals):>8.3f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
