"""A world file's TOML with positions: `read_source` (with `extends`), `Table` (typed,
positioned access to one table) and small readers shared by the sections.

`tomllib` gives no positions, so this module scans the text for table headers and keys
itself (`_scan_positions`)."""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from motion.errors import WorldError
from motion.world.model import ANGLE, COORDINATE, Pose, Vec3
from sitcalc.errors import decode_utf8
from sitcalc.language.ast import Pos

# --------------------------------------------------------------------------- positions

_HEADER = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\- \"]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"^(\s*)([A-Za-z0-9_\-]+|\"[^\"]*\")\s*=")


def _bracket_delta(line: str) -> int:
    depth = 0
    quote: str | None = None
    for ch in line:
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            break
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
    return depth


def _scan_positions(text: str, file: str) -> dict[tuple, Pos]:
    """Positions of table headers and keys: `("robot",)`, `("robot", "joints")`,
    `("obstacle", 2)`, `("obstacle", 2, "size")`, top-level `("extends",)`."""
    found: dict[tuple, Pos] = {}
    table: tuple = ()
    counts: dict[str, int] = {}
    depth = 0
    in_string = False
    for number, line in enumerate(text.splitlines(), start=1):
        if in_string:
            if line.count('"""') % 2 == 1:
                in_string = False
            continue
        if depth > 0:
            depth += _bracket_delta(line)
            continue
        header = _HEADER.match(line)
        if header and not _KEY.match(line):
            name = header.group(2).strip().strip('"')
            column = line.index(header.group(1)) + 1
            if header.group(1) == "[[":
                index = counts.get(name, 0)
                counts[name] = index + 1
                table = (name, index)
            else:
                table = tuple(name.split("."))
            found.setdefault(table, Pos(file, number, column))
            continue
        key = _KEY.match(line)
        if key:
            name = key.group(2).strip('"')
            found.setdefault(table + (name,), Pos(file, number, len(key.group(1)) + 1))
            rest = line[key.end() :]
            if rest.count('"""') % 2 == 1:
                in_string = True
            depth = max(_bracket_delta(rest), 0)
    return found


# --------------------------------------------------------------------------- loading


@dataclass
class Source:
    data: dict[str, Any]
    positions: dict[tuple, Pos]
    file: str
    directory: Path


def read_source(path: Path, chain: tuple[Path, ...] = ()) -> Source:
    file = str(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise WorldError(f"cannot read world file: {exc.strerror or exc}", pos=None) from None
    text = decode_utf8(raw, file, "world files", WorldError)
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise WorldError(f"invalid TOML: arrays or tables nested deeper than "
                         f"{_TOML_NESTING} levels", pos=_deep_nesting(text, file)) from None
    except ValueError as exc:
        if isinstance(exc, tomllib.TOMLDecodeError) or "digits" not in str(exc):
            raise _toml_error(exc, file) from None
        match = re.search(r"\d{4300,}", text)
        raise WorldError("invalid TOML: an integer with thousands of digits (no key of a "
                         "world accepts one)", pos=_offset_pos(text, file, match.start()
                                                               if match else 0)) from None
    positions = _scan_positions(text, file)
    source = Source(data, positions, file, path.parent)
    parent = data.pop("extends", None)
    if parent is None:
        return source
    where = positions.get(("extends",), Pos(file, 1, 1))
    if not isinstance(parent, str):
        raise WorldError("'extends' must be a string (the path of a world file)", pos=where)
    try:
        parent_path = (path.parent / parent).resolve()
        usable = parent_path.is_file()
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte
        raise WorldError(f"'extends': {parent[:80]!r} is not a usable file name "
                         f"({getattr(exc, 'strerror', None) or exc})", pos=where) from None
    if parent_path in chain or parent_path == path.resolve():
        raise WorldError(f"'extends' closes a cycle at {parent!r}", pos=where)
    if not usable:
        raise WorldError(f"'extends': no world file {parent!r}", pos=where)
    base = read_source(parent_path, chain + (path.resolve(),))
    return _merge(base, source)


def _toml_error(exc: ValueError, file: str) -> WorldError:
    match = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
    message = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(exc))
    pos = Pos(file, int(match.group(1)), int(match.group(2))) if match else Pos(file, 1, 1)
    return WorldError(f"invalid TOML: {message}", pos=pos)


_TOML_NESTING = 100  # the brackets nested deeper than this are reported (tomllib recurses)


def _offset_pos(text: str, file: str, offset: int) -> Pos:
    line = text.count("\n", 0, offset) + 1
    return Pos(file, line, offset - (text.rfind("\n", 0, offset) + 1) + 1)


