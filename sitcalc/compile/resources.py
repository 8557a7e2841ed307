"""Where the fixed ASP programs of `encodings/` are read from.

Installed, they are the package `cpmp_encodings` (the folder cannot be a package named
`encodings`: the standard library has one). In a source tree that is not installed they are
read from the `encodings/` folder next to `sitcalc/`.
"""

from __future__ import annotations

import importlib.resources
import os
import re
from pathlib import Path

from sitcalc.compile.program import PARTS
from sitcalc.errors import CpmpError

_SOURCE_TREE = Path(__file__).resolve().parents[2] / "encodings"


def encoding_text(name: str) -> str:
    """The text of `encodings/<name>` (e.g. `"sitcalc.lp"`)."""
    try:
        resource = importlib.resources.files("cpmp_encodings").joinpath(name)
        if resource.is_file():
            return resource.read_text(encoding="utf-8")
    except (ModuleNotFoundError, OSError):  # not installed, or an editable namespace stub
        pass
    path = _SOURCE_TREE / name
    try:
        return path.read_text(encoding="utf-8")
    except OSError as error:
        message = f"the encoding {name!r} is missing from this installation: {error}"
        raise CpmpError(message) from None


_HEADER = re.compile(rf"^#program\s+({'|'.join(PARTS)})\s*(\(\s*t\s*\))?\s*\.\s*$", re.MULTILINE)


def encoding_parts(name: str) -> dict[str, str]:
    """The rules of `encodings/<name>` split by its `#program` lines (`split_parts`)."""
    return split_parts(encoding_text(name))


def split_parts(text: str) -> dict[str, str]:
    """ASP text split by its `#program` lines into the parts of `program.PARTS` (text before
    the first `#program` line belongs to base), as `Program.add` takes them."""
    parts = dict.fromkeys(PARTS, "")
    matches = list(_HEADER.finditer(text))
    parts["base"] = text[: matches[0].start()] if matches else text
    for i, match in enumerate(matches):
        end = matches[i + 1].start() if i + 1 < len(matches) else len(text)
        parts[match.group(1)] += text[match.end():end]
    return {part: body.strip("\n") + "\n" for part, body in parts.items()}


def cache_root() -> Path:
    """Where cpmp caches what it builds (parse tables, roadmaps, generated URDF files):
    `$CPMP_CACHE_DIR`, else `$XDG_CACHE_HOME/cpmp`, else `~/.cache/cpmp`."""
    env = os.environ.get("CPMP_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "cpmp"
