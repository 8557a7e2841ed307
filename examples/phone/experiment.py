"""The paper's experiment ("An Experiment in Simulation", Choi & Amir): call #A, #B and #C.

For arms of 2 to 9 joints (examples/phone/world_j2.toml ... world_j9.toml) this builds the
roadmap (from the cache when it is there), extracts the motion facts, solves the goal of
`phone_motion.sc` (every number called) with CPMP, decodes the plan into a joint trajectory,
validates the trajectory by replay in pybullet, and prints one table:

    joints  vertices  edges  transitions  clingo reads  realized actions  plan length
    roadmap s  extract s  solve s  decode s  validate s  validated  note

`clingo reads` is `classes/moves`: the size of the compact abstraction the combined solve
reads instead of every region and transition (docs/cpmp.md, "The compact abstraction").

`realized actions` is `r/a`: of the `a` ground actions that switch shared atoms, `r` can be
realized by some transition of the roadmap (the rest are the paper's invalidated actions).
A stage that fails ends its row with the error (or, when no plan exists, the diagnostics'
reason); the other arms still run.

    python examples/phone/experiment.py                     # 2..9 joints, the worlds' sizes
    python examples/phone/experiment.py --joints 3-5 --vertices 3000 --markdown
    python examples/phone/experiment.py --ray [ADDRESS]     # every arm a Ray task
    python examples/phone/experiment.py --write-readme      # the table into README.md

`--write-readme [FILE]` (default: the README.md of this checkout) replaces what stands between
the lines `<!-- experiment table: begin -->` and `<!-- experiment table: end -->` with the
markdown table and a line saying how it was made (command, date, commit, load average),
leaving the rest of the file as it is; a file without the two markers is refused.

Exit status: 0 when every arm either validated or has no plan, 1 when a stage failed with
an error, 2 for bad options (or a README without the markers).
"""

from __future__ import annotations

import argparse
import datetime
import functools
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from sitcalc.tools.sweep import add_ray_options

HERE = Path(__file__).resolve().parent
THEORY = HERE / "phone_motion.sc"
README = HERE.parent.parent / "README.md"
BEGIN = "<!-- experiment table: begin -->"
END = "<!-- experiment table: end -->"
STAGES = ("roadmap", "extract", "solve", "decode", "validate")
JOINTS = range(2, 10)
MAX_HORIZON = 20


@dataclass(frozen=True)
class Row:
    """One arm of the experiment (None: the stage did not run)."""

    joints: int
    world: str
    vertices: int | None = None
    edges: int | None = None
    transitions: int | None = None
    abstraction: tuple[int, int] | None = None  # (classes, moves) clingo reads
    realized: tuple[int, int] | None = None  # (realizable, shared-switching) ground actions
    plan_length: int | None = None
    plan: tuple[str, ...] | None = None
    seconds: tuple[tuple[str, float], ...] = ()
    validated: bool = False
    status: str = ""  # "validated", "no plan", "error"
    note: str = ""
    cache: str | None = None
    extra: dict[str, object] = field(default_factory=dict, compare=False)

    def stage_seconds(self, stage: str) -> float | None:
        for name, value in self.seconds:
            if name == stage:
                return value
        return None


def world_path(joints: int) -> Path:
    return HERE / f"world_j{joints}.toml"


