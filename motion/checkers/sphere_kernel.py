"""The compiled (numba) inner loops of the sphere backend (`motion.checkers.sphere_backend`).

One pass per state, no temporaries: forward kinematics of the URDF chain (`kinematics`),
then every checked link against every scene solid and every self-collision pair through the
stages the backend's docstring lists (`check`). What the stages cannot decide is returned as
(state, row, solid) and (state, pair) lists for the exact python-fcl checks, which stay in
Python. Every test here is the same inequality as the one its docstring names, so a state is
called free only when a proof says so.

numba compiles these functions on their first call (seconds) and caches the machine code
(`cache=True`) where numba puts it: `__pycache__` beside this file, else numba's per-user
cache folder, or `$NUMBA_CACHE_DIR`. A cache that cannot be written costs the compile on
every run, never a failure. Only URDF robots use this module (the generated arm's backend,
`motion.checkers.geometry`, does not import it).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

BOX, SPHERE, CYLINDER, HULL = 0, 1, 2, 3  # solid kinds
FIXED, REVOLUTE, PRISMATIC = 0, 1, 2  # joint kinds
STATIC = -1  # the owner code of a static solid (a movable one: its bit; an object: -2)


def _jit(fn: Any) -> Any:
    """`numba.njit` with an on-disk cache when one can be placed, without it otherwise."""
    try:
        return numba.njit(cache=True, nogil=True)(fn)
    except RuntimeError:  # pragma: no cover - no writable cache location
        return numba.njit(nogil=True)(fn)


# Every function takes whole arrays and indices (no slices, no allocations in the loops):
# a slice or a small array made per test costs more than the test.


@_jit
def kinematics(qs, base_r, base_t, parent, r0, t0, kind, axis, col, rots, poss):  # type: ignore[no-untyped-def]
    """Fill `rots` (B, 1 + J, 3, 3) and `poss` (B, 1 + J, 3): frame 0 the robot's base,
    frame j + 1 joint j's child link (its parent's frame times its origin times its motion)."""
    for b in range(qs.shape[0]):
        for i in range(3):
            poss[b, 0, i] = base_t[i]
            for k in range(3):
                rots[b, 0, i, k] = base_r[i, k]
        for j in range(parent.shape[0]):
            p = parent[j]
            a00, a01, a02 = rots[b, p, 0, 0], rots[b, p, 0, 1], rots[b, p, 0, 2]
            a10, a11, a12 = rots[b, p, 1, 0], rots[b, p, 1, 1], rots[b, p, 1, 2]
            a20, a21, a22 = rots[b, p, 2, 0], rots[b, p, 2, 1], rots[b, p, 2, 2]
            x, y, z = t0[j, 0], t0[j, 1], t0[j, 2]
            p0 = poss[b, p, 0] + a00 * x + a01 * y + a02 * z
            p1 = poss[b, p, 1] + a10 * x + a11 * y + a12 * z
            p2 = poss[b, p, 2] + a20 * x + a21 * y + a22 * z
            if kind[j] == REVOLUTE:  # the origin's rotation times Rodrigues about the axis
                angle = qs[b, col[j]]
                c, s = math.cos(angle), math.sin(angle)
                t = 1.0 - c
                x, y, z = axis[j, 0], axis[j, 1], axis[j, 2]
                m00, m01, m02 = t * x * x + c, t * x * y - s * z, t * x * z + s * y
                m10, m11, m12 = t * x * y + s * z, t * y * y + c, t * y * z - s * x
                m20, m21, m22 = t * x * z - s * y, t * y * z + s * x, t * z * z + c
                n00 = r0[j, 0, 0] * m00 + r0[j, 0, 1] * m10 + r0[j, 0, 2] * m20
                n01 = r0[j, 0, 0] * m01 + r0[j, 0, 1] * m11 + r0[j, 0, 2] * m21
                n02 = r0[j, 0, 0] * m02 + r0[j, 0, 1] * m12 + r0[j, 0, 2] * m22
                n10 = r0[j, 1, 0] * m00 + r0[j, 1, 1] * m10 + r0[j, 1, 2] * m20
                n11 = r0[j, 1, 0] * m01 + r0[j, 1, 1] * m11 + r0[j, 1, 2] * m21
                n12 = r0[j, 1, 0] * m02 + r0[j, 1, 1] * m12 + r0[j, 1, 2] * m22
                n20 = r0[j, 2, 0] * m00 + r0[j, 2, 1] * m10 + r0[j, 2, 2] * m20
                n21 = r0[j, 2, 0] * m01 + r0[j, 2, 1] * m11 + r0[j, 2, 2] * m21
                n22 = r0[j, 2, 0] * m02 + r0[j, 2, 1] * m12 + r0[j, 2, 2] * m22
            else:
                n00, n01, n02 = r0[j, 0, 0], r0[j, 0, 1], r0[j, 0, 2]
                n10, n11, n12 = r0[j, 1, 0], r0[j, 1, 1], r0[j, 1, 2]
                n20, n21, n22 = r0[j, 2, 0], r0[j, 2, 1], r0[j, 2, 2]
            q = j + 1
            rots[b, q, 0, 0] = a00 * n00 + a01 * n10 + a02 * n20
            rots[b, q, 0, 1] = a00 * n01 + a01 * n11 + a02 * n21
            rots[b, q, 0, 2] = a00 * n02 + a01 * n12 + a02 * n22
            rots[b, q, 1, 0] = a10 * n00 + a11 * n10 + a12 * n20
            rots[b, q, 1, 1] = a10 * n01 + a11 * n11 + a12 * n21
            rots[b, q, 1, 2] = a10 * n02 + a11 * n12 + a12 * n22
            rots[b, q, 2, 0] = a20 * n00 + a21 * n10 + a22 * n20
            rots[b, q, 2, 1] = a20 * n01 + a21 * n11 + a22 * n21
            rots[b, q, 2, 2] = a20 * n02 + a21 * n12 + a22 * n22
            if kind[j] == PRISMATIC:
                d = qs[b, col[j]]
                x, y, z = axis[j, 0] * d, axis[j, 1] * d, axis[j, 2] * d
                p0 += rots[b, q, 0, 0] * x + rots[b, q, 0, 1] * y + rots[b, q, 0, 2] * z
                p1 += rots[b, q, 1, 0] * x + rots[b, q, 1, 1] * y + rots[b, q, 1, 2] * z
                p2 += rots[b, q, 2, 0] * x + rots[b, q, 2, 1] * y + rots[b, q, 2, 2] * z
            poss[b, q, 0], poss[b, q, 1], poss[b, q, 2] = p0, p1, p2


@_jit
def _frame(rots, poss, b, f):  # type: ignore[no-untyped-def]
    """Frame f of state b as 12 numbers (rotation by rows, then position)."""
    return (rots[b, f, 0, 0], rots[b, f, 0, 1], rots[b, f, 0, 2], rots[b, f, 1, 0],
            rots[b, f, 1, 1], rots[b, f, 1, 2], rots[b, f, 2, 0], rots[b, f, 2, 1],
            rots[b, f, 2, 2], poss[b, f, 0], poss[b, f, 1], poss[b, f, 2])


@_jit
def _apply(t, x, y, z):  # type: ignore[no-untyped-def]
    """The frame `t` (`_frame`) applied to the point (x, y, z)."""
    return (t[9] + t[0] * x + t[1] * y + t[2] * z, t[10] + t[3] * x + t[4] * y + t[5] * z,
            t[11] + t[6] * x + t[7] * y + t[8] * z)


@_jit
def _box_gap(box, x, y, z):  # type: ignore[no-untyped-def]
    """The squared distance from (x, y, z) to a box given as (centre, rotation by rows,
    half extents)."""
    d0, d1, d2 = x - box[0], y - box[1], z - box[2]
    ex = max(abs(d0 * box[3] + d1 * box[6] + d2 * box[9]) - box[12], 0.0)
    ey = max(abs(d0 * box[4] + d1 * box[7] + d2 * box[10]) - box[13], 0.0)
    ez = max(abs(d0 * box[5] + d1 * box[8] + d2 * box[11]) - box[14], 0.0)
    return ex * ex + ey * ey + ez * ez


@_jit
def _box(centre, rot, size, m):  # type: ignore[no-untyped-def]
    """Box m as 15 numbers for `_box_gap`."""
    return (centre[m, 0], centre[m, 1], centre[m, 2], rot[m, 0, 0], rot[m, 0, 1], rot[m, 0, 2],
            rot[m, 1, 0], rot[m, 1, 1], rot[m, 1, 2], rot[m, 2, 0], rot[m, 2, 1], rot[m, 2, 2],
            size[m, 0], size[m, 1], size[m, 2])


@_jit
def _distance(m, kind, centre, rot, size, planes, plo, phi, px, py, pz):  # type: ignore[no-untyped-def]
    """A lower bound of the distance from a point to solid m: exact for boxes, spheres and
    cylinders (local z), for a hull (`planes` plo[m]..phi[m]: unit normals and offsets) its
    largest signed facet distance."""
    k = kind[m]
    if k == HULL:
        best = -np.inf
        for j in range(plo[m], phi[m]):
            d = planes[j, 0] * px + planes[j, 1] * py + planes[j, 2] * pz + planes[j, 3]
            if d > best:
                best = d
        return best
    d0, d1, d2 = px - centre[m, 0], py - centre[m, 1], pz - centre[m, 2]
    x = d0 * rot[m, 0, 0] + d1 * rot[m, 1, 0] + d2 * rot[m, 2, 0]
    y = d0 * rot[m, 0, 1] + d1 * rot[m, 1, 1] + d2 * rot[m, 2, 1]
    z = d0 * rot[m, 0, 2] + d1 * rot[m, 1, 2] + d2 * rot[m, 2, 2]
    if k == BOX:
        ex = max(abs(x) - size[m, 0], 0.0)
        ey = max(abs(y) - size[m, 1], 0.0)
        ez = max(abs(z) - size[m, 2], 0.0)
        return math.sqrt(ex * ex + ey * ey + ez * ez)
    if k == SPHERE:
        return math.sqrt(x * x + y * y + z * z) - size[m, 0]
    dr = max(math.sqrt(x * x + y * y) - size[m, 0], 0.0)
    dz = max(abs(z) - size[m, 1], 0.0)
    return math.sqrt(dr * dr + dz * dz)


@_jit
def _vertex_test(m, kind, centre, rot, size, planes, plo, phi, verts, v0, v1, rots, poss, b, f,
                 clearance, lowest):  # type: ignore[no-untyped-def]
    """A link's hull vertices verts[v0:v1] (in its frame f) against box or hull m: 1 (free)
    when all lie more than `clearance` beyond one face plane of the solid, 2 (touching) when
    one lies within `clearance` of a box or inside a hull, else 0. `lowest`: scratch."""
    t = _frame(rots, poss, b, f)
    if kind[m] == BOX:
        lo0 = lo1 = lo2 = np.inf
        hi0 = hi1 = hi2 = -np.inf
        near = False
        s0, s1, s2 = size[m, 0], size[m, 1], size[m, 2]
        for v in range(v0, v1):
            wx, wy, wz = _apply(t, verts[v, 0], verts[v, 1], verts[v, 2])
            d0, d1, d2 = wx - centre[m, 0], wy - centre[m, 1], wz - centre[m, 2]
            x = d0 * rot[m, 0, 0] + d1 * rot[m, 1, 0] + d2 * rot[m, 2, 0]
            y = d0 * rot[m, 0, 1] + d1 * rot[m, 1, 1] + d2 * rot[m, 2, 1]
            z = d0 * rot[m, 0, 2] + d1 * rot[m, 1, 2] + d2 * rot[m, 2, 2]
            lo0, lo1, lo2 = min(lo0, x), min(lo1, y), min(lo2, z)
            hi0, hi1, hi2 = max(hi0, x), max(hi1, y), max(hi2, z)
            ex, ey, ez = max(abs(x) - s0, 0.0), max(abs(y) - s1, 0.0), max(abs(z) - s2, 0.0)
            if ex * ex + ey * ey + ez * ez < clearance * clearance:
                near = True
        h0, h1, h2 = s0 + clearance, s1 + clearance, s2 + clearance
        if hi0 < -h0 or lo0 > h0 or hi1 < -h1 or lo1 > h1 or hi2 < -h2 or lo2 > h2:
            return 1
        return 2 if near else 0
    count = phi[m] - plo[m]
    for j in range(count):
        lowest[j] = np.inf
    inside = False
    for v in range(v0, v1):
        wx, wy, wz = _apply(t, verts[v, 0], verts[v, 1], verts[v, 2])
        highest = -np.inf
        for j in range(count):
            q = plo[m] + j
            d = planes[q, 0] * wx + planes[q, 1] * wy + planes[q, 2] * wz + planes[q, 3]
            lowest[j] = min(lowest[j], d)
            highest = max(highest, d)
        if highest < 0.0:
            inside = True
    for j in range(count):
        if lowest[j] > clearance:
            return 1
    return 2 if inside else 0


@_jit
def _table_apart(qs, b, k, tdim, tcol, tlo, thi, tshape, toff, bits):  # type: ignore[no-untyped-def]
    """Is state b in a cell of pair k's `PairTable` proved apart (False without a table or
    beyond its limits)?"""
    if tdim[k] == 0:
        return False
    flat = 0
    for d in range(tdim[k]):
        cells = tshape[k, d]
        x = (qs[b, tcol[k, d]] - tlo[k, d]) / (thi[k, d] - tlo[k, d]) * cells
        if not (x >= 0.0 and x <= cells):
            return False
        flat = flat * cells + min(max(int(x), 0), cells - 1)
    return bits[toff[k] + flat]


@_jit
def _self_pair(ra, rc, rots, poss, frame_of, b, bound_c, bound_r, coarse_c, coarse_r,
               outer_c, outer_r, inner_c, inner_r, clearance, oa, oc, keep_a, keep_c):  # type: ignore[no-untyped-def]
    """Self-collision pair (ra, rc) of state b by spheres: 0 apart, 1 touching (inner spheres
    meet), 2 undecided. oa, oc, keep_a, keep_c: scratch."""
    ta, tc = _frame(rots, poss, b, frame_of[ra]), _frame(rots, poss, b, frame_of[rc])
    ax, ay, az = _apply(ta, bound_c[ra, 0], bound_c[ra, 1], bound_c[ra, 2])
    cx, cy, cz = _apply(tc, bound_c[rc, 0], bound_c[rc, 1], bound_c[rc, 2])
    reach = bound_r[ra] + bound_r[rc] + clearance
    if (ax - cx) ** 2 + (ay - cy) ** 2 + (az - cz) ** 2 > reach * reach:
        return 0
    close = False  # the coarse balls (each contains a group of outer spheres)
    groups = coarse_r.shape[1]
    for g in range(groups):
        if coarse_r[ra, g] == -np.inf:
            continue
        x0, x1, x2 = _apply(ta, coarse_c[ra, g, 0], coarse_c[ra, g, 1],
                         coarse_c[ra, g, 2])
        for h in range(groups):
            limit = coarse_r[ra, g] + coarse_r[rc, h] + clearance
            if not limit > 0:
                continue
            y0, y1, y2 = _apply(tc, coarse_c[rc, h, 0], coarse_c[rc, h, 1],
                             coarse_c[rc, h, 2])
            if (x0 - y0) ** 2 + (x1 - y1) ** 2 + (x2 - y2) ** 2 <= limit * limit:
                close = True
                break
        if close:
            break
    if not close:
        return 0
    count = outer_r.shape[1]  # outer spheres reaching the other link's bounding ball
    for i in range(count):
        keep_a[i] = keep_c[i] = False
        if outer_r[ra, i] != -np.inf:
            oa[i, 0], oa[i, 1], oa[i, 2] = _apply(ta, outer_c[ra, i, 0],
                                               outer_c[ra, i, 1], outer_c[ra, i, 2])
            grow = outer_r[ra, i] + bound_r[rc] + clearance
            keep_a[i] = (oa[i, 0] - cx) ** 2 + (oa[i, 1] - cy) ** 2 + (oa[i, 2] - cz) ** 2 \
                <= grow * grow
        if outer_r[rc, i] != -np.inf:
            oc[i, 0], oc[i, 1], oc[i, 2] = _apply(tc, outer_c[rc, i, 0],
                                               outer_c[rc, i, 1], outer_c[rc, i, 2])
            grow = outer_r[rc, i] + bound_r[ra] + clearance
            keep_c[i] = (oc[i, 0] - ax) ** 2 + (oc[i, 1] - ay) ** 2 + (oc[i, 2] - az) ** 2 \
                <= grow * grow
    close = False
    for i in range(count):
        if not keep_a[i]:
            continue
        for j in range(count):
            if not keep_c[j]:
                continue
            limit = outer_r[ra, i] + outer_r[rc, j] + clearance
            if (oa[i, 0] - oc[j, 0]) ** 2 + (oa[i, 1] - oc[j, 1]) ** 2 \
                    + (oa[i, 2] - oc[j, 2]) ** 2 <= limit * limit:
                close = True
                break
        if close:
            break
    if not close:
        return 0
    count = inner_r.shape[1]  # inner spheres that meet: touching
    for i in range(count):
        if inner_r[ra, i] == -np.inf:
            continue
        x0, x1, x2 = _apply(ta, inner_c[ra, i, 0], inner_c[ra, i, 1],
                         inner_c[ra, i, 2])
        for j in range(count):
            limit = inner_r[ra, i] + inner_r[rc, j]
            if not limit > 0:
                continue
            y0, y1, y2 = _apply(tc, inner_c[rc, j, 0], inner_c[rc, j, 1],
                             inner_c[rc, j, 2])
            if (x0 - y0) ** 2 + (x1 - y1) ** 2 + (x2 - y2) ** 2 < limit * limit:
                return 1
    return 2


@_jit
def _scene_stages(b, r, f, m, rots, poss, kind, centre, rot, size, planes, plo, phi,
                  outer_c, outer_r, inner_c, inner_r, verts, vlo, vhi, clearance, lowest):  # type: ignore[no-untyped-def]
    """Link row r (frame f) of state b against solid m, past the broad phase: 0 apart (no
    outer sphere reaches it, or the hull vertices say so), 1 touching (an inner sphere meets
    it, or a hull vertex does), 2 undecided."""
    t = _frame(rots, poss, b, f)
    is_box = kind[m] == BOX
    box = _box(centre, rot, size, m)
    hit = False
    for s in range(outer_r.shape[1]):
        radius = outer_r[r, s]
        if radius == -np.inf:
            continue
        x, y, z = _apply(t, outer_c[r, s, 0], outer_c[r, s, 1], outer_c[r, s, 2])
        reach = radius + clearance
        if is_box:
            hit = _box_gap(box, x, y, z) <= reach * reach
        else:
            hit = _distance(m, kind, centre, rot, size, planes, plo, phi, x, y, z) <= reach
        if hit:
            break
    if not hit:
        return 0
    for s in range(inner_r.shape[1]):
        radius = inner_r[r, s]
        if radius == -np.inf:
            continue
        x, y, z = _apply(t, inner_c[r, s, 0], inner_c[r, s, 1], inner_c[r, s, 2])
        if is_box:
            if _box_gap(box, x, y, z) < radius * radius:
                return 1
        elif _distance(m, kind, centre, rot, size, planes, plo, phi, x, y, z) < (
                0.0 if kind[m] == HULL else radius):
            return 1
    if vhi[r] > vlo[r] and (is_box or kind[m] == HULL):
        found = _vertex_test(m, kind, centre, rot, size, planes, plo, phi, verts, vlo[r], vhi[r],
                             rots, poss, b, f, clearance, lowest)
        return 0 if found == 1 else (1 if found == 2 else 2)
    return 2


BLOCK = 64  # states per pass of check's two stages


@_jit
def _scene(lo, hi, rows, frame_of, kind, centre, rot, size, planes, plo, phi, owner, bound_r,
           outer_c, outer_r, inner_c, inner_r, verts, vlo, vhi, hand_row, clearance, rots, poss,
           mid, static, movable, und_b, und_r, und_m, count):  # type: ignore[no-untyped-def]
    """The link rows of states lo..hi-1 against every solid: the bounding ball (written out: nearly
    every combination stops there), then `_scene_stages`. Marks `static` / `movable` and
    appends what stays undecided at `count`; returns the new count."""
    lowest = np.empty(planes.shape[0] + 1)
    for b in range(lo, hi):
        for r in range(rows.shape[0]):
            if static[b]:
                break
            if not rows[r]:
                continue
            mx, my, mz = mid[b - lo, r, 0], mid[b - lo, r, 1], mid[b - lo, r, 2]
            reach = bound_r[r] + clearance
            for m in range(kind.shape[0]):
                if static[b]:
                    break
                own = owner[m]
                if own >= 0 and (movable[b] >> own) & 1:
                    continue
                if own == -2 and hand_row[r]:
                    continue  # the hand may touch objects
                if kind[m] == BOX:  # the bounding ball against the box
                    d0, d1, d2 = mx - centre[m, 0], my - centre[m, 1], mz - centre[m, 2]
                    ex = abs(d0 * rot[m, 0, 0] + d1 * rot[m, 1, 0] + d2 * rot[m, 2, 0]) - size[m, 0]
                    ey = abs(d0 * rot[m, 0, 1] + d1 * rot[m, 1, 1] + d2 * rot[m, 2, 1]) - size[m, 1]
                    ez = abs(d0 * rot[m, 0, 2] + d1 * rot[m, 1, 2] + d2 * rot[m, 2, 2]) - size[m, 2]
                    ex, ey, ez = max(ex, 0.0), max(ey, 0.0), max(ez, 0.0)
                    if ex * ex + ey * ey + ez * ez > reach * reach:
                        continue
                elif _distance(m, kind, centre, rot, size, planes, plo, phi, mx, my, mz) > reach:
                    continue
                found = _scene_stages(b, r, frame_of[r], m, rots, poss, kind, centre, rot, size,
                                      planes, plo, phi, outer_c, outer_r, inner_c, inner_r,
                                      verts, vlo, vhi, clearance, lowest)
                if found == 1:
                    if own >= 0:
                        movable[b] |= np.int64(1) << own
                    else:
                        static[b] = True
                elif found == 2:
                    und_b[count], und_r[count], und_m[count] = b, r, m
                    count += 1
    return count


@_jit
def _self(lo, hi, qs, rots, poss, frame_of, mid, bound_c, bound_r, coarse_c, coarse_r, outer_c,
          outer_r, inner_c, inner_r, pair_a, pair_b, tdim, tcol, tlo, thi, tshape, toff, bits,
          self_clearance, static, pend_b, pend_p, pending):  # type: ignore[no-untyped-def]
    """The self-collision pairs of the states lo..hi-1 still free: bounding balls, the table, then
    `_self_pair`. Marks `static` and lists the pairs left to the exact check (none for a state
    found colliding: it needs no exact pair check) at `pending`; returns the new count."""
    spheres = outer_r.shape[1]
    oa, oc = np.empty((spheres, 3)), np.empty((spheres, 3))
    keep_a, keep_c = np.empty(spheres, dtype=np.bool_), np.empty(spheres, dtype=np.bool_)
    for b in range(lo, hi):
        first = pending
        for k in range(pair_a.shape[0]):
            if static[b]:
                break
            ra, rc = pair_a[k], pair_b[k]
            reach = bound_r[ra] + bound_r[rc] + self_clearance
            i = b - lo
            if ((mid[i, ra, 0] - mid[i, rc, 0]) ** 2 + (mid[i, ra, 1] - mid[i, rc, 1]) ** 2
                    + (mid[i, ra, 2] - mid[i, rc, 2]) ** 2) > reach * reach:
                continue  # the bounding balls are apart
            if tdim[k] and _table_apart(qs, b, k, tdim, tcol, tlo, thi, tshape, toff, bits):
                continue
            found = _self_pair(ra, rc, rots, poss, frame_of, b, bound_c, bound_r, coarse_c,
                               coarse_r, outer_c, outer_r, inner_c, inner_r, self_clearance,
                               oa, oc, keep_a, keep_c)
            if found == 1:
                static[b] = True
            elif found == 2:
                pend_b[pending], pend_p[pending] = b, k
                pending += 1
        if static[b]:
            pending = first
    return pending


@_jit
def check(qs, rots, poss, rows, frame_of, kind, centre, rot, size, planes, plo, phi, owner,
          bound_c, bound_r, coarse_c, coarse_r, outer_c, outer_r, inner_c, inner_r,
          verts, vlo, vhi, hand_row, clearance, pair_a, pair_b, tdim, tcol, tlo, thi, tshape,
          toff, bits, self_clearance, static, movable, und_b, und_r, und_m, pend_b, pend_p):  # type: ignore[no-untyped-def]
    """The sphere stages for a batch, in place on `static` and `movable`: the link rows
    `rows` (a mask) against every solid (`_scene`), then the self-collision pairs (`_self`)
    of the states still free. Returns (undecided scene combinations, undecided pairs): the
    first entries of `und_b/und_r/und_m` and of `pend_b/pend_p`, in the order of the states."""
    links = rows.shape[0]
    mid = np.empty((BLOCK, links, 3))  # a block's bounding-ball centres
    count, pending = 0, 0
    for lo in range(0, qs.shape[0], BLOCK):  # blocks of states whose frames stay in cache
        hi = min(lo + BLOCK, qs.shape[0])
        for b in range(lo, hi):
            for r in range(links):
                f = frame_of[r]
                cx, cy, cz = bound_c[r, 0], bound_c[r, 1], bound_c[r, 2]
                for i in range(3):
                    mid[b - lo, r, i] = (poss[b, f, i] + rots[b, f, i, 0] * cx
                                         + rots[b, f, i, 1] * cy + rots[b, f, i, 2] * cz)
        count = _scene(lo, hi, rows, frame_of, kind, centre, rot, size, planes, plo, phi, owner,
                       bound_r, outer_c, outer_r, inner_c, inner_r, verts, vlo, vhi, hand_row,
                       clearance, rots, poss, mid, static, movable, und_b, und_r, und_m, count)
        pending = _self(lo, hi, qs, rots, poss, frame_of, mid, bound_c, bound_r, coarse_c,
                        coarse_r, outer_c, outer_r, inner_c, inner_r, pair_a, pair_b, tdim, tcol,
                        tlo, thi, tshape, toff, bits, self_clearance, static, pend_b, pend_p,
                        pending)
    return count, pending
