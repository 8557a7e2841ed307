"""Sphere sets fitted to a robot's collision geometry, and their on-disk cache.

The batched URDF checker (`motion.checkers.sphere_backend`) filters with two sphere sets per link:

* **outer** spheres, whose union contains the link's solids (proved by construction, below):
  a link whose outer spheres miss a solid does not touch it;
* **inner** spheres, each inside one of the link's convex solids: a link whose inner sphere
  overlaps a solid touches it.

Only the (state, link, solid) combinations that the two sets leave undecided go to the exact
narrow phase (python-fcl on the convex hulls).

The solids are those the other backends collide: boxes, spheres, cylinders, capsules, and
meshes as the convex hull of each part (pybullet's split of an OBJ file, `load_mesh_parts`).

**The cover** of a convex solid (its vertices `V`, in its principal axes) is found by
best-first recursive bisection: every piece is `conv(points)` of a point set, starting with
`V`; its outer ball is a small ball around its points (Badoiu-Clarkson steps, radius the
exact distance to the farthest point, so it contains the piece). The piece whose ball reaches
farthest beyond the solid's planes (measured over 96 directions) is cut in two across its
longest extent: each half's points are the piece's points on that side plus the crossings of
its hull's edges with the cutting plane, so each half is exactly the cut piece and the two
halves' balls still contain it. Cutting stops when every ball is within `tolerance` of the
solid or after `limit` pieces. The inner ball of a piece is centred at the mean of its hull's
vertices with the distance to its nearest facet as radius (inside the piece, hence inside the
solid). Cylinders are covered as a circumscribed prism (which contains them); spheres are
their own sphere; a capsule gets spheres along its axis, spaced so that they contain it.
Containment never depends on the tolerance or the limit: they only trade sphere count
against tightness.

The fit depends only on the URDF (its bytes and its meshes' bytes) and the settings: it is
cached under `<cache>/spheres/<key>.npz` (`$CPMP_CACHE_DIR` as for roadmaps) with the key a
SHA-256 of those bytes, the settings and this module's source.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from motion.errors import MotionError
from motion.world.robot import Geom, RobotModel, transform
from sitcalc.compile.resources import cache_root
from sitcalc.frozen import frozen

FORMAT = 1
_PRISM_SIDES = 24  # a cylinder is covered as the circumscribed 24-gon prism


@frozen
class FitSettings:
    """How spheres are fitted (a cache key part).

    `tolerance`: how far an outer sphere may reach beyond the solid it covers (metres);
    `limit`: pieces per convex solid at most (the bisection stops there);
    `inner`: inner spheres smaller than this fraction of the solid's largest are dropped."""

    tolerance: float = 0.006
    limit: int = 16
    inner: float = 0.3

    def to_json(self) -> dict[str, float | int]:
        return {"tolerance": self.tolerance, "limit": self.limit, "inner": self.inner}


@dataclass(frozen=True, eq=False)
class SphereSet:
    """Spheres in link frames (pybullet link indices, -1 the root).

    `outer_link[k]`, `outer_centre[k]`, `outer_radius[k]`: outer sphere k; likewise `inner_*`.
    `outer_part[k]` / `inner_part[k]`: the index of the convex solid of its link the sphere
    was fitted to (the order of `convex_solids(model, link)`)."""

    outer_link: np.ndarray  # int64 [S]
    outer_part: np.ndarray  # int64 [S]
    outer_centre: np.ndarray  # float64 [S, 3]
    outer_radius: np.ndarray  # float64 [S]
    inner_link: np.ndarray  # int64 [I]
    inner_part: np.ndarray  # int64 [I]
    inner_centre: np.ndarray  # float64 [I, 3]
    inner_radius: np.ndarray  # float64 [I]
    settings: FitSettings
    key: str = ""

    def count(self, link: int) -> int:
        return int(np.count_nonzero(self.outer_link == link))


# --------------------------------------------------------------------------- convex solids


