"""The `cpmp` command line: a thin orchestrator over the pipeline stages.

Subcommands of this package: `check`, `compile`, `solve`, `query`, `translate`. Other packages
(the motion layer, the REPL) add theirs through the entry-point group `cpmp.commands`: each
entry point names `register(subparsers)`, which adds a subparser and sets `run=function(args)`.
`sitcalc` itself never imports them.

Exit codes: 0 plan found / query answered, 1 no plan (any other status), 2 any error in the
input or the command (message on stderr, no traceback).

Progress (stage lines, horizons, bars) goes to stderr, never stdout: live on a terminal,
plain lines otherwise, none with `--quiet` (`sitcalc.tools.progress`). Options after a `--` go to
clingo, as `--clingo-opt` does (`solve` and `plan`).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import errno
import gc
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from sitcalc.errors import CpmpError
from sitcalc.solving.result import QueryAnswer, Result, Stats, Status
from sitcalc.tools import progress
from sitcalc.tools.cli_options import (
    ALL_MODELS,
    EXIT_ERROR,
    EXIT_OK,
    CommandParser,
    UsageError,
    add_solve_options,
    check_all_readable,
    check_theory_files,
    clingo_options,
    count_argument,
    counted,
    error_json,
    expect_file,
    load_theory,
    print_json,
    print_result,
    remove_stale_plan_file,
    resolve_max_horizon,
    solve_options,
    solver_models,
    write_plan_files,
)

# the commands' shared options live in cli_options; the motion commands and tests read them
# here, with the commands themselves
__all__ = [
    "BUILTIN_COMMANDS",
    "HELP_FORMAT",
    "UsageError",
    "add_solve_options",
    "all_models_result",
    "build_parser",
    "clingo_options",
    "count_argument",
    "entry_points",
    "examples",
    "expect_file",
    "main",
    "print_result",
    "remove_stale_plan_file",
    "solver_models",
    "write_plan_files",
]

_LONGEST_ALARM = 10.0**8  # seconds: beyond this (or `inf`) the timer is not set at all


class _Deadline(Exception):
    """`--timeout` ran out while the theory was read and checked (pure Python work)."""


@contextlib.contextmanager
def _alarm(seconds: float | None) -> Iterator[None]:
    """Raise `_Deadline` in the main thread once `seconds` pass inside the block (SIGALRM;
    a no-op without a timeout, for one too long for a timer (`inf`), off the main thread,
    or where there is no SIGALRM)."""
    if (seconds is None or not seconds < _LONGEST_ALARM or not hasattr(signal, "setitimer")
            or threading.current_thread() is not threading.main_thread()):
        yield
        return

    def ring(signum: int, frame: object) -> None:
        raise _Deadline()

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, max(seconds, 1e-3))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


class _Stage:
    """What the command is doing, for errors that carry no position (RecursionError,
    MemoryError): `input` names the file or option, `doing` the stage."""

    input = ""
    doing = ""


@contextlib.contextmanager
def _stage(input_name: str, doing: str) -> Iterator[None]:
    saved = (_Stage.input, _Stage.doing)
    _Stage.input, _Stage.doing = input_name, doing
    try:
        yield
    finally:
        _Stage.input, _Stage.doing = saved


def _load_timed(paths: Sequence[str], timeout: float | None, started: float,
                noops: bool = True, goal_given: bool = False) -> Any:
    """Load the theory; None when `--timeout` ran out meanwhile."""
    with _stage(paths[0], "reading and checking the theory"):
        try:
            with _alarm(None if timeout is None else timeout - (time.perf_counter() - started)):
                return load_theory(paths, noops, goal_given)
        except _Deadline:
            return None


# --------------------------------------------------------------------------- commands


def run_check(args: argparse.Namespace) -> int:
    check_all_readable(args.files)
    check_theory_files(args.files, "check")
    theory = load_theory(args.files)
    if args.json:
        print_json({
            "ok": True,
            "sorts": len(theory.sorts),
            "fluents": len(theory.fluents),
            "actions": len(theory.actions),
        })
    else:
        sys.stdout.write(
            f"{theory.path}: ok ({counted(len(theory.sorts), 'sort')}, "
            f"{counted(len(theory.fluents), 'fluent')}, {counted(len(theory.actions), 'action')})\n"
        )
    return EXIT_OK


def run_compile(args: argparse.Namespace) -> int:
    from sitcalc import compile_text

    check_all_readable(args.files)
    check_theory_files(args.files, "compile")
    theory = load_theory(args.files, goal_given=args.goal is not None)
    text = compile_text(theory, args.goal)
    if args.output:
        write_output(args.output, text)
    else:
        sys.stdout.write(text)
    return EXIT_OK


def write_output(path: str, text: str) -> None:
    """`-o FILE`: write it, making its folder (`-o out/phone.lp` on a fresh clone)."""
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text, encoding="utf-8")
    except OSError as error:
        raise CpmpError(f"{path}: cannot write: {error.strerror or error}") from None


def _timeout_result(timeout: float, started: float, doing: str) -> Result:
    return Result(Status.TIMEOUT, stats=Stats(total_seconds=time.perf_counter() - started),
                  reason=f"time-out after {timeout:g} s while {doing}")

def run_solve(args: argparse.Namespace) -> int:
    from sitcalc import solve
    from sitcalc.solving.solver import parse_goal

    started = time.perf_counter()
    check_all_readable(args.files)
    check_theory_files(args.files, "solve")
    resolve_max_horizon(args)
    options = solve_options(args)
    reporter = progress.current()
    if reporter is not None and reporter.enabled and not args.factored:
        options["on_step"] = reporter.horizon
    theory = _load_timed(args.files, args.timeout, started, noops=args.min_horizon == 0,
                         goal_given=args.goal is not None)
    if theory is None:
        return print_result(_timeout_result(args.timeout, started, "reading and checking "
                                            "the theory"), args)
    goal = None
    if args.goal is not None:
        with _stage("--goal", "reading the goal"):
            goal = parse_goal(theory, args.goal)
    formatter: Callable[[tuple[str, ...]], list[str]] | None = None
    ipc: Callable[[tuple[str, ...]], list[str]] | None = None
    if args.plan_format == "ipc" and len(args.files) != 2:
        raise UsageError("--plan-format ipc needs a PDDL domain and problem")
    if len(args.files) == 2:
        from sitcalc import pddl

        def to_ipc(plan: tuple[str, ...]) -> list[str]:
            return list(pddl.plan_to_ipc(plan, theory))

        ipc = to_ipc
        if args.plan_format == "ipc":
            formatter = ipc

    if args.factored:
        from sitcalc.factored import solve_factored

        with _stage(args.files[0], "solving (factored)"):
            result = solve_factored(theory, goal, depth=args.depth,
                                    max_horizon=args.max_horizon, timeout=args.timeout,
                                    threads=args.threads, clingo_args=options["clingo_args"])
    elif len(args.files) == 2 and goal is None:
        from sitcalc import pddl

        # LM-cut (admissible) gives the first horizon unless --min-horizon is given, and its
        # landmarks become counting constraints (no plan is lost, short horizons fail fast);
        # without --min-horizon and with one model, plans of at most t steps let the search
        # skip horizons (docs/pddl.md, "Horizon schedule")
        if args.min_horizon == 0:
            del options["min_horizon"]
        with _stage(args.files[0], "compiling and solving"):
            result = pddl.solve_pddl(args.files[0], args.files[1], theory=theory,
                                     use_landmarks=not args.no_landmarks, started=started,
                                     **options)
    else:
        with _stage(args.files[0], "compiling and solving"):
            result = solve(theory, goal, started=started, **options)
    if result.status is Status.NO_PLAN_WITHIN_HORIZON and not args.max_horizon_given:
        result = dataclasses.replace(result, reason=f"{result.reason} (the default "
                                     f"--max-horizon {args.max_horizon}: raise it to look "
                                     "further)")
    result = all_models_result(result, args.models)
    if args.plan_file:
        plans = [list(ipc(p)) if ipc else list(p) for p in result.plans]
        if result.status is Status.PLAN_FOUND and plans:
            write_plan_files(args.plan_file, plans, ipc=len(args.files) == 2)
        else:
            remove_stale_plan_file(args.plan_file)
    return print_result(result, args, formatter=formatter)


def all_models_result(result: Result, models: int) -> Result:
    """With `--models 0`, say "all" where the solver's stats and reason show its count."""
    if models != 0:
        return result
    extra = tuple((k, 0 if k == "models_requested" else v) for k, v in result.stats.extra)
    reason = result.reason.replace(f" of {ALL_MODELS} plans", " plans (all were asked for)")
    return dataclasses.replace(result, stats=dataclasses.replace(result.stats, extra=extra),
                               reason=reason)


