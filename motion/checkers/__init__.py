"""Collision checking: one interface (`collision.py`: the answer types, `CollisionChecker`, the
shared base classes) and its backends, chosen by `make_checker`: numpy capsule geometry for
generated arms (`fast_backend.py`, distances in `geometry.py`), the numba sphere filter for URDF
robots (`sphere_backend.py`, `sphere_kernel.py`, `spheres.py`), python-fcl (`fcl_backend.py`) and
pybullet (`pybullet_backend.py`). A backend is imported only when it is chosen (python-fcl,
pybullet and numba take a while to load)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from motion.checkers.collision import BACKENDS, CollisionChecker
from motion.errors import MotionError

if TYPE_CHECKING:
    from motion.world import World

__all__ = ["BACKENDS", "CollisionChecker", "make_checker"]


def make_checker(world: World, backend: str = "fast", margin: float = 0.0) -> CollisionChecker:
    """A collision checker for `world`.

    `margin` (metres) inflates the robot's links (negative: shrinks them) for the
    obstacle and self-collision tests; it is 0 in normal use and lets tests find the states
    that lie within a band around contact. Labels never depend on it.
    """
    if backend == "fast":
        if world.robot.generated is None:
            from motion.checkers.sphere_backend import SphereChecker

            return SphereChecker(world, margin=margin)
        from motion.checkers.fast_backend import FastChecker

        return FastChecker(world, margin=margin)
    if backend == "fcl":
        from motion.checkers.fcl_backend import FclChecker

        return FclChecker(world, margin=margin)
    if backend == "pybullet":
        from motion.checkers.pybullet_backend import PybulletChecker

        return PybulletChecker(world, margin=margin)
    raise MotionError(
        f"unknown collision backend {backend!r} (choose one of {', '.join(BACKENDS)})"
    )