@dataclass(frozen=True, eq=False)
class ConvexSolid:
    """One convex solid of a link, in the link frame. `kind` is "hull" (a mesh part),
    "box", "sphere", "cylinder" or "capsule"; `planes` (K, 4) are its half-spaces
    `n . x + d <= 0` (unit `n`; for a cylinder its circumscribed prism, for a sphere and a
    capsule none); `vertices` (V, 3) of the hull (or the prism); `geom` is the URDF element;
    `centre` and `axis` place a sphere or a capsule in the link frame."""

    kind: str
    planes: np.ndarray
    vertices: np.ndarray
    geom: Geom
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)  # sphere / capsule: in the link frame
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)  # capsule axis in the link frame


def _box_planes(half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    planes = []
    for k in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[k] = sign
            planes.append((*n, -half[k]))
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return np.array(planes, dtype=float), corners * half


def _prism(radius: float, half_length: float) -> tuple[np.ndarray, np.ndarray]:
    """The 24-gon prism circumscribed about a cylinder along z (it contains the cylinder)."""
    outer = radius / math.cos(math.pi / _PRISM_SIDES)
    angles = (np.arange(_PRISM_SIDES) + 0.5) * (2 * math.pi / _PRISM_SIDES)
    ring = np.stack([outer * np.cos(angles), outer * np.sin(angles)], axis=1)
    verts = np.concatenate(
        [np.c_[ring, np.full(_PRISM_SIDES, h)] for h in (-half_length, half_length)]
    )
    normals = np.arange(_PRISM_SIDES) * (2 * math.pi / _PRISM_SIDES)
    planes = [(math.cos(a), math.sin(a), 0.0, -radius) for a in normals]
    planes += [(0.0, 0.0, 1.0, -half_length), (0.0, 0.0, -1.0, -half_length)]
    return np.array(planes, dtype=float), verts


def hull_planes(verts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Half-spaces (unit normals, duplicates merged) and vertices of the convex hull."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(verts)
    except (QhullError, ValueError):
        hull = ConvexHull(verts, qhull_options="QJ")
    planes = np.unique(np.round(hull.equations, 12), axis=0)
    return planes, verts[np.unique(hull.simplices)]


def _transform_planes(planes: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    rot, shift = matrix[:3, :3], matrix[:3, 3]
    normals = planes[:, :3] @ rot.T
    return np.c_[normals, planes[:, 3] - normals @ shift]


def convex_solids(model: RobotModel, link: int) -> list[ConvexSolid]:
    """The convex solids of a link (mesh parts as convex hulls), in the link frame."""
    from motion.checkers.fcl_backend import convex_hulls

    out: list[ConvexSolid] = []
    for geom in model.link_geoms(link):
        matrix = transform(geom.xyz, geom.rpy)
        rot = matrix[:3, :3]
        ox, oy, oz = (float(v) for v in matrix[:3, 3])
        origin = (ox, oy, oz)
        if geom.kind == "sphere":
            out.append(ConvexSolid("sphere", np.zeros((0, 4)), np.zeros((0, 3)), geom, origin))
            continue
        if geom.kind == "capsule":
            ax, ay, az = (float(v) for v in rot[:, 2])
            axis = (ax, ay, az)
            solid = ConvexSolid("capsule", np.zeros((0, 4)), np.zeros((0, 3)), geom, origin, axis)
            out.append(solid)
            continue
        if geom.kind == "box":
            parts = [_box_planes(np.asarray(geom.size, dtype=float) / 2)]
        elif geom.kind == "cylinder":
            parts = [_prism(geom.radius, geom.length / 2)]
        elif geom.kind == "mesh":
            assert geom.mesh is not None
            parts = []
            for verts, _tris in convex_hulls(geom.mesh, geom.scale):
                parts.append(hull_planes(verts))
        else:  # pragma: no cover - the URDF parser refuses other kinds
            raise MotionError(f"unsupported collision geometry {geom.kind!r}")
        kind = "hull" if geom.kind == "mesh" else geom.kind
        for planes, verts in parts:
            out.append(
                ConvexSolid(
                    kind,
                    _transform_planes(planes, matrix),
                    verts @ rot.T + matrix[:3, 3],
                    geom,
                )
            )
    return out


# --------------------------------------------------------------------------- the cover


def _fibonacci_directions(count: int) -> np.ndarray:
    k = np.arange(count) + 0.5
    z = 1 - 2 * k / count
    phi = k * math.pi * (3 - math.sqrt(5))
    rho = np.sqrt(1 - z * z)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


_DIRECTIONS = _fibonacci_directions(96)


def _hull(points: np.ndarray) -> Any:  # a scipy ConvexHull (untyped), or None
    from scipy.spatial import ConvexHull, QhullError

    try:
        return ConvexHull(points)
    except (QhullError, ValueError):
        return None


def _clip(points: np.ndarray, axis: int, cut: float, keep_below: bool) -> np.ndarray | None:
    """The vertices of `conv(points)` cut by the plane `x[axis] = cut` (the side below it
    or above it): the points on that side and the crossings of the hull's edges with the
    plane (edges of its triangulated facets; a diagonal's crossing lies in the solid, so the
    convex hull of the result is exactly the cut piece). None when the piece is flat."""
    hull = _hull(points)
    if hull is None:
        return None
    side = points[:, axis] - cut
    if not keep_below:
        side = -side
    tris = hull.simplices
    edges = np.unique(np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [0, 2]]]),
                              axis=1), axis=0)
    a, b = edges[:, 0], edges[:, 1]
    cross = (side[a] < 0) != (side[b] < 0)
    a, b = a[cross], b[cross]
    t = side[a] / (side[a] - side[b])
    hits = points[a] + t[:, None] * (points[b] - points[a])
    hits[:, axis] = cut
    out = np.concatenate([points[side <= 0], hits])
    return out if len(out) >= 4 else None


