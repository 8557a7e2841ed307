"""World descriptions: `world.toml` loaded into frozen dataclasses (schema in docs/world.md).

`load_world(path) -> World` validates every key; an error raises `motion.errors.WorldError`
with the position (file, line, column) of the offending key, or of its table header when a
key is missing. `tomllib` gives no positions, so this module scans the text for table headers
and keys itself (`_scan_positions`).

A world file may start with `extends = "other.toml"`: the other file is loaded first, then
the tables of this file are merged into it key by key (`[robot]`, `[roadmap]`) and its arrays
of tables (`[[obstacle]]`, `[[object]]`, `[[label]]`) are appended. Errors still name the file
and line where the offending key was written.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

from sitcalc.ast import Pos
from sitcalc.errors import CpmpError, decode_utf8
from sitcalc.frozen import frozen

from .errors import MotionError, WorldError

SCHEMA_VERSION = 1
PLANNERS = ("prm", "prmstar", "lazyprm")
SHAPES = ("box", "sphere", "cylinder", "mesh")
LABEL_KINDS = ("hand_near", "hand_in")
MIN_JOINTS, MAX_JOINTS = 2, 9
# The accepted range of every numeric key (docs/world.md): a value outside is an error at the
# key, before anything is built from it (a huge `vertices` or a tiny `resolution` would make
# the roadmap build run without end; a huge coordinate loses every digit of precision).
COORDINATE = (-1000.0, 1000.0)  # metres: positions, hand_in boxes, hand_offset
ANGLE = (-100.0, 100.0)  # radians: rpy, yaw
EXTENT = (1e-4, 100.0)  # metres: sizes, radii, lengths of shapes and links
JOINT_LIMIT = (-1000.0, 1000.0)  # radians or metres: lower, upper
SCALE = (1e-4, 1e4)  # mesh scale factors
DISTANCE = (0.0, 100.0)  # metres: label distance, a URDF hand's radius
VERTICES = (1, 5_000_000)
SEED = (0, 2**32 - 1)
RESOLUTION = (1e-3, 10.0)  # radians (or metres) per checked state
NEIGHBOURS = (1, 1000)
EFSPACE = (1e-2, 100.0)  # metres: EF-space cell size

Vec3 = tuple[float, float, float]


# --------------------------------------------------------------------------- dataclasses


@frozen
class Pose:
    """Position (metres) and fixed-axis roll-pitch-yaw (radians, URDF convention)."""

    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)


@frozen
class Shape:
    """A solid. Box: `size` = full extents along the local axes. Sphere: `radius`.
    Cylinder: `radius`, `length` along local z, centred. Mesh: `mesh` (absolute path of an OBJ
    or STL file) scaled per axis by `scale`; collision uses its convex hull."""

    kind: str
    size: Vec3 = (0.0, 0.0, 0.0)
    radius: float = 0.0
    length: float = 0.0
    mesh: str | None = None
    scale: Vec3 = (1.0, 1.0, 1.0)


@frozen
class Obstacle:
    """A static obstacle, or a movable-state one when `condition_text` is set: present only
    while that formula over the theory's fluents holds (e.g. `~door_open(d1)`)."""

    name: str
    shape: Shape
    pose: Pose
    condition_text: str | None = None
    condition: Any = field(default=None, compare=False, hash=False, repr=False)
    pos: Pos | None = field(default=None, compare=False, hash=False, repr=False)

    @property
    def movable(self) -> bool:
        return self.condition_text is not None