def run_query(args: argparse.Namespace) -> int:
    from sitcalc import query

    check_all_readable([args.theory])
    expect_file(args.theory, "theory", "cpmp query THEORY.sc QUERY")
    with _stage(args.theory, "reading and checking the theory"):
        theory = load_theory([args.theory])
    with _stage("the query", "answering the query"):
        answer = query(theory, args.query)
    if isinstance(answer, Result):
        return print_result(answer, args)
    assert isinstance(answer, QueryAnswer)
    if args.json:
        print_json(answer.to_json())
    else:
        line = "true" if answer.answer else "false"
        if answer.index is not None:
            line += f" (action {answer.index}, {answer.action}: {answer.reason})"
        elif answer.reason:
            line += f" ({answer.reason})"
        sys.stdout.write(line + "\n")
    return EXIT_OK


def run_translate(args: argparse.Namespace) -> int:
    from sitcalc import pddl

    check_all_readable([args.domain, args.problem])
    check_theory_files([args.domain, args.problem], "translate")
    text = pddl.translate(args.domain, args.problem)
    if args.output:
        write_output(args.output, text)
    else:
        sys.stdout.write(text)
    return EXIT_OK


# --------------------------------------------------------------------------- parser


def examples(*lines: str) -> str:
    """The epilog every subcommand's help ends with: `examples:` and the command lines."""
    return "examples:\n" + "\n".join(f"  {line}" for line in lines)


