"""`cpmp repl [THEORY.sc] [WORLD.toml]`: an interactive session over the same engine.

What a line typed at the prompt can be (docs/repl.md has the full reference):

* a query, as in the language: `?- GOAL.` plans (shortest first), `?- holds(PHI, do([...],
  s0)).` and `?- legal(do([...], s0)).` answer true or false with the reason;
* a theory statement (`fluent f.`, `push(B) causes pressed(B).`, `initially ...`), added to
  the session's theory and checked like a file (`sitcalc.check.extend`); an error leaves the
  theory unchanged;
* a command: `:load`, `:reload`, `:world`, `:horizon`, `:step`, `:models`, `:next`,
  `:solve`, `:show`, `:program`, `:stats`, `:time`, `:help`, `:quit`.

A statement or query may run over several lines: input is collected until a line ends with
`.` (outside comments). Errors name `<input>:LINE:COLUMN` (LINE counts the lines read in this
session) and show the typed line with a caret.

Plan queries keep their clingo control: the solver's `IncrementalPlanner` holds the grounded
program of the current `?- GOAL.` (its horizon loop and termination tests, not a copy of
them), so that `:step` grounds only `step(t+1)`/`check(t+1)` and solves again, and `:next`
blocks the plans already shown and solves again on the same control. Projection and
legality queries go through the queries module, exactly as `cpmp query` does.

Ctrl-C during a solve cancels clingo's solve handle and returns to the prompt; the session
(theory, grounded program) is kept. On a terminal, prompt_toolkit gives line editing,
history (`$CPMP_HISTORY`, default `~/.cache/cpmp/repl_history`) and tab completion; when
stdin is not a terminal, lines are read plainly, with no prompt and no escape codes.
"""

from __future__ import annotations

import argparse
import difflib
import io
import os
import re
import shlex
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from importlib.metadata import entry_points
from types import ModuleType
from typing import Any, Protocol, TextIO

from sitcalc.check.theory import Theory
from sitcalc.errors import CheckErrors, CpmpError, SourceError, check_readable
from sitcalc.frozen import frozen
from sitcalc.language.ast import Formula, HoldsQuery, LegalQuery, PlanQuery, Statement
from sitcalc.solving.result import QueryAnswer, Result
from sitcalc.solving.solver import IncrementalPlanner, goal_formula
from sitcalc.tools.cli_options import count_argument, whole_number
from sitcalc.tools.repl_input import (
    EXIT_ERROR,
    INPUT,
    PlainReader,
    Reader,
    TerminalReader,
    history_path,
    read_loop,
)
from sitcalc.tools.repl_text import (
    answer_line,
    name_lines,
    plural,
    ranges_text,
    result_lines,
    strip_comments,
    theory_lines,
)

__all__ = [
    "INPUT",
    "Interrupted",
    "Repl",
    "World",
    "add_arguments",
    "history_path",
    "main",
    "open_world_plugin",
    "planner_for",
    "register",
    "run",
]


WORLD_GROUP = "cpmp.repl_world"


# --------------------------------------------------------------------------- engine modules


def _queries() -> ModuleType:
    from sitcalc.solving import queries

    return queries


# --------------------------------------------------------------------------- the planner


class Interrupted(Exception):
    """Ctrl-C stopped an operation on the current query: a solve at `horizon` (the planner
    stays usable), or, with `horizon` None, grounding (the query was dropped)."""

    def __init__(self, horizon: int | None) -> None:
        super().__init__(f"interrupted at horizon {horizon}" if horizon is not None
                         else "interrupted (the current query was dropped)")
        self.horizon = horizon


def planner_for(theory: Theory, goal: Formula, *, clingo_args: Sequence[str] = ()
                ) -> IncrementalPlanner:
    """The planner of one `?- GOAL.`: the theory compiled with GOAL on the solver's
    `IncrementalPlanner` (its horizon loop and termination tests, kept across `:step` and
    `:next`), with the static-goal test on."""
    from sitcalc.compile import compile_theory

    program = compile_theory(theory, goal)
    return IncrementalPlanner(program, theory, goal=goal, clingo_args=clingo_args)


