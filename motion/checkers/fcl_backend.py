"""The python-fcl collision backend: link poses from numpy forward kinematics, FCL narrow
phase, `DynamicAABBTreeCollisionManager` broad phases for the scene and for the robot.

Generated arms are capsules (links) and a sphere (hand); URDF robots use their collision
elements (boxes, spheres, cylinders, capsules; meshes as the convex hull of their vertices, as
pybullet does for moving links). Scene meshes are convex hulls too. fcl objects never leave
this module.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import fcl
import numpy as np

from motion.checkers.collision import CheckerBase, ContactArrays
from motion.errors import MotionError
from motion.world import Obstacle, Shape, World
from motion.world.robot import (
    Geom,
    Kinematics,
    arm_link_names,
    arm_segments,
    load_mesh_parts,
    rpy_matrix,
    transform,
)
from sitcalc.compile.resources import cache_root

_Z = np.array([0.0, 0.0, 1.0])


# --------------------------------------------------------------------------- shapes


_HULLS: dict[tuple, list[tuple[np.ndarray, np.ndarray]]] = {}
_HULL_FORMAT = 2  # bump when the hulls' file layout or their computation changes


def convex_hulls(path: str, scale: Sequence[float]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Vertices (V, 3) and triangles (T, 3) of the convex hull of each part of a scaled mesh
    file (`load_mesh_parts`: pybullet's split of an OBJ file into shapes).

    Kept in memory and on disk (`hulls/<hash>.npz` in the cache, keyed by the file's bytes and
    the scale): a run that finds them there neither parses the mesh nor imports scipy (half a
    second of a cached `cpmp plan` on a URDF robot)."""
    key = (path, tuple(scale))
    found = _HULLS.get(key)
    if found is not None:
        return found
    stored = _hull_file(path, scale)
    hulls = _read_hulls(stored) if stored is not None else None
    if hulls is None:
        hulls = _compute_hulls(path, scale)
        if stored is not None:
            _write_hulls(stored, hulls)
    _HULLS[key] = hulls
    return hulls


def _compute_hulls(path: str, scale: Sequence[float]) -> list[tuple[np.ndarray, np.ndarray]]:
    from scipy.spatial import ConvexHull, QhullError

    hulls = []
    for verts in load_mesh_parts(path):
        verts = verts * np.asarray(scale, dtype=float)
        try:
            hull = ConvexHull(verts)
        except (QhullError, ValueError):
            try:
                hull = ConvexHull(verts, qhull_options="QJ")  # flat or tiny part: joggle
            except (QhullError, ValueError):
                continue
        used = np.unique(hull.simplices)
        remap = -np.ones(len(verts), dtype=np.int64)
        remap[used] = np.arange(len(used))
        hulls.append((verts[used], remap[hull.simplices]))
    if not hulls:
        raise MotionError(f"mesh {path!r} has no 3-d convex hull (is it flat?)")
    return hulls


def _hull_file(path: str, scale: Sequence[float]) -> Path | None:
    """Where the hulls of the mesh at `path` (scaled) are cached; None when it cannot be read
    (`load_mesh_parts` then says why)."""
    try:
        data = Path(path).read_bytes()
    except OSError:
        return None
    digest = hashlib.sha256(data)
    digest.update(repr((_HULL_FORMAT, Path(path).suffix.lower(),
                        tuple(float(s) for s in scale))).encode())
    return cache_root() / "hulls" / f"{digest.hexdigest()[:24]}.npz"


def _read_hulls(stored: Path) -> list[tuple[np.ndarray, np.ndarray]] | None:
    try:  # arr_0, arr_1: the first part's vertices and triangles, and so on
        with np.load(stored) as data:
            count = len(data.files) // 2
            return [(data[f"arr_{2 * i}"].astype(float), data[f"arr_{2 * i + 1}"].astype(np.int64))
                    for i in range(count)]
    except (OSError, ValueError, KeyError):
        return None