@frozen
class WorldObject:
    """A button or switch: a box (`size` full extents at `pose`) that only the hand may touch.
    `normal` (world frame, unit) is the outward normal of its touchable face."""

    name: str
    pose: Pose
    size: Vec3
    normal: Vec3
    pos: Pos | None = field(default=None, compare=False, hash=False, repr=False)

    def face(self) -> tuple[Vec3, Vec3, Vec3, Vec3, float, float]:
        """`(centre, normal, u, v, half_u, half_v)` of the touchable face: `u`, `v` are the
        box axes spanning it and `half_u`, `half_v` its half extents along them."""
        from .robot import rpy_matrix

        rot = rpy_matrix(self.pose.rpy)
        normal = tuple(self.normal)
        axis = max(range(3), key=lambda i: abs(sum(rot[k, i] * normal[k] for k in range(3))))
        others = [i for i in range(3) if i != axis]
        centre = tuple(self.pose.xyz[k] + normal[k] * self.size[axis] / 2 for k in range(3))
        u = tuple(float(rot[k, others[0]]) for k in range(3))
        v = tuple(float(rot[k, others[1]]) for k in range(3))
        return (
            centre,  # type: ignore[return-value]
            normal,  # type: ignore[return-value]
            u,  # type: ignore[return-value]
            v,  # type: ignore[return-value]
            self.size[others[0]] / 2,
            self.size[others[1]] / 2,
        )


@frozen
class Label:
    """The labeling function of one ground shared atom (docs/world.md).

    `hand_near`: the atom holds when the hand's surface is within `distance` of the touchable
    face of the object named `object`. `hand_in`: the atom holds when the hand point lies in
    the axis-aligned box `[region_min, region_max)` (half-open, so boxes can tile space);
    `object` is "" and `distance` 0 then."""

    atom: str
    kind: str
    object: str
    distance: float
    region_min: Vec3 | None = None
    region_max: Vec3 | None = None
    pos: Pos | None = field(default=None, compare=False, hash=False, repr=False)


@frozen
class GeneratedArm:
    """A serial arm: joint 1 yaws about the base's z axis and moves link 1 (a vertical column
    of `link_lengths[0]`); joints 2..N pitch about the yawed y axis, each moving link k of
    `link_lengths[k-1]`; all pitch angles 0 = straight up. Links are capsules of
    `link_radii`; the hand is a sphere of `hand_radius` at the tip of link N."""

    joints: int
    link_lengths: tuple[float, ...]
    link_radii: tuple[float, ...]
    hand_radius: float

    @property
    def reach(self) -> float:
        """Distance from the shoulder (top of the column) to the tip, fully stretched."""
        return sum(self.link_lengths[1:])


@frozen
class Robot:
    """The robot: a URDF file (`urdf`, absolute path) or a generated arm (`generated`).
    `hand` names the hand link (`"hand"` for a generated arm); the hand point is that link's
    frame moved by `hand_offset` (in the link frame), with `hand_radius` its touch radius."""

    base: Pose
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    hand: str
    urdf: str | None = None
    generated: GeneratedArm | None = None
    hand_offset: Vec3 = (0.0, 0.0, 0.0)
    hand_radius: float = 0.0
    joint_names: tuple[str, ...] = ()
    start: tuple[float, ...] | None = None
    self_collision: bool = True
    self_collision_ignore: tuple[tuple[str, str], ...] = ()

    @property
    def dof(self) -> int:
        return len(self.lower)


@frozen
class RoadmapSettings:
    """`planner`: `prm`, `prmstar` or `lazyprm`; `vertices`: roadmap size; `seed`;
    `resolution`: edge checking step (max-norm, radians); `neighbours`: k of PRM's k-nearest
    connection; `efspace`: cell size (metres) of the EF-space projection, or None."""

    planner: str = "prm"
    vertices: int = 1000
    seed: int = 0
    resolution: float = 0.05
    neighbours: int = 10
    efspace: float | None = None


@frozen
class JointLimits:
    """`[limits]`: per joint (configuration order) the largest speed (rad/s, m/s for a
    prismatic joint), acceleration (per s²) and jerk (per s³) of a timed trajectory
    (motion/timing.py); None where the world gives none. Not part of the content key: they
    change no roadmap."""

    velocity: tuple[float, ...] | None = None
    acceleration: tuple[float, ...] | None = None
    jerk: tuple[float, ...] | None = None