# --------------------------------------------------------------------------- worlds


class World(Protocol):
    """What a `cpmp.repl_world` plug-in's `open_world(theory, path)` returns."""

    def plan(self, goal: Formula, **options: Any) -> Result: ...

    def describe(self) -> str: ...


WorldOpener = Callable[[Theory, str], World]


def open_world_plugin() -> WorldOpener:
    """The `world` entry point of the group `cpmp.repl_world` (the motion package's)."""
    found = [e for e in entry_points(group=WORLD_GROUP) if e.name == "world"]
    if not found:
        raise CpmpError("the motion extra is not installed: :world needs the plug-in "
                        f"'world' in the entry-point group {WORLD_GROUP} "
                        "(pip install 'cpmp[motion]')")
    try:
        opener: WorldOpener = found[0].load()
    except Exception as error:
        raise CpmpError(f"the world plug-in {found[0].value} cannot be loaded: "
                        f"{type(error).__name__}: {error}") from None
    return opener


# --------------------------------------------------------------------------- the session

_KEYWORDS = ("holds", "legal", "do", "s0", "forall", "exists", "true", "false", "initially",
             "always", "goal", "causes", "if", "in", "poss", "sort", "fluent", "action",
             "rigid", "shared", "include")


@frozen
class _Command:
    name: str
    usage: str
    help: str
    run: Callable[[Repl, list[str]], None]


class _Quit(Exception):
    pass