def _deep_nesting(text: str, file: str) -> Pos:
    """Where the brackets of `text` first nest deeper than `_TOML_NESTING` (strings and
    comments not told apart: the position is a pointer for a human)."""
    depth = 0
    for offset, char in enumerate(text):
        depth += (char in "[{") - (char in "]}")
        if depth > _TOML_NESTING:
            return _offset_pos(text, file, offset)
    return Pos(file, 1, 1)


# "movable", "surface", "pose": the pick-and-place tables, read by motion/pickplace/world.py
_ARRAYS = ("obstacle", "object", "label", "movable", "surface", "pose")


def _merge(base: Source, over: Source) -> Source:
    data = dict(base.data)
    positions = dict(base.positions)
    for key, value in over.data.items():
        if key in _ARRAYS and isinstance(value, list) and isinstance(data.get(key), list):
            offset = len(data[key])
            data[key] = data[key] + value
            for path, pos in over.positions.items():
                if path[:1] == (key,) and len(path) >= 2:
                    positions[(key, path[1] + offset) + path[2:]] = pos
        elif isinstance(value, dict) and isinstance(data.get(key), dict):
            merged = dict(data[key])
            merged.update(value)
            data[key] = merged
            for path, pos in over.positions.items():
                if path[:1] == (key,):
                    positions[path] = pos
        else:
            data[key] = value
            for path, pos in over.positions.items():
                if path[:1] == (key,):
                    positions[path] = pos
    for path, pos in over.positions.items():
        if len(path) == 1 and path[0] not in _ARRAYS:
            positions[path] = pos
    # Relative paths (urdf, mesh) resolve against the file that wrote them: record it.
    resolved = Source(data, positions, over.file, over.directory)
    resolved.data = data
    return resolved


class Table:
    """Typed access to one TOML table with positioned errors."""

    def __init__(self, source: Source, path: tuple, data: dict[str, Any], title: str) -> None:
        self.source = source
        self.path = path
        self.data = data
        self.title = title
        self.used: set[str] = set()

    def where(self, key: str | None = None) -> Pos:
        positions = self.source.positions
        if key is not None and self.path + (key,) in positions:
            return positions[self.path + (key,)]
        if self.path in positions:
            return positions[self.path]
        return Pos(self.source.file, 1, 1)

    def file_of(self, key: str) -> Path:
        """Directory against which a relative path written at `key` resolves."""
        pos = self.where(key)
        return Path(pos.file).parent if pos.file else self.source.directory

    def error(self, key: str | None, message: str) -> WorldError:
        return WorldError(message, pos=self.where(key))

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str) -> Any:
        self.used.add(key)
        return self.data[key]

    def _missing(self, key: str) -> WorldError:
        return self.error(None, f"{self.title}: missing key '{key}'")

    def number(
        self,
        key: str,
        default: float | None = None,
        *,
        positive: bool = False,
        nonneg: bool = False,
        within: tuple[float, float] | None = None,
    ) -> float:
        if key not in self.data:
            if default is None:
                raise self._missing(key)
            return float(default)
        value = self.raw(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, f"{self.title}: '{key}' must be a number, not {_kind(value)}")
        value = _as_float(value)
        if not math.isfinite(value):
            raise self.error(key, f"{self.title}: '{key}' must be finite")
        if positive and value <= 0:
            raise self.error(key, f"{self.title}: '{key}' must be positive, not {value:g}")
        if nonneg and value < 0:
            raise self.error(key, f"{self.title}: '{key}' must not be negative, not {value:g}")
        self._within(key, (value,), within)
        return value

    def _within(self, key: str, values: Sequence[float], within: tuple[float, float] | None,
                what: str = "") -> None:
        """The error at `key` for a value outside its accepted range `within` (inclusive)."""
        if within is None:
            return
        low, high = within
        for value in values:
            if not low <= value <= high:
                shown = f"{value:g}" if abs(value) < 1e30 else f"{value:.3g}"
                raise self.error(key, f"{self.title}: {what or repr(key)} must be in "
                                      f"{low:g}..{high:g} (the accepted range), not {shown}")

    def integer(self, key: str, default: int | None = None,
                within: tuple[int, int] | None = None) -> int:
        if key not in self.data:
            if default is None:
                raise self._missing(key)
            return default
        value = self.raw(key)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"{self.title}: '{key}' must be an integer, not {_kind(value)}")
        if within is not None and not within[0] <= value <= within[1]:
            shown = str(value) if len(str(value)) <= 24 else f"{value:.3g}"
            raise self.error(key, f"{self.title}: '{key}' must be in {within[0]}..{within[1]} "
                                  f"(the accepted range), not {shown}")
        return value

    def string(self, key: str, default: str | None = None) -> str:
        if key not in self.data:
            if default is None:
                raise self._missing(key)
            return default
        value = self.raw(key)
        if not isinstance(value, str):
            raise self.error(key, f"{self.title}: '{key}' must be a string, not {_kind(value)}")
        return value

    def boolean(self, key: str, default: bool) -> bool:
        if key not in self.data:
            return default
        value = self.raw(key)
        if not isinstance(value, bool):
            raise self.error(key, f"{self.title}: '{key}' must be true or false")
        return value

    def numbers(
        self,
        key: str,
        count: int | None = None,
        default: Sequence[float] | None = None,
        *,
        positive: bool = False,
        scalar_ok: bool = False,
        within: tuple[float, float] | None = None,
    ) -> tuple[float, ...]:
        """A list of numbers (`count` of them when given); with `scalar_ok` a single number
        stands for `count` equal ones."""
        if key not in self.data:
            if default is None:
                raise self._missing(key)
            return tuple(float(v) for v in default)
        value = self.raw(key)
        if (
            scalar_ok
            and count is not None
            and isinstance(value, int | float)
            and not isinstance(value, bool)
        ):
            value = [value] * count
        if not isinstance(value, list) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value
        ):
            what = "a number or a list of numbers" if scalar_ok else "a list of numbers"
            raise self.error(key, f"{self.title}: '{key}' must be {what}, not {_kind(value)}")
        if count is not None and len(value) != count:
            raise self.error(
                key, f"{self.title}: '{key}' must have {count} entries, has {len(value)}"
            )
        out = tuple(_as_float(v) for v in value)
        if not all(math.isfinite(v) for v in out):
            raise self.error(key, f"{self.title}: '{key}' must be finite numbers")
        if positive and any(v <= 0 for v in out):
            raise self.error(key, f"{self.title}: every entry of '{key}' must be positive")
        self._within(key, out, within, f"every entry of '{key}'")
        return out

    def vec3(self, key: str, default: Sequence[float] | None = None,
             within: tuple[float, float] | None = COORDINATE) -> Vec3:
        return self.numbers(key, 3, default, within=within)  # type: ignore[return-value]

    def finish(self) -> None:
        for key in self.data:
            if key not in self.used:
                raise self.error(key, f"{self.title}: unknown key '{key}'")