@frozen
class World:
    file: str
    robot: Robot
    obstacles: tuple[Obstacle, ...]
    objects: tuple[WorldObject, ...]
    labels: tuple[Label, ...]
    roadmap: RoadmapSettings
    name: str = ""
    limits: JointLimits = field(default_factory=JointLimits)

    @property
    def static_obstacles(self) -> tuple[Obstacle, ...]:
        return tuple(o for o in self.obstacles if not o.movable)

    @property
    def movable_obstacles(self) -> tuple[Obstacle, ...]:
        return tuple(o for o in self.obstacles if o.movable)

    @property
    def movable_names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.obstacles if o.movable)

    @property
    def label_atoms(self) -> tuple[str, ...]:
        return tuple(label.atom for label in self.labels)

    def object(self, name: str) -> WorldObject:
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(name)

    def content_key(self) -> str:
        """SHA-256 (hex) of the resolved geometry: robot (incl. the URDF's bytes and its
        collision meshes' bytes), obstacles (incl. mesh bytes), objects, labels. The
        `[roadmap]` settings, the file name and comments are not part of it."""
        data = {
            "schema": SCHEMA_VERSION,
            "robot": asdict(self.robot),
            "obstacles": [
                {
                    "name": o.name,
                    "shape": asdict(o.shape),
                    "pose": asdict(o.pose),
                    "condition": o.condition_text,
                }
                for o in self.obstacles
            ],
            "objects": [
                {"name": o.name, "pose": asdict(o.pose), "size": o.size, "normal": o.normal}
                for o in self.objects
            ],
            "labels": [
                {
                    "atom": la.atom,
                    "kind": la.kind,
                    "object": la.object,
                    "distance": la.distance,
                    "min": la.region_min,
                    "max": la.region_max,
                }
                for la in self.labels
            ],
        }
        files: list[str] = []
        if self.robot.urdf is not None:
            files.append(self.robot.urdf)
            from .robot import parse_urdf

            model = parse_urdf(self.robot.urdf)
            for geoms in (model.root_geoms, *model.geoms):
                files.extend(g.mesh for g in geoms if g.mesh is not None)
        files.extend(o.shape.mesh for o in self.obstacles if o.shape.mesh is not None)
        digest = hashlib.sha256()
        digest.update(json.dumps(data, sort_keys=True, default=str).encode())
        for name in sorted(set(files)):
            # hash the bytes, not the path: the same world in two checkouts shares a key
            digest.update(hashlib.sha256(Path(name).read_bytes()).digest())
        return digest.hexdigest()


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
class _Source:
    data: dict[str, Any]
    positions: dict[tuple, Pos]
    file: str
    directory: Path


def _read_source(path: Path, chain: tuple[Path, ...] = ()) -> _Source:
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
    source = _Source(data, positions, file, path.parent)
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
    base = _read_source(parent_path, chain + (path.resolve(),))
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


# "movable", "surface", "pose": the pick-and-place tables, read by motion/pickworld.py
_ARRAYS = ("obstacle", "object", "label", "movable", "surface", "pose")


def _merge(base: _Source, over: _Source) -> _Source:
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
    resolved = _Source(data, positions, over.file, over.directory)
    resolved.data = data
    return resolved


class _Table:
    """Typed access to one TOML table with positioned errors."""

    def __init__(self, source: _Source, path: tuple, data: dict[str, Any], title: str) -> None:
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


def _resolve_file(table: _Table, key: str, what: str) -> str:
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


def _pose(table: _Table) -> Pose:
    xyz = table.vec3("pos") if table.has("pos") else table.vec3("xyz", (0.0, 0.0, 0.0))
    rpy = table.vec3("rpy", (0.0, 0.0, 0.0), ANGLE)
    if table.has("yaw"):
        if table.has("rpy"):
            raise table.error("yaw", f"{table.title}: give 'rpy' or 'yaw', not both")
        rpy = (0.0, 0.0, table.number("yaw", within=ANGLE))
    return Pose(xyz, rpy)


def _subtable(source: _Source, key: str, required: bool) -> dict[str, Any] | None:
    value = source.data.get(key)
    if value is None:
        if required:
            raise WorldError(f"missing table [{key}]", pos=Pos(source.file, 1, 1))
        return None
    if not isinstance(value, dict):
        pos = source.positions.get((key,), Pos(source.file, 1, 1))
        raise WorldError(f"'{key}' must be a table [{key}], not {_kind(value)}", pos=pos)
    return value