class HelpFormat(argparse.HelpFormatter):
    """Descriptions wrapped as usual; the examples that end every help kept line by line."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text.startswith("examples:"):
            return "".join(indent + line for line in text.splitlines(keepends=True))
        return super()._fill_text(text, width, indent)


HELP_FORMAT = HelpFormat


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The `cpmp` parser. With `command` (the word after `cpmp`), only the plugin of that
    name is loaded, and none for a built-in command: importing every plugin (the motion
    layer's among them) cost a fifth of a second on every call. Help and unknown commands
    load them all."""
    parser = CommandParser(prog="cpmp",
                     description="Situation Calculus planning with clingo, joined "
                     "to sampling-based motion planning (CPMP).",
                     formatter_class=HELP_FORMAT,
                     epilog=examples("cpmp solve examples/phone/phone.sc",
                                     "cpmp plan examples/phone/phone_motion.sc "
                                     "examples/phone/world.toml --out out/phone.json",
                                     "cpmp COMMAND --help"))
    from sitcalc import __version__

    parser.add_argument("--version", action="version", version=f"cpmp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=CommandParser)
    files_help = "THEORY.sc, or DOMAIN.pddl PROBLEM.pddl"

    p = sub.add_parser("check", help="parse and check a theory", formatter_class=HELP_FORMAT,
                       description="Parse and check a theory (or a PDDL task); errors are "
                                   "printed as file:line:column.",
                       epilog=examples("cpmp check examples/phone/phone.sc"))
    p.add_argument("files", nargs="+", metavar="FILE", help=files_help)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run_check)

    p = sub.add_parser("compile", help="print the theory compiled to ASP",
                       formatter_class=HELP_FORMAT,
                       description="Print the theory compiled to ASP (the parts base, step(t), "
                                   "check(t); docs/asp.md).",
                       epilog=examples("cpmp compile examples/phone/phone.sc -o out/phone.lp"))
    p.add_argument("files", nargs="+", metavar="FILE", help=files_help)
    p.add_argument("--goal", metavar="FORMULA", help="replace the file's goals")
    p.add_argument("-o", "--output", metavar="OUT.lp", help="write to OUT.lp, not stdout")
    p.set_defaults(run=run_compile)

    p = sub.add_parser("solve", help="find a shortest plan", formatter_class=HELP_FORMAT,
                       description="Find a shortest plan of a theory's goals (or of a PDDL "
                                   "task), horizon by horizon.",
                       epilog=examples("cpmp solve examples/phone/phone.sc",
                                       "cpmp solve examples/phone/phone.sc --models 0 --json",
                                       "cpmp solve DOMAIN.pddl PROBLEM.pddl --plan-file sas_plan",
                                       "cpmp solve examples/phone/phone.sc -- "
                                       "--configuration=crafty"))
    p.add_argument("files", nargs="+", metavar="FILE", help=files_help)
    add_solve_options(p, pddl=True)
    p.add_argument("--plan-format", choices=("sc", "ipc"), default="sc",
                   help="sc: status, horizon and the plan as .sc terms (default); ipc: only the "
                        "plan, as IPC '(move a b)' lines")
    p.add_argument("--factored", action="store_true",
                   help="FactoredPlan over a tree decomposition (plans may be longer)")
    p.add_argument("--depth", type=count_argument, default=2, metavar="N",
                   help="with --factored: interactions per node (default 2)")
    p.add_argument("--no-landmarks", action="store_true",
                   help="PDDL: no LM-cut landmark constraints (docs/pddl.md)")
    p.set_defaults(run=run_solve)

    p = sub.add_parser("query", help="projection, legality or planning query",
                       formatter_class=HELP_FORMAT,
                       description="Answer a projection (holds), legality (legal) or planning "
                                   "(a goal) query against a theory.",
                       epilog=examples("cpmp query examples/phone/phone.sc "
                                       "'legal(do([push(num_a)], s0))'",
                                       "cpmp query examples/phone/phone.sc "
                                       "'holds(pressed(num_a), do([push(num_a)], s0))'"))
    p.add_argument("theory", metavar="THEORY.sc", help="the theory file")
    p.add_argument("query", metavar="QUERY",
                   help="'holds(PHI, do([...], s0))' | 'legal(do([...], s0))' | a goal")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run_query)

    p = sub.add_parser("translate", help="translate PDDL into a .sc theory",
                       formatter_class=HELP_FORMAT,
                       description="Translate a PDDL domain and problem into a readable .sc "
                                   "theory (docs/pddl.md).",
                       epilog=examples("cpmp translate DOMAIN.pddl PROBLEM.pddl -o out/task.sc"))
    p.add_argument("domain", metavar="DOMAIN.pddl", help="the PDDL domain file")
    p.add_argument("problem", metavar="PROBLEM.pddl", help="the PDDL problem file")
    p.add_argument("-o", "--output", metavar="OUT.sc", help="write to OUT.sc, not stdout")
    p.set_defaults(run=run_translate)

    if command in sub.choices:  # a built-in command: no plugin is read
        return parser
    entries = sorted(entry_points(group="cpmp.commands"), key=lambda e: e.name)
    if any(entry.name == command for entry in entries):
        entries = [entry for entry in entries if entry.name == command]
    for entry in entries:
        try:
            register = entry.load()
        except Exception as error:  # a broken plugin must not break the other commands
            sys.stderr.write(f"cpmp: warning: command {entry.name!r} unavailable: {error}\n")
            continue
        register(sub)
    return parser