def _short(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return text[0] if text else type(error).__name__


def run_arm(
    joints: int,
    *,
    vertices: int | None = None,
    use_cache: bool = True,
    timeout: float | None = None,
    max_horizon: int | None = None,
    theory: Path = THEORY,
    progress: bool | None = False,
) -> Row:
    """Run every stage for one arm; a failing stage ends the row with its error."""
    from sitcalc.errors import CpmpError

    world = world_path(joints)
    seconds: list[tuple[str, float]] = []
    values: dict[str, object] = {"joints": joints, "world": world.name}

    def row(status: str, note: str = "", validated: bool = False) -> Row:
        return Row(seconds=tuple(seconds), validated=validated, status=status, note=note, **values)  # type: ignore[arg-type]

    stage = "roadmap"
    try:
        from motion.decoding.localplan import local_plan
        from motion.planning.cpmp import diagnose, load_problem, plan, shared_effects
        from motion.validation.validate import validate

        problem = load_problem(
            theory, world, use_cache=use_cache, vertices=vertices, progress=progress
        )
        for name, value in problem.seconds:
            if name in ("roadmap", "extract"):
                seconds.append((name, value))
        stats = problem.roadmap_stats()
        values.update(
            vertices=int(stats["vertices"]),
            edges=int(stats["edges"]),
            transitions=int(stats["transitions"]),
            abstraction=(int(stats["abstraction"]["classes"]), int(stats["abstraction"]["moves"])),
            cache=stats["cache"],
        )
        stage = "solve"
        t0 = time.perf_counter()
        diag = diagnose(problem)
        switching = [a for a, (on, off) in shared_effects(problem.theory).items() if on or off]
        invalid = {a.action for a in diag.invalidated}
        values["realized"] = (len([a for a in switching if a not in invalid]), len(switching))
        options: dict[str, object] = {}
        if timeout is not None:
            options["timeout"] = timeout
        if max_horizon is not None:
            options["max_horizon"] = max_horizon
        result = plan(problem, diagnostics=diag, **options)
        seconds.append(("solve", time.perf_counter() - t0))
        if result.plan is None:
            reason = result.diagnostics.message or result.status.value
            return row("no plan", f"{result.status.value}: {reason}")
        values.update(plan_length=len(result.plan), plan=tuple(result.plan))
        stage = "decode"
        t0 = time.perf_counter()
        traj, _ = local_plan(problem, result)
        seconds.append(("decode", time.perf_counter() - t0))
        stage = "validate"
        t0 = time.perf_counter()
        report = validate(traj, problem.theory, problem.world)
        seconds.append(("validate", time.perf_counter() - t0))
        note = "" if report.goal_reached else "goal not reached"
        return row("validated", note, validated=True)
    except CpmpError as exc:
        return row("error", f"{stage}: {_short(exc)}")
    except Exception as exc:  # noqa: BLE001 - a failed stage is a row, not a crash
        return row("error", f"{stage}: {type(exc).__name__}: {_short(exc)}")


# --------------------------------------------------------------------------- the table

COLUMNS = (
    "joints",
    "vertices",
    "edges",
    "transitions",
    "clingo reads",
    "realized actions",
    "plan length",
    *(f"{s} s" for s in STAGES),
    "validated",
    "note",
)


def _cells(row: Row) -> list[str]:
    def num(value: int | None) -> str:
        return "-" if value is None else str(value)

    def sec(stage: str) -> str:
        value = row.stage_seconds(stage)
        return "-" if value is None else f"{value:.2f}"

    realized = "-" if row.realized is None else f"{row.realized[0]}/{row.realized[1]}"
    reads = "-" if row.abstraction is None else f"{row.abstraction[0]}/{row.abstraction[1]}"
    return [
        str(row.joints),
        num(row.vertices),
        num(row.edges),
        num(row.transitions),
        reads,
        realized,
        num(row.plan_length),
        *(sec(s) for s in STAGES),
        "yes" if row.validated else "no",
        row.note,
    ]


def format_table(rows: Sequence[Row], *, markdown: bool = False) -> str:
    """The rows as an aligned text table, or as a markdown table."""
    body = [_cells(r) for r in rows]
    if markdown:
        lines = ["| " + " | ".join(COLUMNS) + " |"]
        lines.append("|" + "|".join("---:" if c not in ("note",) else "---" for c in COLUMNS) + "|")
        for cells in body:
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        return "\n".join(lines)
    widths = [
        max(len(c), *(len(cells[i]) for cells in body)) if body else len(c)
        for i, c in enumerate(COLUMNS)
    ]
    lines = [
        "  ".join(
            c.rjust(w) if i < len(COLUMNS) - 1 else c
            for i, (c, w) in enumerate(zip(COLUMNS, widths, strict=True))
        )
    ]
    for cells in body:
        lines.append(
            "  ".join(
                cell.rjust(w) if i < len(COLUMNS) - 1 else cell
                for i, (cell, w) in enumerate(zip(cells, widths, strict=True))
            ).rstrip()
        )
    return "\n".join(lines)


def parse_joints(text: str) -> tuple[int, ...]:
    """`2-9`, `3`, `2,4,6-7` -> the joint counts (each 2..9)."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                out.extend(range(lo, hi + 1))
            else:
                out.append(int(part))
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a joint range: {text!r}") from None
    bad = [j for j in out if j not in JOINTS]
    if not out or bad:
        raise argparse.ArgumentTypeError(
            f"joints must be between 2 and 9 (e.g. 2-9 or 3,5), not {text!r}"
        )
    return tuple(dict.fromkeys(out))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="experiment.py",
        description="The paper's phone experiment: call #A, #B and #C with arms of 2 to 9 joints.",
    )
    parser.add_argument(
        "--joints",
        type=parse_joints,
        default=tuple(JOINTS),
        help="joint counts to run, e.g. 2-9 (default) or 3,5",
    )
    parser.add_argument(
        "--vertices",
        type=int,
        default=None,
        help="roadmap vertices (default: each world's [roadmap] vertices)",
    )
    parser.add_argument(
        "--no-cache", action="store_true", help="build every roadmap anew (and do not store it)"
    )
    parser.add_argument("--markdown", action="store_true", help="print the table as markdown")
    parser.add_argument("--timeout", type=float, default=None, help="seconds per solve")
    parser.add_argument(
        "--max-horizon",
        type=int,
        default=MAX_HORIZON,
        help=f"longest plan tried (default {MAX_HORIZON}; the plans with motion have 17 "
        "actions, and an arm that cannot reach a button would search on for a long time)",
    )
    parser.add_argument("--progress", action="store_true", help="show roadmap progress on stderr")
    parser.add_argument("--write-readme", nargs="?", const=str(README), default=None,
                        metavar="FILE", help="write the markdown table into FILE (default: "
                        "README.md) between its experiment table markers")
    add_ray_options(parser, "every arm a Ray task, docs/ray.md")
    args = parser.parse_args(argv)
    if args.vertices is not None and args.vertices < 1:
        parser.error("--vertices must be at least 1")
    if args.write_readme is not None:
        try:  # refuse before the experiment runs, not after
            replace_block(Path(args.write_readme).read_text(encoding="utf-8"), "")
        except (OSError, ValueError) as error:
            parser.error(f"--write-readme: {error}")
    load_before = _load()
    from motion.quiet import silence_at_exit

    silence_at_exit()
    arm = functools.partial(
        run_arm,
        vertices=args.vertices,
        use_cache=not args.no_cache,
        timeout=args.timeout,
        max_horizon=args.max_horizon,
        progress=True if args.progress and args.ray is None else False,
    )
    if args.ray is None:
        rows = []
        for joints in args.joints:
            if sys.stderr.isatty():
                print(f"phone experiment: {joints} joints ...", file=sys.stderr, flush=True)
            rows.append(arm(joints))
    else:  # every arm a Ray task; progress and retries on this driver (sitcalc.tools.sweep)
        from sitcalc.tools.sweep import run_cases

        rows = [row for _, row in run_cases(arm, args.joints, ray=args.ray,
                                            workers=args.ray_workers, label="phone experiment",
                                            describe=lambda j: f"{j} joints")]
    print(format_table(rows, markdown=args.markdown))
    if args.write_readme is not None:
        command = "python examples/phone/experiment.py " + " ".join(
            a for a in (argv if argv is not None else sys.argv[1:]))
        made = (f"Made by `{command.strip()}` on {datetime.date.today().isoformat()} at "
                f"{_commit()}, load average {load_before} at the start and {_load()} at the "
                f"end ({os.cpu_count()} cores):")
        path = Path(args.write_readme)
        text = replace_block(path.read_text(encoding="utf-8"),
                             made + "\n\n" + format_table(rows, markdown=True))
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
        print(f"experiment.py: wrote the table into {path}", file=sys.stderr)
    return 1 if any(r.status == "error" for r in rows) else 0


def replace_block(text: str, block: str) -> str:
    """`text` with what stands between the marker lines BEGIN and END replaced by `block`
    (the markers and everything outside them kept). ValueError when the markers are missing,
    repeated or out of order."""
    lines = text.splitlines(keepends=True)
    begins = [i for i, line in enumerate(lines) if line.strip() == BEGIN]
    ends = [i for i, line in enumerate(lines) if line.strip() == END]
    if len(begins) != 1 or len(ends) != 1:
        raise ValueError(f"the file needs exactly one line {BEGIN!r} and one line {END!r} "
                         f"(found {len(begins)} and {len(ends)})")
    b, e = begins[0], ends[0]
    if e < b:
        raise ValueError(f"{END!r} comes before {BEGIN!r}")
    inner = block.strip("\n")
    middle = [inner + "\n"] if inner else []
    return "".join(lines[:b + 1] + middle + lines[e:])


def _load() -> str:
    try:
        return f"{os.getloadavg()[0]:.1f}"
    except OSError:  # pragma: no cover - no load average on this platform
        return "unknown"


def _commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(HERE), "rev-parse", "--short=12", "HEAD"],
                             capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return "an unknown commit"
    return out.stdout.strip() or "an unknown commit"


if __name__ == "__main__":
    sys.exit(main())
