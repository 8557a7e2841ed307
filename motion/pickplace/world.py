"""Objects the robot moves: the pick-and-place part of a world file (docs/world.md).

A world file may describe, beside its robot and obstacles, *movable objects* the robot picks
up and puts down:

* `[[surface]]`: the top face of a box obstacle on which objects may rest, with `placements`
  stable poses sampled on it (the paper's `Pstable`, made finite): `table_1`, `table_2`, ...
* `[[pose]]`: poses given by name (an object's initial pose, a spot a goal names);
* `[[movable]]`: an object (box, cylinder, sphere or mesh, or a URDF file's one collision
  element), its initial pose (`at`, a pose name), the surfaces it may rest on and its grasps
  (generated for boxes and cylinders: top and side grasps, or given as transforms);
* `[gripper]`: the hand's grasp point (between the fingertips) and how grasps are made.

Every pose is a constant the theory can name: `at(O, P)` (object `O` rests at pose `P`) and
`holding(O)` are the shared fluents the world labels. A pose is a point of a surface, the
same name for every object; where an object stands at a pose depends on its shape (its
bottom rests on the surface, `clearance` above it).

`load_pick_world(path)` reads these tables (with the same located errors as the rest of the
world file, `sitcalc.errors.WorldError` at file:line:column) into a `PickWorld`; the robot,
obstacles and roadmap settings stay in `World` (`motion.world.load_world`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import field
from pathlib import Path
from typing import Any

import numpy as np

from motion.errors import MotionError, WorldError
from motion.world import Obstacle, Pose, Shape, World, load_world
from motion.world.load import read_shape
from motion.world.reader import (
    Source,
    Table,
    read_source,
    resolve_file,
    subtable,
    table_array,
)
from motion.world.robot import matrix_quaternion, parse_urdf, rpy_matrix, transform
from sitcalc.frozen import frozen
from sitcalc.language.ast import Pos

GENERATED_GRASPS = ("top_x", "top_y", "side_px", "side_nx", "side_py", "side_ny")
GRASP_GROUPS = {"top": ("top_x", "top_y"), "side": ("side_px", "side_nx", "side_py", "side_ny")}
_NAME = re.compile(r"[a-z][A-Za-z0-9_]*\Z")


# --------------------------------------------------------------------------- dataclasses


@frozen
class Surface:
    """The top face of the box obstacle `obstacle`: `centre` (world, the face's middle),
    `half` its half extents along the box's `yaw`ed axes, `top` its height."""

    name: str
    obstacle: str
    centre: tuple[float, float]
    half: tuple[float, float]
    yaw: float
    top: float
    placements: int
    margin: float
    pos: Pos | None = field(default=None, compare=False, hash=False, repr=False)

    def contains(self, xy: Sequence[float], inset: float = 0.0) -> bool:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = xy[0] - self.centre[0], xy[1] - self.centre[1]
        u, v = c * dx + s * dy, -s * dx + c * dy
        return abs(u) <= self.half[0] - inset + 1e-12 and abs(v) <= self.half[1] - inset + 1e-12


@frozen
class PlacePose:
    """A pose objects may rest at: a point `xy` of `surface` and a `yaw`. `sampled`: one of
    the surface's stable placements (else given by a `[[pose]]`)."""

    name: str
    surface: str
    xy: tuple[float, float]
    yaw: float
    sampled: bool
    pos: Pos | None = field(default=None, compare=False, hash=False, repr=False)


@frozen
class Grasp:
    """How the hand holds an object: `xyz`, `rpy` place the object's frame in the hand
    link's frame (the attached object moves with the hand by this transform); `approach` is
    the unit direction, in the hand frame, along which the hand moves onto the object."""

    name: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    approach: tuple[float, float, float] = (0.0, 0.0, 1.0)


@frozen
class Movable:
    """An object the robot moves: its `shape` (frame at its centre; a mesh's own frame),
    initial pose `start` (a pose name), the surfaces it may rest on, its grasps, and its
    extent below its frame's origin (`below`: how high its origin stands over a surface)."""

    name: str
    shape: Shape
    start: str
    surfaces: tuple[str, ...]
    grasps: tuple[Grasp, ...]
    below: float
    radius: float  # footprint radius about the origin (for spacing the sampled poses)
    color: tuple[float, float, float, float]
    pos: Pos | None = field(default=None, compare=False, hash=False, repr=False)
    at_pos: Pos | None = field(default=None, compare=False, hash=False, repr=False)


@frozen
class Gripper:
    """`tcp`: the grasp point in the hand frame (between the fingertips); `max_width`: the
    widest object side the fingers close on; `approach`: the pre-grasp distance (m) along the
    grasp's approach; `clearance`: how far above its surface an object rests (m, so a placed
    object does not touch the surface; more than the fast backend's 5 mm clearance, within
    which it calls a held object touching); `ik_restarts`: IK attempts per pose and grasp;
    `fingers`: joint values of the (open) fingers, by joint name."""

    tcp: tuple[float, float, float] = (0.0, 0.0, 0.105)
    max_width: float = 0.07
    approach: float = 0.08
    clearance: float = 0.008
    ik_restarts: int = 12
    fingers: tuple[tuple[str, float], ...] = ()


@frozen
class PickWorld:
    """The movable objects of a world, their surfaces, poses and the gripper."""

    world: World
    movables: tuple[Movable, ...]
    surfaces: tuple[Surface, ...]
    poses: tuple[PlacePose, ...]
    gripper: Gripper

    def movable(self, name: str) -> Movable:
        return next(m for m in self.movables if m.name == name)

    def pose(self, name: str) -> PlacePose:
        return next(p for p in self.poses if p.name == name)

    def surface(self, name: str) -> Surface:
        return next(s for s in self.surfaces if s.name == name)

    def poses_of(self, movable: Movable) -> tuple[PlacePose, ...]:
        """The poses `movable` may rest at (those on its surfaces)."""
        return tuple(p for p in self.poses if p.surface in movable.surfaces)

    def object_matrix(self, movable: Movable, pose: PlacePose) -> np.ndarray:
        """4x4 world transform of `movable` resting at `pose`."""
        top = self.surface(pose.surface).top
        z = top + movable.below + self.gripper.clearance
        return transform((pose.xy[0], pose.xy[1], z), (0.0, 0.0, pose.yaw))

    def obstacle_name(self, movable: Movable, pose: PlacePose) -> str:
        """The movable-state obstacle standing for `movable` at `pose` (present while
        `at(movable, pose)`)."""
        return f"{movable.name}_at_{pose.name}"

    def atoms(self) -> tuple[str, ...]:
        """Every shared atom the world labels: `at(O,P)` for the poses O may rest at,
        `holding(O)`, and the atoms of its `[[label]]` entries."""
        out = [f"at({m.name},{p.name})" for m in self.movables for p in self.poses_of(m)]
        out.extend(f"holding({m.name})" for m in self.movables)
        out.extend(self.world.label_atoms)
        return tuple(out)

    def pose_obstacles(self, exclude: str | None = None) -> tuple[Obstacle, ...]:
        """One movable-state obstacle per (object, pose), present while `at(O,P)`; without
        the poses of object `exclude` (the held one)."""
        out = []
        for m in self.movables:
            if m.name == exclude:
                continue
            for p in self.poses_of(m):
                mat = self.object_matrix(m, p)
                out.append(Obstacle(self.obstacle_name(m, p), m.shape,
                                    Pose(tuple(mat[:3, 3]), (0.0, 0.0, p.yaw)),
                                    f"at({m.name},{p.name})"))
        return tuple(out)


# --------------------------------------------------------------------------- loading

def has_movables(path: str | Path) -> bool:
    """Does the world file (or a file it extends) describe movable objects? False for a file
    that is not a readable world (the caller's own loading reports why)."""
    try:
        source = read_source(Path(path))
    except WorldError:
        return False
    return bool(source.data.get("movable"))


def load_pick_world(path: str | Path, world: World | None = None) -> PickWorld:
    """The movable objects of the world file `path` (its robot and obstacles: `world`, or
    `load_world(path)`). Raises `WorldError` at the offending key."""
    path = Path(path)
    world = world or load_world(path)
    source = read_source(path)
    gripper = _gripper(source, world)
    obstacles = {o.name: o for o in world.obstacles}
    surfaces = _surfaces(source, obstacles)
    names = {o.name for o in world.obstacles} | {o.name for o in world.objects}
    movables_raw = table_array(source, "movable")
    if not movables_raw:
        raise WorldError("the world has no [[movable]] object", pos=Pos(source.file, 1, 1))
    given = _given_poses(source, surfaces)
    movables = _movables(source, surfaces, given, gripper, names)
    poses = given + _sample_poses(surfaces, movables, given, world.roadmap.seed,
                                  world.static_obstacles)
    seen: dict[str, PlacePose] = {}
    for p in poses:
        if p.name in seen or p.name in names or p.name in {s.name for s in surfaces}:
            raise WorldError(f"the pose name {p.name!r} is used twice", pos=p.pos)
        seen[p.name] = p
    pick = PickWorld(world, movables, surfaces, poses, gripper)
    for m in movables:
        start = seen.get(m.start)
        if start is None:
            raise WorldError(f"[[movable]] {m.name}: 'at' must name a pose (a [[pose]] or a "
                             f"sampled placement: {', '.join(seen)}), not {m.start!r}",
                             pos=m.at_pos)
        if start.surface not in m.surfaces:
            raise WorldError(f"[[movable]] {m.name}: its pose {m.start!r} is on "
                             f"{start.surface!r}, not one of its surfaces", pos=m.at_pos)
    _check_start_overlap(pick)
    if len(pick.pose_obstacles()) + len(world.movable_obstacles) > 63:
        raise WorldError(f"{len(pick.pose_obstacles())} (object, pose) pairs: at most 63 "
                         "movable-state obstacles fit a roadmap's bit masks; use fewer "
                         "placements", pos=Pos(source.file, 1, 1))
    return pick


def _gripper(source: Source, world: World) -> Gripper:
    data = subtable(source, "gripper", False)
    if data is None:
        return Gripper()
    table = Table(source, ("gripper",), data, "[gripper]")
    fingers_raw = table.raw("fingers") if table.has("fingers") else {}
    if not isinstance(fingers_raw, dict):
        raise table.error("fingers", "[gripper]: 'fingers' must be a table {joint = value}")
    fingers = []
    for joint, value in fingers_raw.items():
        if joint not in world.robot.joint_names:
            raise table.error("fingers", f"[gripper]: the robot has no joint {joint!r}")
        k = world.robot.joint_names.index(joint)
        if not isinstance(value, int | float) or not (
                world.robot.lower[k] <= value <= world.robot.upper[k]):
            raise table.error("fingers", f"[gripper]: finger joint {joint} = {value!r} is not a "
                              f"number within [{world.robot.lower[k]:g}, {world.robot.upper[k]:g}]")
        fingers.append((joint, float(value)))
    gripper = Gripper(
        tcp=table.vec3("tcp", Gripper.tcp),
        max_width=table.number("max_width", Gripper.max_width, positive=True),
        approach=table.number("approach", Gripper.approach, positive=True),
        clearance=table.number("clearance", Gripper.clearance, nonneg=True),
        ik_restarts=max(1, table.integer("ik_restarts", Gripper.ik_restarts)),
        fingers=tuple(fingers),
    )
    table.finish()
    return gripper


def _check_name(table: Table, name: str) -> None:
    if not _NAME.match(name):
        raise table.error("name", f"{table.title}: name {name!r} must start with a lower-case "
                          "letter and contain only letters, digits and '_' (it is a constant "
                          "of the theory)")


def _surfaces(source: Source, obstacles: dict[str, Obstacle]) -> tuple[Surface, ...]:
    out: list[Surface] = []
    for index, data in enumerate(table_array(source, "surface")):
        table = Table(source, ("surface", index), data, f"[[surface]] #{index + 1}")
        name = table.string("name")
        _check_name(table, name)
        if any(s.name == name for s in out):
            raise table.error("name", f"{table.title}: the surface {name!r} is defined twice")
        obstacle_name = table.string("obstacle", name)
        obstacle = obstacles.get(obstacle_name)
        if obstacle is None:
            raise table.error("obstacle" if table.has("obstacle") else "name",
                              f"{table.title}: no obstacle {obstacle_name!r} to rest on")
        if obstacle.shape.kind != "box" or obstacle.movable:
            raise table.error("obstacle", f"{table.title}: the obstacle {obstacle_name!r} must "
                              "be a static box (its top face is the surface)")
        roll, pitch, yaw = obstacle.pose.rpy
        if abs(roll) > 1e-9 or abs(pitch) > 1e-9:
            raise table.error("obstacle", f"{table.title}: the obstacle {obstacle_name!r} is "
                              "tilted (only a yaw keeps its top face level)")
        placements = table.integer("placements", 0)
        if placements < 0:
            raise table.error("placements", f"{table.title}: 'placements' must not be negative")
        margin = table.number("margin", 0.02, nonneg=True)
        size = obstacle.shape.size
        xyz = obstacle.pose.xyz
        table.finish()
        out.append(Surface(name, obstacle_name, (xyz[0], xyz[1]), (size[0] / 2, size[1] / 2),
                           yaw, xyz[2] + size[2] / 2, placements, margin, table.where()))
    return tuple(out)


def _given_poses(source: Source, surfaces: tuple[Surface, ...]) -> tuple[PlacePose, ...]:
    by_name = {s.name: s for s in surfaces}
    out: list[PlacePose] = []
    for index, data in enumerate(table_array(source, "pose")):
        table = Table(source, ("pose", index), data, f"[[pose]] #{index + 1}")
        name = table.string("name")
        _check_name(table, name)
        surface = table.string("surface")
        if surface not in by_name:
            raise table.error("surface", f"{table.title}: no [[surface]] named {surface!r}")
        xy = table.numbers("xy", 2)
        yaw = table.number("yaw", 0.0)
        if not by_name[surface].contains(xy):
            raise table.error("xy", f"{table.title}: {list(xy)} is not on the surface {surface!r}")
        table.finish()
        out.append(PlacePose(name, surface, (xy[0], xy[1]), yaw, False, table.where()))
    return tuple(out)


def _extent(shape: Shape) -> tuple[float, float]:
    """(below, footprint radius) of an upright shape about its frame's origin."""
    if shape.kind == "box":
        return shape.size[2] / 2, math.hypot(shape.size[0], shape.size[1]) / 2
    if shape.kind == "cylinder":
        return shape.length / 2, shape.radius
    if shape.kind == "sphere":
        return shape.radius, shape.radius
    from motion.world.robot import load_mesh

    assert shape.mesh is not None  # a mesh shape has its file (read_shape)
    points = np.asarray(load_mesh(shape.mesh)[0], dtype=np.float64) * np.asarray(shape.scale)
    return float(-points[:, 2].min()), float(np.hypot(points[:, 0], points[:, 1]).max())


def generated_grasps(shape: Shape, gripper: Gripper) -> dict[str, Grasp]:
    """Top and side grasps of a box or a cylinder whose side between the fingers fits
    `gripper.max_width`. The hand's z axis is its approach, its y axis the fingers' closing
    direction (the Panda's and most parallel grippers' convention); the grasp point `tcp`
    is put at the object's centre."""
    if shape.kind == "box":
        sx, sy, sz = shape.size
    elif shape.kind == "cylinder":
        sx = sy = 2 * shape.radius
        sz = shape.length
    else:
        return {}
    tcp = np.asarray(gripper.tcp, dtype=float)
    # (name, hand z in the object frame, hand y in the object frame, width between fingers)
    axes = {
        "top_x": ((0, 0, -1), (1, 0, 0), sx),
        "top_y": ((0, 0, -1), (0, 1, 0), sy),
        "side_px": ((1, 0, 0), (0, 1, 0), sy),
        "side_nx": ((-1, 0, 0), (0, -1, 0), sy),
        "side_py": ((0, 1, 0), (-1, 0, 0), sx),
        "side_ny": ((0, -1, 0), (1, 0, 0), sx),
    }
    del sz
    out: dict[str, Grasp] = {}
    for name, (z, y, width) in axes.items():
        if width > gripper.max_width:
            continue
        zh, yh = np.asarray(z, dtype=float), np.asarray(y, dtype=float)
        xh = np.cross(yh, zh)
        rot_obj_hand = np.column_stack([xh, yh, zh])  # hand axes in the object frame
        # hand origin in the object frame: the tcp lands on the object's centre
        origin = -rot_obj_hand @ tcp
        mat = np.eye(4)
        mat[:3, :3] = rot_obj_hand
        mat[:3, 3] = origin
        inv = np.linalg.inv(mat)  # the object in the hand frame
        gx, gy, gz = (float(v) for v in inv[:3, 3])
        out[name] = Grasp(name, (gx, gy, gz),
                          _rpy(inv[:3, :3]), (0.0, 0.0, 1.0))
    return out


def _rpy(rot: np.ndarray) -> tuple[float, float, float]:
    """Fixed-axis roll, pitch, yaw of a rotation matrix (R = Rz(y) Ry(p) Rx(r))."""
    from motion.quiet import import_pybullet

    quat = matrix_quaternion(rot)
    return tuple(float(v) for v in import_pybullet().getEulerFromQuaternion(quat))  # type: ignore[return-value]


def _movables(source: Source, surfaces: tuple[Surface, ...], given: tuple[PlacePose, ...],
              gripper: Gripper, names: set[str]) -> tuple[Movable, ...]:
    out: list[Movable] = []
    # not the arm's orange or the hand's red (motion/render/style.py), so a held object shows
    palette = ((0.15, 0.35, 0.95, 1), (0.2, 0.75, 0.3, 1), (0.6, 0.3, 0.8, 1),
               (0.95, 0.85, 0.1, 1), (0.1, 0.75, 0.8, 1))
    for index, data in enumerate(table_array(source, "movable")):
        table = Table(source, ("movable", index), data, f"[[movable]] #{index + 1}")
        name = table.string("name")
        _check_name(table, name)
        if name in names or any(m.name == name for m in out):
            raise table.error("name", f"{table.title}: the name {name!r} is used twice")
        shape = urdf_shape(table) if table.has("urdf") else read_shape(table)
        start = table.string("at")  # checked once the sampled poses are known
        all_surfaces = tuple(s.name for s in surfaces)
        raw = table.raw("surfaces") if table.has("surfaces") else list(all_surfaces)
        if not isinstance(raw, list) or not all(isinstance(s, str) for s in raw):
            raise table.error("surfaces", f"{table.title}: 'surfaces' must be a list of names")
        for s in raw:
            if s not in all_surfaces:
                raise table.error("surfaces", f"{table.title}: no [[surface]] named {s!r}")
        grasps = _grasps(table, shape, gripper)
        color = table.numbers("color", 3, palette[index % len(palette)][:3])
        below, radius = _extent(shape)
        table.finish()
        out.append(Movable(name, shape, start, tuple(raw), grasps, below, radius,
                           (color[0], color[1], color[2], 1.0), table.where(),
                           table.where("at")))
    return tuple(out)


def urdf_shape(table: Table) -> Shape:
    """The shape of a movable given as a URDF file (`urdf`, found like a mesh file): its one
    link's one collision element (box, sphere, cylinder or mesh), as a shape with its frame at
    the element's origin. The element's rotation must keep the shape upright: a box may be
    turned by quarter turns (its size permuted), a cylinder only about its axis, a mesh not
    at all (a sphere any way)."""
    if table.has("shape"):
        raise table.error("urdf", f"{table.title}: give 'shape' or 'urdf', not both")
    path = resolve_file(table, "urdf", "URDF file")
    try:
        model = parse_urdf(path)
    except MotionError as exc:
        raise table.error("urdf", f"{table.title}: {exc}") from None
    geoms = [(link, g) for link in range(-1, len(model.links)) for g in model.link_geoms(link)]
    where = f"{table.title}: the URDF {Path(path).name!r}"
    if len(geoms) != 1:
        raise table.error("urdf", f"{where} has {len(geoms)} collision elements; a movable's "
                                  "URDF has one link with one collision element")
    geom = geoms[0][1]
    rot = rpy_matrix(geom.rpy)
    axis_aligned = np.allclose(np.abs(rot), np.round(np.abs(rot)), atol=1e-6)
    if geom.kind == "box":
        if not axis_aligned:
            raise table.error("urdf", f"{where}: its box is not turned by quarter turns")
        size = np.abs(rot) @ np.asarray(geom.size, dtype=float)
        return Shape("box", size=(float(size[0]), float(size[1]), float(size[2])))
    if geom.kind == "sphere":
        return Shape("sphere", radius=geom.radius)
    if geom.kind == "cylinder":
        if not np.allclose(np.abs(rot[:, 2]), (0.0, 0.0, 1.0), atol=1e-6):
            raise table.error("urdf", f"{where}: its cylinder does not stand upright")
        return Shape("cylinder", radius=geom.radius, length=geom.length)
    if geom.kind == "mesh" and geom.mesh is not None:
        if not np.allclose(rot, np.eye(3), atol=1e-9):
            raise table.error("urdf", f"{where}: its mesh is rotated (give the mesh itself)")
        return Shape("mesh", mesh=geom.mesh, scale=geom.scale)
    raise table.error("urdf", f"{where}: a {geom.kind} collision element is not supported "
                              "(box, sphere, cylinder or mesh)")


def _grasps(table: Table, shape: Shape, gripper: Gripper) -> tuple[Grasp, ...]:
    """An object's grasps: generated ones by name (`top`, `side`, or one of
    `GENERATED_GRASPS`) and given ones as tables; the default is top and side."""
    generated = generated_grasps(shape, gripper)
    raw = table.raw("grasps") if table.has("grasps") else ["top", "side"]
    if not isinstance(raw, list):
        raise table.error("grasps", f"{table.title}: 'grasps' must be a list")
    out: list[Grasp] = []
    for item in raw:
        if isinstance(item, str):
            out.extend(_named_grasps(table, item, generated))
        elif isinstance(item, dict):
            out.append(_given_grasp(table, item))
        else:
            raise table.error("grasps", f"{table.title}: 'grasps' entries are names or tables")
    grasp_names = [g.name for g in out]
    if len(set(grasp_names)) != len(grasp_names):
        raise table.error("grasps", f"{table.title}: a grasp is named twice")
    if not out:
        raise table.error("grasps" if table.has("grasps") else "shape",
                          f"{table.title}: no grasp fits the gripper (max_width "
                          f"{gripper.max_width:g} m); give grasps as tables")
    for g in out:
        if not _NAME.match(g.name):
            raise table.error("grasps", f"{table.title}: grasp name {g.name!r} must be lower-case")
    return tuple(out)


def _named_grasps(table: Table, item: str, generated: dict[str, Grasp]) -> list[Grasp]:
    """The generated grasps a name stands for (a group such as `top`, or one grasp); those
    the gripper cannot close on are left out."""
    names = GRASP_GROUPS.get(item, (item,))
    if any(n not in GENERATED_GRASPS for n in names):
        raise table.error("grasps", f"{table.title}: unknown grasp {item!r} (generated "
                          f"ones: top, side, {', '.join(GENERATED_GRASPS)}; or a table "
                          "{name, pos, rpy})")
    return [generated[n] for n in names if n in generated]


def _given_grasp(table: Table, item: dict[str, Any]) -> Grasp:
    """A grasp given as a table {name, pos, rpy, approach}: the object's pose in the hand
    frame and the direction the hand approaches it from (normalised)."""
    keys = set(item) - {"name", "pos", "rpy", "approach"}
    if keys or "name" not in item or "pos" not in item:
        raise table.error("grasps", f"{table.title}: a given grasp is a table "
                          "{name, pos, rpy, approach} (pos: the object in the hand frame)")
    try:
        xyz = tuple(float(v) for v in item["pos"])
        rpy = tuple(float(v) for v in item.get("rpy", (0, 0, 0)))
        approach = tuple(float(v) for v in item.get("approach", (0, 0, 1)))
    except (TypeError, ValueError):
        raise table.error("grasps", f"{table.title}: grasp {item['name']!r}: pos, rpy and "
                          "approach are 3 numbers each") from None
    if len(xyz) != 3 or len(rpy) != 3 or len(approach) != 3:
        raise table.error("grasps", f"{table.title}: grasp {item['name']!r}: pos, rpy "
                          "and approach are 3 numbers each")
    norm = math.sqrt(sum(a * a for a in approach))
    if norm == 0:
        raise table.error("grasps", f"{table.title}: grasp approach must not be zero")
    return Grasp(str(item["name"]), xyz, rpy,  # type: ignore[arg-type]
                 tuple(a / norm for a in approach))  # type: ignore[arg-type]


def _blocked(xy: np.ndarray, radius: float, bottom: float, height: float,
             obstacles: tuple[Obstacle, ...], own: str) -> bool:
    """Does an upright footprint disc (`radius` about `xy`, from `bottom` up by `height`)
    meet a static box obstacle other than `own` (bounding boxes, conservatively)?"""
    for o in obstacles:
        if o.name == own or o.shape.kind != "box":
            continue
        half = np.abs(rpy_matrix(o.pose.rpy)) @ (np.asarray(o.shape.size) / 2)
        lo, hi = np.asarray(o.pose.xyz) - half, np.asarray(o.pose.xyz) + half
        if (lo[2] < bottom + height and hi[2] > bottom + 1e-9
                and lo[0] - radius < xy[0] < hi[0] + radius
                and lo[1] - radius < xy[1] < hi[1] + radius):
            return True
    return False


def _sample_poses(surfaces: tuple[Surface, ...], movables: tuple[Movable, ...],
                  given: tuple[PlacePose, ...], seed: int,
                  obstacles: tuple[Obstacle, ...]) -> tuple[PlacePose, ...]:
    """`placements` stable placements per surface: uniform points of its top face (kept
    `margin` plus the largest footprint inside its edges), at least two footprints apart
    from each other and from the given poses on it, so that objects at different poses
    never overlap, and clear of the other static boxes (a sink standing on a table).
    Deterministic in `[roadmap] seed`."""
    out: list[PlacePose] = []
    for k, surface in enumerate(surfaces):
        if surface.placements == 0:
            continue
        users = [m for m in movables if surface.name in m.surfaces] or list(movables)
        radius = max(m.radius for m in users)
        height = max(2 * m.below for m in users)
        inset = surface.margin + radius
        if inset >= min(surface.half):
            raise WorldError(f"[[surface]] {surface.name}: too small for its objects "
                             f"(footprint radius {radius:.3f} m, margin {surface.margin:g})",
                             pos=surface.pos)
        rng = np.random.default_rng([seed, k])
        taken = [np.asarray(p.xy) for p in given if p.surface == surface.name]
        found: list[tuple[float, float]] = []
        c, s = math.cos(surface.yaw), math.sin(surface.yaw)
        for _ in range(4000):
            if len(found) == surface.placements:
                break
            u = rng.uniform(-surface.half[0] + inset, surface.half[0] - inset)
            v = rng.uniform(-surface.half[1] + inset, surface.half[1] - inset)
            xy = np.array([surface.centre[0] + c * u - s * v, surface.centre[1] + s * u + c * v])
            if _blocked(xy, radius, surface.top, height, obstacles, surface.obstacle):
                continue
            if all(np.linalg.norm(xy - t) >= 2 * radius + 0.01 for t in taken):
                taken.append(xy)
                found.append((round(float(xy[0]), 4), round(float(xy[1]), 4)))
        if len(found) < surface.placements:
            raise WorldError(f"[[surface]] {surface.name}: only {len(found)} of "
                             f"{surface.placements} placements fit without overlapping",
                             pos=surface.pos)
        out.extend(PlacePose(f"{surface.name}_{i + 1}", surface.name, xy, surface.yaw, True,
                             surface.pos) for i, xy in enumerate(found))
    return tuple(out)


def _check_start_overlap(pick: PickWorld) -> None:
    starts = [(m, pick.pose(m.start)) for m in pick.movables]
    for i, (a, pa) in enumerate(starts):
        for b, pb in starts[i + 1:]:
            if pa.name == pb.name:
                raise WorldError(f"[[movable]] {b.name}: starts at {pa.name!r} like {a.name!r}",
                                 pos=b.at_pos)
