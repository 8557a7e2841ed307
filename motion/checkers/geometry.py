"""Vectorised geometry in numpy: exact distances, the scene's arrays and the labeling functions.

The fast backend (`fast_backend.py`) handles generated arms, whose links are capsules (segments
with radii) and whose hand is a sphere (a zero-length capsule). For a batch of B configurations
it computes every link segment by closed-form forward kinematics, prunes capsule/obstacle pairs
whose axis-aligned bounding boxes do not overlap, and computes exact distances for the rest:

* segment-box: the squared distance from a point of the segment to a box is a piecewise
  quadratic in the segment parameter, with breakpoints where a coordinate crosses a face
  plane; its minimum lies at a breakpoint, an end, or the stationary point of one piece, and
  all of these are evaluated (exact);
* segment-sphere: closest point on the segment (exact);
* segment-segment (self-collision): Ericson's closest points (exact);
* segment-cylinder: the distance to a convex set is convex along a line: golden-section
  search (60 steps, error below 1e-12 of the segment length);
* meshes (convex hulls) are left to fcl for the pairs that survive the pruning.

The labeling functions (`LabelFunctions`) live here too: every backend uses them, so labels
are identical whatever the backend.
"""

from __future__ import annotations

import math

import numpy as np

from motion.errors import MotionError
from motion.world import World
from motion.world.robot import rpy_matrix

_EPS = 1e-12


# --------------------------------------------------------------------------- distances


