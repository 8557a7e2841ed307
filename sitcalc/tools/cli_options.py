"""What the `cpmp` commands share (the motion commands too): exit codes, usage errors, argument
types, the solve options and clingo's, which file is which (theory, PDDL domain, problem,
world), loading a theory, printing a result (text or JSON) and writing plan files.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from sitcalc.errors import CheckErrors, CpmpError, SourceError, check_readable
from sitcalc.solving.result import Result, Status
from sitcalc.tools import progress

EXIT_OK = 0
EXIT_NO_PLAN = 1
EXIT_ERROR = 2


class UsageError(CpmpError):
    """A command-line usage error (bad option value, wrong number of files)."""


class CommandParser(argparse.ArgumentParser):
    """argparse that reports usage errors as `UsageError` (exit 2, our format)."""

    def error(self, message: str) -> Any:  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message}")


# --------------------------------------------------------------------------- helpers


def whole_number(minimum: int | None = None, maximum: int | None = None,
                 what: str = "a whole number") -> Callable[[str], int]:
    """An argparse type: an integer within [minimum, maximum] (either bound optional), its
    errors naming `what` was expected and the value given."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if maximum is not None and minimum is not None and not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(
                f"expected {what} from {minimum} to {maximum}, got {value}")
        if minimum is not None and value < minimum:
            raise argparse.ArgumentTypeError(f"expected a number >= {minimum}, got {value}")
        return value

    parse.__name__ = what.replace(" ", "_")
    return parse


_non_negative = whole_number(0)
# a whole number of at least 1 (`--vertices`, `--depth`, `--ray-workers`, `--threads`)
count_argument = whole_number(1)


# `--models N`: N >= 1 plans, or 0 for all (as clingo's `--models 0`)
_models = whole_number(0)


# `--models 0`: every plan of the shortest length (clingo's own 0; the solver takes a count)
ALL_MODELS = 2**31 - 1


def solver_models(models: int) -> int:
    """The count the solver is asked for: `ALL_MODELS` for 0."""
    return ALL_MODELS if models == 0 else models