def _as_float(value: int | float) -> float:
    """`value` as a float; an integer too large for one is infinite (refused as not finite)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a float"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def _pybullet_data_path() -> Path | None:
    try:
        import pybullet_data
    except ImportError:
        return None
    return Path(pybullet_data.getDataPath())


def resolve_file(table: Table, key: str, what: str) -> str:
    """A file named at `key`: relative to the world file that wrote it, else in
    `pybullet_data.getDataPath()`; absolute paths as they are."""
    name = table.string(key)
    candidate = Path(name).expanduser()
    tried: list[Path] = []
    if candidate.is_absolute():
        tried.append(candidate)
    else:
        tried.append(table.file_of(key) / candidate)
        data_dir = _pybullet_data_path()
        if data_dir is not None:
            tried.append(data_dir / candidate)
    for path in tried:
        try:
            if path.is_file():
                return str(path.resolve())
        except (OSError, ValueError) as exc:  # a name too long, a NUL byte
            raise table.error(key, f"{table.title}: {what} {name[:80]!r}: not a usable file "
                                   f"name ({getattr(exc, 'strerror', None) or exc})") from None
    looked = " or ".join(repr(str(p)) for p in tried)
    raise table.error(key, f"{table.title}: {what} {name!r} not found (looked for {looked})")


def read_pose(table: Table) -> Pose:
    xyz = table.vec3("pos") if table.has("pos") else table.vec3("xyz", (0.0, 0.0, 0.0))
    rpy = table.vec3("rpy", (0.0, 0.0, 0.0), ANGLE)
    if table.has("yaw"):
        if table.has("rpy"):
            raise table.error("yaw", f"{table.title}: give 'rpy' or 'yaw', not both")
        rpy = (0.0, 0.0, table.number("yaw", within=ANGLE))
    return Pose(xyz, rpy)


def subtable(source: Source, key: str, required: bool) -> dict[str, Any] | None:
    value = source.data.get(key)
    if value is None:
        if required:
            raise WorldError(f"missing table [{key}]", pos=Pos(source.file, 1, 1))
        return None
    if not isinstance(value, dict):
        pos = source.positions.get((key,), Pos(source.file, 1, 1))
        raise WorldError(f"'{key}' must be a table [{key}], not {_kind(value)}", pos=pos)
    return value


def table_array(source: Source, key: str) -> list[dict[str, Any]]:
    value = source.data.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        pos = source.positions.get((key,), Pos(source.file, 1, 1))
        raise WorldError(f"'{key}' must be an array of tables [[{key}]]", pos=pos)
    return value