def _write_hulls(stored: Path, hulls: list[tuple[np.ndarray, np.ndarray]]) -> None:
    arrays = [a for verts, tris in hulls for a in (verts, tris)]
    try:
        stored.parent.mkdir(parents=True, exist_ok=True)
        tmp = stored.with_name(f".{stored.stem}.{os.getpid()}.tmp.npz")
        np.savez(tmp, *arrays)
        os.replace(tmp, stored)
    except OSError:  # a cache that cannot be written costs the hulls' computation next time
        pass


def _convex(verts: np.ndarray, tris: np.ndarray) -> fcl.Convex:
    faces = np.hstack([np.full((len(tris), 1), 3, dtype=np.int64), tris]).ravel()
    return fcl.Convex(verts.astype(float), len(tris), faces.astype(np.int64))


def mesh_geometries(path: str, scale: Sequence[float]) -> list[fcl.CollisionGeometry]:
    return [_convex(v, t) for v, t in convex_hulls(path, scale)]


def shape_geometries(shape: Shape) -> list[fcl.CollisionGeometry]:
    """The fcl solids of a world shape (several for a mesh of several parts)."""
    if shape.kind == "box":
        return [fcl.Box(*shape.size)]
    if shape.kind == "sphere":
        return [fcl.Sphere(shape.radius)]
    if shape.kind == "cylinder":
        return [fcl.Cylinder(shape.radius, shape.length)]
    if shape.kind == "mesh":
        assert shape.mesh is not None
        return mesh_geometries(shape.mesh, shape.scale)
    raise MotionError(f"unknown shape {shape.kind!r}")


def geom_geometries(geom: Geom) -> list[fcl.CollisionGeometry]:
    """The fcl solids of a URDF collision element."""
    if geom.kind == "box":
        return [fcl.Box(*geom.size)]
    if geom.kind == "sphere":
        return [fcl.Sphere(geom.radius)]
    if geom.kind == "cylinder":
        return [fcl.Cylinder(geom.radius, geom.length)]
    if geom.kind == "capsule":
        return [fcl.Capsule(geom.radius, geom.length)]
    assert geom.mesh is not None
    return mesh_geometries(geom.mesh, geom.scale)


def fcl_tf(matrix: np.ndarray) -> fcl.Transform:
    return fcl.Transform(np.ascontiguousarray(matrix[:3, :3]), np.ascontiguousarray(matrix[:3, 3]))