def number_argument(what: str, *, zero: bool = False,
                    infinite: bool = False) -> Callable[[str], float]:
    """An argparse type: a number above 0 (at least 0 with `zero`), finite unless `infinite`
    (`inf` then means no bound), its errors naming `what` was expected."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if (math.isnan(value) or value < 0 or (value == 0 and not zero)
                or (math.isinf(value) and not infinite)):
            bound = ">= 0" if zero else "> 0"
            raise argparse.ArgumentTypeError(f"expected {what} {bound}, got {text}")
        return value

    parse.__name__ = what.replace(" ", "_")
    return parse


# `--timeout` (`inf`: none), `cpmp view --seconds`
seconds_argument = number_argument("a number of seconds", infinite=True)


def counted(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def print_json(data: Any) -> None:
    sys.stdout.write(json.dumps(data, indent=None, sort_keys=False) + "\n")
    sys.stdout.flush()


def _located(error: SourceError) -> dict[str, Any]:
    data: dict[str, Any] = {"message": error.message}
    if error.pos is not None:
        data.update(file=error.pos.file, line=error.pos.line, column=error.pos.column)
    return data


def error_json(error: BaseException) -> dict[str, Any]:
    """`{"status": "ERROR", "error": {...first error...}, "errors": [...all...]}`."""
    errors: list[dict[str, Any]]
    if isinstance(error, CheckErrors) and error.errors:
        errors = [_located(e) for e in error.errors]
    elif isinstance(error, SourceError):
        errors = [_located(error)]
    else:
        errors = [{"message": str(error)}]
    return {"status": "ERROR", "error": errors[0], "errors": errors}


def load_theory(paths: Sequence[str], noops: bool = True, goal_given: bool = False) -> Any:
    """Load a `.sc` theory, or a PDDL domain + problem pair (`pddl.load_pddl`). `noops=False`:
    with the action instances that change nothing or cannot help reach the goal, which a
    plan of at least `--min-horizon` steps may need. `goal_given`: the plan is for another
    goal than the problem's (`--goal`), so nothing that was read off the problem's goal is
    used: no symmetry breaking (objects interchangeable for that goal) and no relevance
    guards (instances that cannot help reach that goal)."""
    from sitcalc import load

    if len(paths) == 1:
        if paths[0].lower().endswith(".pddl"):
            raise UsageError(
                f"{paths[0]}: a PDDL domain needs its problem file too: "
                "cpmp solve DOMAIN.pddl PROBLEM.pddl"
            )
        return load(paths[0])
    if len(paths) == 2:
        from sitcalc import pddl

        return pddl.load_pddl(paths[0], paths[1], noops=noops, symmetry=not goal_given,
                              relevance=noops and not goal_given)
    raise UsageError(f"expected THEORY.sc or DOMAIN.pddl PROBLEM.pddl, got {len(paths)} files")


def check_all_readable(paths: Sequence[str]) -> None:
    for path in paths:
        check_readable(path, "PDDL file" if path.lower().endswith(".pddl") else "theory file")


# --------------------------------------------------------------------------- which file is which

_KIND_NAMES = {
    "theory": "a theory (.sc)",
    "world": "a world file (.toml)",
    "domain": "a PDDL domain",
    "problem": "a PDDL problem",
    "pddl": "a PDDL file",
    "trajectory": "a trajectory (.json)",
}
_PDDL_DEFINE = re.compile(r"\(\s*define\s*\(\s*(domain|problem)\b", re.IGNORECASE)


def file_kind(path: str) -> str | None:
    """What a command-line file is, by its name (and for PDDL by its `(define (domain|problem`):
    "theory", "world", "domain", "problem", "pddl" (undecided), "trajectory" or None."""
    lower = str(path).lower()
    if lower.endswith(".sc"):
        return "theory"
    if lower.endswith(".toml"):
        return "world"
    if lower.endswith(".json"):
        return "trajectory"
    if not lower.endswith(".pddl"):
        return None
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            head = handle.read(1 << 16)
    except OSError:
        return "pddl"
    text = "\n".join(line.split(";", 1)[0] for line in head.splitlines())
    found = _PDDL_DEFINE.search(text)
    return found.group(1).lower() if found else "pddl"


def expect_file(path: str, expected: str, usage: str) -> None:
    """A `UsageError` when `path` is plainly another kind of file than `expected` (a world
    where a theory belongs: arguments in the wrong order); `usage` shows the right call."""
    kind = file_kind(path)
    if kind is None or kind == expected or (kind == "pddl" and expected in ("domain", "problem")):
        return
    if expected == "pddl" and kind in ("domain", "problem"):
        return
    raise UsageError(f"{path}: {_KIND_NAMES[kind]} was given where {_KIND_NAMES[expected]} is "
                     f"expected: {usage}")


def check_theory_files(paths: Sequence[str], command: str) -> None:
    """The files of `check`, `compile` and `solve`: THEORY.sc, or DOMAIN.pddl PROBLEM.pddl."""
    kinds = [file_kind(p) for p in paths]
    usage = f"cpmp {command} THEORY.sc | cpmp {command} DOMAIN.pddl PROBLEM.pddl"
    if "world" in kinds:
        world = paths[kinds.index("world")]
        raise UsageError(f"{world}: a world file (.toml) was given where a theory is expected: "
                         f"{usage} (a theory with a world: cpmp plan THEORY.sc WORLD.toml)")
    if "trajectory" in kinds:
        traj = paths[kinds.index("trajectory")]
        raise UsageError(f"{traj}: a trajectory (.json) was given where a theory is expected: "
                         f"{usage} (cpmp view TRAJ.json shows a trajectory)")
    if len(paths) == 2:
        if kinds == ["problem", "domain"]:
            raise UsageError(f"{paths[0]}: the PDDL problem was given before its domain "
                             f"{paths[1]}: cpmp {command} DOMAIN.pddl PROBLEM.pddl")
        if "theory" in kinds:
            raise UsageError(f"{paths[kinds.index('theory')]}: a theory (.sc) is one file: "
                             f"{usage}")
        expect_file(paths[0], "domain", f"cpmp {command} DOMAIN.pddl PROBLEM.pddl")
        expect_file(paths[1], "problem", f"cpmp {command} DOMAIN.pddl PROBLEM.pddl")


def solve_options(args: argparse.Namespace) -> dict[str, Any]:
    if args.min_horizon > args.max_horizon:
        raise UsageError(
            f"--min-horizon {args.min_horizon} is larger than --max-horizon {args.max_horizon}"
        )
    return {
        "max_horizon": args.max_horizon,
        "min_horizon": args.min_horizon,
        "timeout": args.timeout,
        "models": solver_models(args.models),
        "threads": args.threads,
        "clingo_args": clingo_options(args),
    }


DEFAULT_MAX_HORIZON = 50


def add_solve_options(parser: argparse.ArgumentParser, pddl: bool = False) -> None:
    """The options shared by `solve`, `plan` and the REPL's planner (`pddl`: `solve`, whose
    PDDL search has its own default horizon, `resolve_max_horizon`)."""
    parser.add_argument("--goal", metavar="FORMULA", help="replace the file's goals")
    parser.add_argument("--plan-file", metavar="FILE",
                        help="write the plan alone to FILE, one action a line (PDDL: IPC "
                             "syntax with a '; cost = N (unit cost)' line, as Fast Downward's "
                             "sas_plan; with --models N > 1 FILE.1 .. FILE.N)")
    if pddl:
        parser.add_argument("--max-horizon", type=_non_negative, default=None, metavar="N",
                            help=f"the longest plan looked for (default "
                                 f"{DEFAULT_MAX_HORIZON}; PDDL without --goal, --min-horizon "
                                 "or --models: 200)")
    else:
        parser.add_argument("--max-horizon", type=_non_negative, default=DEFAULT_MAX_HORIZON,
                            metavar="N",
                            help=f"the longest plan looked for (default {DEFAULT_MAX_HORIZON})")
    parser.add_argument("--min-horizon", type=_non_negative, default=0, metavar="N",
                        help="plans at least this long (PDDL: also every horizon in turn)")
    parser.add_argument("--timeout", type=seconds_argument, default=None, metavar="S",
                        help="wall-clock seconds for the whole solve")
    parser.add_argument("--models", type=_models, default=1, metavar="N",
                        help="N different plans of the shortest length; 0: all of them "
                             "(default 1)")
    parser.add_argument("--threads", type=_threads, default=1, metavar="N",
                        help="clingo solver threads: N > 1 runs a portfolio of N "
                             "configurations, the first answer wins (default 1)")
    parser.add_argument("--clingo-opt", action="append", default=[], metavar="OPT",
                        dest="clingo_opt",
                        help="pass OPT to clingo, written with '=': "
                             "--clingo-opt=--configuration=crafty (repeat for more; all words "
                             "after a '--' go to clingo too)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    progress.add_progress_options(parser)


# clingo options cpmp sets itself: the solver's models, enumeration and projection
_OWN_CLINGO = ("-n", "--models", "-e", "--enum-mode", "--project", "--opt-mode")


def clingo_options(args: argparse.Namespace) -> list[str]:
    """The `--clingo-opt` values and the words after `--`; cpmp's own are refused."""
    options = list(getattr(args, "clingo_opt", None) or [])
    for option in options:
        name = option.split("=", 1)[0]
        if name in _OWN_CLINGO or (name.startswith("-n") and name[2:].isdigit()):
            own = "--models" if name in ("-n", "--models") or name.startswith("-n") else name
            hint = " (use cpmp's --models N)" if own == "--models" else ""
            raise UsageError(f"clingo option {option!r}: cpmp sets {own} itself{hint}")
        if not option.startswith("-"):
            raise UsageError(f"clingo option {option!r} is not an option (clingo options "
                             "start with '-'; files are not passed)")
    return options