def _array(source: _Source, key: str) -> list[dict[str, Any]]:
    value = source.data.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        pos = source.positions.get((key,), Pos(source.file, 1, 1))
        raise WorldError(f"'{key}' must be an array of tables [[{key}]]", pos=pos)
    return value


def _robot(source: _Source) -> Robot:
    data = _subtable(source, "robot", True)
    assert data is not None
    table = _Table(source, ("robot",), data, "[robot]")
    if table.has("base"):
        xyz = table.vec3("base")
    else:
        xyz = (0.0, 0.0, 0.0)
    rpy = table.vec3("base_rpy", (0.0, 0.0, 0.0), ANGLE)
    if table.has("base_yaw"):
        if table.has("base_rpy"):
            raise table.error("base_yaw", "[robot]: give 'base_rpy' or 'base_yaw', not both")
        rpy = (0.0, 0.0, table.number("base_yaw", within=ANGLE))
    base = Pose(xyz, rpy)
    has_urdf, has_joints = table.has("urdf"), table.has("joints")
    if has_urdf == has_joints:
        raise table.error(
            "joints" if has_joints else None,
            "[robot]: give either 'urdf' (a robot file) or 'joints' (a generated arm), "
            + ("not both" if has_urdf else "one of them"),
        )
    ignore_raw = table.raw("self_collision_ignore") if table.has("self_collision_ignore") else []
    if not isinstance(ignore_raw, list) or not all(
        isinstance(p, list) and len(p) == 2 and all(isinstance(n, str) for n in p)
        for p in ignore_raw
    ):
        raise table.error(
            "self_collision_ignore",
            "[robot]: 'self_collision_ignore' must be a list of [link, link] name pairs",
        )
    ignore = tuple((a, b) for a, b in ignore_raw)
    self_collision = table.boolean("self_collision", True)
    if has_joints:
        robot = _generated_robot(table, base, self_collision, ignore)
    else:
        robot = _urdf_robot(table, base, self_collision, ignore)
    if table.has("start"):
        start = table.numbers("start", robot.dof)
        for k, value in enumerate(start):
            if not robot.lower[k] <= value <= robot.upper[k]:
                raise table.error(
                    "start",
                    f"[robot]: 'start' value {value:g} of joint {k + 1} is outside its "
                    f"limits [{robot.lower[k]:g}, {robot.upper[k]:g}]",
                )
        robot = replace(robot, start=start)
    table.finish()
    return robot


def _generated_robot(
    table: _Table, base: Pose, self_collision: bool, ignore: tuple[tuple[str, str], ...]
) -> Robot:
    joints = table.integer("joints")
    if not MIN_JOINTS <= joints <= MAX_JOINTS:
        raise table.error(
            "joints",
            f"[robot]: 'joints' must be between {MIN_JOINTS} and {MAX_JOINTS}, not {joints}",
        )
    lengths = table.numbers("link_lengths", joints, positive=True, within=EXTENT)
    radius_key = "link_radii" if table.has("link_radii") else "link_radius"
    radii = table.numbers(radius_key, joints, (0.02,) * joints, positive=True, scalar_ok=True,
                          within=EXTENT)
    hand_radius = table.number("hand_radius", radii[-1] * 1.5, positive=True, within=EXTENT)
    for key in ("hand", "hand_offset"):
        if table.has(key):
            raise table.error(
                key, f"[robot]: '{key}' is for URDF robots; a generated arm's hand is its tip"
            )
    # Links two apart must clear each other when the arm is straight (zero configuration).
    rr = radii + (hand_radius,)
    for k in range(1, joints):
        if lengths[k] <= rr[k - 1] + rr[k + 1]:
            raise table.error(
                "link_lengths",
                f"[robot]: link {k + 1} ({lengths[k]:g} m) must be longer than the radii of "
                f"its neighbours ({rr[k - 1]:g} + {rr[k + 1]:g} m), or they always collide",
            )
    lower = table.numbers("lower", joints, (-math.pi,) * joints, scalar_ok=True,
                          within=JOINT_LIMIT)
    upper = table.numbers("upper", joints, (math.pi,) * joints, scalar_ok=True,
                          within=JOINT_LIMIT)
    for k in range(joints):
        if not lower[k] < upper[k]:
            raise table.error(
                "lower",
                f"[robot]: joint {k + 1}: lower limit {lower[k]:g} is not "
                f"below upper limit {upper[k]:g}",
            )
    arm = GeneratedArm(joints, lengths, radii, hand_radius)
    return Robot(
        base=base,
        lower=lower,
        upper=upper,
        hand="hand",
        generated=arm,
        hand_radius=hand_radius,
        joint_names=tuple(f"joint_{k + 1}" for k in range(joints)),
        self_collision=self_collision,
        self_collision_ignore=ignore,
    )


