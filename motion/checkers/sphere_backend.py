"""The batched collision backend for URDF robots: sphere filters, exact checks where undecided.

For a batch of configurations it computes every link's world frame (`FastKinematics`, the
frames of `RobotModel.fk`) and then, for every (state, link, solid) combination:

1. **broad phase**: the link's bounding ball (around its outer spheres) against the solid;
   apart means free;
2. **outer spheres** (`motion.checkers.spheres`: their union contains the link's solids): if none of
   them meets the solid (exact distances to boxes, spheres and cylinders; for a convex hull
   the largest signed distance to its facet planes, a lower bound of the distance), the link
   does not touch it;
3. **inner spheres** (each inside a convex solid of the link): if one meets the solid (for a
   hull: its centre inside it), the link touches it;
4. **vertices** (boxes and hulls): all of the link's hull vertices beyond one face plane of
   the solid: free; one of them within the clearance: touching (`_vertex_test`);
5. otherwise python-fcl decides on the link's exact solids (the `fcl` backend's geometry).

Forward kinematics and stages 1-4 (and the sphere stages of self-collision below) run
compiled, one state at a time (`motion.checkers.sphere_kernel`); this class prepares their arrays
and runs the exact checks.

A link counts as touching a solid when it comes within `CLEARANCE` (3 mm) of it, and another
link within `SELF_CLEARANCE` (2 mm): pybullet, which validates every decoded trajectory by
replay, pads convex meshes by its collision margin, so a state that fcl finds a millimetre
clear may touch in pybullet; the clearances keep the roadmap's free states free for both
(the differential test in tests/test_sphere_backend.py measures it).

Self-collision is checked over the link pairs of `self_collision_pairs` (the URDF's
parent/child pairs and the pairs touching in the home configuration excluded) less the pairs
proved never to come within `SELF_CLEARANCE` inside the joint limits (`never_touching` on the
outer spheres, or a `PairTable` all of whose cells are apart); a pair with at most two
movable joints between its links keeps its `PairTable`, and a state in a cell proved apart
skips it. The remaining pairs go through the same stages (bounding balls, coarse balls,
outer and inner spheres, python-fcl). So every state the `fcl` backend calls colliding is
colliding here too; this backend also calls colliding the states within these clearances of
contact. Labels are computed from the same frames (`LabelFunctions`).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any

import fcl
import numpy as np

from motion.checkers.collision import ChunkedChecker
from motion.checkers.fcl_backend import fcl_tf, geom_geometries, scene_solids, self_collision_pairs
from motion.checkers.spheres import FitSettings, SphereSet, convex_solids, hull_planes, load_or_fit
from motion.errors import MotionError
from motion.world import World
from motion.world.robot import Joint, Kinematics, RobotModel, axis_rotations, rpy_matrix, transform
from sitcalc.compile.resources import cache_root

_STATIC, _OBJECT = -1, -2
CLEARANCE = 0.003  # metres a link must stay away from the scene's solids to be called free
SELF_CLEARANCE = 0.002  # metres between two checked links
_BOX, _SPHERE, _CYLINDER, _HULL = 0, 1, 2, 3


class _Solids:
    """The scene's solids (obstacles, mesh parts, objects) in one list, in the order of
    `scene_solids`, with what the sphere tests need."""

    def __init__(self, world: World) -> None:
        from motion.checkers.fcl_backend import convex_hulls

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
        # as flat arrays for the compiled stages (`motion.checkers.sphere_kernel`)
        self.kinds = np.array(self.kind, dtype=np.int64)
        self.rots = np.array(self.rot).reshape(-1, 3, 3)
        self.sizes = np.array(self.size).reshape(-1, 3)
        counts = [len(p) for p in self.planes]
        self.plane_hi = np.cumsum(counts, dtype=np.int64)
        self.plane_lo = self.plane_hi - np.array(counts, dtype=np.int64)
        self.all_planes = np.concatenate(self.planes + [np.zeros((0, 4))]).reshape(-1, 4)

    def _add(self, kind: int, centre: np.ndarray, rot: np.ndarray, size: np.ndarray,
             planes: np.ndarray | None, bound: float) -> None:
        self.kind.append(kind)
        self.centre.append(centre)
        self.rot.append(rot)
        self.size.append(size)
        self.planes.append(planes if planes is not None else np.zeros((0, 4)))
        self.bound.append(bound)


def _link_vertices(model: RobotModel, link: int) -> np.ndarray | None:
    """The vertices of the convex hull of a link's solids (in its frame) when they are all
    boxes and mesh hulls (so the link is inside it, and the vertices are points of its
    solids); None for a link with spheres, capsules or cylinders."""
    solids = convex_solids(model, link)
    if not solids or any(s.kind not in ("hull", "box") for s in solids):
        return None
    _, verts = hull_planes(np.concatenate([s.vertices for s in solids]))
    return np.ascontiguousarray(verts)


def _cached_vertices(model: RobotModel, links: list[int], key: str) -> list[np.ndarray | None]:
    """`_link_vertices` of every link, from `<cache>/spheres/vertices-<key>.npz` when there
    (the spheres' key covers the URDF's and its meshes' bytes; the hulls of the meshes take
    seconds), else computed and written (a cache that cannot be written is skipped)."""
    path = cache_root() / "spheres" / f"vertices-{key}.npz"
    try:
        with np.load(path) as data:
            if [int(x) for x in data["links"]] == links:
                return [data[f"v{row}"] if data[f"v{row}"].size else None
                        for row in range(len(links))]
    except (OSError, ValueError, KeyError):
        pass
    found = [_link_vertices(model, lk) for lk in links]
    arrays: dict[str, Any] = {f"v{row}": v if v is not None else np.zeros((0, 3))
                              for row, v in enumerate(found)}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.npz")
        np.savez(tmp, links=np.array(links, dtype=np.int64), **arrays)
        os.replace(tmp, path)
    except OSError:
        pass
    return found


def _matrix(rot: np.ndarray, pos: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = pos
    return out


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


class SphereChecker(ChunkedChecker):
    """The batched sphere backend for URDF robots (see the module docstring)."""

    CHUNK = 4096  # states per pass (the frames of a pass stay in the CPU cache)

    def __init__(self, world: World, margin: float = 0.0,
                 settings: FitSettings | None = None) -> None:
        if world.robot.generated is not None:
            raise MotionError("the sphere backend is for URDF robots")
        if margin != 0.0:
            raise MotionError("the sphere backend has no collision margin")
        self._bind(world, margin)
        model = self.kin.model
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
        self.vertices = _cached_vertices(model, self.links, self.spheres.key)
        self.fast_fk = FastKinematics(self.kin)
        hand = self.kin.hand_links
        self.hand_row = np.array([lk in hand for lk in self.links], dtype=bool)
        self.scene = _Solids(world)
        pairs = [p for p in self_collision_pairs(world, self.kin)
                 if p[0] in self.row and p[1] in self.row]
        self.parts = self._parts()
        self.request = fcl.CollisionRequest()
        self.distance_request = fcl.DistanceRequest()
        self.apart, tables = self._apart(pairs)
        pairs = [p for p in pairs if p not in self.apart]
        # per checked pair, its table of cells proved apart (None: the spheres decide)
        self.tables = [tables.get(p, tables.get((p[1], p[0]))) for p in pairs]
        self.pair_a = np.array([self.row[a] for a, _ in pairs], dtype=np.int64)
        self.pair_b = np.array([self.row[b] for _, b in pairs], dtype=np.int64)
        self.exact_checks = 0  # exact (fcl) link tests run so far (for reports)
        # links fixed to the root do not move: their scene contacts are computed once
        self.moving_row = np.array([self._moves(lk) for lk in self.links], dtype=bool)
        self._fixed_static, self._fixed_movable = False, 0
        self._flat_geometry()
        if not self.moving_row.all():
            home = np.clip(np.zeros(self.dof), self.lower, self.upper)[None, :]
            self._fixed_static, self._fixed_movable = self._fixed(home)

    def _parts(self) -> list[list[tuple[fcl.CollisionObject, np.ndarray]]]:
        """The exact solids of every link (fcl objects and their offsets in the link frame)."""
        out = []
        for link in self.links:
            items = []
            for geom in self.kin.model.link_geoms(link):
                for geometry in geom_geometries(geom):
                    items.append((fcl.CollisionObject(geometry, fcl.Transform()),
                                  transform(geom.xyz, geom.rpy)))
            out.append(items)
        return out

    def _apart(self, pairs: list[tuple[int, int]]) -> tuple[list[tuple[int, int]], dict]:
        """The pairs proved never to come within `SELF_CLEARANCE` at any configuration within
        the limits (by their outer spheres, `never_touching`, or by a `PairTable` all of whose
        cells are apart), and the tables of the other pairs with at most two movable joints
        between them. Cached beside the spheres (a pure function of the spheres, the limits
        and the pairs)."""
        path = cache_root() / "spheres" / f"apart-{_apart_key(self, pairs)}.json"
        try:
            found = json.loads(path.read_text())
            apart = [(int(a), int(c)) for a, c in found["apart"]]
            tables = {(int(t["a"]), int(t["c"])): PairTable.from_json(t) for t in found["tables"]}
            return apart, tables
        except (OSError, ValueError, TypeError, KeyError):
            pass
        apart, tables = [], {}
        for pair in pairs:
            if self._never_touching(*pair):
                apart.append(pair)
                continue
            table = self._pair_table(*pair)
            if table is None:
                continue
            if table.apart.all():
                apart.append(pair)
            elif table.apart.any():
                tables[(table.a, table.c)] = table
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp")
            text = {"apart": apart, "tables": [t.to_json() for t in tables.values()]}
            tmp.write_text(json.dumps(text))
            os.replace(tmp, path)
        except OSError:
            pass
        return apart, tables

    def _pair_table(self, a: int, c: int) -> PairTable | None:
        """The `PairTable` of a link and its ancestor with at most two movable (revolute or
        continuous) joints between them, None for other pairs.

        A box of joint values is proved apart when the exact distance between the two links
        at its centre, less the most the descendant's solids can move within the box (`rho_i`
        times the half width of joint i, `rho_i` bounding how far its solids are from joint
        i's origin: the chain's offsets after it plus its outer spheres' reach), exceeds
        `SELF_CLEARANCE`; other boxes are quartered (halved for one joint) down to the
        table's cells, by levels with one batch of forward kinematics each."""
        model = self.kin.model
        if _chain(model, c, a) is not None:
            a, c = c, a
        chain = _chain(model, a, c)
        if chain is None or any(j.type == "prismatic" for j in chain):
            return None
        moving = [model.joints.index(j) for j in chain if j.type != "fixed"]
        if not 1 <= len(moving) <= 2:
            return None
        rc = self.row[c]
        ok = np.isfinite(self.outer_r[rc])
        reach = float((np.linalg.norm(self.outer_c[rc, ok], axis=1) + self.outer_r[rc, ok]).max())
        column = {j: k for k, j in enumerate(model.movable)}
        cols = tuple(column[j] for j in moving)
        rho = np.array([sum(float(np.linalg.norm(x.xyz)) for x in chain[chain.index(
            model.joints[j]) + 1:]) + reach for j in moving])
        home = np.clip(np.zeros(self.dof), self.lower, self.upper)
        lo = np.array([self.lower[k] for k in cols], dtype=float)
        hi = np.array([self.upper[k] for k in cols], dtype=float)
        cells = TABLE_CELLS[len(cols)]
        width = (hi - lo) / cells
        apart = np.zeros((cells,) * len(cols), dtype=bool)
        boxes = [(np.zeros(len(cols), dtype=np.int64), cells)]  # (first cell, cells per side)
        while boxes:
            qs = np.repeat(home[None, :], len(boxes), axis=0)
            centres = np.array([lo + (first + size / 2) * width for first, size in boxes])
            qs[:, cols] = centres
            frames = self.kin.link_transforms(qs)
            split = []
            for n, (first, size) in enumerate(boxes):
                gap = self._pair_distance(frames[n], self.row[a], rc)
                if gap - float(rho @ (size * width / 2)) > SELF_CLEARANCE:
                    apart[tuple(slice(f, f + size) for f in first)] = True
                elif size > 1:
                    half = size // 2
                    for corner in np.ndindex(*(2,) * len(cols)):
                        split.append((first + half * np.array(corner), half))
            boxes = split
        return PairTable(a, c, cols, lo, hi, apart)

    def _pair_distance(self, frames: np.ndarray, ra: int, rc: int) -> float:
        """The exact distance between two links' solids (0 when they collide)."""
        first = self._place(frames[self.frame_of[ra]], ra)
        frame = frames[self.frame_of[rc]]
        second = [(obj, fcl_tf(frame @ offset)) for obj, offset in self.parts[rc]]
        best = math.inf
        for x in first:
            for y, pose in second:
                y.setTransform(pose)
                if fcl.collide(x, y, self.request, fcl.CollisionResult()) > 0:
                    return 0.0
                best = min(best, fcl.distance(x, y, self.distance_request, fcl.DistanceResult()))
        return best

    def _never_touching(self, a: int, c: int) -> bool:
        """Is the pair proved never to come within `SELF_CLEARANCE` (`never_touching`)?"""
        if _chain(self.kin.model, c, a) is not None:
            a, c = c, a
        ra, rc = self.row[a], self.row[c]
        return never_touching(self.kin.model, a, c, self.outer_c[ra], self.outer_r[ra],
                              self.outer_c[rc], self.outer_r[rc], np.asarray(self.lower),
                              np.asarray(self.upper), SELF_CLEARANCE)

    def _moves(self, link: int) -> bool:
        """Does the link's frame depend on the configuration?"""
        joints = self.kin.model.joints
        while link >= 0:
            if joints[link].type != "fixed":
                return True
            link = joints[link].parent
        return False

    def _flat_geometry(self) -> None:
        """The checker's geometry as flat arrays for `motion.checkers.sphere_kernel.check`."""
        scene = self.scene
        verts = [v if v is not None else np.zeros((0, 3)) for v in self.vertices]
        counts = np.array([len(v) for v in verts], dtype=np.int64)
        vhi = np.cumsum(counts)
        tdim = np.zeros(len(self.tables), dtype=np.int64)
        tcol = np.zeros((len(self.tables), 2), dtype=np.int64)
        tlo, thi = np.zeros((len(self.tables), 2)), np.ones((len(self.tables), 2))
        tshape = np.ones((len(self.tables), 2), dtype=np.int64)
        toff = np.zeros(len(self.tables), dtype=np.int64)
        bits: list[np.ndarray] = []
        offset = 0
        for k, table in enumerate(self.tables):
            if table is None:
                continue
            n = len(table.cols)
            tdim[k] = n
            tcol[k, :n], tlo[k, :n], thi[k, :n] = table.cols, table.lo, table.hi
            tshape[k, :n] = table.apart.shape
            toff[k] = offset
            bits.append(table.apart.ravel())
            offset += table.apart.size
        self._geometry = (
            self.frame_of, scene.kinds, scene.centres, scene.rots, scene.sizes, scene.all_planes,
            scene.plane_lo, scene.plane_hi, scene.owner, self.bound_c, self.bound_r,
            self.coarse_c, self.coarse_r, self.outer_c, self.outer_r, self.inner_c, self.inner_r,
            np.concatenate(verts + [np.zeros((0, 3))]), vhi - counts, vhi, self.hand_row,
            CLEARANCE)
        self._pairs = (self.pair_a, self.pair_b, tdim, tcol, tlo, thi, tshape, toff,
                       np.concatenate(bits + [np.zeros(0, dtype=bool)]), SELF_CLEARANCE)
        self._no_pairs = (self.pair_a[:0], self.pair_b[:0], *self._pairs[2:])

    def _spheres(self, qs: np.ndarray, rot_all: np.ndarray, pos_all: np.ndarray,
                 static: np.ndarray, movable: np.ndarray, rows: np.ndarray, pairs: tuple
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The compiled sphere stages on a batch, in place on `static` and `movable`; returns
        the undecided (state, row, solid) and (state, pair) combinations."""
        from motion.checkers.sphere_kernel import check

        size = len(qs) * len(self.links) * len(self.scene.owner)
        und = np.empty((3, size), dtype=np.int64)
        pend = np.empty((2, len(qs) * len(pairs[0])), dtype=np.int64)
        count, pending = check(qs, rot_all, pos_all, rows, *self._geometry, *pairs, static,
                               movable, und[0], und[1], und[2], pend[0], pend[1])
        return und[0, :count], und[1, :count], und[2, :count], pend[0, :pending], pend[1, :pending]

    def _fixed(self, home: np.ndarray) -> tuple[bool, int]:
        """The scene contacts of the links fixed to the root (at any configuration)."""
        rot_all, pos_all = self.fast_fk(home)
        static, movable = np.zeros(1, dtype=bool), np.zeros(1, dtype=np.int64)
        _, rows, solids, _, _ = self._spheres(home, rot_all, pos_all, static, movable,
                                              ~self.moving_row, self._no_pairs)
        for r, m in zip(rows.tolist(), solids.tolist(), strict=True):
            frame = _matrix(rot_all[0, self.frame_of[r]], pos_all[0, self.frame_of[r]])
            if self._exact_solid(frame, r, m):
                owner = int(self.scene.owner[m])
                if owner >= 0:
                    movable[0] |= 1 << owner
                else:
                    static[0] = True
        return bool(static[0]), int(movable[0])

    # ------------------------------------------------------------------ batches

    def _chunk(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        qs = np.ascontiguousarray(qs, dtype=float)
        rot_all, pos_all = self.fast_fk(qs)
        h = self.kin.hand_index + 1
        labels = self.labels.masks(pos_all[:, h] + rot_all[:, h] @ self.kin.hand_offset)
        static = self.limits_violated(qs) | self._fixed_static
        movable = np.full(len(qs), self._fixed_movable, dtype=np.int64)
        states, rows, solids, pair_states, pairs = self._spheres(
            qs, rot_all, pos_all, static, movable, self.moving_row, self._pairs)
        # exact checks, static solids first (a static hit makes the rest moot)
        owners = self.scene.owner[solids]
        order = np.argsort(owners >= 0, kind="stable")
        for b, r, m in zip(states[order].tolist(), rows[order].tolist(),
                           solids[order].tolist(), strict=True):
            owner = int(self.scene.owner[m])
            if static[b] or (owner >= 0 and movable[b] >> owner & 1):
                continue
            f = self.frame_of[r]
            if self._exact_solid(_matrix(rot_all[b, f], pos_all[b, f]), r, m):
                if owner >= 0:
                    movable[b] |= 1 << owner
                else:
                    static[b] = True
        for b, p in zip(pair_states.tolist(), pairs.tolist(), strict=True):
            if static[b]:
                continue
            ra, rc = int(self.pair_a[p]), int(self.pair_b[p])
            fa, fc = self.frame_of[ra], self.frame_of[rc]
            if self._exact_pair(_matrix(rot_all[b, fa], pos_all[b, fa]),
                                _matrix(rot_all[b, fc], pos_all[b, fc]), ra, rc):
                static[b] = True
        return static, movable, labels

    # ------------------------------------------------------------------ exact checks

    def _place(self, frame: np.ndarray, row: int) -> list[fcl.CollisionObject]:
        out = []
        for obj, offset in self.parts[row]:
            obj.setTransform(fcl_tf(frame @ offset))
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

    def _exact_pair(self, frame_a: np.ndarray, frame_c: np.ndarray, ra: int, rc: int) -> bool:
        """Do link rows ra and rc (at world frames `frame_a`, `frame_c`) come within
        `SELF_CLEARANCE` of each other (python-fcl)?"""
        self.exact_checks += 1
        first = self._place(frame_a, ra)
        second = self._place(frame_c, rc)
        for x in first:
            for y in second:
                if fcl.collide(x, y, self.request, fcl.CollisionResult()) > 0:
                    return True
                found = fcl.distance(x, y, self.distance_request, fcl.DistanceResult())
                if found < SELF_CLEARANCE:
                    return True
        return False


GRID_SAMPLES = (1, 2048, 6400)  # joint-space samples per pair by later movable joints (0..2)


def _chain(model: RobotModel, top: int, link: int) -> list[Joint] | None:
    """The joints from link `top` down to link `link` (top first), or None when `top` is
    not an ancestor of `link`."""
    joints: list[Joint] = []
    while link != top:
        if link < 0:
            return None
        joints.append(model.joints[link])
        link = model.joints[link].parent
    return joints[::-1]


def never_touching(model: RobotModel, top: int, link: int, top_c: np.ndarray,
                   top_r: np.ndarray, link_c: np.ndarray, link_r: np.ndarray,
                   lower: np.ndarray, upper: np.ndarray, clearance: float) -> bool:
    """Is it proved that the outer spheres of links `top` (an ancestor) and `link` stay more
    than `clearance` apart at every configuration within the limits?

    Along the chain of joints from `top` to `link` (revolute, continuous or fixed; one
    prismatic joint or more: not proved), the first movable joint is bounded over a full
    turn: rotating about an axis keeps a point's height along it and its distance from it, so
    two points are at least as far apart as their (height, distance) pairs, whatever that
    joint's angle. The other movable joints (at most two) are sampled on a grid of cell
    centres within their limits; a point whose frame sits `rho_i` from joint i's origin (at
    most the sum of the chain's offsets after it plus the point's own offset) moves by at most
    `rho_i` times the angle change, and the (height, distance) map moves by no more than the
    point, so every configuration is within `sum_i rho_i * cell_i / 2` of a sample's."""
    chain = _chain(model, top, link)
    if chain is None or any(j.type == "prismatic" for j in chain):
        return False
    moving = [i for i, j in enumerate(chain) if j.type != "fixed"]
    column = {j: c for c, j in enumerate(model.movable)}
    fixed = np.eye(4)  # top frame -> the first movable joint's child frame at angle 0
    for joint in chain[: moving[0] + 1 if moving else len(chain)]:
        fixed = fixed @ transform(joint.xyz, joint.rpy)
    top_local = (top_c - fixed[:3, 3]) @ fixed[:3, :3]  # top's centres in that frame
    rest = chain[moving[0] + 1:] if moving else []
    later = [j for j in rest if j.type != "fixed"]
    if len(later) > 2:
        return False
    per = round(GRID_SAMPLES[len(later)] ** (1 / len(later))) if later else 1
    grids, cells = [], []
    for joint in later:
        index = model.joints.index(joint)
        lo, hi = float(lower[column[index]]), float(upper[column[index]])
        if joint.type == "continuous":
            lo, hi = -math.pi, math.pi
        cell = (hi - lo) / per
        grids.append(lo + (np.arange(per) + 0.5) * cell)
        cells.append(cell)
    samples = (np.stack(np.meshgrid(*grids, indexing="ij"), -1).reshape(-1, len(later))
               if later else np.zeros((1, 0)))
    frames = np.broadcast_to(np.eye(4), (len(samples), 4, 4)).copy()
    error = np.zeros(len(link_c))
    norm_c = np.linalg.norm(link_c, axis=1)
    k = 0
    for joint in rest:
        local = np.broadcast_to(transform(joint.xyz, joint.rpy), (len(samples), 4, 4)).copy()
        if joint.type != "fixed":
            axis = np.asarray(joint.axis, dtype=float)
            local[:, :3, :3] = local[:, :3, :3] @ axis_rotations(axis / np.linalg.norm(axis),
                                                                  samples[:, k])
            offsets = sum(float(np.linalg.norm(j.xyz)) for j in rest[rest.index(joint) + 1:])
            error = error + (offsets + norm_c) * cells[k] / 2
            k += 1
        frames = frames @ local
    ok_t, ok_c = np.isfinite(top_r), np.isfinite(link_r)
    top_local, top_r = top_local[ok_t], top_r[ok_t]
    link_c, link_r, error = link_c[ok_c], link_r[ok_c], error[ok_c]
    points = np.einsum("gij,sj->gsi", frames[:, :3, :3], link_c) + frames[:, None, :3, 3]
    need = top_r[:, None] + link_r[None, :] + clearance  # (T, S)
    if not moving:  # a rigid pair: the actual distance
        gap = np.linalg.norm(points[0][None] - top_local[:, None], axis=-1)
        return bool((gap > need).all())
    first = chain[moving[0]]
    axis = np.asarray(first.axis, dtype=float)
    axis = axis / np.linalg.norm(axis)

    def height_distance(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h = p @ axis
        return h, np.linalg.norm(p - h[..., None] * axis, axis=-1)

    hc, dc = height_distance(points)  # (G, S)
    ht, dt = height_distance(top_local)  # (T,)
    need = need + error[None, :]
    for lo in range(0, len(samples), 512):  # stop at the first sample that is too close
        gap = np.hypot(hc[lo:lo + 512, None, :] - ht[None, :, None],
                       dc[lo:lo + 512, None, :] - dt[None, :, None])  # (g, T, S)
        if (gap <= need).any():
            return False
    return True


TABLE_CELLS = {1: 1024, 2: 256}  # cells per joint of a `PairTable` (by movable joints)


class PairTable:
    """Which cells of the joint values of one self-collision pair are proved apart.

    The pose of link `c` relative to its ancestor `a` depends only on the joints between
    them (configuration columns `cols`), whose limits `lo`..`hi` are cut into equal cells;
    `apart[i, j]` holds when no configuration in cell (i, j) brings the two links within
    `SELF_CLEARANCE` (`SphereChecker._pair_table`). The other cells are left to the spheres."""

    def __init__(self, a: int, c: int, cols: tuple[int, ...], lo: np.ndarray, hi: np.ndarray,
                 apart: np.ndarray) -> None:
        self.a, self.c, self.cols = a, c, tuple(cols)
        self.lo, self.hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        self.apart = np.asarray(apart, dtype=bool)

    def lookup(self, qs: np.ndarray) -> np.ndarray:
        """(B,) the states whose cell is proved apart (states beyond the limits: False)."""
        cells = np.array(self.apart.shape)
        inside = np.ones(len(qs), dtype=bool)
        index = []
        for k, col in enumerate(self.cols):
            x = (qs[:, col] - self.lo[k]) / (self.hi[k] - self.lo[k]) * cells[k]
            inside &= (x >= 0) & (x <= cells[k])
            index.append(np.clip(x.astype(np.int64), 0, cells[k] - 1))
        return self.apart[tuple(index)] & inside

    def to_json(self) -> dict:
        return {"a": self.a, "c": self.c, "cols": list(self.cols), "lo": self.lo.tolist(),
                "hi": self.hi.tolist(), "shape": list(self.apart.shape),
                "apart": np.packbits(self.apart.ravel()).tobytes().hex()}

    @classmethod
    def from_json(cls, data: dict) -> PairTable:
        shape = tuple(int(n) for n in data["shape"])
        bits = np.unpackbits(np.frombuffer(bytes.fromhex(data["apart"]), dtype=np.uint8))
        apart = bits[: int(np.prod(shape))].astype(bool).reshape(shape)
        return cls(int(data["a"]), int(data["c"]), tuple(data["cols"]), np.array(data["lo"]),
                   np.array(data["hi"]), apart)


def _apart_key(checker: SphereChecker, pairs: list[tuple[int, int]]) -> str:
    digest = hashlib.sha256(b"apart 1")
    digest.update(Path(__file__).read_bytes())
    digest.update(checker.spheres.key.encode())
    digest.update(json.dumps([list(map(float, checker.lower)), list(map(float, checker.upper)),
                              pairs, SELF_CLEARANCE, TABLE_CELLS[1], TABLE_CELLS[2]]).encode())
    return digest.hexdigest()[:40]


class FastKinematics:
    """Forward kinematics of a URDF chain for a batch, as rotations and positions (the same
    frames as `RobotModel.fk` with the robot's base, without 4x4 products): a joint's frame
    is its parent's times its origin times its motion
    (`motion.checkers.sphere_kernel.kinematics`)."""

    def __init__(self, kin: Kinematics) -> None:
        import motion.checkers.sphere_kernel as sk

        model = kin.model
        column = {j: c for c, j in enumerate(model.movable)}
        kinds = {"revolute": sk.REVOLUTE, "continuous": sk.REVOLUTE, "prismatic": sk.PRISMATIC}
        count = len(model.joints)
        self.base_r = np.ascontiguousarray(kin.base[:3, :3], dtype=float)
        self.base_t = np.ascontiguousarray(kin.base[:3, 3], dtype=float)
        self.parent = np.array([j.parent + 1 for j in model.joints], dtype=np.int64)
        self.r0, self.t0 = np.zeros((count, 3, 3)), np.zeros((count, 3))
        self.kind = np.array([kinds.get(j.type, sk.FIXED) for j in model.joints], dtype=np.int64)
        self.axis = np.zeros((count, 3))
        self.col = np.array([column.get(j, -1) for j in range(count)], dtype=np.int64)
        for j, joint in enumerate(model.joints):
            origin = transform(joint.xyz, joint.rpy)
            self.r0[j], self.t0[j] = origin[:3, :3], origin[:3, 3]
            self.axis[j] = joint.axis  # unit (the URDF reader normalises it)
        self.count = count + 1
        self._run = sk.kinematics

    def __call__(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(B, 1 + links, 3, 3) rotations and (B, 1 + links, 3) positions."""
        qs = np.ascontiguousarray(qs, dtype=float)
        rots = np.empty((len(qs), self.count, 3, 3))
        poss = np.empty((len(qs), self.count, 3))
        self._run(qs, self.base_r, self.base_t, self.parent, self.r0, self.t0, self.kind,
                  self.axis, self.col, rots, poss)
        return rots, poss