def write_plan_files(path: str, plans: Sequence[Sequence[str]], ipc: bool) -> list[str]:
    """Write each plan to `path` (one plan) or `path.1 .. path.N` (several), one action a
    line; IPC plans end with Fast Downward's `; cost = N (unit cost)`. The files written."""
    names = [path] if len(plans) == 1 else [f"{path}.{k}" for k in range(1, len(plans) + 1)]
    for name, plan in zip(names, plans, strict=True):
        lines = [*plan, f"; cost = {len(plan)} (unit cost)"] if ipc else list(plan)
        target = Path(name)
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text("".join(f"{line}\n" for line in lines), encoding="utf-8")
        except OSError as error:
            raise CpmpError(f"{name}: cannot write the plan: {error.strerror or error}") from None
    return names


def remove_stale_plan_file(path: str) -> None:
    """No plan: a plan file of an earlier run must not pass for this run's (Fast Downward's
    driver deletes its plan files before a search too)."""
    with contextlib.suppress(FileNotFoundError, IsADirectoryError):
        Path(path).unlink()


def _threads(text: str) -> int:
    from sitcalc.solving.solver import MAX_THREADS

    value = count_argument(text)
    if value > MAX_THREADS:
        raise argparse.ArgumentTypeError(f"at most {MAX_THREADS} threads, not {value}")
    return value