def _urdf_robot(
    table: _Table, base: Pose, self_collision: bool, ignore: tuple[tuple[str, str], ...]
) -> Robot:
    from .robot import parse_urdf

    path = _resolve_file(table, "urdf", "URDF file")
    try:
        model = parse_urdf(path)
    except MotionError as exc:
        raise table.error("urdf", f"[robot]: {exc}") from None
    hand = table.string("hand")
    if hand != model.root and hand not in model.links:
        raise table.error(
            "hand",
            f"[robot]: robot {model.name!r} has no link {hand!r} (links: "
            + ", ".join((model.root,) + model.links)
            + ")",
        )
    for a, b in ignore:
        for name in (a, b):
            if name != model.root and name not in model.links:
                raise table.error(
                    "self_collision_ignore", f"[robot]: robot {model.name!r} has no link {name!r}"
                )
    movable = [model.joints[j] for j in model.movable]
    dof = len(movable)
    if dof == 0:
        raise table.error("urdf", f"[robot]: robot {model.name!r} has no movable joint")
    lower = table.numbers("lower", dof, [j.lower for j in movable], scalar_ok=True,
                          within=JOINT_LIMIT)
    upper = table.numbers("upper", dof, [j.upper for j in movable], scalar_ok=True,
                          within=JOINT_LIMIT)
    for k in range(dof):
        if not lower[k] < upper[k]:
            raise table.error(
                "lower",
                f"[robot]: joint {movable[k].name}: lower limit "
                f"{lower[k]:g} is not below upper limit {upper[k]:g}",
            )
    hand_offset = table.vec3("hand_offset", (0.0, 0.0, 0.0))
    hand_radius = table.number("hand_radius", 0.0, nonneg=True, within=DISTANCE)
    for key in ("link_lengths", "link_radius", "link_radii"):
        if table.has(key):
            raise table.error(key, f"[robot]: '{key}' is for generated arms, not URDF robots")
    return Robot(
        base=base,
        lower=lower,
        upper=upper,
        hand=hand,
        urdf=path,
        hand_offset=hand_offset,
        hand_radius=hand_radius,
        joint_names=tuple(j.name for j in movable),
        self_collision=self_collision,
        self_collision_ignore=ignore,
    )


def _shape(table: _Table) -> Shape:
    kind = table.string("shape")
    if kind not in SHAPES:
        raise table.error(
            "shape", f"{table.title}: unknown shape {kind!r} (choose one of {', '.join(SHAPES)})"
        )
    if kind == "box":
        size = table.numbers("size", 3, positive=True, within=EXTENT)
        return Shape("box", size=size)  # type: ignore[arg-type]
    if kind == "sphere":
        return Shape("sphere", radius=table.number("radius", positive=True, within=EXTENT))
    if kind == "cylinder":
        return Shape(
            "cylinder",
            radius=table.number("radius", positive=True, within=EXTENT),
            length=table.number("length", positive=True, within=EXTENT),
        )
    mesh = _resolve_file(table, "mesh", "mesh file")
    if Path(mesh).suffix.lower() not in (".obj", ".stl"):
        raise table.error("mesh", f"{table.title}: meshes must be .obj or .stl files")
    scale = table.numbers("scale", 3, (1.0, 1.0, 1.0), positive=True, scalar_ok=True,
                          within=SCALE)
    return Shape("mesh", mesh=mesh, scale=scale)  # type: ignore[arg-type]


