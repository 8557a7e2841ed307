"""The code blocks of README.md and docs/*.md, run as they stand, so that a snippet cannot rot.

What runs is decided by each fenced block's info string (docs/CONTRIBUTING-HELPERS.md,
"Snippets in the docs"): its first word is the language, the other words are flags.

    ```console       `$ cmd` lines run in bash; the lines under a command are its expected
                     output: stdout, or stdout followed by stderr; `...` alone on a line
                     stands for any lines (also none), `...` inside a line for any text
    ```sh            every command runs and must exit 0 (a line ending in `\\` goes on)
    ```python        runs in a fresh namespace
    ```pycon         a doctest (`>>>` lines and their output, `...` elides text)
    ```sc            a whole theory: it must load (`sitcalc.load`) without an error

    flags:  notest        shown, not run
            slow          run only in the slow suite (`pytest -m slow`)
            continuation  (python, pycon) run in the namespace the previous python or
                          pycon block of the file left
            error         (sc) the theory must fail to load with a located error
            file=NAME     the block's text is written to NAME before anything after it runs
                          (any language; sc blocks are then loaded from there)
            exit=N        (console, sh) the commands exit with status N instead of 0

Every other block (```text, ```toml, ```lp, no info string, ...) is not run, unless it has
`file=NAME`. Each Markdown file gets a scratch directory that looks like the repository's root
(its top-level entries are linked in), so `examples/phone/phone.sc` resolves as it does for
a reader in a clone, while files the snippets write (`--out`, `file=`) land in the scratch
directory. Commands run with the tested interpreter's `bin/` first on PATH (its `cpmp` and
`python3`) and the session's roadmap cache (tests/conftest.py), so the small roadmaps of
the motion tests are built once.
"""

from __future__ import annotations

import doctest
import io
import os
import re
import shlex
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md")])
RUN = {"console", "sh", "python", "pycon", "sc"}
FLAGS = {"notest", "slow", "continuation", "error"}
KEYED = {"file", "exit"}
COMMAND_TIMEOUT = 600  # seconds: a hang is a failure, not a stuck suite

pytestmark = pytest.mark.usefixtures("cache_dir")


@dataclass(frozen=True)
class Block:
    doc: Path
    line: int  # of the opening fence, from 1
    lang: str
    flags: frozenset[str]
    options: tuple[tuple[str, str], ...]
    text: str

    def option(self, key: str) -> str | None:
        return dict(self.options).get(key)

    @property
    def where(self) -> str:
        return f"{self.doc.relative_to(ROOT)}:{self.line}"

    @property
    def runs(self) -> bool:
        return "notest" not in self.flags and (self.lang in RUN or self.option("file") is not None)


_FENCE = re.compile(r"^(?P<indent>\s*)(?P<fence>`{3,}|~{3,})(?P<info>.*)$")


def blocks(doc: Path) -> list[Block]:
    """The fenced code blocks of a Markdown file, in order. An info string word that is
    neither a known flag nor `key=value` is an error (a typo would silently stop a test)."""
    lines = doc.read_text(encoding="utf-8").splitlines()
    out: list[Block] = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m or (m["fence"][0] == "`" and "`" in m["info"]):
            i += 1
            continue
        indent = len(m["indent"])
        fence, words = m["fence"], m["info"].split()
        start, body = i + 1, []
        i += 1
        while i < len(lines):
            stripped = lines[i].strip()
            if stripped.startswith(fence[0] * len(fence)) and set(stripped) == {fence[0]}:
                break
            body.append(lines[i][indent:] if lines[i][:indent].strip() == "" else lines[i])
            i += 1
        else:
            raise AssertionError(f"{doc.relative_to(ROOT)}:{start}: code block never closed")
        i += 1
        lang = words[0] if words else ""
        flags, options = set(), []
        for word in words[1:]:
            key, eq, value = word.partition("=")
            if eq and key in KEYED:
                options.append((key, value))
            elif word in FLAGS:
                flags.add(word)
            elif lang in RUN or "file" in {k for k, _ in options}:
                raise AssertionError(
                    f"{doc.relative_to(ROOT)}:{start}: unknown flag {word!r} "
                    f"in the info string (known: {sorted(FLAGS | KEYED)})"
                )
        out.append(Block(doc, start, lang, frozenset(flags), tuple(options), "\n".join(body)))
    return out


