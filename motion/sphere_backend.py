"""The batched collision backend for URDF robots: sphere filters, exact checks where undecided.

For a batch of configurations it computes every link's world frame by numpy forward kinematics
(`RobotModel.fk`) and then, for every (state, link, solid) combination:

1. **broad phase**: the link's bounding ball (around its outer spheres) against the solid's
   bounding ball; apart means free;
2. **outer spheres** (`motion.spheres`: their union contains the link's solids): if none of
   them meets the solid (exact distances to boxes, spheres and cylinders; for a convex hull
   the largest signed distance to its facet planes, a lower bound of the distance), the link
   does not touch it;
3. **inner spheres** (each inside a convex solid of the link): if one meets the solid (for a
   hull: its centre inside it), the link touches it;
4. otherwise python-fcl decides on the link's exact solids (the `fcl` backend's geometry).

A link counts as touching a solid when it comes within `CLEARANCE` (5 mm) of it, and another
link within `SELF_CLEARANCE` (2 mm): pybullet, which validates every decoded trajectory by
replay, pads convex meshes by its collision margin, so a state that fcl finds a millimetre
clear may touch in pybullet; the clearances keep the roadmap's free states free for both.

Self-collision is checked over the link pairs of `self_collision_pairs` (the URDF's
parent/child pairs and the pairs touching in the home configuration excluded). So every
state the `fcl` backend calls colliding is colliding here too; this backend also calls
colliding the states within these clearances of contact. Labels are computed from the same
frames (`LabelFunctions`).
"""

from __future__ import annotations

import fcl
import numpy as np

from sitcalc.errors import MotionError

from .collision import CheckerBase, ContactArrays
from .fcl_backend import _tf, geom_geometries, scene_solids, self_collision_pairs
from .geometry import LabelFunctions
from .robot import Kinematics, rpy_matrix, transform
from .spheres import FitSettings, SphereSet, hull_planes, load_or_fit
from .world import World

_STATIC, _OBJECT = -1, -2
CLEARANCE = 0.005  # metres a link must stay away from the scene's solids to be called free
SELF_CLEARANCE = 0.002  # metres between two checked links
_BOX, _SPHERE, _CYLINDER, _HULL = 0, 1, 2, 3