def _inner_ball(points: np.ndarray) -> tuple[np.ndarray, float]:
    """A ball inside `conv(points)`: centred at the mean of the hull's vertices, radius its
    distance to the nearest facet plane (0 when the piece is flat)."""
    hull = _hull(points)
    if hull is None:
        return points.mean(axis=0), 0.0
    centre = points[hull.vertices].mean(axis=0)
    depth = -(hull.equations[:, :3] @ centre + hull.equations[:, 3])
    return centre, float(max(depth.min(), 0.0))


def enclosing_ball(points: np.ndarray, rounds: int = 200) -> tuple[np.ndarray, float]:
    """A small ball containing every point (Badoiu-Clarkson steps towards the farthest
    point; the radius is the exact distance to the farthest point, so it contains them)."""
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    for k in range(1, rounds + 1):
        far = points[int(np.argmax(np.einsum("ij,ij->i", points - centre, points - centre)))]
        centre = centre + (far - centre) / (k + 1)
    radius = float(np.sqrt(np.einsum("ij,ij->i", points - centre, points - centre).max()))
    return centre, radius * (1 + 1e-12) + 1e-12


def _overshoot(planes: np.ndarray, centre: np.ndarray, radius: float) -> float:
    """How far the ball reaches beyond the polytope's planes, over 96 directions (a lower
    bound of how far it sticks out; used to decide where to cut, not for containment)."""
    points = centre + radius * _DIRECTIONS
    return float((points @ planes[:, :3].T + planes[:, 3]).max())