def _params() -> Iterator[Any]:
    for doc in DOCS:
        for index, block in enumerate(blocks(doc)):
            if not block.runs:
                continue
            marks = [pytest.mark.slow] if "slow" in block.flags else []
            yield pytest.param(doc, index, id=f"{block.where}-{block.lang}", marks=marks)


# --------------------------------------------------------------------------- per-file state


@dataclass
class _State:
    """What the blocks of one Markdown file share: the scratch directory and the namespace
    of the python blocks, and which blocks have run."""

    scratch: Path
    blocks: list[Block]
    done: set[int] = field(default_factory=set)
    failed: set[int] = field(default_factory=set)
    namespace: dict[str, Any] = field(default_factory=dict)


_STATES: dict[Path, _State] = {}


@pytest.fixture(scope="module")
def docs_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("docs")


def _state(doc: Path, root: Path) -> _State:
    if doc not in _STATES:
        scratch = root / doc.relative_to(ROOT).as_posix().replace("/", "_")
        scratch.mkdir()
        for entry in ROOT.iterdir():
            if entry.name != ".git":
                (scratch / entry.name).symlink_to(entry)
        _STATES[doc] = _State(scratch, blocks(doc))
    return _STATES[doc]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env["PYTHONUNBUFFERED"] = "1"  # stdout and stderr interleave as the program wrote them
    env["COLUMNS"] = "100"
    env.pop("FORCE_COLOR", None)
    env["NO_COLOR"] = "1"
    return env


# --------------------------------------------------------------------------- runners


def _match(expected: list[str], actual: str) -> bool:
    """Whether `actual` fits the expected lines: `...` alone is any lines (also none),
    `...` inside a line any text; trailing spaces and trailing blank lines are ignored."""
    parts = []
    for line in expected:
        line = line.rstrip()
        if line.strip() == "...":
            parts.append(r"(?:[^\n]*\n)*?")
        else:
            parts.append("[^\n]*".join(re.escape(p) for p in line.split("...")) + r"\n")
    lines = [line.rstrip() for line in actual.splitlines()]
    while lines and not lines[-1]:
        lines.pop()
    text = "".join(line + "\n" for line in lines)
    return re.fullmatch("".join(parts), text) is not None


_EXPANDS = re.compile(r"[$`]")  # expansions, also inside double quotes
_GLOBS = re.compile(r"[*?]|(^|\s)~")  # globs and ~, outside quotes


def _in_process(command: str) -> list[str] | None:
    """The arguments of a plain `cpmp ...` command (no pipe, redirection, expansion or
    second command), which runs in this process: the same `sitcalc.tools.cli.main` the console
    script calls, without the 0.3-1 s of a fresh interpreter. Anything else runs in bash."""
    unquoted = re.sub(r"'[^']*'", "", command)
    if (
        _EXPANDS.search(unquoted)
        or _GLOBS.search(re.sub(r'"[^"]*"', "", unquoted))
        or "\n" in command
    ):
        return None
    lexer = shlex.shlex(command, posix=True, punctuation_chars=True)
    lexer.whitespace_split = True
    try:
        words = list(lexer)
    except ValueError:
        return None
    if not words or words[0] != "cpmp" or any(set(w) <= set("|&;<>()") for w in words):
        return None
    return words[1:]


def _shell(command: str, cwd: Path) -> tuple[int, str, str]:
    """Run a command as a reader would type it: its exit status, stdout and stderr."""
    args = _in_process(command)
    if args is not None:
        from sitcalc.tools.cli import main

        out, err = io.StringIO(), io.StringIO()
        with pytest.MonkeyPatch.context() as mp:
            mp.chdir(cwd)
            mp.setattr(sys, "stdout", out)
            mp.setattr(sys, "stderr", err)
            mp.setattr(sys, "stdin", io.StringIO(""))
            try:
                code = main(args)
            except SystemExit as exit_:  # argparse's --help and usage errors
                code = exit_.code if isinstance(exit_.code, int) else 1
        return code, out.getvalue(), err.getvalue()
    proc = subprocess.run(
        ["bash", "-c", command],
        cwd=cwd,
        env=_env(),
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=COMMAND_TIMEOUT,
    )
    return proc.returncode, proc.stdout, proc.stderr