class Repl:
    """The state of one session and the handling of each complete input.

    `execute(text, line)` handles one input (a command, a query or statements) whose first
    line is line `line` of the session; it returns False when it reported an error. Output
    goes to `out`, errors to `err`.
    """

    def __init__(self, out: TextIO, err: TextIO, *, max_horizon: int = 50, models: int = 1,
                 world_opener: WorldOpener | None = None) -> None:
        from sitcalc.check import check
        from sitcalc.language.parse import parse_text

        self.out = out
        self.err = err
        self.theory: Theory = check(parse_text("", "<empty>"))
        self.theory_path: str | None = None
        self.typed: list[Statement] = []  # statements added at the prompt (for :reload)
        self.lines: list[str] = []  # every line read, for error lines
        self.horizon: int | None = None  # None: auto
        self.max_horizon = max_horizon
        self.default_max_horizon = max_horizon  # what `:horizon auto` comes back to
        self.models = models
        self.timing = False
        self.world: World | None = None
        self.world_path: str | None = None
        self._world_opener = world_opener
        self.planner: IncrementalPlanner | None = None
        self.query_text: str | None = None
        self.last: Result | None = None
        self.quit = False
        self.commands = {c.name: c for c in _COMMANDS}

    # ---- output

    def say(self, *lines: str) -> None:
        for line in lines:
            self.out.write(line + "\n")
        self.out.flush()

    def complain(self, text: str) -> None:
        self.err.write(text.rstrip("\n") + "\n")
        self.err.flush()

    def _render(self, error: CpmpError) -> str:
        items = error.errors if isinstance(error, CheckErrors) else (error,)
        for item in items:
            if (isinstance(item, SourceError) and item.pos is not None
                    and item.pos.file == INPUT and 1 <= item.pos.line <= len(self.lines)):
                item.line_text = self.lines[item.pos.line - 1].expandtabs(1)
        if isinstance(error, CheckErrors):
            return "\n".join(item.render() for item in error.errors)
        return error.render()

    # ---- input

    def read_line(self, line: str) -> int:
        """Record a line read; its number in the session."""
        self.lines.append(line.rstrip("\n"))
        return len(self.lines)

    def _padded(self, text: str, first: int) -> str:
        return "\n" * (first - 1) + text

    def execute(self, text: str, first: int = 1) -> bool:
        """Handle one complete input; False if it reported an error."""
        start = time.perf_counter()
        code = strip_comments(text).strip()
        if not code:
            return True
        timed = not code.startswith(":t")
        try:
            if code.startswith(":"):
                self._command(code)
            elif code.startswith("?-"):
                self._query(self._padded(text, first))
            else:
                self._statements(self._padded(text, first))
            return True
        except _Quit:
            self.quit = True
            return True
        except Interrupted as stop:
            self.say(str(stop))
            return True
        except KeyboardInterrupt:
            self.say("interrupted")
            return True
        except CpmpError as error:
            self.complain(self._render(error))
            return False
        except RecursionError:
            self.complain("error: input nests too deeply to process")
            return False
        except OSError as error:
            self.complain(f"error: {error.filename or ''}: {error.strerror or error}")
            return False
        except Exception as error:  # a bug: one line, the session goes on
            if os.environ.get("CPMP_DEBUG"):
                traceback.print_exc(file=self.err)
            self.complain(f"error: internal error: {type(error).__name__}: {error}")
            return False
        finally:
            if self.timing and timed:
                self.say(f"time: {time.perf_counter() - start:.3f} s")

    # ---- statements

    def _statements(self, text: str) -> None:
        from sitcalc.check import extend
        from sitcalc.language.parse import parse_statements

        statements = parse_statements(text, INPUT)
        if not statements:
            return
        theory = extend(self.theory, statements, sources=((INPUT, "\n".join(self.lines)),))
        self._set_theory(theory)
        self.typed.extend(statements)
        self.say("ok")

    def _set_theory(self, theory: Theory) -> None:
        self.theory = theory
        self.planner = None
        self.query_text = None
        if self.world is not None and self.world_path is not None:
            try:
                self.world = self._opener()(theory, self.world_path)
            except CpmpError as error:
                self.world = None
                self.complain(self._render(error))
                self.complain(f"the world {self.world_path} was unloaded")
                self.world_path = None

    # ---- queries

    def _query(self, text: str) -> None:
        from sitcalc.check import check_formula
        from sitcalc.language.parse import parse_query

        parsed = parse_query(text, INPUT)
        if isinstance(parsed, PlanQuery):
            goal = check_formula(self.theory, parsed.goal, where="goal", text=text)
            self._plan(goal, " ".join(text.split()))
            return
        assert isinstance(parsed, HoldsQuery | LegalQuery)
        answer = _queries().query(self.theory, parsed)
        assert isinstance(answer, QueryAnswer)
        self.say(answer_line(answer))

    def _plan(self, goal: Formula, shown: str) -> None:
        self.planner = None
        self.query_text = shown
        self.last = None  # until this query answers (an interrupted one never does)
        if self.world is not None:
            if self.horizon is None:
                options = {"max_horizon": self.max_horizon, "min_horizon": 0}
            else:
                options = {"max_horizon": self.horizon, "min_horizon": self.horizon}
            result = self.world.plan(goal, models=self.models, **options)
            self.last = result
            self.say(*result_lines(result))
            return
        planner = planner_for(self.theory, goal)
        self.planner = planner
        horizon, models = self.horizon, self.models
        if horizon is None:
            self._run(planner, lambda: planner.search(self.max_horizon, models=models))
        else:
            self._run(planner, lambda: planner.solve_at(horizon, models=models))

    def _run(self, planner: IncrementalPlanner, operation: Callable[[], Result]) -> None:
        try:
            result = operation()
        except KeyboardInterrupt:
            if planner.interrupted is not None:  # a cancelled solve: the planner is usable
                raise Interrupted(planner.interrupted) from None
            if self.planner is planner:  # cut elsewhere (grounding): its state is unknown
                self.planner = None
            raise Interrupted(None) from None
        self.last = result
        self.say(*result_lines(result))

    def _current(self, what: str) -> IncrementalPlanner:
        if self.world is not None and self.planner is None:
            raise CpmpError(f":{what} works on the theory's grounded program; with a world "
                            "loaded, ?- queries are planned by the world (:world off to "
                            "plan on the theory alone)")
        if self.planner is None:
            raise CpmpError(f":{what} needs a current plan query: type ?- GOAL. first")
        return self.planner

    # ---- commands

    def _command(self, line: str) -> None:
        try:
            words = shlex.split(line)
        except ValueError as error:
            raise CpmpError(f"cannot read the command: {error}") from None
        name = words[0][1:]
        command = self.commands.get(_ALIASES.get(name, name))
        if command is None:
            matches = [c for c in self.commands if c.startswith(name)] if name else []
            if len(matches) == 1:
                command = self.commands[matches[0]]
            elif matches:
                raise CpmpError(f"ambiguous command :{name}: "
                                + ", ".join(f":{m}" for m in sorted(matches)))
            else:
                close = difflib.get_close_matches(name, list(self.commands), n=1)
                hint = f"; did you mean :{close[0]}?" if close else "; :help lists them"
                raise CpmpError(f"unknown command :{name}{hint}")
        command.run(self, words[1:])

    def _opener(self) -> WorldOpener:
        return self._world_opener if self._world_opener is not None else open_world_plugin()

    def load(self, path: str) -> None:
        from sitcalc import load

        check_readable(path)
        theory = load(path)
        self.theory_path = path
        self.typed = []
        self._set_theory(theory)
        self.say(f"loaded {path}: {self._summary(theory)}")

    def open_world(self, path: str) -> None:
        opener = self._opener()
        check_readable(path, "world file")
        try:
            world = opener(self.theory, path)
        except CpmpError:
            raise
        except Exception as error:
            raise CpmpError(f"the world plug-in failed on {path}: "
                            f"{type(error).__name__}: {error}") from None
        self.world = world
        self.world_path = path
        self.planner = None
        self.say(world.describe())

    @staticmethod
    def _summary(theory: Theory) -> str:
        return (f"{plural(len(theory.sorts), 'sort')}, {plural(len(theory.fluents), 'fluent')}, "
                f"{plural(len(theory.actions), 'action')}")

    def symbols(self) -> list[str]:
        """The names completion offers: the theory's sorts, symbols, constants, keywords."""
        names = {name for name, _ in self.theory.sorts}
        names.update(s.name for s in self.theory.symbols)
        names.update(self.theory.constants)
        names.update(_KEYWORDS)
        return sorted(names)

    def completions(self, text: str) -> list[str]:
        """Completions of the last word of `text` (commands after ':', else symbols)."""
        stripped = text.lstrip()
        if stripped.startswith(":") and " " not in stripped:
            return [f":{c}" for c in sorted(self.commands) if f":{c}".startswith(stripped)]
        if stripped.startswith(":"):
            command = stripped.split()[0][1:]
            word = "" if stripped.endswith(" ") else stripped.split()[-1]
            if command == "horizon":
                return [w for w in ("auto",) if w.startswith(word)]
            if command == "time":
                return [w for w in ("on", "off") if w.startswith(word)]
            if command == "world":
                return [w for w in ("off",) if w.startswith(word)]
            if command != "show":
                return []
        else:
            match = re.search(r"[A-Za-z0-9_]*$", text)
            word = match.group() if match else ""
        if not word:
            return []
        return [name for name in self.symbols() if name.startswith(word) and name != word]

    @staticmethod
    def path_completions(arg: str) -> list[str]:
        """Completions of the file name `arg` (as typed, `~` expanded): the entries of its
        directory that start with its last part, directories with a trailing `/` so that
        the next Tab goes on inside them; hidden ones only when the part starts with `.`."""
        head, part = os.path.split(arg)
        where = os.path.expanduser(head) or "."
        try:
            names = sorted(os.listdir(where))
        except OSError:
            return []
        out = []
        for name in names:
            if not name.startswith(part) or (name.startswith(".") and not part.startswith(".")):
                continue
            slash = "/" if os.path.isdir(os.path.join(where, name)) else ""
            out.append(os.path.join(head, name) + slash)
        return out

    # the command implementations

    def cmd_load(self, args: list[str]) -> None:
        if len(args) != 1:
            raise CpmpError("usage: :load FILE")
        self.load(args[0])

    def cmd_reload(self, args: list[str]) -> None:
        from sitcalc import load
        from sitcalc.check import extend

        if args:
            raise CpmpError("usage: :reload")
        if self.theory_path is None:
            raise CpmpError("no theory file to reload: :load FILE first")
        theory = load(self.theory_path)
        if self.typed:
            theory = extend(theory, tuple(self.typed), sources=((INPUT, "\n".join(self.lines)),))
        self._set_theory(theory)
        extra = f" and {plural(len(self.typed), 'typed statement')}" if self.typed else ""
        self.say(f"reloaded {self.theory_path}{extra}: {self._summary(theory)}")

    def cmd_world(self, args: list[str]) -> None:
        if not args:
            self.say(self.world.describe() if self.world is not None else "no world loaded")
            return
        if len(args) != 1:
            raise CpmpError("usage: :world FILE | :world off")
        if args[0] == "off":
            self.world = None
            self.world_path = None
            self.say("world unloaded")
            return
        self.open_world(args[0])

    def cmd_horizon(self, args: list[str]) -> None:
        if len(args) > 2 or (len(args) == 2 and args[0] != "auto"):
            raise CpmpError("usage: :horizon N | :horizon auto [MAX]")
        if args and args[0] == "auto":
            self.max_horizon = (_number(args[1], "the maximum horizon") if len(args) == 2
                                else self.default_max_horizon)
            self.horizon = None
        elif args:
            self.horizon = _number(args[0], "the horizon")
        if self.horizon is None:
            self.say(f"horizon: auto (0..{self.max_horizon})")
        else:
            self.say(f"horizon: {self.horizon} (fixed)")

    def cmd_models(self, args: list[str]) -> None:
        if len(args) > 1:
            raise CpmpError("usage: :models N")
        if args:
            models = _number(args[0], "the number of models")
            if models < 1:
                raise CpmpError("the number of models must be at least 1")
            self.models = models
        self.say(f"models: {self.models}")

    def cmd_step(self, args: list[str]) -> None:
        if args:
            raise CpmpError("usage: :step")
        planner = self._current("step")
        self._run(planner, lambda: planner.step(models=self.models))

    def cmd_next(self, args: list[str]) -> None:
        if args:
            raise CpmpError("usage: :next")
        planner = self._current("next")
        self._run(planner, lambda: planner.next_plan(models=self.models))

    def cmd_solve(self, args: list[str]) -> None:
        if args:
            raise CpmpError("usage: :solve")
        goal = goal_formula(self.theory)
        self._plan(goal, "(the theory's goals)")

    def cmd_show(self, args: list[str]) -> None:
        if len(args) > 1:
            raise CpmpError("usage: :show [NAME]")
        self.say(*(name_lines(self.theory, args[0]) if args else theory_lines(self.theory)))

    def cmd_program(self, args: list[str]) -> None:
        if args:
            raise CpmpError("usage: :program")
        if self.planner is not None:
            text = self.planner.program.text()
        else:
            from sitcalc import compile_text

            text = compile_text(self.theory)
        self.out.write(text if text.endswith("\n") else text + "\n")
        self.out.flush()

    def cmd_stats(self, args: list[str]) -> None:
        if args:
            raise CpmpError("usage: :stats")
        theory = self.theory
        where = self.theory_path or "(no file)"
        lines = [f"theory: {where}: {self._summary(theory)}, "
                 f"{plural(len(self.typed), 'typed statement')}"]
        planner = self.planner
        if self.query_text is not None:
            lines.append(f"query: {self.query_text}")
        if self.last is not None and self.query_text is not None:
            result = self.last
            at = f" at horizon {result.horizon}" if result.horizon is not None else ""
            lines.append(f"status: {result.status.value}{at}")
        elif self.query_text is not None:
            lines.append("status: none (the query was interrupted or failed)")
        if planner is not None:
            steps = planner.grounded_steps
            parts = ["base"]
            if steps:
                parts.append(f"step({ranges_text(range(1, steps + 1))})")
            if planner.grounded_checks:
                parts.append(f"check({ranges_text(planner.grounded_checks)})")
            lines.append("grounded: " + ", ".join(parts))
            lines.append(f"ground calls: {planner.ground_calls}")
            lines.append(f"solve calls: {planner.solve_calls}")
            if planner.plans:
                lines.append(f"plans shown at horizon {planner.horizon}: {len(planner.plans)}")
            rules, atoms = planner.session.size()
            lines.append(f"ground rules: {rules}")
            lines.append(f"atoms: {atoms}")
            if self.timing:
                lines.append(f"ground seconds: {planner.ground_seconds:.3f}")
                lines.append(f"solve seconds: {planner.solve_seconds:.3f}")
        elif self.last is not None and self.query_text is not None:
            stats = self.last.stats
            lines.append(f"ground rules: {stats.ground_rules}")
            lines.append(f"atoms: {stats.atoms}")
            if self.timing:
                lines.append(f"total seconds: {stats.total_seconds:.3f}")
        horizon = "auto" if self.horizon is None else f"{self.horizon} (fixed)"
        lines.append(f"settings: horizon {horizon}, max horizon {self.max_horizon}, "
                     f"models {self.models}, timing {'on' if self.timing else 'off'}"
                     + (f", world {self.world_path}" if self.world is not None else ""))
        self.say(*lines)

    def cmd_time(self, args: list[str]) -> None:
        if len(args) > 1 or (args and args[0] not in ("on", "off")):
            raise CpmpError("usage: :time [on|off]")
        self.timing = (not self.timing) if not args else args[0] == "on"
        self.say(f"timing: {'on' if self.timing else 'off'}")

    def cmd_help(self, args: list[str]) -> None:
        width = max(len(c.usage) for c in _COMMANDS)
        lines = [
            "?- GOAL.                       plan: a shortest plan for GOAL",
            "?- holds(PHI, do([...], s0)).  projection: true or false",
            "?- legal(do([...], s0)).       executability, naming the first failing action",
            "a statement (fluent f. ...)    add it to the session's theory",
            "",
        ]
        lines.extend(f"{c.usage.ljust(width)}  {c.help}" for c in _COMMANDS)
        lines.append("")
        lines.append("Commands may be abbreviated (:q, :h). Ctrl-C stops a solve; Ctrl-D quits.")
        self.say(*lines)

    def cmd_quit(self, args: list[str]) -> None:
        raise _Quit()