def entry_points(group: str) -> list[Any]:
    """The installed plugins of `group` (importlib.metadata, imported here: 10-15 ms that a
    built-in command does not pay)."""
    from importlib import metadata

    return list(metadata.entry_points(group=group))


EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports a Ctrl-C
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE: the reader of stdout went away (`| head -1`)


# The commands defined here (the others are plugins, `cpmp.commands`).
BUILTIN_COMMANDS = ("check", "compile", "solve", "query", "translate")


def main(argv: Sequence[str] | None = None) -> int:
    """Run `cpmp ARGV`; the exit code. Called without `argv` (the console script,
    `python -m sitcalc`), it is the process itself, and it leaves at once (`os._exit`, after
    flushing stdout and stderr) when a grounding that was timed out or interrupted still runs
    in clingo's worker thread, instead of waiting for it, and after a built-in command: these
    leave no file open and no `atexit` work but that wait, and the interpreter's teardown
    (freeing clingo's program and every module) took 13-27 ms of a 0.1-0.6 s `cpmp solve`.
    Plugins (the motion layer, the REPL) exit normally, unless the command used Ray
    (`cpmp roadmap --ray`, `cpmp plan --ray`): then the process leaves Ray first
    (`ray.shutdown`, which also stops a local instance it started) and then at once,
    without the teardown of Ray's, pybullet's and OMPL's modules (`_leave_ray`)."""
    words = list(sys.argv[1:] if argv is None else argv)
    if argv is None and words and words[0] in BUILTIN_COMMANDS:
        _batch_gc()
    code = _main(words)
    if argv is None:
        _flush()
        from sitcalc.solving.solver import grounding_in_progress

        if grounding_in_progress() or (words and words[0] in BUILTIN_COMMANDS) \
                or _leave_ray():
            _flush()
            os._exit(code)
    return code