class _Solids:
    """The scene's solids (obstacles, mesh parts, objects) in one list, in the order of
    `scene_solids`, with what the sphere tests need."""

    def __init__(self, world: World) -> None:
        from .fcl_backend import convex_hulls

        self.kind: list[int] = []
        self.centre: list[np.ndarray] = []
        self.rot: list[np.ndarray] = []  # world-from-solid rotation
        self.size: list[np.ndarray] = []  # box: half extents; cylinder: (radius, half, 0)
        self.planes: list[np.ndarray] = []  # hull: world planes
        self.bound: list[float] = []  # radius of a ball around the solid at `centre`
        for obstacle in world.obstacles:
            shape = obstacle.shape
            rot = rpy_matrix(obstacle.pose.rpy)
            centre = np.asarray(obstacle.pose.xyz, dtype=float)
            if shape.kind == "mesh":
                assert shape.mesh is not None
                for verts, _tris in convex_hulls(shape.mesh, shape.scale):
                    world_verts = verts @ rot.T + centre
                    planes, _ = hull_planes(world_verts)
                    mid = (world_verts.min(axis=0) + world_verts.max(axis=0)) / 2
                    bound = float(np.linalg.norm(world_verts - mid, axis=1).max())
                    self._add(_HULL, mid, rot, np.zeros(3), planes, bound)
            elif shape.kind == "box":
                half = np.asarray(shape.size, dtype=float) / 2
                self._add(_BOX, centre, rot, half, None, float(np.linalg.norm(half)))
            elif shape.kind == "sphere":
                size = np.array([shape.radius, 0.0, 0.0])
                self._add(_SPHERE, centre, rot, size, None, shape.radius)
            else:
                size = np.array([shape.radius, shape.length / 2, 0.0])
                self._add(_CYLINDER, centre, rot, size, None, float(np.hypot(*size[:2])))
        for obj in world.objects:
            half = np.asarray(obj.size, dtype=float) / 2
            centre = np.asarray(obj.pose.xyz, dtype=float)
            bound = float(np.linalg.norm(half))
            self._add(_BOX, centre, rpy_matrix(obj.pose.rpy), half, None, bound)
        solids = scene_solids(world)
        if len(solids) != len(self.kind):  # pragma: no cover - the two walks must agree
            raise MotionError("internal error: scene solids out of step")
        self.objects = [s[0] for s in solids]
        self.owner = np.array([s[2] for s in solids], dtype=np.int64)
        self.centres = np.array(self.centre).reshape(-1, 3)
        self.bounds = np.array(self.bound, dtype=float)

    def _add(self, kind: int, centre: np.ndarray, rot: np.ndarray, size: np.ndarray,
             planes: np.ndarray | None, bound: float) -> None:
        self.kind.append(kind)
        self.centre.append(centre)
        self.rot.append(rot)
        self.size.append(size)
        self.planes.append(planes if planes is not None else np.zeros((0, 4)))
        self.bound.append(bound)

    def distance(self, m: int, points: np.ndarray) -> np.ndarray:
        """A lower bound of the distance from `points` (..., 3) to solid m (exact for boxes,
        spheres and cylinders; for a hull the largest signed facet distance)."""
        kind = self.kind[m]
        if kind == _HULL:
            planes = self.planes[m]
            return (points @ planes[:, :3].T + planes[:, 3]).max(axis=-1)
        local = (points - self.centre[m]) @ self.rot[m]
        size = self.size[m]
        if kind == _BOX:
            excess = np.maximum(np.abs(local) - size, 0.0)
            return np.sqrt(np.einsum("...i,...i->...", excess, excess))
        if kind == _SPHERE:
            return np.linalg.norm(local, axis=-1) - size[0]
        rho = np.sqrt(local[..., 0] ** 2 + local[..., 1] ** 2)
        dr = np.maximum(rho - size[0], 0.0)
        dz = np.maximum(np.abs(local[..., 2]) - size[1], 0.0)
        return np.sqrt(dr * dr + dz * dz)

    def inside(self, m: int, points: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """Balls that certainly meet solid m."""
        if self.kind[m] == _HULL:
            return self.distance(m, points) < 0.0
        return self.distance(m, points) < radii


def _sq(v: np.ndarray) -> np.ndarray:
    """Squared lengths over the last axis."""
    return np.einsum("...i,...i->...", v, v)


def _padded(links: np.ndarray, centres: np.ndarray, radii: np.ndarray,
            order: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Spheres per link as (L, S, 3) centres and (L, S) radii, padded with radius -inf."""
    count = max([int(np.count_nonzero(links == lk)) for lk in order] + [1])
    out_c = np.zeros((len(order), count, 3))
    out_r = np.full((len(order), count), -np.inf)
    for row, link in enumerate(order):
        pick = links == link
        n = int(np.count_nonzero(pick))
        out_c[row, :n] = centres[pick]
        out_r[row, :n] = radii[pick]
    return out_c, out_r


COARSE = 4  # coarse balls per link (each around a group of its outer spheres)


def _coarse(centres: np.ndarray, radii: np.ndarray, groups: int) -> tuple[np.ndarray, np.ndarray]:
    """Per link, `groups` balls each containing a run of its outer spheres (sorted along
    their principal direction): `|c_i - c| + r_i <= R` for every sphere i of the group, so
    they contain the link's solids too."""
    out_c = np.zeros((len(radii), groups, 3))
    out_r = np.full((len(radii), groups), -np.inf)
    for row in range(len(radii)):
        ok = np.isfinite(radii[row])
        c, r = centres[row, ok], radii[row, ok]
        if len(c) > 1:
            _, _, axes = np.linalg.svd(c - c.mean(axis=0), full_matrices=False)
            order = np.argsort((c - c.mean(axis=0)) @ axes[0])
        else:
            order = np.arange(len(c))
        for g, idx in enumerate(np.array_split(order, min(groups, len(c)))):
            lo = (c[idx] - r[idx, None]).min(axis=0)
            hi = (c[idx] + r[idx, None]).max(axis=0)
            mid = (lo + hi) / 2
            out_c[row, g] = mid
            out_r[row, g] = float((np.linalg.norm(c[idx] - mid, axis=1) + r[idx]).max())
    return out_c, out_r


class SphereChecker(CheckerBase):
    """The batched sphere backend for URDF robots (see the module docstring)."""

    CHUNK = 4096  # states per numpy pass

    def __init__(self, world: World, margin: float = 0.0,
                 settings: FitSettings | None = None) -> None:
        if world.robot.generated is not None:
            raise MotionError("the sphere backend is for URDF robots")
        if margin != 0.0:
            raise MotionError("the sphere backend has no collision margin")
        self.world = world
        self.kin = Kinematics(world.robot)
        model = self.kin.model
        self.dof = self.kin.dof
        self.lower = world.robot.lower
        self.upper = world.robot.upper
        self.movable_names = world.movable_names
        self.label_atoms = world.label_atoms
        self.labels = LabelFunctions(world)
        self.spheres: SphereSet = load_or_fit(model, settings)
        # the links with collision geometry, as rows
        self.links = [lk for lk in range(-1, len(model.links)) if model.link_geoms(lk)]
        self.row = {lk: r for r, lk in enumerate(self.links)}
        sp = self.spheres
        self.outer_c, self.outer_r = _padded(sp.outer_link, sp.outer_centre, sp.outer_radius,
                                             self.links)
        self.inner_c, self.inner_r = _padded(sp.inner_link, sp.inner_centre, sp.inner_radius,
                                             self.links)
        # each link's bounding ball (in its frame) around its outer spheres
        self.bound_c = np.zeros((len(self.links), 3))
        self.bound_r = np.zeros(len(self.links))
        for r in range(len(self.links)):
            ok = np.isfinite(self.outer_r[r])
            c = self.outer_c[r, ok]
            mid = (c - self.outer_r[r, ok, None]).min(axis=0) / 2 + (
                c + self.outer_r[r, ok, None]).max(axis=0) / 2
            self.bound_c[r] = mid
            self.bound_r[r] = float((np.linalg.norm(c - mid, axis=1) + self.outer_r[r, ok]).max())
        self.coarse_c, self.coarse_r = _coarse(self.outer_c, self.outer_r, COARSE)
        self.frame_of = np.array([lk + 1 for lk in self.links], dtype=np.int64)
        hand = self.kin.hand_links
        self.hand_row = np.array([lk in hand for lk in self.links], dtype=bool)
        self.scene = _Solids(world)
        pairs = [p for p in self_collision_pairs(world, self.kin)
                 if p[0] in self.row and p[1] in self.row]
        self.pair_a = np.array([self.row[a] for a, _ in pairs], dtype=np.int64)
        self.pair_b = np.array([self.row[b] for _, b in pairs], dtype=np.int64)
        # exact solids of every link (fcl objects and their offsets in the link frame)
        self.parts: list[list[tuple[fcl.CollisionObject, np.ndarray]]] = []
        for link in self.links:
            items = []
            for geom in model.link_geoms(link):
                for geometry in geom_geometries(geom):
                    items.append((fcl.CollisionObject(geometry, fcl.Transform()),
                                  transform(geom.xyz, geom.rpy)))
            self.parts.append(items)
        self.request = fcl.CollisionRequest()
        self.distance_request = fcl.DistanceRequest()
        self.exact_checks = 0  # exact (fcl) link tests run so far (for reports)
        # links fixed to the root do not move: their scene contacts are computed once
        self.moving_row = np.array([self._moves(lk) for lk in self.links], dtype=bool)
        self._fixed_static, self._fixed_movable = False, 0
        if not self.moving_row.all():
            home = np.clip(np.zeros(self.dof), self.lower, self.upper)[None, :]
            self._fixed_static, self._fixed_movable = self._fixed(home)

    def _moves(self, link: int) -> bool:
        """Does the link's frame depend on the configuration?"""
        joints = self.kin.model.joints
        while link >= 0:
            if joints[link].type != "fixed":
                return True
            link = joints[link].parent
        return False

    def _fixed(self, home: np.ndarray) -> tuple[bool, int]:
        frames = self.kin.link_transforms(home)
        placed = frames[:, self.frame_of]
        static, movable = np.zeros(1, dtype=bool), np.zeros(1, dtype=np.int64)
        undecided: list = []
        self._scene(placed[:, :, :3, :3], placed[:, :, :3, 3], static, movable, undecided,
                    rows=~self.moving_row)
        for _states, rows, m in undecided:
            for r in rows.tolist():
                if self._exact_solid(frames[0, self.frame_of[r]], r, m):
                    owner = int(self.scene.owner[m])
                    if owner >= 0:
                        movable[0] |= 1 << owner
                    else:
                        static[0] = True
        return bool(static[0]), int(movable[0])

    # ------------------------------------------------------------------ batches

    def contact_arrays(self, qs: np.ndarray) -> ContactArrays:
        qs = self._as_batch(qs)
        count = len(qs)
        static = np.empty(count, dtype=bool)
        movable = np.empty(count, dtype=np.int64)
        labels = np.empty(count, dtype=np.int64)
        for lo in range(0, count, self.CHUNK):
            hi = min(lo + self.CHUNK, count)
            static[lo:hi], movable[lo:hi], labels[lo:hi] = self._chunk(qs[lo:hi])
        return self._arrays(static, movable, labels)

    def _chunk(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        frames = self.kin.link_transforms(qs)
        hand = frames[:, self.kin.hand_index + 1]
        labels = self.labels.masks(hand[:, :3, 3] + hand[:, :3, :3] @ self.kin.hand_offset)
        static = self.limits_violated(qs) | self._fixed_static
        movable = np.full(len(qs), self._fixed_movable, dtype=np.int64)
        placed = frames[:, self.frame_of]
        rot = placed[:, :, :3, :3]  # (B, L, 3, 3)
        pos = placed[:, :, :3, 3]  # (B, L, 3)
        undecided: list[tuple[np.ndarray, np.ndarray, int]] = []  # (states, rows, solid)
        self._scene(rot, pos, static, movable, undecided, rows=self.moving_row)
        pending_self = self._self(rot, pos, static)
        # exact checks, static solids first (a static hit makes the rest moot)
        undecided.sort(key=lambda item: self.scene.owner[item[2]] >= 0)
        for states, rows, m in undecided:
            owner = int(self.scene.owner[m])
            for b, r in zip(states.tolist(), rows.tolist(), strict=True):
                if static[b] or (owner >= 0 and movable[b] >> owner & 1):
                    continue
                if self._exact_solid(frames[b, self.frame_of[r]], r, m):
                    if owner >= 0:
                        movable[b] |= 1 << owner
                    else:
                        static[b] = True
        for b, p in pending_self:
            if not static[b] and self._exact_pair(frames[b], int(self.pair_a[p]),
                                                  int(self.pair_b[p])):
                static[b] = True
        return static, movable, labels

    def _scene(self, rot: np.ndarray, pos: np.ndarray, static: np.ndarray,
               movable: np.ndarray, undecided: list, rows: np.ndarray) -> None:
        """The links `rows` (a mask) against the scene, in place; the combinations the
        spheres leave undecided are appended to `undecided`."""
        scene = self.scene
        if not len(scene.owner):
            return
        centre = pos + np.einsum("blij,lj->bli", rot, self.bound_c)  # (B, L, 3)
        live = np.flatnonzero(~static)
        centre = centre[live]
        for m in range(len(scene.owner)):
            near = scene.distance(m, centre) <= self.bound_r[None, :] + CLEARANCE  # (B', L)
            near[:, ~rows] = False
            if scene.owner[m] == _OBJECT:
                near[:, self.hand_row] = False
            b, r = np.nonzero(near)
            if not len(b):
                continue
            b = live[b]
            outer = pos[b, r, None, :] + np.matmul(self.outer_c[r], rot[b, r].transpose(0, 2, 1))
            hit = (scene.distance(m, outer) <= self.outer_r[r] + CLEARANCE).any(axis=1)
            b, r = b[hit], r[hit]
            if not len(b):
                continue
            inner = pos[b, r, None, :] + np.matmul(self.inner_c[r], rot[b, r].transpose(0, 2, 1))
            radii = self.inner_r[r]
            sure = (scene.inside(m, inner, radii) & np.isfinite(radii)).any(axis=1)
            owner = int(scene.owner[m])
            if sure.any():
                if owner >= 0:
                    movable[b[sure]] |= np.int64(1) << owner
                else:
                    static[b[sure]] = True
            if (~sure).any():
                undecided.append((b[~sure], r[~sure], m))

    def _self(self, rot: np.ndarray, pos: np.ndarray,
              static: np.ndarray) -> list[tuple[int, int]]:
        """Self-collision by spheres (in place on `static`); returns the undecided
        (state, pair) combinations."""
        if not len(self.pair_a):
            return []
        a, c = self.pair_a, self.pair_b
        centre = pos + np.einsum("blij,lj->bli", rot, self.bound_c)
        reach = self.bound_r[a] + self.bound_r[c] + SELF_CLEARANCE
        near = _sq(centre[:, a] - centre[:, c]) <= reach * reach
        near[static] = False
        b, p = np.nonzero(near)
        if not len(b):
            return []
        ra, rc = a[p], c[p]

        def world(centres: np.ndarray, rows: np.ndarray) -> np.ndarray:
            return pos[b, rows, None, :] + np.matmul(centres[rows], rot[b, rows].transpose(0, 2, 1))

        # coarse balls first (they contain the links)
        ga, gc = world(self.coarse_c, ra), world(self.coarse_c, rc)
        limit = self.coarse_r[ra][:, :, None] + self.coarse_r[rc][:, None, :] + SELF_CLEARANCE
        close = (_sq(ga[:, :, None] - gc[:, None]) <= limit * limit) & (limit > 0)
        hit = close.any(axis=(1, 2))
        b, p, ra, rc = b[hit], p[hit], ra[hit], rc[hit]
        if not len(b):
            return []
        oa, oc = world(self.outer_c, ra), world(self.outer_c, rc)
        # spheres of each link that reach the other's bounding ball (most do not)
        ca, cc = centre[b, rc][:, None, :], centre[b, ra][:, None, :]
        grow_a = self.outer_r[ra] + self.bound_r[rc][:, None] + SELF_CLEARANCE
        reach_a = _sq(oa - ca) <= grow_a * grow_a
        reach_a &= np.isfinite(self.outer_r[ra])
        grow_c = self.outer_r[rc] + self.bound_r[ra][:, None] + SELF_CLEARANCE
        reach_c = _sq(oc - cc) <= grow_c * grow_c
        reach_c &= np.isfinite(self.outer_r[rc])
        t, i, j = np.nonzero(reach_a[:, :, None] & reach_c[:, None, :])
        limit = self.outer_r[ra[t], i] + self.outer_r[rc[t], j] + SELF_CLEARANCE
        close = _sq(oa[t, i] - oc[t, j]) <= limit * limit
        hit = np.zeros(len(b), dtype=bool)
        hit[t[close]] = True
        b, p, ra, rc = b[hit], p[hit], ra[hit], rc[hit]
        if not len(b):
            return []
        ia = pos[b, ra, None, :] + np.matmul(self.inner_c[ra], rot[b, ra].transpose(0, 2, 1))
        ic = pos[b, rc, None, :] + np.matmul(self.inner_c[rc], rot[b, rc].transpose(0, 2, 1))
        dist = _sq(ia[:, :, None] - ic[:, None])
        limit = self.inner_r[ra][:, :, None] + self.inner_r[rc][:, None, :]
        sure = ((dist < limit * limit) & (limit > 0)).any(axis=(1, 2))
        static[b[sure]] = True
        return list(zip(b[~sure].tolist(), p[~sure].tolist(), strict=True))

    # ------------------------------------------------------------------ exact checks

    def _place(self, frame: np.ndarray, row: int) -> list[fcl.CollisionObject]:
        out = []
        for obj, offset in self.parts[row]:
            obj.setTransform(_tf(frame @ offset))
            out.append(obj)
        return out

    def _exact_solid(self, frame: np.ndarray, row: int, m: int) -> bool:
        self.exact_checks += 1
        target = self.scene.objects[m]
        for obj in self._place(frame, row):
            if fcl.collide(obj, target, self.request, fcl.CollisionResult()) > 0:
                return True
            found = fcl.distance(obj, target, self.distance_request, fcl.DistanceResult())
            if found < CLEARANCE:
                return True
        return False

    def _exact_pair(self, frames: np.ndarray, ra: int, rc: int) -> bool:
        self.exact_checks += 1
        first = self._place(frames[self.frame_of[ra]], ra)
        second = self._place(frames[self.frame_of[rc]], rc)
        for x in first:
            for y in second:
                if fcl.collide(x, y, self.request, fcl.CollisionResult()) > 0:
                    return True
                found = fcl.distance(x, y, self.distance_request, fcl.DistanceResult())
                if found < SELF_CLEARANCE:
                    return True
        return False