def _run_console(block: Block, cwd: Path) -> None:
    want = int(block.option("exit") or 0)
    commands: list[tuple[str, list[str]]] = []
    for line in block.text.splitlines():
        if line.startswith("$ "):
            commands.append((line[2:], []))
        elif commands and commands[-1][0].endswith("\\"):
            commands[-1] = (commands[-1][0][:-1] + "\n" + line, [])
        elif commands:
            commands[-1][1].append(line)
        elif line.strip():
            pytest.fail(f"{block.where}: a console block starts with a `$ ` command")
    assert commands, f"{block.where}: a console block without a `$ ` command"
    for command, expected in commands:
        code, out, err = _shell(command, cwd)
        shown = (
            f"{block.where}: $ {command}\n--- stdout ---\n{out}--- stderr ---\n{err}"
            f"--- expected ---\n" + "\n".join(expected)
        )
        assert code == want, f"exit status {code}, expected {want}\n{shown}"
        # What is shown is stdout, or stdout followed by stderr: progress and diagnostics on
        # stderr need not be shown, an error message may be.
        if any(line.strip() for line in expected):
            assert _match(expected, out) or _match(expected, out + err), (
                f"the output differs\n{shown}"
            )


def _run_sh(block: Block, cwd: Path) -> None:
    want = int(block.option("exit") or 0)
    command = ""
    for line in block.text.splitlines():
        command += line[:-1] + "\n" if line.endswith("\\") else line
        if line.endswith("\\"):
            continue
        if command.strip() and not command.lstrip().startswith("#"):
            code, out, err = _shell(command, cwd)
            assert code == want, (
                f"{block.where}: $ {command}\nexit status {code}, expected {want}\n{out}{err}"
            )
        command = ""


def _run_python(block: Block, state: _State) -> None:
    code = compile(block.text, block.where, "exec")
    exec(code, state.namespace)  # noqa: S102 - the docs' own snippets


def _run_pycon(block: Block, state: _State) -> None:
    test = doctest.DocTestParser().get_doctest(
        block.text, state.namespace, block.where, str(block.doc), block.line
    )
    test.globs = state.namespace  # DocTest copies its globals; continuations need them
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    report = io.StringIO()
    runner.run(test, out=report.write, clear_globs=False)
    assert not runner.failures, report.getvalue()


def _run_sc(block: Block, path: Path) -> None:
    import sitcalc

    if "error" in block.flags:
        with pytest.raises(sitcalc.CpmpError) as error:
            sitcalc.load(path)
        rendered = error.value.render() if hasattr(error.value, "render") else str(error.value)
        assert re.search(r":\d+:\d+: error: ", rendered), (
            f"{block.where}: the error names no file:line:column:\n{rendered}"
        )
    else:
        try:
            sitcalc.load(path)
        except sitcalc.CpmpError as error:
            pytest.fail(f"{block.where}: the theory does not load:\n{error}")


def _target(state: _State, block: Block) -> Path:
    """Where a `file=NAME` block is written: inside the scratch directory, never through
    its links into the repository."""
    name = Path(block.option("file") or "")
    assert (
        not name.is_absolute()
        and ".." not in name.parts
        and not (state.scratch / name.parts[0]).is_symlink()
    ), f"{block.where}: file={name} must be a new file of the scratch directory"
    return state.scratch / name


def _run(state: _State, index: int) -> None:
    block = state.blocks[index]
    name = block.option("file")
    if name is not None:
        target = _target(state, block)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(block.text + "\n", encoding="utf-8")
    if block.lang not in RUN:
        return
    if block.lang in {"python", "pycon"}:
        if "continuation" in block.flags:
            previous = [k for k in range(index) if state.blocks[k].lang in {"python", "pycon"}]
            assert previous, f"{block.where}: a continuation with no python block before it"
            assert previous[-1] not in state.failed, (
                f"{block.where}: the block it continues ({state.blocks[previous[-1]].where}) failed"
            )
        else:
            state.namespace = {"__name__": "__docs__"}
        with pytest.MonkeyPatch.context() as mp:
            mp.chdir(state.scratch)
            (_run_python if block.lang == "python" else _run_pycon)(block, state)
    elif block.lang == "console":
        _run_console(block, state.scratch)
    elif block.lang == "sh":
        _run_sh(block, state.scratch)
    elif block.lang == "sc":
        path = state.scratch / (name or f"_block_{block.line}.sc")
        if name is None:
            path.write_text(block.text + "\n", encoding="utf-8")
        _run_sc(block, path)