def _value_start(table: _Table, key: str, raw: str) -> Pos | None:
    """Where the text of the one-line string value at `key` starts (the character after the
    opening quote), when the value is written literally (no escapes); else None."""
    where = table.where(key)
    try:
        line = Path(where.file).read_text(encoding="utf-8").splitlines()[where.line - 1]
    except (OSError, IndexError):
        return None
    equals = line.find("=", where.column - 1)
    if equals < 0:
        return None
    quote = min((i for i in (line.find('"', equals), line.find("'", equals)) if i >= 0), default=-1)
    if quote < 0 or line[quote + 1 : quote + 1 + len(raw)] != raw:
        return None
    return Pos(where.file, where.line, quote + 2)


def _shift(node: Any, start: Pos, file: str) -> Any:
    """A copy of an AST with every position of the parsed string (`file`, line 1) moved to
    where that string stands in the world file."""
    if isinstance(node, Pos):
        if node.file == file and node.line == 1:
            return Pos(start.file, start.line, start.column + node.column - 1)
        return node
    if isinstance(node, tuple):
        return tuple(_shift(item, start, file) for item in node)
    if is_dataclass(node) and not isinstance(node, type):
        changes = {f.name: _shift(getattr(node, f.name), start, file) for f in fields(node)}
        return replace(node, **changes)
    return node


def _parse_condition(text: str, table: _Table) -> Any:
    """Parse a `present_while` formula with the theory parser when it is available; its
    positions (and a syntax error's) point into the world file."""
    try:
        from sitcalc import parse as sc_parse
    except ImportError:
        return None
    parse_formula: Callable[..., Any] | None = getattr(sc_parse, "parse_formula", None)
    if parse_formula is None:
        return None
    raw = table.data["present_while"]
    start = _value_start(table, "present_while", raw)
    pseudo = f"<present_while of {table.title}>"
    try:
        formula = parse_formula(raw, pseudo)
    except CpmpError as exc:
        message = getattr(exc, "message", str(exc))
        pos = getattr(exc, "pos", None)
        where = table.where("present_while")
        if start is not None and isinstance(pos, Pos) and pos.line == 1:
            where = Pos(start.file, start.line, start.column + pos.column - 1)
        raise WorldError(
            f"{table.title}: 'present_while' is not a formula: {message}", pos=where
        ) from None
    except TypeError:
        return None
    return _shift(formula, start, pseudo) if start is not None else formula


def _obstacles(source: _Source, names: set[str]) -> tuple[Obstacle, ...]:
    out: list[Obstacle] = []
    for index, data in enumerate(_array(source, "obstacle")):
        table = _Table(source, ("obstacle", index), data, f"[[obstacle]] #{index + 1}")
        condition_text: str | None = None
        if table.has("present_while"):
            condition_text = table.string("present_while").strip()
            if not condition_text:
                raise table.error("present_while", f"{table.title}: 'present_while' is empty")
            if not table.has("name"):
                raise table.error(
                    None, f"{table.title}: a movable-state obstacle (present_while) needs a 'name'"
                )
        name = table.string("name", f"obstacle{index + 1}")
        _unique_name(table, name, names)
        shape = _shape(table)
        pose = _pose(table)
        condition = _parse_condition(condition_text, table) if condition_text else None
        table.finish()
        out.append(Obstacle(name, shape, pose, condition_text, condition, table.where()))
    return tuple(out)


def _unique_name(table: _Table, name: str, names: set[str]) -> None:
    if not re.fullmatch(r"[a-z][A-Za-z0-9_]*", name):
        raise table.error(
            "name",
            f"{table.title}: name {name!r} must start with a lower-case letter and "
            "contain only letters, digits and '_' (it is a constant of the theory)",
        )
    if name in names:
        raise table.error("name", f"{table.title}: the name {name!r} is used twice")
    names.add(name)