def _segment_transform(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation taking z onto a->b, and the midpoint (for a capsule along that segment)."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    if length < 1e-12:
        return np.eye(3), (a + b) / 2
    z = axis / length
    v = np.cross(_Z, z)
    s = float(np.linalg.norm(v))
    c = float(z[2])
    if s < 1e-12:
        rot = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        rot = np.eye(3) + vx + vx @ vx * ((1 - c) / (s * s))
    return rot, (a + b) / 2


def segment_rotations(axes: np.ndarray) -> np.ndarray:
    """Rotations (..., 3, 3) taking z onto each direction of `axes` (..., 3) (identity for a
    zero axis), vectorised `_segment_transform`."""
    length = np.linalg.norm(axes, axis=-1, keepdims=True)
    z = np.where(length > 1e-12, axes / np.where(length > 1e-12, length, 1.0), _Z)
    c = z[..., 2]
    vx, vy = -z[..., 1], z[..., 0]  # v = e_z x z = (-z_y, z_x, 0)
    s2 = vx * vx + vy * vy
    k = np.where(s2 > 1e-24, (1 - c) / np.where(s2 > 1e-24, s2, 1.0), 0.0)
    out = np.zeros(axes.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - k * vy * vy
    out[..., 0, 1] = k * vx * vy
    out[..., 0, 2] = vy
    out[..., 1, 0] = k * vx * vy
    out[..., 1, 1] = 1 - k * vx * vx
    out[..., 1, 2] = -vx
    out[..., 2, 0] = -vy
    out[..., 2, 1] = vx
    out[..., 2, 2] = 1 - k * s2
    flip = (s2 <= 1e-24) & (c < 0)  # pointing straight down: rotate pi about x
    out[flip] = np.diag([1.0, -1.0, -1.0])
    return out


# --------------------------------------------------------------------------- the scene


class _Owner:
    STATIC = -1
    OBJECT = -2


def scene_solids(world: World) -> list[tuple[fcl.CollisionObject, int, int]]:
    """(object, id of its geometry, owner) for every obstacle and object: owner -1 static,
    -2 object, j >= 0 the j-th movable-state obstacle. fcl's contacts report the geometry
    object, so its `id` identifies the solid."""
    movable = world.movable_names
    solids: list[tuple[fcl.CollisionObject, int, int]] = []
    for obstacle in world.obstacles:
        owner = movable.index(obstacle.name) if obstacle.movable else _Owner.STATIC
        matrix = transform(obstacle.pose.xyz, obstacle.pose.rpy)
        for geometry in shape_geometries(obstacle.shape):
            solids.append((fcl.CollisionObject(geometry, fcl_tf(matrix)), id(geometry), owner))
    for obj in world.objects:
        geometry = fcl.Box(*obj.size)
        matrix = transform(obj.pose.xyz, obj.pose.rpy)
        solids.append((fcl.CollisionObject(geometry, fcl_tf(matrix)), id(geometry), _Owner.OBJECT))
    return solids


class MeshPairs:
    """Capsule-vs-mesh tests for the fast backend (meshes as convex hulls, in fcl)."""

    def __init__(self, meshes: Iterable[tuple[Obstacle, int]]) -> None:
        self.objects: list[fcl.CollisionObject] = []
        owners: list[int] = []
        lo: list[np.ndarray] = []
        hi: list[np.ndarray] = []
        for obstacle, owner in meshes:
            assert obstacle.shape.mesh is not None
            rot = rpy_matrix(obstacle.pose.rpy)
            matrix = transform(obstacle.pose.xyz, obstacle.pose.rpy)
            for verts, tris in convex_hulls(obstacle.shape.mesh, obstacle.shape.scale):
                world_verts = verts @ rot.T + np.asarray(obstacle.pose.xyz)
                lo.append(world_verts.min(axis=0))
                hi.append(world_verts.max(axis=0))
                self.objects.append(fcl.CollisionObject(_convex(verts, tris), fcl_tf(matrix)))
                owners.append(owner)
        self.owner = np.array(owners, dtype=np.int64)
        self.lo = np.array(lo).reshape(-1, 3)
        self.hi = np.array(hi).reshape(-1, 3)
        self.request = fcl.CollisionRequest()

    def capsule_hits(
        self, a: np.ndarray, b: np.ndarray, radii: np.ndarray, which: np.ndarray
    ) -> np.ndarray:
        out = np.zeros(len(a), dtype=bool)
        for t in range(len(a)):
            length = float(np.linalg.norm(b[t] - a[t]))
            rot, mid = _segment_transform(a[t], b[t])
            if length < 1e-12:
                geometry: fcl.CollisionGeometry = fcl.Sphere(float(radii[t]))
            else:
                geometry = fcl.Capsule(float(radii[t]), length)
            probe = fcl.CollisionObject(geometry, fcl.Transform(rot, mid))
            result = fcl.CollisionResult()
            out[t] = fcl.collide(probe, self.objects[int(which[t])], self.request, result) > 0
        return out


# --------------------------------------------------------------------------- self-collision


def generated_self_pairs(world: World) -> tuple[tuple[int, int], ...]:
    """Checked link pairs of a generated arm (pybullet link indices: link_k is k-1, the hand
    is `joints`): every pair at least two links apart, minus `self_collision_ignore`."""
    arm = world.robot.generated
    assert arm is not None
    if not world.robot.self_collision:
        return ()
    names = arm_link_names(arm.joints)
    ignore = {frozenset(p) for p in world.robot.self_collision_ignore}
    return tuple(
        (i, j)
        for i in range(len(names))
        for j in range(i + 2, len(names))
        if frozenset((names[i], names[j])) not in ignore
    )


_SELF_PAIRS: dict[str, tuple[tuple[int, int], ...]] = {}


def self_collision_pairs(
    world: World, kin: Kinematics | None = None
) -> tuple[tuple[int, int], ...]:
    """The link pairs (pybullet link indices, -1 = root) checked for self-collision.

    Generated arm: `generated_self_pairs`. URDF robot: every pair of links with collision
    geometry except parent/child pairs, pairs named in `self_collision_ignore`, and pairs
    that already touch in the home configuration (every joint at 0, clamped into its limits),
    which are taken to be designed to touch (like MoveIt's default disabled pairs)."""
    if world.robot.generated is not None:
        return generated_self_pairs(world)
    if not world.robot.self_collision:
        return ()
    key = world.content_key()
    found = _SELF_PAIRS.get(key)
    if found is not None:
        return found
    kin = kin or Kinematics(world.robot)
    model = kin.model
    ignore = {frozenset(p) for p in world.robot.self_collision_ignore}
    links = [i for i in range(-1, len(model.links)) if model.link_geoms(i)]
    home = np.clip(np.zeros(kin.dof), world.robot.lower, world.robot.upper)
    frames = kin.link_transforms(home[None, :])[0]

    def name(i: int) -> str:
        return model.root if i == -1 else model.links[i]

    def objects(i: int) -> list[fcl.CollisionObject]:
        return [
            fcl.CollisionObject(geometry, fcl_tf(frames[i + 1] @ transform(g.xyz, g.rpy)))
            for g in model.link_geoms(i)
            for geometry in geom_geometries(g)
        ]

    placed = {i: objects(i) for i in links}
    pairs: list[tuple[int, int]] = []
    request = fcl.CollisionRequest()
    for x, a in enumerate(links):
        for b in links[x + 1 :]:
            if model.adjacent(a, b) or frozenset((name(a), name(b))) in ignore:
                continue
            touching = any(
                fcl.collide(oa, ob, request, fcl.CollisionResult()) > 0
                for oa in placed[a]
                for ob in placed[b]
            )
            if not touching:
                pairs.append((a, b))
    result = tuple(pairs)
    _SELF_PAIRS[key] = result
    return result


# --------------------------------------------------------------------------- the checker


class FclChecker(CheckerBase):
    """python-fcl backend (see the module docstring)."""

    def __init__(self, world: World, margin: float = 0.0) -> None:
        self._bind(world, margin)
        arm = world.robot.generated
        if arm is None and margin != 0.0:
            raise MotionError("the fcl backend supports a collision margin for generated arms only")
        # scene
        self._env = fcl.DynamicAABBTreeCollisionManager()
        self._owner: dict[int, int] = {}  # id(geometry) -> owner code
        self._keep: list[object] = []  # the scene's objects must outlive the manager
        solids = scene_solids(world)
        self._keep.extend(solids)
        self._env.registerObjects([s[0] for s in solids])
        self._env.setup()
        for _obj, geometry_id, owner in solids:
            self._owner[geometry_id] = owner
        # robot
        self._robot = fcl.DynamicAABBTreeCollisionManager()
        self._link_of: dict[int, int] = {}  # id(geometry) -> link index
        self._parts: list[tuple[fcl.CollisionObject, int, np.ndarray]] = []  # obj, link, offset
        if arm is not None:
            names = arm_link_names(arm.joints)
            for k in range(len(names)):
                radius = (arm.link_radii[k] if k < arm.joints else arm.hand_radius) + margin
                radius = max(radius, 1e-9)
                if k < arm.joints:
                    geometry: fcl.CollisionGeometry = fcl.Capsule(radius, arm.link_lengths[k])
                else:
                    geometry = fcl.Sphere(radius)
                obj = fcl.CollisionObject(geometry, fcl.Transform())
                self._parts.append((obj, k, np.eye(4)))
                self._link_of[id(geometry)] = k
            hand_links = {arm.joints}
        else:
            model = self.kin.model
            for link in range(-1, len(model.links)):
                for geom in model.link_geoms(link):
                    for geometry in geom_geometries(geom):
                        obj = fcl.CollisionObject(geometry, fcl.Transform())
                        self._parts.append((obj, link, transform(geom.xyz, geom.rpy)))
                        self._link_of[id(geometry)] = link
            hand_links = set(self.kin.hand_links)
        self._hand_links = frozenset(hand_links)
        self._robot.registerObjects([p[0] for p in self._parts])
        self._robot.setup()
        self._pairs = frozenset(self_collision_pairs(world, self.kin))
        self._request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)

    def _poses(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (B, parts, 3, 3) and translations (B, parts, 3) of every robot
        part, vectorised."""
        arm = self.world.robot.generated
        if arm is not None:
            starts, ends = arm_segments(arm, self.kin.base, qs)
            links = np.array([link for _, link, _ in self._parts])
            rots = segment_rotations(ends[:, links] - starts[:, links])
            return rots, (starts[:, links] + ends[:, links]) / 2
        frames = self.kin.link_transforms(qs)
        links = np.array([link + 1 for _, link, _ in self._parts])
        offsets = np.array([offset for _, _, offset in self._parts])
        placed = np.einsum("bpij,pjk->bpik", frames[:, links], offsets)
        return placed[:, :, :3, :3], placed[:, :, :3, 3]

    def contact_arrays(self, qs: np.ndarray) -> ContactArrays:
        qs = self._as_batch(qs)
        count = len(qs)
        static = self.limits_violated(qs)
        movable = np.zeros(count, dtype=np.int64)
        rots, shifts = self._poses(qs)
        objects = [obj for obj, _, _ in self._parts]
        for i in range(count):
            for p, obj in enumerate(objects):
                obj.setTransform(fcl.Transform(rots[i, p], shifts[i, p]))
            self._robot.update()
            hit_static, hit_movable = self._check()
            static[i] |= hit_static
            movable[i] = hit_movable
        labels = self.labels.masks(self.kin.hand_points(qs))
        return self._arrays(static, movable, labels)

    def _check(self) -> tuple[bool, int]:
        state = {"static": False, "movable": 0}
        request = self._request
        owner_of = self._owner
        link_of = self._link_of
        hand_links = self._hand_links

        def scene_callback(o1: fcl.CollisionObject, o2: fcl.CollisionObject, _: object) -> bool:
            result = fcl.CollisionResult()
            if fcl.collide(o1, o2, request, result) == 0:
                return False
            contact = result.contacts[0]
            g1, g2 = id(contact.o1), id(contact.o2)
            if g1 in owner_of:
                owner, link = owner_of[g1], link_of[g2]
            else:
                owner, link = owner_of[g2], link_of[g1]
            if owner == _Owner.OBJECT:
                if link not in hand_links:
                    state["static"] = True
                    return True
            elif owner == _Owner.STATIC:
                state["static"] = True
                return True
            else:
                state["movable"] |= 1 << owner
            return False

        self._env.collide(self._robot, None, scene_callback)
        if not state["static"] and self._pairs:
            pairs = self._pairs

            def self_callback(o1: fcl.CollisionObject, o2: fcl.CollisionObject, _: object) -> bool:
                result = fcl.CollisionResult()
                if fcl.collide(o1, o2, request, result) == 0:
                    return False
                contact = result.contacts[0]
                a, b = link_of[id(contact.o1)], link_of[id(contact.o2)]
                if (min(a, b), max(a, b)) in pairs:
                    state["static"] = True
                    return True
                return False

            self._robot.collide(None, self_callback)
        return bool(state["static"]), int(state["movable"])

    def close(self) -> None:
        self._parts = []
        self._keep = []