def _leave_ray() -> bool:
    """Disconnect from Ray if this process is connected (the module is looked up, never
    imported: Ray stays optional); whether it was. After a Ray build Ray's shutdown takes
    about 0.3 s, and the interpreter's teardown that `os._exit` then skips (Ray's threads,
    pybullet, OMPL) took about 0.6 s more."""
    ray = sys.modules.get("ray")
    if ray is None or not ray.is_initialized():
        return False
    try:
        ray.shutdown()
    except Exception:  # noqa: BLE001 - the process leaves anyway; the cluster drops it
        pass
    return True


# Allocations between two young-generation collections of the cyclic garbage collector in a
# built-in command (Python's default: 700).
GC_YOUNG = 20_000


def _batch_gc() -> None:
    """Collect garbage less often in a one-shot process: the objects that exist by now (the
    modules imported, about 15,000) move to the permanent generation (`gc.freeze`), and a
    young collection waits for `GC_YOUNG` allocations. Garbage cycles are still collected;
    the AST, the theory and the compiled program, built of many small objects and kept to
    the end, are no longer walked over and over. `cpmp solve` on the IPC tasks spent
    3.5-4.5 ms of its run in 20-35 collections after this point, and none or one with it."""
    gc.freeze()
    _, older, oldest = gc.get_threshold()
    gc.set_threshold(GC_YOUNG, older, oldest)


def split_clingo_words(argv: list[str]) -> tuple[list[str], list[str]]:
    """`cpmp solve T.sc -- --configuration=crafty`: the words before the first `--`, and the
    words after it (clingo's options)."""
    if "--" not in argv:
        return argv, []
    at = argv.index("--")
    return argv[:at], argv[at + 1:]


def _main(argv: list[str]) -> int:
    argv, clingo_words = split_clingo_words(argv)
    wants_json = "--json" in argv
    try:
        try:
            parser = build_parser(argv[0] if argv and not argv[0].startswith("-") else None)
            args = parser.parse_args(argv)
            if not getattr(args, "run", None):
                parser.print_help(sys.stderr)
                return EXIT_ERROR
            if clingo_words:
                if not hasattr(args, "clingo_opt"):
                    raise UsageError(f"cpmp {args.command}: the words after '--' are options "
                                     "for clingo, which only solve and plan take")
                args.clingo_opt = [*args.clingo_opt, *clingo_words]
            reporter = progress.Reporter(args.command, progress.mode_of(args))
            with progress.activate(reporter):
                return int(args.run(args))
        except BrokenPipeError:
            raise
        except CpmpError as error:
            return _fail(error, wants_json)
        except KeyboardInterrupt:
            sys.stderr.write("cpmp: interrupted\n")
            if wants_json:
                print_json({"status": "ERROR", "error": {"message": "interrupted"},
                             "errors": [{"message": "interrupted"}]})
            return EXIT_INTERRUPTED
        except RecursionError:
            return _fail(CpmpError(_where() + "a formula or term nests too deeply to process "
                                   f"(deeper than Python's limit of {sys.getrecursionlimit()} "
                                   "levels)" + _doing()), wants_json)
        except MemoryError:
            return _fail(CpmpError(_where() + "out of memory" + _doing()), wants_json)
        except OSError as error:
            if isinstance(error, BrokenPipeError) or error.errno == errno.EPIPE:
                raise BrokenPipeError from None
            name = f"{error.filename}: " if error.filename else ""
            return _fail(CpmpError(f"{name}{error.strerror or error}"), wants_json)
        except Exception as error:  # a bug: say so in one line, traceback only on request
            if os.environ.get("CPMP_DEBUG"):
                import traceback

                traceback.print_exc()
            return _fail(CpmpError(f"internal error: {type(error).__name__}: {error}"),
                         wants_json)
    except BrokenPipeError:
        return _broken_pipe()


def _where() -> str:
    return f"{_Stage.input}: " if _Stage.input else ""


def _doing() -> str:
    return f" while {_Stage.doing}" if _Stage.doing else ""


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except BrokenPipeError:
            _broken_pipe()
        except (OSError, ValueError):
            pass


def _broken_pipe() -> int:
    """stdout's reader is gone: stop quietly (no message could reach it). Further writes,
    Python's own flush at exit included, go to /dev/null."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass
    return EXIT_BROKEN_PIPE


def _fail(error: CpmpError, wants_json: bool) -> int:
    sys.stderr.write(error.render() + "\n")
    if wants_json:
        print_json(error_json(error))
    return EXIT_ERROR


if __name__ == "__main__":
    raise SystemExit(main())
