"""The world's frozen dataclasses and the ranges its numeric keys accept
(docs/world.md)."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, field
from pathlib import Path
from typing import Any

from motion.world.robot import parse_urdf, rpy_matrix
from sitcalc.frozen import frozen
from sitcalc.language.ast import Pos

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
    (motion/decoding/timing.py); None where the world gives none. Not part of the content key: they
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


