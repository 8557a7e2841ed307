"""`load_world`: the sections of a world file read into a `World`, every key checked."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import fields, is_dataclass, replace
from pathlib import Path
from typing import Any

from motion.errors import MotionError, WorldError
from motion.world.model import (
    ANGLE,
    DISTANCE,
    EFSPACE,
    EXTENT,
    JOINT_LIMIT,
    LABEL_KINDS,
    MAX_JOINTS,
    MIN_JOINTS,
    NEIGHBOURS,
    PLANNERS,
    RESOLUTION,
    SCALE,
    SEED,
    SHAPES,
    VERTICES,
    GeneratedArm,
    JointLimits,
    Label,
    Obstacle,
    Pose,
    RoadmapSettings,
    Robot,
    Shape,
    World,
    WorldObject,
)
from motion.world.reader import (
    Source,
    Table,
    read_pose,
    read_source,
    resolve_file,
    subtable,
    table_array,
)
from motion.world.robot import parse_urdf, rpy_matrix
from sitcalc.errors import CpmpError
from sitcalc.language.ast import Pos


def _robot(source: Source) -> Robot:
    data = subtable(source, "robot", True)
    assert data is not None
    table = Table(source, ("robot",), data, "[robot]")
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
    table: Table, base: Pose, self_collision: bool, ignore: tuple[tuple[str, str], ...]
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
    table: Table, base: Pose, self_collision: bool, ignore: tuple[tuple[str, str], ...]
) -> Robot:

    path = resolve_file(table, "urdf", "URDF file")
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


def read_shape(table: Table) -> Shape:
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
    mesh = resolve_file(table, "mesh", "mesh file")
    if Path(mesh).suffix.lower() not in (".obj", ".stl"):
        raise table.error("mesh", f"{table.title}: meshes must be .obj or .stl files")
    scale = table.numbers("scale", 3, (1.0, 1.0, 1.0), positive=True, scalar_ok=True,
                          within=SCALE)
    return Shape("mesh", mesh=mesh, scale=scale)  # type: ignore[arg-type]


def _value_start(table: Table, key: str, raw: str) -> Pos | None:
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


def _parse_condition(text: str, table: Table) -> Any:
    """Parse a `present_while` formula with the theory parser when it is available; its
    positions (and a syntax error's) point into the world file."""
    try:
        from sitcalc.language import parse as sc_parse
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


def _obstacles(source: Source, names: set[str]) -> tuple[Obstacle, ...]:
    out: list[Obstacle] = []
    for index, data in enumerate(table_array(source, "obstacle")):
        table = Table(source, ("obstacle", index), data, f"[[obstacle]] #{index + 1}")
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
        shape = read_shape(table)
        pose = read_pose(table)
        condition = _parse_condition(condition_text, table) if condition_text else None
        table.finish()
        out.append(Obstacle(name, shape, pose, condition_text, condition, table.where()))
    return tuple(out)


def _unique_name(table: Table, name: str, names: set[str]) -> None:
    if not re.fullmatch(r"[a-z][A-Za-z0-9_]*", name):
        raise table.error(
            "name",
            f"{table.title}: name {name!r} must start with a lower-case letter and "
            "contain only letters, digits and '_' (it is a constant of the theory)",
        )
    if name in names:
        raise table.error("name", f"{table.title}: the name {name!r} is used twice")
    names.add(name)


def _objects(source: Source, names: set[str]) -> tuple[WorldObject, ...]:

    out: list[WorldObject] = []
    for index, data in enumerate(table_array(source, "object")):
        table = Table(source, ("object", index), data, f"[[object]] #{index + 1}")
        name = table.string("name")
        table.title = f"[[object]] {name!r}"
        _unique_name(table, name, names)
        pose = read_pose(table)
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


def _labels(source: Source, objects: tuple[WorldObject, ...]) -> tuple[Label, ...]:
    object_names = {o.name for o in objects}
    out: list[Label] = []
    seen: set[str] = set()
    for index, data in enumerate(table_array(source, "label")):
        table = Table(source, ("label", index), data, f"[[label]] #{index + 1}")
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


def _roadmap(source: Source) -> RoadmapSettings:
    data = subtable(source, "roadmap", False)
    if data is None:
        return RoadmapSettings()
    table = Table(source, ("roadmap",), data, "[roadmap]")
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


def _limits(source: Source, dof: int) -> JointLimits:
    data = subtable(source, "limits", False)
    if data is None:
        return JointLimits()
    table = Table(source, ("limits",), data, "[limits]")
    values = {
        key: table.numbers(key, dof, positive=True, scalar_ok=True) if table.has(key) else None
        for key in ("velocity", "acceleration", "jerk")
    }
    table.finish()
    return JointLimits(**values)


_TOP_KEYS = ("robot", "obstacle", "object", "label", "roadmap", "limits", "name", "description",
             # the pick-and-place tables: motion.pickplace.world.load_pick_world reads them
             "movable", "surface", "pose", "gripper")


def load_world(path: str | Path) -> World:
    """Load and validate a world file (see docs/world.md); raises `WorldError`."""
    path = Path(path)
    if not path.is_file():
        raise WorldError(f"no world file {str(path)!r}", pos=None)
    source = read_source(path)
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
