"""Where the fixed ASP programs of `encodings/` are read from.

Installed, they are the package `cpmp_encodings` (the folder cannot be a package named
`encodings`: the standard library has one). In a source tree that is not installed they are
read from the `encodings/` folder next to `sitcalc/`.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

from .errors import CpmpError

_SOURCE_TREE = Path(__file__).resolve().parent.parent / "encodings"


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