def _prepare(state: _State, index: int) -> None:
    """Make ready what block `index` may depend on, also when it runs alone (selected with
    -k, or after a deselected slow block): the files of the `file=` blocks before it, and
    the chain of python blocks a continuation continues."""
    for k in range(index):
        b = state.blocks[k]
        name = b.option("file")
        if name is not None and k not in state.done and "notest" not in b.flags:
            target = _target(state, b)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(b.text + "\n", encoding="utf-8")
    chain: list[int] = []
    k = index
    while "continuation" in state.blocks[k].flags:
        k -= 1
        while k >= 0 and not (state.blocks[k].lang in {"python", "pycon"} and state.blocks[k].runs):
            k -= 1
        if k < 0:
            break
        chain.append(k)
    for k in reversed(chain):
        if k not in state.done and k not in state.failed:
            _run(state, k)
            state.done.add(k)


@pytest.mark.parametrize(("doc", "index"), list(_params()))
def test_snippet(doc: Path, index: int, docs_root: Path) -> None:
    state = _state(doc, docs_root)
    _prepare(state, index)
    try:
        _run(state, index)
    except BaseException:
        state.failed.add(index)
        raise
    state.done.add(index)


# --------------------------------------------------------------------------- the harness itself


def test_every_doc_parses() -> None:
    """Every fence is closed and every flag is known (blocks() raises otherwise)."""
    for doc in DOCS:
        blocks(doc)


def test_language_reference_runs_every_example() -> None:
    """docs/language.md teaches the language: every `.sc` block in it is checked."""
    sc = [b for b in blocks(ROOT / "docs" / "language.md") if b.lang == "sc"]
    assert len(sc) >= 10
    assert not [b.where for b in sc if "notest" in b.flags]


def test_ci_runs_the_readme_test_command() -> None:
    """`.ci/run` runs exactly the test command the README gives."""
    commands = {
        line.strip()
        for b in blocks(ROOT / "README.md")
        if b.lang in {"sh", "console"}
        for line in b.text.splitlines()
        if "-m pytest" in line and "-m slow" not in line
    }
    assert len(commands) == 1, commands
    command = commands.pop().removeprefix("$ ")
    words = shlex.split(command)
    assert words[0] == "python3"
    ran = []
    for line in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines():
        if not line.lstrip().startswith("#"):
            ran.append(shlex.split(line.replace('"$PYTHON"', "python3")))
    assert words in ran, f".ci/run does not run {command!r}"


def test_what_runs_in_process() -> None:
    assert _in_process("cpmp query t.sc 'holds(~p | q, s0)'") == [
        "query",
        "t.sc",
        "holds(~p | q, s0)",
    ]
    assert _in_process('cpmp solve "a b.sc" --json') == ["solve", "a b.sc", "--json"]
    for shell in [
        "cpmp solve t.sc | head",
        "cpmp solve t.sc > out",
        "printf x | cpmp repl",
        "cpmp solve $F",
        "cpmp check *.sc",
        "cpmp check ~/t.sc",
        "python3 -V",
        "cpmp check a.sc && cpmp check b.sc",
        'cpmp solve "$F"',
    ]:
        assert _in_process(shell) is None, shell


def test_the_matcher() -> None:
    assert _match(["a", "...", "d"], "a\nb\nc\nd\n")
    assert _match(["a", "...", "b"], "a\nb")
    assert _match(["seconds: ..."], "seconds: 1.2, 3.4\n\n")
    assert not _match(["a", "d"], "a\nb\nd\n")
    assert not _match(["seconds: ..."], "second: 1\n")
    assert _match(["x ...", "..."], "x 1\ny\nz\n")