def _objects(source: _Source, names: set[str]) -> tuple[WorldObject, ...]:
    from .robot import rpy_matrix

    out: list[WorldObject] = []
    for index, data in enumerate(_array(source, "object")):
        table = _Table(source, ("object", index), data, f"[[object]] #{index + 1}")
        name = table.string("name")
        table.title = f"[[object]] {name!r}"
        _unique_name(table, name, names)
        pose = _pose(table)
        size = table.numbers("size", 3, positive=True, within=EXTENT)
        normal = table.vec3("normal", within=None)
        norm = math.sqrt(sum(v * v for v in normal))
        if norm == 0:
            raise table.error("normal", f"{table.title}: 'normal' must not be zero")
        unit = tuple(v / norm for v in normal)
        rot = rpy_matrix(pose.rpy)
        aligned = max(abs(sum(rot[k, i] * unit[k] for k in range(3))) for i in range(3))
        if aligned < 1 - 1e-6:
            raise table.error(
                "normal",
                f"{table.title}: 'normal' must be the normal of a face of the box "
                "(parallel to one of its axes)",
            )
        table.finish()
        out.append(WorldObject(name, pose, size, unit, table.where()))  # type: ignore[arg-type]
    return tuple(out)


_ATOM = re.compile(
    r"[a-z][A-Za-z0-9_]*(\((-?[0-9]+|[a-z][A-Za-z0-9_]*)(,(-?[0-9]+|[a-z][A-Za-z0-9_]*))*\))?"
)


def _labels(source: _Source, objects: tuple[WorldObject, ...]) -> tuple[Label, ...]:
    object_names = {o.name for o in objects}
    out: list[Label] = []
    seen: set[str] = set()
    for index, data in enumerate(_array(source, "label")):
        table = _Table(source, ("label", index), data, f"[[label]] #{index + 1}")
        atom = re.sub(r"\s+", "", table.string("atom"))
        if not _ATOM.fullmatch(atom):
            raise table.error(
                "atom",
                f"{table.title}: 'atom' must be a ground atom such as 'touching(key1)', "
                f"not {atom!r}",
            )
        if atom in seen:
            raise table.error("atom", f"{table.title}: atom {atom!r} has two labels")
        seen.add(atom)
        table.title = f"[[label]] {atom!r}"
        kind = table.string("kind", "hand_near")
        if kind not in LABEL_KINDS:
            raise table.error(
                "kind",
                f"{table.title}: unknown label kind {kind!r} (choose one of "
                + ", ".join(LABEL_KINDS)
                + ")",
            )
        if kind == "hand_in":
            lo = table.vec3("min")
            hi = table.vec3("max")
            if not all(a < b for a, b in zip(lo, hi, strict=True)):
                raise table.error("max", f"{table.title}: 'max' must exceed 'min' on every axis")
            for key in ("object", "distance"):
                if table.has(key):
                    raise table.error(key, f"{table.title}: '{key}' is for kind 'hand_near'")
            table.finish()
            out.append(Label(atom, kind, "", 0.0, lo, hi, table.where()))
            continue
        for key in ("min", "max"):
            if table.has(key):
                raise table.error(key, f"{table.title}: '{key}' is for kind 'hand_in'")
        obj = table.string("object")
        if obj not in object_names:
            raise table.error("object", f"{table.title}: no [[object]] named {obj!r}")
        distance = table.number("distance", 0.02, nonneg=True, within=DISTANCE)
        table.finish()
        out.append(Label(atom, kind, obj, distance, pos=table.where()))
    return tuple(out)


def _roadmap(source: _Source) -> RoadmapSettings:
    data = _subtable(source, "roadmap", False)
    if data is None:
        return RoadmapSettings()
    table = _Table(source, ("roadmap",), data, "[roadmap]")
    default = RoadmapSettings()
    planner = table.string("planner", default.planner).lower()
    if planner not in PLANNERS:
        raise table.error(
            "planner",
            f"[roadmap]: unknown planner {planner!r} (choose one of " + ", ".join(PLANNERS) + ")",
        )
    vertices = table.integer("vertices", default.vertices, VERTICES)
    seed = table.integer("seed", default.seed, SEED)
    resolution = table.number("resolution", default.resolution, within=RESOLUTION)
    neighbours = table.integer("neighbours", default.neighbours, NEIGHBOURS)
    efspace = table.number("efspace", within=EFSPACE) if table.has("efspace") else None
    table.finish()
    return RoadmapSettings(planner, vertices, seed, resolution, neighbours, efspace)