def cover_polytope(
    planes: np.ndarray, verts: np.ndarray, tolerance: float, limit: int = 16
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Outer balls whose union contains the convex polytope `planes` (vertices `verts`),
    and inner balls inside it: `(outer centres, outer radii, inner centres, inner radii)`,
    by best-first bisection in the polytope's principal axes (the module docstring)."""
    mean = verts.mean(axis=0)
    _, _, axes = np.linalg.svd(verts - mean, full_matrices=False)
    rot = axes  # rows: principal directions
    local = (verts - mean) @ rot.T
    # the polytope in the principal frame: n . x + d with x = rot (p - mean)
    normals = planes[:, :3] @ rot.T
    offsets = planes[:, 3] + planes[:, :3] @ mean
    frame_planes = np.c_[normals, offsets]
    oc, orad, ic, irad = _bisect(frame_planes, local, tolerance, limit)
    return oc @ rot + mean, orad, ic @ rot + mean, irad


def _bisect(
    planes: np.ndarray, verts: np.ndarray, tolerance: float, limit: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Best-first bisection (see `cover_polytope`): split the piece whose ball reaches
    farthest beyond the solid, across its longest extent, until every ball is within
    `tolerance` of the solid or there are `limit` pieces."""
    import heapq

    def node(points: np.ndarray) -> tuple[float, int, np.ndarray, np.ndarray, float]:
        centre, radius = enclosing_ball(points)
        extent = points.max(axis=0) - points.min(axis=0)
        reach = _overshoot(planes, centre, radius) if extent.max() > tolerance else 0.0
        return (-reach, next(counter), points, centre, radius)

    counter = iter(range(1 << 62))
    heap = [node(verts)]
    final: list[tuple[float, int, np.ndarray, np.ndarray, float]] = []
    while heap and len(heap) + len(final) < limit:
        item = heapq.heappop(heap)
        if -item[0] <= tolerance:
            final.append(item)
            continue
        pts = item[2]
        axis = int(np.argmax(pts.max(axis=0) - pts.min(axis=0)))
        cut = float((pts[:, axis].min() + pts[:, axis].max()) / 2)
        halves = [_clip(pts, axis, cut, below) for below in (True, False)]
        children = [node(h) for h in halves if h is not None]
        if len(children) < 2:
            final.append(item)
            continue
        for child in children:
            heapq.heappush(heap, child)
    accepted = final + heap
    inner = [_inner_ball(a[2]) for a in accepted]
    outer_c = np.array([a[3] for a in accepted])
    outer_r = np.array([a[4] for a in accepted])
    inner_c = np.array([c for c, _ in inner]).reshape(-1, 3)
    inner_r = np.array([r for _, r in inner])
    keep = inner_r > 0
    return outer_c, outer_r, inner_c[keep], inner_r[keep]


def _capsule_spheres(
    centre: np.ndarray, axis: np.ndarray, radius: float, length: float, tolerance: float
) -> tuple[np.ndarray, np.ndarray]:
    """Spheres of radius `radius + t` along the axis, spaced so that they contain the capsule
    (consecutive spheres meet the capsule's surface circle halfway between them)."""
    grown = radius + tolerance
    half_gap = math.sqrt(grown * grown - radius * radius)
    count = max(2, math.ceil(length / (2 * half_gap)) + 1)
    ts = np.linspace(-length / 2, length / 2, count)
    return centre + ts[:, None] * axis, np.full(count, grown)


# --------------------------------------------------------------------------- the robot


def fit_robot(model: RobotModel, settings: FitSettings) -> SphereSet:
    """Outer and inner spheres of every link with collision geometry."""
    outer: list[tuple[int, int, np.ndarray, np.ndarray]] = []
    inner: list[tuple[int, int, np.ndarray, np.ndarray]] = []
    for link in range(-1, len(model.links)):
        for part, solid in enumerate(convex_solids(model, link)):
            geom = solid.geom
            if solid.kind == "sphere":
                c = np.asarray(solid.centre)[None, :]
                r = np.array([geom.radius])
                outer.append((link, part, c, r))
                inner.append((link, part, c, r))
                continue
            if solid.kind == "capsule":
                c0, ax = np.asarray(solid.centre), np.asarray(solid.axis)
                cs, rs = _capsule_spheres(c0, ax, geom.radius, geom.length, settings.tolerance)
                outer.append((link, part, cs, rs))
                ts = np.linspace(-geom.length / 2, geom.length / 2, 3)
                inner.append((link, part, c0 + ts[:, None] * ax, np.full(3, geom.radius)))
                continue
            cs, rs, ci, ri = cover_polytope(
                solid.planes, solid.vertices, settings.tolerance, settings.limit
            )
            outer.append((link, part, cs, rs))
            big = ri >= settings.inner * ri.max() if len(ri) else ri.astype(bool)
            inner.append((link, part, ci[big], ri[big]))

    def stack(items: list[tuple[int, int, np.ndarray, np.ndarray]]) -> tuple[np.ndarray, ...]:
        if not items:
            return (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0))
        links = np.concatenate([np.full(len(r), lk, np.int64) for lk, _, _, r in items])
        parts = np.concatenate([np.full(len(r), p, np.int64) for _, p, _, r in items])
        return links, parts, np.concatenate([c for *_, c, _ in items]), np.concatenate(
            [r for *_, r in items]
        )

    o_link, o_part, o_c, o_r = stack(outer)
    i_link, i_part, i_c, i_r = stack(inner)
    return SphereSet(o_link, o_part, o_c, o_r, i_link, i_part, i_c, i_r, settings)


# --------------------------------------------------------------------------- the cache


def sphere_key(model: RobotModel, settings: FitSettings) -> str:
    """SHA-256 of the URDF's bytes, its collision meshes' bytes, the settings and this
    module's source."""
    digest = hashlib.sha256(f"spheres {FORMAT}".encode())
    digest.update(Path(__file__).read_bytes())
    digest.update(json.dumps(settings.to_json(), sort_keys=True).encode())
    digest.update(Path(model.path).read_bytes())
    meshes = sorted({g.mesh for geoms in (model.root_geoms, *model.geoms) for g in geoms if g.mesh})
    for mesh in meshes:
        digest.update(hashlib.sha256(Path(mesh).read_bytes()).digest())
    return digest.hexdigest()[:40]


_ARRAYS = ("outer_link", "outer_part", "outer_centre", "outer_radius",
           "inner_link", "inner_part", "inner_centre", "inner_radius")
_MEMORY: dict[str, SphereSet] = {}


def load_or_fit(
    model: RobotModel, settings: FitSettings | None = None, root: Path | None = None
) -> SphereSet:
    """The robot's spheres from memory, from `<cache>/spheres/<key>.npz`, or fitted (and
    written there; an unwritable or corrupt cache file is ignored)."""
    settings = settings or FitSettings()
    key = sphere_key(model, settings)
    found = _MEMORY.get(key)
    if found is not None:
        return found
    path = (root or cache_root()) / "spheres" / f"{key}.npz"
    spheres = _read(path, settings, key)
    if spheres is None:
        fitted = fit_robot(model, settings)
        spheres = SphereSet(**{n: getattr(fitted, n) for n in _ARRAYS}, settings=settings, key=key)
        _write(path, spheres)
    _MEMORY[key] = spheres
    return spheres


def _read(path: Path, settings: FitSettings, key: str) -> SphereSet | None:
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: np.array(data[name]) for name in _ARRAYS}
            stored = bytes(data["key"]).decode()
    except (OSError, KeyError, ValueError, EOFError):
        return None
    if stored != key:
        return None
    return SphereSet(**arrays, settings=settings, key=key)


def _write(path: Path, spheres: SphereSet) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.npz")
        arrays = {name: getattr(spheres, name) for name in _ARRAYS}
        np.savez(tmp, key=np.frombuffer(spheres.key.encode(), dtype=np.uint8), **arrays)
        os.replace(tmp, path)
    except OSError:
        pass


def covers(
    centres: np.ndarray, radii: np.ndarray, points: np.ndarray, slack: float = 0.0
) -> np.ndarray:
    """Which `points` lie in some ball grown by `slack` (for tests and checks)."""
    out = np.zeros(len(points), dtype=bool)
    for lo in range(0, len(points), 4096):
        p = points[lo : lo + 4096]
        d = np.linalg.norm(p[:, None, :] - centres[None, :, :], axis=2) - radii[None, :]
        out[lo : lo + 4096] = (d <= slack).any(axis=1)
    return out


def describe(spheres: SphereSet, names: Sequence[str]) -> str:
    """One line per link: outer and inner sphere counts (for reports)."""
    lines = []
    for link in sorted(set(spheres.outer_link.tolist())):
        name = names[link + 1]
        lines.append(
            f"{name}: {spheres.count(link)} outer, "
            f"{int(np.count_nonzero(spheres.inner_link == link))} inner"
        )
    return "\n".join(lines)