def _number(text: str, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise CpmpError(f"{what} must be a whole number, not {text!r}") from None
    if value < 0:
        raise CpmpError(f"{what} must be >= 0, not {value}")
    return value


_ALIASES = {"h": "help", "?": "help", "q": "quit", "exit": "quit"}

_COMMANDS = (
    _Command("load", ":load FILE", "load a theory file (replaces the session's theory)",
             Repl.cmd_load),
    _Command("reload", ":reload", "read the file again and re-add the typed statements",
             Repl.cmd_reload),
    _Command("world", ":world [FILE|off]", "load a world (motion plug-in), show it, unload it",
             Repl.cmd_world),
    _Command("horizon", ":horizon [N|auto [MAX]]", "plan only at exactly N steps, or 0..MAX",
             Repl.cmd_horizon),
    _Command("step", ":step", "one more horizon on the current query (same ground program)",
             Repl.cmd_step),
    _Command("models", ":models [N]", "plans to find in each solve", Repl.cmd_models),
    _Command("next", ":next", "the next plans of the same length", Repl.cmd_next),
    _Command("solve", ":solve", "plan for the theory's own goals", Repl.cmd_solve),
    _Command("show", ":show [NAME]", "the declarations, or one symbol and its axioms",
             Repl.cmd_show),
    _Command("program", ":program", "the compiled ASP program (of the current query)",
             Repl.cmd_program),
    _Command("stats", ":stats", "grounding and solving statistics", Repl.cmd_stats),
    _Command("time", ":time [on|off]", "toggle timing output", Repl.cmd_time),
    _Command("help", ":help", "this text", Repl.cmd_help),
    _Command("quit", ":quit", "leave (so does Ctrl-D)", Repl.cmd_quit),
)


# --------------------------------------------------------------------------- command line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("theory", nargs="?", metavar="THEORY.sc", help="the theory to start with")
    parser.add_argument("world", nargs="?", metavar="WORLD.toml",
                        help="a world for the motion plug-in (like :world)")
    parser.add_argument("--max-horizon", type=whole_number(0), default=50, metavar="N",
                        help="largest horizon of ?- queries in auto mode (default 50)")
    parser.add_argument("--horizon", type=whole_number(0), default=None, metavar="N",
                        help="plan only at exactly N steps (like :horizon N)")
    parser.add_argument("--models", type=count_argument, default=1, metavar="N",
                        help="plans to find in each solve (like :models N)")
    parser.add_argument("--strict", action="store_true",
                        help="stop at the first error, with exit code 2 (for scripts)")
    parser.add_argument("--plain", action="store_true",
                        help="read plain lines even on a terminal (no line editing)")


def register(subparsers: Any) -> None:
    """Add `cpmp repl` (the `cpmp.commands` entry point names this function)."""
    from sitcalc.tools.cli import HELP_FORMAT, examples

    parser = subparsers.add_parser(
        "repl", help="interactive session: queries, statements and :commands",
        description="An interactive session over the sitcalc engine. :help lists the "
                    "commands.", formatter_class=HELP_FORMAT,
        epilog=examples("cpmp repl examples/phone/phone.sc",
                        "cpmp repl examples/glasshouse/glasshouse.sc "
                        "examples/glasshouse/world.toml"))
    add_arguments(parser)
    parser.set_defaults(run=run)


def _interactive(stdin: TextIO, stdout: TextIO, plain: bool) -> bool:
    if plain or stdin is not sys.stdin or stdout is not sys.stdout:
        return False
    try:
        if not (stdin.isatty() and stdout.isatty()):
            return False
    except (AttributeError, ValueError):
        return False
    try:
        import prompt_toolkit  # noqa: F401
    except ImportError:
        return False
    return True


def run(args: argparse.Namespace, *, stdin: TextIO | None = None, stdout: TextIO | None = None,
        stderr: TextIO | None = None, world_opener: WorldOpener | None = None) -> int:
    """Run a session (the `run` of `cpmp repl`). Exit code 0 at EOF or `:quit`; with
    `--strict`, 2 at the first error (a bad theory or world on the command line included)."""
    stdin = stdin if stdin is not None else sys.stdin
    stdout = stdout if stdout is not None else sys.stdout
    stderr = stderr if stderr is not None else sys.stderr
    repl = Repl(stdout, stderr, max_horizon=args.max_horizon, models=args.models,
                world_opener=world_opener)
    repl.horizon = args.horizon
    interactive = _interactive(stdin, stdout, args.plain)
    if interactive:
        repl.say("cpmp repl: ?- GOAL. plans, :help lists the commands, Ctrl-D quits")
    if args.theory is not None:
        if not _startup(repl, lambda: repl.load(args.theory), interactive) and args.strict:
            return EXIT_ERROR
        repl.theory_path = args.theory  # :reload tries again after a fix
    if args.world is not None:
        if not _startup(repl, lambda: repl.open_world(args.world), interactive) and args.strict:
            return EXIT_ERROR
    reader: Reader = TerminalReader(repl) if interactive else PlainReader(stdin)
    return read_loop(repl, reader, args.strict, interactive)


def _startup(repl: Repl, action: Callable[[], None], interactive: bool) -> bool:
    out = repl.out
    if not interactive:  # scripts see only the answers to their own lines
        repl.out = io.StringIO()
    try:
        action()
        return True
    except CpmpError as error:
        repl.complain(repl._render(error))
        return False
    finally:
        repl.out = out


def main(argv: Sequence[str] | None = None, *, stdin: TextIO | None = None,
         stdout: TextIO | None = None, stderr: TextIO | None = None,
         world_opener: WorldOpener | None = None) -> int:
    """`cpmp repl` as a function (tests pass streams; `world_opener` replaces the plug-in)."""
    parser = argparse.ArgumentParser(prog="cpmp repl")
    add_arguments(parser)
    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    except SystemExit as stop:
        return int(stop.code or 0)
    return run(args, stdin=stdin, stdout=stdout, stderr=stderr, world_opener=world_opener)


if __name__ == "__main__":
    raise SystemExit(main())