def _limits(source: _Source, dof: int) -> JointLimits:
    data = _subtable(source, "limits", False)
    if data is None:
        return JointLimits()
    table = _Table(source, ("limits",), data, "[limits]")
    values = {
        key: table.numbers(key, dof, positive=True, scalar_ok=True) if table.has(key) else None
        for key in ("velocity", "acceleration", "jerk")
    }
    table.finish()
    return JointLimits(**values)


_TOP_KEYS = ("robot", "obstacle", "object", "label", "roadmap", "limits", "name", "description",
             # the pick-and-place tables: motion.pickworld.load_pick_world reads them
             "movable", "surface", "pose", "gripper")


def load_world(path: str | Path) -> World:
    """Load and validate a world file (see docs/world.md); raises `WorldError`."""
    path = Path(path)
    if not path.is_file():
        raise WorldError(f"no world file {str(path)!r}", pos=None)
    source = _read_source(path)
    for key in source.data:
        if key not in _TOP_KEYS:
            pos = source.positions.get((key,), Pos(source.file, 1, 1))
            raise WorldError(f"unknown top-level key or table '{key}'", pos=pos)
    name = source.data.get("name", path.stem)
    if not isinstance(name, str):
        raise WorldError("'name' must be a string", pos=source.positions.get(("name",)))
    robot = _robot(source)
    names: set[str] = set()
    obstacles = _obstacles(source, names)
    objects = _objects(source, names)
    labels = _labels(source, objects)
    roadmap = _roadmap(source)
    _check_reachable_faces(obstacles, objects)
    limits = _limits(source, robot.dof)
    return World(str(path), robot, obstacles, objects, labels, roadmap, name, limits)


_SURFACE = 1e-6  # metres: a point this close to an obstacle's surface is on it


def _depth(obstacle: Obstacle, point: Sequence[float]) -> float | None:
    """How deep `point` lies inside the obstacle (its distance to the surface; <= 0 outside),
    for a box, a sphere or a cylinder; None for a mesh (not checked)."""
    from .robot import rpy_matrix

    shape = obstacle.shape
    rot = rpy_matrix(obstacle.pose.rpy)
    offset = [point[k] - obstacle.pose.xyz[k] for k in range(3)]
    local = [sum(rot[k, i] * offset[k] for k in range(3)) for i in range(3)]
    if shape.kind == "box":
        return min(shape.size[i] / 2 - abs(local[i]) for i in range(3))
    if shape.kind == "sphere":
        return shape.radius - math.sqrt(sum(v * v for v in local))
    if shape.kind == "cylinder":
        return min(shape.radius - math.hypot(local[0], local[1]), shape.length / 2 - abs(local[2]))
    return None


def _check_reachable_faces(obstacles: Sequence[Obstacle],
                           objects: Sequence[WorldObject]) -> None:
    """Refuse an object whose touchable face lies inside a static obstacle: a button pressed
    from within a wall cannot be right, and planning would only end in UNSOLVABLE without a
    word about the world. The face is a rectangle and the obstacles are convex, so it lies
    inside when its four corners do (a face flush with the obstacle's surface does not).
    Mesh obstacles are not checked."""
    for obj in objects:
        centre, _, u, v, hu, hv = obj.face()
        corners = [tuple(centre[k] + su * hu * u[k] + sv * hv * v[k] for k in range(3))
                   for su in (-1, 1) for sv in (-1, 1)]
        for obstacle in obstacles:
            if obstacle.movable:
                continue
            depths = [_depth(obstacle, corner) for corner in corners]
            if all(d is not None and d > _SURFACE for d in depths):
                where = (f" ({obstacle.pos.file}:{obstacle.pos.line})"
                         if obstacle.pos is not None else "")
                raise WorldError(
                    f"[[object]] {obj.name!r}: its touchable face lies inside the static "
                    f"obstacle {obstacle.name!r}{where} (its corners "
                    f"{min(d for d in depths if d is not None):.3g} m deep or more), so the "
                    "hand cannot touch it: move the object out of the obstacle", pos=obj.pos)
