"""The "fast" backend for generated arms: capsule-vs-primitive distances (`geometry.py`) over a
whole batch of states in numpy; meshes, where a world has them, go to python-fcl."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from motion.checkers.collision import ChunkedChecker
from motion.checkers.geometry import (
    Scene,
    segment_box_distance,
    segment_cylinder_distance,
    segment_point_distance,
    segment_segment_distance,
)
from motion.world import World
from motion.world.robot import arm_segments

if TYPE_CHECKING:
    from motion.checkers.fcl_backend import MeshPairs

def _overlap(lo: np.ndarray, hi: np.ndarray, olo: np.ndarray, ohi: np.ndarray) -> np.ndarray:
    """(B, K, M) AABB overlap of capsules (B, K, 3) and solids (M, 3)."""
    out = lo[:, :, None, 0] <= ohi[None, None, :, 0]
    out &= hi[:, :, None, 0] >= olo[None, None, :, 0]
    for axis in (1, 2):
        out &= lo[:, :, None, axis] <= ohi[None, None, :, axis]
        out &= hi[:, :, None, axis] >= olo[None, None, :, axis]
    return out


class FastChecker(ChunkedChecker):
    """The vectorised numpy backend for generated arms (see the module docstring)."""

    def __init__(self, world: World, margin: float = 0.0) -> None:
        arm = world.robot.generated
        if arm is None:
            raise ValueError("the fast backend needs a generated arm")
        self.arm = arm
        self._bind(world, margin)
        self.base = self.kin.base
        self.dof = arm.joints
        self.scene = Scene(world)
        radii = np.array(arm.link_radii + (arm.hand_radius,), dtype=float)
        self.radii = np.maximum(radii + margin, 0.0)
        self.hand = arm.joints  # index of the hand capsule
        self.pairs = self._self_pairs(world)
        self._pair_mask = np.zeros((len(radii), len(radii)), dtype=bool)
        self._pair_mask[self.pairs[:, 0], self.pairs[:, 1]] = True
        self._mesh_checker: MeshPairs | None = None
        self._moving = np.arange(1, arm.joints + 1, dtype=np.int64)
        self._fixed_static, self._fixed_movable = self._fixed_link()

    def _self_pairs(self, world: World) -> np.ndarray:
        if not world.robot.self_collision:
            return np.zeros((0, 2), dtype=np.int64)
        names = ("link_" + str(k + 1) for k in range(self.arm.joints))
        link_names = tuple(names) + ("hand",)
        ignore = {frozenset(p) for p in world.robot.self_collision_ignore}
        count = len(link_names)
        pairs = [
            (i, j)
            for i in range(count)
            for j in range(i + 2, count)
            if frozenset((link_names[i], link_names[j])) not in ignore
        ]
        return np.array(pairs, dtype=np.int64).reshape(-1, 2)

    def segments(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return arm_segments(self.arm, self.base, qs)

    CHUNK = 8192  # states per numpy pass (keeps the temporaries in cache)

    def _chunk(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        count = len(qs)
        starts, ends = self.segments(qs)
        labels = self.labels.masks(ends[:, self.hand])
        static = self.limits_violated(qs)
        radii = self.radii
        if len(self.pairs):
            lo = np.minimum(starts, ends) - radii[None, :, None]
            hi = np.maximum(starts, ends) + radii[None, :, None]
            # AABB overlap of every capsule pair (B, K, K), one axis at a time, no gathers
            # (pairs are i < j - 1: rows 0..K-3 against columns 2..K-1)
            a_lo, a_hi = lo[:, :-2, None], hi[:, :-2, None]
            b_lo, b_hi = lo[:, None, 2:], hi[:, None, 2:]
            near = a_lo[..., 0] <= b_hi[..., 0]
            near &= a_hi[..., 0] >= b_lo[..., 0]
            for axis in (1, 2):
                near &= a_lo[..., axis] <= b_hi[..., axis]
                near &= a_hi[..., axis] >= b_lo[..., axis]
            near &= self._pair_mask[None, :-2, 2:]
            b, pi, pj = np.nonzero(near)
            pj = pj + 2
            if len(b):
                dist = segment_segment_distance(
                    starts[b, pi], ends[b, pi], starts[b, pj], ends[b, pj]
                )
                static[b[dist <= radii[pi] + radii[pj]]] = True
        movable = np.full(count, self._fixed_movable, dtype=np.int64)
        if self._fixed_static:
            static[:] = True
            return static, movable, labels
        live = np.flatnonzero(~static)
        if len(live):
            ks = self._moving
            sub_static = np.zeros(len(live), dtype=bool)
            sub_movable = np.zeros(len(live), dtype=np.int64)
            self._scene(starts[live][:, ks], ends[live][:, ks], ks, sub_static, sub_movable)
            static[live] |= sub_static
            movable[live] |= sub_movable
        return static, movable, labels

    def _fixed_link(self) -> tuple[bool, int]:
        """Link 1 (the column) only spins about its own axis: its contacts with the scene do
        not depend on the configuration, so they are computed once."""
        starts, ends = self.segments(np.zeros((1, self.dof)))
        static = np.zeros(1, dtype=bool)
        movable = np.zeros(1, dtype=np.int64)
        ks = np.array([0], dtype=np.int64)
        self._scene(starts[:, ks], ends[:, ks], ks, static, movable)
        return bool(static[0]), int(movable[0])

    def _scene(
        self,
        starts: np.ndarray,
        ends: np.ndarray,
        ks: np.ndarray,
        static: np.ndarray,
        movable: np.ndarray,
    ) -> None:
        """Capsules `ks` (their segments (B, len(ks), 3)) against the scene, in place."""
        radii = self.radii[ks]
        lo = np.minimum(starts, ends) - radii[None, :, None]
        hi = np.maximum(starts, ends) + radii[None, :, None]
        scene = self.scene
        hand_col = np.flatnonzero(ks == self.hand)
        if len(scene.box_owner):
            near = _overlap(lo, hi, scene.box_lo, scene.box_hi)
            if len(hand_col):
                near[:, hand_col[0], scene.box_owner == Scene.OBJECT] = False
            b, k, m = np.nonzero(near)
            if len(b):
                rot_t = scene.box_rot[m].transpose(0, 2, 1)
                c = scene.box_centre[m]
                p0 = np.einsum("tij,tj->ti", rot_t, starts[b, k] - c)
                p1 = np.einsum("tij,tj->ti", rot_t, ends[b, k] - c)
                hit = segment_box_distance(p0, p1, scene.box_half[m]) <= radii[k]
                self._record(hit, b, scene.box_owner[m], static, movable)
        if len(scene.sphere_owner):
            near = _overlap(
                lo,
                hi,
                scene.sphere_centre - scene.sphere_radius[:, None],
                scene.sphere_centre + scene.sphere_radius[:, None],
            )
            b, k, m = np.nonzero(near)
            if len(b):
                dist = segment_point_distance(starts[b, k], ends[b, k], scene.sphere_centre[m])
                hit = dist <= radii[k] + scene.sphere_radius[m]
                self._record(hit, b, scene.sphere_owner[m], static, movable)
        if len(scene.cyl_owner):
            near = _overlap(lo, hi, scene.cyl_lo, scene.cyl_hi)
            b, k, m = np.nonzero(near)
            if len(b):
                rot_t = scene.cyl_rot[m].transpose(0, 2, 1)
                c = scene.cyl_centre[m]
                p0 = np.einsum("tij,tj->ti", rot_t, starts[b, k] - c)
                p1 = np.einsum("tij,tj->ti", rot_t, ends[b, k] - c)
                dist = segment_cylinder_distance(p0, p1, scene.cyl_radius[m], scene.cyl_half[m])
                hit = dist <= radii[k]
                self._record(hit, b, scene.cyl_owner[m], static, movable)
        if scene.meshes:
            self._meshes(starts, ends, lo, hi, radii, static, movable)

    @staticmethod
    def _record(
        hit: np.ndarray, b: np.ndarray, owner: np.ndarray, static: np.ndarray, movable: np.ndarray
    ) -> None:
        if not hit.any():
            return
        hb = b[hit]
        ho = owner[hit]
        fixed = ho < 0
        static[hb[fixed]] = True
        if (~fixed).any():
            np.bitwise_or.at(movable, hb[~fixed], np.int64(1) << ho[~fixed])

    def _meshes(
        self,
        starts: np.ndarray,
        ends: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        radii: np.ndarray,
        static: np.ndarray,
        movable: np.ndarray,
    ) -> None:
        if self._mesh_checker is None:
            from motion.checkers.fcl_backend import MeshPairs

            self._mesh_checker = MeshPairs(self.scene.meshes)
        checker = self._mesh_checker
        near = _overlap(lo, hi, checker.lo, checker.hi)
        b, k, m = np.nonzero(near)
        if not len(b):
            return
        hit = checker.capsule_hits(starts[b, k], ends[b, k], radii[k], m)
        self._record(hit, b, checker.owner[m], static, movable)
