"""Robot models: URDF parsing, the generated serial arm, and forward kinematics in numpy.

Two kinds of robot share one model, `RobotModel`:

* a URDF robot: the file is parsed here (links, joints, collision geometry), so forward
  kinematics and the fcl backend need no simulator;
* a generated serial arm (`[robot] joints = N` in world.toml): a rotating base (yaw about z)
  followed by N-1 pitch joints (about the yawed y axis), as in the paper's 5-DOF arm. Its URDF
  is generated (and written to a cache directory so pybullet can load it) and parsed back by the
  same code, so both robots go through one path; the arm also has a vectorised closed-form
  forward kinematics, `arm_segments`, which the fast collision path uses.

Link indices follow pybullet: the root link is -1 and joint j's child link is link j; joints
are numbered depth-first from the root, children in document order. Configurations list the
non-fixed joints in that order.
"""

from __future__ import annotations

import hashlib
import math
import os
import struct
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from motion.errors import MotionError
from sitcalc.compile.resources import cache_root
from sitcalc.frozen import frozen

if TYPE_CHECKING:
    from motion.world import GeneratedArm, Robot

Vec3 = tuple[float, float, float]

MOVABLE_TYPES = ("revolute", "continuous", "prismatic")


# --------------------------------------------------------------------------- rotations


def rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    """The URDF rotation `Rz(yaw) @ Ry(pitch) @ Rx(roll)` of fixed-axis roll-pitch-yaw."""
    r, p, y = (float(v) for v in rpy)
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def transform(xyz: Sequence[float], rpy: Sequence[float]) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rpy_matrix(rpy)
    out[:3, 3] = np.asarray(xyz, dtype=float)
    return out