def point_box_distance(points: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Distance from points (..., 3) in a box's frame to the solid box of half extents."""
    excess = np.maximum(np.abs(points) - half, 0.0)
    return np.sqrt(np.einsum("...i,...i->...", excess, excess))


def segment_box_distance(p0: np.ndarray, p1: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Exact distance from segments p0->p1 (T, 3), in each box's frame, to solid boxes
    centred at the origin with half extents `half` (T, 3)."""
    d = p1 - p0
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = (-half - p0) / d
        hi = (half - p0) / d
    breaks = np.concatenate([lo, hi], axis=1)
    breaks = np.where(np.isfinite(breaks), breaks, 0.0)
    ts = np.concatenate(
        [np.zeros((len(p0), 1)), np.ones((len(p0), 1)), np.clip(breaks, 0.0, 1.0)], axis=1
    )
    ts.sort(axis=1)  # (T, 8)
    a = ts[:, :-1]
    b = ts[:, 1:]
    mid = 0.5 * (a + b)  # (T, 7)
    pm = p0[:, None, :] + mid[:, :, None] * d[:, None, :]  # (T, 7, 3)
    hb = half[:, None, :]
    bound = np.where(pm > hb, hb, np.where(pm < -hb, -hb, np.nan))
    active = ~np.isnan(bound)
    off = np.where(active, p0[:, None, :] - np.nan_to_num(bound), 0.0)
    dd = np.where(active, d[:, None, :], 0.0)
    num = -np.einsum("tki,tki->tk", dd, off)
    den = np.einsum("tki,tki->tk", dd, dd)
    with np.errstate(divide="ignore", invalid="ignore"):
        star = np.where(den > _EPS, num / den, a)
    star = np.clip(star, a, b)
    cand = np.concatenate([ts, star], axis=1)  # (T, 15)
    pts = p0[:, None, :] + cand[:, :, None] * d[:, None, :]
    return point_box_distance(pts, hb).min(axis=1)


def segment_point_distance(p0: np.ndarray, p1: np.ndarray, c: np.ndarray) -> np.ndarray:
    d = p1 - p0
    dd = np.einsum("...i,...i->...", d, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dd > _EPS, np.einsum("...i,...i->...", c - p0, d) / dd, 0.0)
    t = np.clip(t, 0.0, 1.0)
    diff = p0 + t[..., None] * d - c
    return np.sqrt(np.einsum("...i,...i->...", diff, diff))


def segment_segment_distance(
    p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray
) -> np.ndarray:
    """Exact distance between segments p1->q1 and p2->q2 (..., 3) (Ericson, 5.1.9)."""
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    f = np.einsum("...i,...i->...", d2, r)
    c = np.einsum("...i,...i->...", d1, r)
    b = np.einsum("...i,...i->...", d1, d2)
    a_ok = a > _EPS
    e_ok = e > _EPS
    safe_a = np.where(a_ok, a, 1.0)
    safe_e = np.where(e_ok, e, 1.0)
    denom = a * e - b * b
    s_general = np.where(
        denom > _EPS * np.maximum(a * e, 1.0),
        np.clip((b * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0, 1.0),
        0.0,
    )
    t_general = (b * s_general + f) / safe_e
    s_low = np.clip(-c / safe_a, 0.0, 1.0)
    s_high = np.clip((b - c) / safe_a, 0.0, 1.0)
    s = np.where(t_general < 0, s_low, np.where(t_general > 1, s_high, s_general))
    t = np.clip(t_general, 0.0, 1.0)
    # degenerate cases
    s = np.where(~e_ok, s_low, s)
    t = np.where(~e_ok, 0.0, t)
    s = np.where(~a_ok, 0.0, s)
    t = np.where(~a_ok, np.clip(f / safe_e, 0.0, 1.0), t)
    s = np.where(~a_ok & ~e_ok, 0.0, s)
    t = np.where(~a_ok & ~e_ok, 0.0, t)
    diff = (p1 + s[..., None] * d1) - (p2 + t[..., None] * d2)
    return np.sqrt(np.einsum("...i,...i->...", diff, diff))


def _point_cylinder_distance(
    points: np.ndarray, radius: np.ndarray, half: np.ndarray
) -> np.ndarray:
    rho = np.sqrt(points[..., 0] ** 2 + points[..., 1] ** 2)
    dr = np.maximum(rho - radius, 0.0)
    dz = np.maximum(np.abs(points[..., 2]) - half, 0.0)
    return np.sqrt(dr * dr + dz * dz)


def segment_cylinder_distance(
    p0: np.ndarray, p1: np.ndarray, radius: np.ndarray, half: np.ndarray, steps: int = 60
) -> np.ndarray:
    """Distance from segments (T, 3), in each cylinder's frame (axis z, centred), to solid
    cylinders of `radius` and half length `half` (T,): golden-section search on a convex
    function of the segment parameter."""
    d = p1 - p0

    def f(t: np.ndarray) -> np.ndarray:
        return _point_cylinder_distance(p0 + t[:, None] * d, radius, half)

    ratio = (math.sqrt(5) - 1) / 2
    lo = np.zeros(len(p0))
    hi = np.ones(len(p0))
    x1 = hi - ratio * (hi - lo)
    x2 = lo + ratio * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(steps):
        left = f1 <= f2
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        nx1 = hi - ratio * (hi - lo)
        nx2 = lo + ratio * (hi - lo)
        # reuse one evaluation per step
        x2_new = np.where(left, x1, nx2)
        x1_new = np.where(left, nx1, x2)
        f2_new = np.where(left, f1, np.nan)
        f1_new = np.where(left, np.nan, f2)
        need1 = np.isnan(f1_new)
        need2 = np.isnan(f2_new)
        if need1.any():
            f1_new[need1] = f(x1_new)[need1]
        if need2.any():
            f2_new[need2] = f(x2_new)[need2]
        x1, x2, f1, f2 = x1_new, x2_new, f1_new, f2_new
    ends = np.minimum(f(np.zeros(len(p0))), f(np.ones(len(p0))))
    return np.minimum(np.minimum(f1, f2), ends)


# --------------------------------------------------------------------------- labels


class LabelFunctions:
    """The world's labeling functions, vectorised over hand points `p` (B, 3).

    `hand_near` (object, distance): with the touchable face's centre `c`, unit normal `n`,
    spanning axes `u`, `v` and half extents `hu`, `hv`: `du = (p-c).u`, `dv = (p-c).v`,
    `dn = (p-c).n`. The atom holds when
    `sqrt(max(|du|-hu,0)^2 + max(|dv|-hv,0)^2 + max(dn,0)^2) <= hand_radius + distance`
    and `dn >= -depth` (the hand point is not behind the object; `depth` is the box's extent
    along `n`).

    `hand_in` (min, max): the atom holds when `min <= p < max` on every axis.
    """

    def __init__(self, world: World) -> None:
        self.atoms = tuple(label.atom for label in world.labels)
        if len(self.atoms) > 62:
            raise MotionError("at most 62 labeled atoms per world are supported")
        near = [j for j, label in enumerate(world.labels) if label.kind == "hand_near"]
        inside = [j for j, label in enumerate(world.labels) if label.kind == "hand_in"]
        self.near_index = np.array(near, dtype=np.int64)
        self.in_index = np.array(inside, dtype=np.int64)
        rows = []
        for j in near:
            label = world.labels[j]
            obj = world.object(label.object)
            centre, normal, u, v, hu, hv = obj.face()
            rot = rpy_matrix(obj.pose.rpy)
            axis = int(np.argmax(np.abs(rot.T @ np.asarray(normal))))
            threshold = world.robot.hand_radius + label.distance
            rows.append((centre, normal, u, v, hu, hv, obj.size[axis], threshold))
        count = len(rows)
        self.centre = np.array([r[0] for r in rows], dtype=float).reshape(count, 3)
        self.normal = np.array([r[1] for r in rows], dtype=float).reshape(count, 3)
        self.u = np.array([r[2] for r in rows], dtype=float).reshape(count, 3)
        self.v = np.array([r[3] for r in rows], dtype=float).reshape(count, 3)
        self.half_u = np.array([r[4] for r in rows], dtype=float)
        self.half_v = np.array([r[5] for r in rows], dtype=float)
        self.depth = np.array([r[6] for r in rows], dtype=float)
        self.threshold = np.array([r[7] for r in rows], dtype=float)
        self.lo = np.array([world.labels[j].region_min for j in inside], dtype=float).reshape(-1, 3)
        self.hi = np.array([world.labels[j].region_max for j in inside], dtype=float).reshape(-1, 3)
        self.bits = np.int64(1) << np.arange(len(self.atoms), dtype=np.int64)
        # a box holding every point within `threshold` of some face (for pruning)
        corners = []
        for k in range(count):
            for su in (-1.0, 1.0):
                for sv in (-1.0, 1.0):
                    corners.append(
                        self.centre[k]
                        + su * self.half_u[k] * self.u[k]
                        + sv * self.half_v[k] * self.v[k]
                    )
        reach = float(self.threshold.max()) + 1e-9 if count else 0.0
        pts = np.array(corners).reshape(-1, 3)
        self.zone_lo = (pts.min(axis=0) - reach) if count else np.zeros(3)
        self.zone_hi = (pts.max(axis=0) + reach) if count else np.zeros(3)

    def truth(self, hand: np.ndarray) -> np.ndarray:
        """(B, L) booleans: label j holds at hand point i."""
        out = np.zeros((len(hand), len(self.atoms)), dtype=bool)
        if len(self.near_index):
            # only hand points inside the box around every face's zone can touch one
            inside = np.all((hand >= self.zone_lo) & (hand <= self.zone_hi), axis=1)
            rows = np.flatnonzero(inside)
            if len(rows):
                out[rows[:, None], self.near_index[None, :]] = self._near(hand[rows])
        if len(self.in_index):
            p = hand[:, None, :]
            out[:, self.in_index] = np.all((p >= self.lo[None]) & (p < self.hi[None]), axis=2)
        return out

    def _near(self, hand: np.ndarray) -> np.ndarray:
        """(B, near labels) truth of the `hand_near` labels."""
        diff = hand[:, None, :] - self.centre[None, :, :]
        du = np.einsum("bli,li->bl", diff, self.u)
        dv = np.einsum("bli,li->bl", diff, self.v)
        dn = np.einsum("bli,li->bl", diff, self.normal)
        eu = np.maximum(np.abs(du) - self.half_u, 0.0)
        ev = np.maximum(np.abs(dv) - self.half_v, 0.0)
        en = np.maximum(dn, 0.0)
        dist = np.sqrt(eu * eu + ev * ev + en * en)
        return (dist <= self.threshold) & (dn >= -self.depth)

    def masks(self, hand: np.ndarray) -> np.ndarray:
        """(B,) int64 bit masks over `atoms`."""
        truth = self.truth(hand)
        if truth.shape[1] == 0:
            return np.zeros(len(hand), dtype=np.int64)
        return (truth.astype(np.int64) * self.bits[None, :]).sum(axis=1)


# --------------------------------------------------------------------------- scene


class Scene:
    """The world's solids as arrays, grouped by shape. Each solid has an owner: `static`
    (code -1), a movable-state obstacle (its bit index >= 0), or an object (code -2: only the
    hand may touch it)."""

    STATIC = -1
    OBJECT = -2

    def __init__(self, world: World) -> None:
        self.movable_names = world.movable_names
        boxes: list[tuple] = []
        spheres: list[tuple] = []
        cylinders: list[tuple] = []
        meshes: list[tuple] = []
        for obstacle in world.obstacles:
            owner = self.movable_names.index(obstacle.name) if obstacle.movable else self.STATIC
            rot = rpy_matrix(obstacle.pose.rpy)
            centre = np.asarray(obstacle.pose.xyz, dtype=float)
            shape = obstacle.shape
            if shape.kind == "box":
                boxes.append((centre, rot, np.asarray(shape.size) / 2, owner, obstacle.name))
            elif shape.kind == "sphere":
                spheres.append((centre, shape.radius, owner, obstacle.name))
            elif shape.kind == "cylinder":
                cylinders.append(
                    (centre, rot, shape.radius, shape.length / 2, owner, obstacle.name)
                )
            else:
                meshes.append((obstacle, owner))
        for obj in world.objects:
            rot = rpy_matrix(obj.pose.rpy)
            boxes.append(
                (
                    np.asarray(obj.pose.xyz, float),
                    rot,
                    np.asarray(obj.size) / 2,
                    self.OBJECT,
                    obj.name,
                )
            )
        self.box_centre = np.array([b[0] for b in boxes]).reshape(-1, 3)
        self.box_rot = np.array([b[1] for b in boxes]).reshape(-1, 3, 3)
        self.box_half = np.array([b[2] for b in boxes]).reshape(-1, 3)
        self.box_owner = np.array([b[3] for b in boxes], dtype=np.int64)
        extent = np.einsum("mij,mj->mi", np.abs(self.box_rot), self.box_half)
        self.box_lo = self.box_centre - extent
        self.box_hi = self.box_centre + extent
        self.sphere_centre = np.array([s[0] for s in spheres]).reshape(-1, 3)
        self.sphere_radius = np.array([s[1] for s in spheres], dtype=float)
        self.sphere_owner = np.array([s[2] for s in spheres], dtype=np.int64)
        self.cyl_centre = np.array([c[0] for c in cylinders]).reshape(-1, 3)
        self.cyl_rot = np.array([c[1] for c in cylinders]).reshape(-1, 3, 3)
        self.cyl_radius = np.array([c[2] for c in cylinders], dtype=float)
        self.cyl_half = np.array([c[3] for c in cylinders], dtype=float)
        self.cyl_owner = np.array([c[4] for c in cylinders], dtype=np.int64)
        axis = self.cyl_rot[:, :, 2]
        cyl_extent = np.abs(axis) * self.cyl_half[:, None] + self.cyl_radius[:, None] * np.sqrt(
            np.maximum(1.0 - axis * axis, 0.0)
        )
        self.cyl_lo = self.cyl_centre - cyl_extent
        self.cyl_hi = self.cyl_centre + cyl_extent
        self.meshes = meshes