def print_result(result: Result, args: argparse.Namespace, extra: dict[str, Any] | None = None,
                 formatter: Callable[[tuple[str, ...]], list[str]] | None = None) -> int:
    plans = [list(formatter(p)) if formatter else list(p) for p in result.plans]
    if args.json:
        data = result.to_json()
        if formatter is not None and plans:
            data["plan"] = plans[0]
            if "plans" in data:
                data["plans"] = plans
        if extra:
            data.update(extra)
        print_json(data)
    elif getattr(args, "plan_format", "sc") == "ipc":
        # the plan only, as the IPC planners print it; the rest goes to stderr
        out = sys.stdout
        if result.status is not Status.PLAN_FOUND:
            why = f": {result.reason}" if result.reason else ""
            sys.stderr.write(f"cpmp: {result.status.value}{why}\n")
        for number, plan in enumerate(plans, start=1):
            if len(plans) > 1:
                out.write(f"; plan {number}\n")
            for action in plan:
                out.write(f"{action}\n")
        out.flush()
    else:
        out = sys.stdout
        out.write(f"status: {result.status.value}\n")
        out.write(f"horizon: {result.horizon if result.horizon is not None else '-'}\n")
        if result.reason:
            out.write(f"reason: {result.reason}\n")
        for number, plan in enumerate(plans, start=1):
            if len(plans) > 1:
                out.write(f"plan {number}:\n")
            for action in plan:
                out.write(f"{action}\n")
        out.flush()
    return EXIT_OK if result.status is Status.PLAN_FOUND else EXIT_NO_PLAN



def resolve_max_horizon(args: argparse.Namespace) -> None:
    """`--max-horizon` not given: `pddl.MAX_HORIZON` (200) for a PDDL task searched with
    plans of at most t steps, which grounds no loop-freedom rules unless it tests for
    termination; else 50."""
    args.max_horizon_given = args.max_horizon is not None
    if args.max_horizon_given:
        return
    args.max_horizon = DEFAULT_MAX_HORIZON
    if (len(args.files) == 2 and args.goal is None and not args.factored
            and args.min_horizon == 0 and args.models == 1):
        from sitcalc import pddl  # the PDDL path imports it anyway

        args.max_horizon = pddl.MAX_HORIZON
