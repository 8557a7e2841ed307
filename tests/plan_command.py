"""`cpmp plan` run in process, as the installed command would run it (tests of the motion CLI)."""

from __future__ import annotations

from typing import Any

import pytest


def run_plan_command(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                     *argv: str) -> tuple[int, str, str]:
    """`cpmp ARGV...` with the `plan` subcommand registered: (exit code, stdout, stderr)."""
    from motion.tools import plan_cli
    from sitcalc.tools import cli

    class EntryPoint:
        name = "plan"

        def load(self) -> Any:
            return plan_cli.register

    monkeypatch.setattr(cli, "entry_points",
                        lambda group: [EntryPoint()] if group == "cpmp.commands" else [])
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err
