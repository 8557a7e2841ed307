"""World descriptions: `world.toml` loaded into frozen dataclasses (schema in docs/world.md).

`load_world(path) -> World` validates every key; an error raises `motion.errors.WorldError`
with the position (file, line, column) of the offending key, or of its table header when a
key is missing. `tomllib` gives no positions, so `reader` scans the text for table headers
and keys itself.

A world file may start with `extends = "other.toml"`: the other file is loaded first, then
the tables of this file are merged into it key by key (`[robot]`, `[roadmap]`) and its arrays
of tables (`[[obstacle]]`, `[[object]]`, `[[label]]`) are appended. Errors still name the file
and line where the offending key was written.

The package: `model` (the frozen dataclasses and the accepted ranges), `reader` (the TOML
text with positions, `extends`, typed tables), `load` (each section read, `load_world`).
"""

from motion.world.load import load_world
from motion.world.model import (
    ANGLE,
    COORDINATE,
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
    SCHEMA_VERSION,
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
    Vec3,
    World,
    WorldObject,
)

__all__ = [
    "ANGLE",
    "COORDINATE",
    "DISTANCE",
    "EFSPACE",
    "EXTENT",
    "GeneratedArm",
    "JOINT_LIMIT",
    "JointLimits",
    "LABEL_KINDS",
    "MAX_JOINTS",
    "MIN_JOINTS",
    "Label",
    "NEIGHBOURS",
    "Obstacle",
    "PLANNERS",
    "Pose",
    "RESOLUTION",
    "RoadmapSettings",
    "Robot",
    "SCALE",
    "SCHEMA_VERSION",
    "SEED",
    "SHAPES",
    "Shape",
    "VERTICES",
    "Vec3",
    "World",
    "WorldObject",
    "load_world",
]
