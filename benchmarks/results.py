"""Where benchmark scripts write what they measured: `benchmarks/results/<name>.json`.

    from results import record          # benchmarks/ is on sys.path when a script runs
    path = record("roadmap", rows, settings={"vertices": 2000})

Each file holds the latest run of one benchmark: the rows it measured, its settings, and the
commit (with a `+dirty` mark when the work tree had changes), the date and the machine it ran
on. A new run replaces the file; git keeps the history. The README and the docs quote one
current table each and the command that makes it, never a log of runs.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"

__all__ = ["RESULTS", "commit", "machine", "record"]


def commit(root: Path = ROOT) -> str:
    """The checkout's commit, with `+dirty` when tracked files have uncommitted changes."""
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def machine() -> dict[str, Any]:
    """What the numbers were measured on."""
    return {
        "node": platform.node(),
        "system": f"{platform.system()} {platform.release()}",
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
    }


def record(
    name: str,
    rows: Sequence[Mapping[str, Any]],
    settings: Mapping[str, Any] | None = None,
    directory: Path | None = None,
) -> Path:
    """Write `rows` (one mapping per measured case) as `<directory>/<name>.json`."""
    out = (directory or RESULTS) / f"{name}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    doc = {
        "benchmark": name,
        "commit": commit(),
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "machine": machine(),
        "settings": dict(settings or {}),
        "rows": [dict(r) for r in rows],
    }
    out.write_text(json.dumps(doc, indent=2, default=str) + "\n", encoding="utf-8")
    return out