def matrix_quaternion(rot: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (pybullet's order)."""
    m = rot
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = math.sqrt(trace + 1.0) * 2
        w, x = 0.25 * s, (m[2, 1] - m[1, 2]) / s
        y, z = (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        w, x = (m[2, 1] - m[1, 2]) / s, 0.25 * s
        y, z = (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        w, x = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s
        y, z = 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        w, x = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s
        y, z = (m[1, 2] + m[2, 1]) / s, 0.25 * s
    return (float(x), float(y), float(z), float(w))


def axis_rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Batched Rodrigues: rotations (B, 3, 3) about the unit `axis` by `angles` (B,)."""
    x, y, z = axis
    c = np.cos(angles)
    s = np.sin(angles)
    t = 1.0 - c
    out = np.empty(angles.shape + (3, 3))
    out[..., 0, 0] = t * x * x + c
    out[..., 0, 1] = t * x * y - s * z
    out[..., 0, 2] = t * x * z + s * y
    out[..., 1, 0] = t * x * y + s * z
    out[..., 1, 1] = t * y * y + c
    out[..., 1, 2] = t * y * z - s * x
    out[..., 2, 0] = t * x * z - s * y
    out[..., 2, 1] = t * y * z + s * x
    out[..., 2, 2] = t * z * z + c
    return out


# --------------------------------------------------------------------------- the model


@frozen
class Geom:
    """One collision element of a link, in the link frame (URDF conventions: cylinders and
    capsules along local z, centred on the origin; capsule `length` between the cap centres)."""

    kind: str  # "box" | "sphere" | "cylinder" | "capsule" | "mesh"
    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)
    size: Vec3 = (0.0, 0.0, 0.0)  # box: full extents
    radius: float = 0.0
    length: float = 0.0
    mesh: str | None = None  # absolute path
    scale: Vec3 = (1.0, 1.0, 1.0)


@frozen
class Joint:
    name: str
    type: str  # "revolute" | "continuous" | "prismatic" | "fixed"
    parent: int  # link index (-1: root)
    child: int  # link index (== the joint's own index)
    xyz: Vec3
    rpy: Vec3
    axis: Vec3
    lower: float
    upper: float


@frozen
class RobotModel:
    """A parsed robot (see the module docstring for the index conventions)."""

    name: str
    path: str
    root: str  # name of the root link (index -1)
    links: tuple[str, ...]  # links[j] is the child link of joints[j]
    joints: tuple[Joint, ...]
    root_geoms: tuple[Geom, ...]
    geoms: tuple[tuple[Geom, ...], ...]  # geoms[j]: collision elements of link j

    @property
    def movable(self) -> tuple[int, ...]:
        """Indices of the non-fixed joints, in configuration order."""
        return tuple(j for j, joint in enumerate(self.joints) if joint.type in MOVABLE_TYPES)

    @property
    def dof(self) -> int:
        return len(self.movable)

    def link_index(self, name: str) -> int:
        if name == self.root:
            return -1
        try:
            return self.links.index(name)
        except ValueError:
            raise MotionError(f"robot {self.name!r} has no link {name!r}") from None

    def link_geoms(self, index: int) -> tuple[Geom, ...]:
        return self.root_geoms if index == -1 else self.geoms[index]

    def descendants(self, index: int) -> frozenset[int]:
        """The link and every link below it in the tree."""
        found = {index}
        changed = True
        while changed:
            changed = False
            for j, joint in enumerate(self.joints):
                if joint.parent in found and j not in found:
                    found.add(j)
                    changed = True
        return frozenset(found)

    def adjacent(self, a: int, b: int) -> bool:
        """Parent and child (joined by one joint)."""
        return (b >= 0 and self.joints[b].parent == a) or (a >= 0 and self.joints[a].parent == b)

    def fk(self, qs: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
        """World transforms of every link for a batch of configurations.

        Returns (B, 1 + len(links), 4, 4): index 0 is the root link, index j + 1 is link j.
        `base` is the root's world transform (4x4), the identity by default.
        """
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        count = qs.shape[0]
        out = np.empty((count, len(self.links) + 1, 4, 4))
        out[:, 0] = np.eye(4) if base is None else base
        column = {j: c for c, j in enumerate(self.movable)}
        for j, joint in enumerate(self.joints):
            parent = out[:, joint.parent + 1]
            local = np.broadcast_to(transform(joint.xyz, joint.rpy), (count, 4, 4)).copy()
            if joint.type in ("revolute", "continuous"):
                rot = axis_rotations(np.asarray(joint.axis), qs[:, column[j]])
                local[:, :3, :3] = local[:, :3, :3] @ rot
            elif joint.type == "prismatic":
                shift = qs[:, column[j], None] * np.asarray(joint.axis)[None, :]
                local[:, :3, 3] += np.einsum("bij,bj->bi", local[:, :3, :3], shift)
            out[:, j + 1] = parent @ local
        return out


def _floats(text: str | None, count: int, default: Sequence[float], what: str) -> tuple:
    if text is None:
        return tuple(float(v) for v in default)
    parts = text.split()
    if len(parts) != count:
        raise MotionError(f"{what}: expected {count} numbers, got {text!r}")
    try:
        return tuple(float(v) for v in parts)
    except ValueError:
        raise MotionError(f"{what}: not numbers: {text!r}") from None


def resolve_urdf_resource(filename: str, urdf_path: Path) -> Path:
    """A mesh file named in a URDF: `package://` and `file://` prefixes dropped, relative to
    the URDF's directory (as pybullet does)."""
    name = filename
    for prefix in ("package://", "file://"):
        if name.startswith(prefix):
            name = name[len(prefix) :]
    candidate = Path(name)
    if not candidate.is_absolute():
        candidate = urdf_path.parent / candidate
    return candidate


def _parse_geoms(link: ET.Element, urdf_path: Path) -> tuple[Geom, ...]:
    out: list[Geom] = []
    lname = link.get("name", "?")
    for coll in link.findall("collision"):
        origin = coll.find("origin")
        xyz = _floats(origin.get("xyz") if origin is not None else None, 3, (0, 0, 0), lname)
        rpy = _floats(origin.get("rpy") if origin is not None else None, 3, (0, 0, 0), lname)
        geometry = coll.find("geometry")
        if geometry is None or len(geometry) == 0:
            continue
        shape = geometry[0]
        tag = shape.tag
        if tag == "box":
            size = _floats(shape.get("size"), 3, (0, 0, 0), f"{lname} box size")
            out.append(Geom("box", xyz, rpy, size=size))
        elif tag == "sphere":
            out.append(Geom("sphere", xyz, rpy, radius=float(shape.get("radius", "0"))))
        elif tag in ("cylinder", "capsule"):
            out.append(
                Geom(
                    tag,
                    xyz,
                    rpy,
                    radius=float(shape.get("radius", "0")),
                    length=float(shape.get("length", "0")),
                )
            )
        elif tag == "mesh":
            mesh_file = resolve_urdf_resource(shape.get("filename", ""), urdf_path)
            if not mesh_file.is_file():
                raise MotionError(f"link {lname}: mesh file {str(mesh_file)!r} not found")
            scale_text = shape.get("scale")
            scale = _floats(scale_text, 3, (1, 1, 1), f"{lname} mesh scale")
            out.append(Geom("mesh", xyz, rpy, mesh=str(mesh_file.resolve()), scale=scale))
        else:
            raise MotionError(f"link {lname}: unsupported collision geometry <{tag}>")
    return tuple(out)


def parse_urdf(path: str | Path) -> RobotModel:
    """Parse a URDF file into a `RobotModel` (raises `MotionError` on a malformed file)."""
    urdf_path = Path(path)
    try:
        root_el = ET.parse(urdf_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise MotionError(f"cannot read URDF {str(urdf_path)!r}: {exc}") from None
    if root_el.tag != "robot":
        raise MotionError(f"{str(urdf_path)!r} is not a URDF file (no <robot> element)")
    link_els = {el.get("name", ""): el for el in root_el.findall("link")}
    joint_els = root_el.findall("joint")
    children: dict[str, list[ET.Element]] = {}
    child_names: set[str] = set()
    for el in joint_els:
        parent = el.find("parent")
        child = el.find("child")
        if parent is None or child is None:
            raise MotionError(f"joint {el.get('name')!r} lacks <parent> or <child>")
        pname, cname = parent.get("link", ""), child.get("link", "")
        for name in (pname, cname):
            if name not in link_els:
                raise MotionError(f"joint {el.get('name')!r} names unknown link {name!r}")
        children.setdefault(pname, []).append(el)
        child_names.add(cname)
    roots = [name for name in link_els if name not in child_names]
    if len(roots) != 1:
        raise MotionError(f"URDF {str(urdf_path)!r} must have exactly one root link, has {roots}")
    root = roots[0]
    links: list[str] = []
    joints: list[Joint] = []
    geoms: list[tuple[Geom, ...]] = []

    def visit(link_name: str, link_index: int) -> None:
        for el in children.get(link_name, []):
            jname = el.get("name", f"joint{len(joints)}")
            jtype = el.get("type", "fixed")
            if jtype == "floating" or jtype == "planar":
                raise MotionError(f"joint {jname!r}: type {jtype!r} is not supported")
            child_name = el.find("child").get("link", "")  # type: ignore[union-attr]
            origin = el.find("origin")
            xyz = _floats(origin.get("xyz") if origin is not None else None, 3, (0, 0, 0), jname)
            rpy = _floats(origin.get("rpy") if origin is not None else None, 3, (0, 0, 0), jname)
            axis_el = el.find("axis")
            axis = _floats(axis_el.get("xyz") if axis_el is not None else None, 3, (1, 0, 0), jname)
            norm = math.sqrt(sum(a * a for a in axis))
            if jtype in MOVABLE_TYPES:
                if norm == 0:
                    raise MotionError(f"joint {jname!r} has a zero axis")
                axis = tuple(a / norm for a in axis)
            limit = el.find("limit")
            if jtype == "continuous" or limit is None:
                lower, upper = (-math.pi, math.pi) if jtype != "prismatic" else (-1.0, 1.0)
            else:
                lower = float(limit.get("lower", "0"))
                upper = float(limit.get("upper", "0"))
            index = len(joints)
            joints.append(Joint(jname, jtype, link_index, index, xyz, rpy, axis, lower, upper))
            links.append(child_name)
            geoms.append(_parse_geoms(link_els[child_name], urdf_path))
            visit(child_name, index)

    visit(root, -1)
    return RobotModel(
        name=root_el.get("name", urdf_path.stem),
        path=str(urdf_path.resolve()),
        root=root,
        links=tuple(links),
        joints=tuple(joints),
        root_geoms=_parse_geoms(link_els[root], urdf_path),
        geoms=tuple(geoms),
    )


# --------------------------------------------------------------------------- generated arm


def arm_link_names(joints: int) -> tuple[str, ...]:
    return tuple(f"link_{k}" for k in range(1, joints + 1)) + ("hand",)


def arm_urdf_text(arm: GeneratedArm, lower: Sequence[float], upper: Sequence[float]) -> str:
    """The URDF of a generated arm (base link at the origin; the world pose is applied when
    the robot is placed). Link k is a capsule of `link_lengths[k]` along its local z; the hand
    is a sphere on a fixed joint at the tip of the last link."""

    def inertial(mass: float) -> str:
        return (
            f'<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{mass}"/>'
            '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>'
        )

    lines = ['<?xml version="1.0"?>', f'<robot name="arm{arm.joints}">']
    lines.append(f'  <link name="base_link">{inertial(0.0)}</link>')
    parent = "base_link"
    offset = 0.0
    names = arm_link_names(arm.joints)
    for k in range(arm.joints):
        length = arm.link_lengths[k]
        radius = arm.link_radii[k]
        axis = "0 0 1" if k == 0 else "0 1 0"
        lines.append(
            f'  <joint name="joint_{k + 1}" type="revolute">'
            f'<parent link="{parent}"/><child link="{names[k]}"/>'
            f'<origin xyz="0 0 {offset!r}" rpy="0 0 0"/><axis xyz="{axis}"/>'
            f'<limit lower="{float(lower[k])!r}" upper="{float(upper[k])!r}" '
            'effort="100" velocity="10"/></joint>'
        )
        lines.append(
            f'  <link name="{names[k]}">{inertial(0.1)}'
            f'<collision><origin xyz="0 0 {length / 2!r}" rpy="0 0 0"/>'
            f'<geometry><capsule radius="{radius!r}" length="{length!r}"/></geometry>'
            "</collision></link>"
        )
        parent = names[k]
        offset = length
    lines.append(
        f'  <joint name="hand_joint" type="fixed"><parent link="{parent}"/>'
        f'<child link="hand"/><origin xyz="0 0 {offset!r}" rpy="0 0 0"/></joint>'
    )
    lines.append(
        f'  <link name="hand">{inertial(0.05)}<collision><origin xyz="0 0 0" rpy="0 0 0"/>'
        f'<geometry><sphere radius="{arm.hand_radius!r}"/></geometry></collision></link>'
    )
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def write_arm_urdf(text: str) -> Path:
    """Write a generated URDF under the cache directory (named by its hash; atomic)."""
    digest = hashlib.sha256(text.encode()).hexdigest()[:20]
    directory = cache_root() / "urdf"
    target = directory / f"arm_{digest}.urdf"
    if target.is_file() and target.read_text(encoding="utf-8") == text:
        return target
    try:
        directory.mkdir(parents=True, exist_ok=True)
        tmp = directory / f".{target.name}.{os.getpid()}.tmp"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, target)
    except OSError as exc:
        raise MotionError(
            f"cannot write the generated URDF under {str(directory)!r}: {exc}"
        ) from None
    return target


def arm_segments(arm: GeneratedArm, base: np.ndarray, qs: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form forward kinematics of a generated arm, vectorised over a batch.

    Returns `(starts, ends)`, each (B, joints + 1, 3): segment k < joints is link k+1's axis
    (from its joint to the next joint), segment `joints` is the hand (start == end == tip).
    `base` is the 4x4 world transform of the base. The two arrays are views of one buffer:
    read them, do not write into them.
    """
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    count, n = qs.shape
    lengths = np.asarray(arm.link_lengths)
    yaw = qs[:, 0]
    theta = np.cumsum(qs[:, 1:], axis=1)  # (B, n-1) pitch from vertical
    sin_t = np.sin(theta)
    dirs = np.empty((count, n, 3))
    dirs[:, 0] = (0.0, 0.0, 1.0)
    dirs[:, 1:, 0] = sin_t * np.cos(yaw)[:, None]
    dirs[:, 1:, 1] = sin_t * np.sin(yaw)[:, None]
    dirs[:, 1:, 2] = np.cos(theta)
    dirs *= lengths[None, :, None]
    points = np.empty((count, n + 2, 3))  # joints 1..n, the tip, and the tip again (hand)
    points[:, 0] = 0.0
    np.cumsum(dirs, axis=1, out=points[:, 1 : n + 1])
    points[:, n + 1] = points[:, n]
    rot = base[:3, :3]
    if not np.array_equal(rot, np.eye(3)):
        points = points @ rot.T
    points += base[:3, 3]
    # segment k runs from point k to point k+1; the hand (k = n) from the tip to the tip
    starts = points[:, : n + 1]
    ends = points[:, 1:]
    return starts, ends


# --------------------------------------------------------------------------- the placed robot


class Kinematics:
    """A robot of a world, placed at its base: forward kinematics and the hand point.

    `links` are pybullet link indices (-1 = root); `hand_links` are the hand and the links
    below it (the links allowed to touch objects).
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.model = load_model(robot)
        self.base = transform(robot.base.xyz, robot.base.rpy)
        self.hand_index = self.model.link_index(robot.hand)
        self.hand_links = self.model.descendants(self.hand_index)
        self.hand_offset = np.asarray(robot.hand_offset, dtype=float)

    @property
    def dof(self) -> int:
        return self.model.dof

    def link_transforms(self, qs: np.ndarray) -> np.ndarray:
        """(B, 1 + links, 4, 4): index 0 the root, index j + 1 link j."""
        return self.model.fk(qs, self.base)

    def hand_points(self, qs: np.ndarray) -> np.ndarray:
        """(B, 3) world position of the hand point (the hand link's frame plus
        `hand_offset`; for a generated arm the tip of the last link)."""
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        arm = self.robot.generated
        if arm is not None:
            _, ends = arm_segments(arm, self.base, qs)
            return ends[:, -1]
        frames = self.link_transforms(qs)[:, self.hand_index + 1]
        return frames[:, :3, 3] + frames[:, :3, :3] @ self.hand_offset


def load_model(robot: Robot) -> RobotModel:
    """The `RobotModel` of a world's robot (writing a generated arm's URDF to the cache)."""
    return parse_urdf(robot_urdf_path(robot))


def robot_urdf_path(robot: Robot) -> Path:
    if robot.generated is not None:
        return write_arm_urdf(arm_urdf_text(robot.generated, robot.lower, robot.upper))
    assert robot.urdf is not None
    return Path(robot.urdf)


# --------------------------------------------------------------------------- meshes


def load_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (T, 3) of a Wavefront OBJ or STL (ASCII or binary) file."""
    path = Path(path)
    suffix = path.suffix.lower()
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise MotionError(f"cannot read mesh {str(path)!r}: {exc}") from None
    if suffix == ".obj":
        return _load_obj(data.decode("utf-8", errors="replace"), path)
    if suffix == ".stl":
        return _load_stl(data, path)
    raise MotionError(f"mesh {str(path)!r}: only .obj and .stl meshes are supported")


def load_mesh_parts(path: str | Path) -> list[np.ndarray]:
    """The vertices of each part of a mesh file, as pybullet splits it for collision: an OBJ
    file's shapes (a new shape starts at an `o` or `g` line once the current one has faces),
    each used as its own convex hull; an STL file is one part."""
    path = Path(path)
    if path.suffix.lower() != ".obj":
        return [load_mesh(path)[0]]
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise MotionError(f"cannot read mesh {str(path)!r}: {exc}") from None
    verts: list[tuple[float, float, float]] = []
    parts: list[set[int]] = [set()]
    for line in text.splitlines():
        tokens = line.split()
        if not tokens:
            continue
        if tokens[0] == "v" and len(tokens) >= 4:
            verts.append((float(tokens[1]), float(tokens[2]), float(tokens[3])))
        elif tokens[0] in ("o", "g") and parts[-1]:
            parts.append(set())
        elif tokens[0] == "f":
            for token in tokens[1:]:
                i = int(token.split("/")[0])
                parts[-1].add(i - 1 if i > 0 else len(verts) + i)
    if not verts:
        raise MotionError(f"mesh {str(path)!r} has no vertices")
    array = np.asarray(verts, dtype=float)
    used = [sorted(part) for part in parts if part]
    if not used:
        return [array]
    return [array[idx] for idx in used]


def _load_obj(text: str, path: Path) -> tuple[np.ndarray, np.ndarray]:
    verts: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []
    for line in text.splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v" and len(parts) >= 4:
            verts.append((float(parts[1]), float(parts[2]), float(parts[3])))
        elif parts[0] == "f" and len(parts) >= 4:
            idx = []
            for token in parts[1:]:
                i = int(token.split("/")[0])
                idx.append(i - 1 if i > 0 else len(verts) + i)
            for k in range(1, len(idx) - 1):
                faces.append((idx[0], idx[k], idx[k + 1]))
    if not verts:
        raise MotionError(f"mesh {str(path)!r} has no vertices")
    return np.asarray(verts, dtype=float), np.asarray(faces, dtype=np.int64).reshape(-1, 3)


def _load_stl(data: bytes, path: Path) -> tuple[np.ndarray, np.ndarray]:
    tris: np.ndarray
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        if 84 + 50 * count == len(data):
            record = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
            tris = np.frombuffer(data, dtype=record, count=count, offset=84)["v"].astype(float)
            return _dedupe(tris.reshape(-1, 3), path)
    text = data.decode("utf-8", errors="replace")
    points = [
        tuple(float(v) for v in line.split()[1:4])
        for line in text.splitlines()
        if line.strip().startswith("vertex")
    ]
    if not points or len(points) % 3:
        raise MotionError(f"mesh {str(path)!r} is not a valid STL file")
    return _dedupe(np.asarray(points, dtype=float), path)


def _dedupe(points: np.ndarray, path: Path) -> tuple[np.ndarray, np.ndarray]:
    if len(points) == 0:
        raise MotionError(f"mesh {str(path)!r} has no triangles")
    verts, inverse = np.unique(points, axis=0, return_inverse=True)
    return verts, inverse.reshape(-1, 3).astype(np.int64)
