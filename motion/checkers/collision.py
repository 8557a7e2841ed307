"""The collision interface of the motion layer: one answer type, three interchangeable backends.

A *state* is a robot configuration `q` (a sequence of `dof` floats, radians for revolute joints,
metres for prismatic ones). `CollisionChecker.contact(q)` answers three questions at once:

* `static`: is `q` forbidden whatever the situation? It is when `q` is outside the joint
  limits, when a robot link meets a static obstacle, when two non-adjacent links meet
  (self-collision), or when a link that is not the hand meets an object (button, switch).
* `movable`: which movable-state obstacles (present only while a formula over fluents holds,
  e.g. a door while `~door_open(d1)`) the robot meets at `q`. Whether that is a collision
  depends on the situation; the CPMP layer decides.
* `labels`: the ground shared-fluent atoms true at `q`, from the world's labeling functions
  (hand position by forward kinematics against the object's face). They are computed by the
  same numpy code for every backend, so backends differ only in geometry.

The hand may touch objects: hand-object contact is neither `static` nor `movable`.

Backends (`motion.checkers.make_checker(world, backend)`):

* `"fast"`: vectorised numpy over a whole batch of states; the roadmap's path. Generated
  arms: capsule-vs-primitive distances (`motion.checkers.fast_backend`); URDF robots: sphere filters
  fitted to the links with exact fcl checks where they leave a case undecided
  (`motion.checkers.sphere_backend`).
* `"fcl"`: python-fcl narrow phase with link poses from numpy forward kinematics and a
  `DynamicAABBTreeCollisionManager` broad phase for the scene.
* `"pybullet"`: pybullet in DIRECT mode (one private physics client per checker).

All three implement `CollisionChecker` and give the same answers (up to states within a
fraction of a millimetre of contact, see tests/test_motion_collision.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from motion.checkers.geometry import LabelFunctions
from motion.errors import MotionError
from motion.world.robot import Kinematics
from sitcalc.frozen import frozen

if TYPE_CHECKING:
    from motion.world import World

BACKENDS = ("fast", "fcl", "pybullet")


@frozen
class Contact:
    """What the robot meets in one configuration (see the module docstring).

    When `static` holds the state is forbidden in every situation and `movable` is empty
    (backends stop looking at the first static contact)."""

    static: bool
    movable: frozenset[str]
    labels: frozenset[str]


@frozen
class EdgeContact:
    """What the robot meets along a straight joint-space segment.

    `static` and `movable` are the union over every interpolated state (end points
    included); `labels_seen[i]` is the label set of the i-th interpolated state, in order
    from `q1` (index 0) to `q2` (last index); see `interpolate` for the states.
    """

    static: bool
    movable: frozenset[str]
    labels_seen: tuple[frozenset[str], ...]


@frozen
class ContactArrays:
    """Array form of a batch of contacts (no per-state Python objects; for speed).

    `static[i]` is `Contact.static` of state i; bit j of `movable[i]` says that state i meets
    `movable_names[j]`; bit j of `labels[i]` says that `label_atoms[j]` holds in state i.
    """

    static: np.ndarray  # bool[N]
    movable: np.ndarray  # int64[N] bit masks over movable_names
    labels: np.ndarray  # int64[N] bit masks over label_atoms
    movable_names: tuple[str, ...]
    label_atoms: tuple[str, ...]

    def contact(self, i: int) -> Contact:
        return Contact(
            bool(self.static[i]),
            mask_names(int(self.movable[i]), self.movable_names),
            mask_names(int(self.labels[i]), self.label_atoms),
        )

    def contacts(self) -> list[Contact]:
        movable_sets = _MaskCache(self.movable_names)
        label_sets = _MaskCache(self.label_atoms)
        return [
            Contact(bool(s), movable_sets(m), label_sets(lab))
            for s, m, lab in zip(
                self.static.tolist(), self.movable.tolist(), self.labels.tolist(), strict=True
            )
        ]


@runtime_checkable
class CollisionChecker(Protocol):
    """The one interface of every backend (plain values in and out)."""

    dof: int
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    movable_names: tuple[str, ...]
    label_atoms: tuple[str, ...]

    def contact(self, q: Sequence[float]) -> Contact: ...

    def contacts(self, qs: np.ndarray) -> list[Contact]: ...

    def contact_arrays(self, qs: np.ndarray) -> ContactArrays: ...

    def edge_contacts(
        self, q1: Sequence[float] | np.ndarray, q2: Sequence[float] | np.ndarray,
        resolution: float
    ) -> EdgeContact: ...

    def segment_clear(
        self,
        q1: Sequence[float],
        q2: Sequence[float],
        resolution: float,
        movable_ok: frozenset[str] = frozenset(),
    ) -> bool: ...

    def close(self) -> None: ...


# --------------------------------------------------------------------------- shared helpers


def interpolate(q1: Sequence[float] | np.ndarray, q2: Sequence[float] | np.ndarray,
                resolution: float) -> np.ndarray:
    """The states checked along the segment q1 -> q2: `n + 1` evenly spaced states, end points
    included, with `n = max(1, ceil(max_j |q2_j - q1_j| / resolution))`, so that no joint moves
    more than `resolution` between two consecutive states."""
    if not resolution > 0:
        raise MotionError(f"edge resolution must be positive, not {resolution}")
    a = np.asarray(q1, dtype=float)
    b = np.asarray(q2, dtype=float)
    span = float(np.max(np.abs(b - a))) if a.size else 0.0
    n = max(1, math.ceil(span / resolution - 1e-12))
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    return a[None, :] + t * (b - a)[None, :]


def mask_names(mask: int, names: tuple[str, ...]) -> frozenset[str]:
    return frozenset(name for j, name in enumerate(names) if mask >> j & 1)


class _MaskCache:
    """Interns the frozensets of bit masks (many states share few label sets)."""

    def __init__(self, names: tuple[str, ...]) -> None:
        self.names = names
        self.cache: dict[int, frozenset[str]] = {}

    def __call__(self, mask: int) -> frozenset[str]:
        found = self.cache.get(mask)
        if found is None:
            found = mask_names(mask, self.names)
            self.cache[mask] = found
        return found


class CheckerBase:
    """Shared implementation of the interface on top of `contact_arrays` (backends subclass it)."""

    dof: int
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    movable_names: tuple[str, ...]
    label_atoms: tuple[str, ...]

    def _bind(self, world: World, margin: float) -> None:
        """What every backend keeps of its world: the world and the margin, the robot's
        kinematics and joint limits, the names its answers use, the labeling functions."""
        self.world = world
        self.margin = margin
        self.kin = Kinematics(world.robot)
        self.dof = self.kin.dof
        self.lower = world.robot.lower
        self.upper = world.robot.upper
        self.movable_names = world.movable_names
        self.label_atoms = world.label_atoms
        self.labels = LabelFunctions(world)

    def contact_arrays(self, qs: np.ndarray) -> ContactArrays:  # pragma: no cover - abstract
        raise NotImplementedError

    def _arrays(self, static: np.ndarray, movable: np.ndarray, labels: np.ndarray) -> ContactArrays:
        """Package a batch; `movable` is cleared where `static` holds (see `Contact`)."""
        movable[static] = 0
        return ContactArrays(static, movable, labels, self.movable_names, self.label_atoms)

    def _as_batch(self, qs: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
        arr = np.asarray(qs, dtype=float)
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != self.dof:
            raise MotionError(
                f"configurations must have {self.dof} joint values, got shape {arr.shape}"
            )
        return arr

    def limits_violated(self, qs: np.ndarray) -> np.ndarray:
        lower = np.asarray(self.lower)
        upper = np.asarray(self.upper)
        return np.any((qs < lower - 1e-12) | (qs > upper + 1e-12), axis=1) | ~np.all(
            np.isfinite(qs), axis=1
        )

    def contact(self, q: Sequence[float]) -> Contact:
        return self.contact_arrays(self._as_batch(np.asarray(q, dtype=float))).contact(0)

    def contacts(self, qs: np.ndarray) -> list[Contact]:
        return self.contact_arrays(self._as_batch(qs)).contacts()

    def edge_contacts(
        self, q1: Sequence[float] | np.ndarray, q2: Sequence[float] | np.ndarray,
        resolution: float
    ) -> EdgeContact:
        states = interpolate(q1, q2, resolution)
        arrays = self.contact_arrays(self._as_batch(states))
        movable = 0
        for m in np.unique(arrays.movable).tolist():
            movable |= int(m)
        label_sets = _MaskCache(self.label_atoms)
        return EdgeContact(
            bool(arrays.static.any()),
            mask_names(movable, self.movable_names),
            tuple(label_sets(m) for m in arrays.labels.tolist()),
        )

    def segment_clear(
        self,
        q1: Sequence[float],
        q2: Sequence[float],
        resolution: float,
        movable_ok: frozenset[str] = frozenset(),
    ) -> bool:
        """True when no interpolated state is `static` and every movable-state obstacle met
        along the segment is in `movable_ok` (e.g. the doors that are open)."""
        edge = self.edge_contacts(q1, q2, resolution)
        return not edge.static and edge.movable <= movable_ok

    def close(self) -> None:
        return None

    def __enter__(self) -> CheckerBase:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()



class ChunkedChecker(CheckerBase):
    """A numpy backend: `contact_arrays` runs `_chunk` over slices of `CHUNK` states, so the
    temporaries of a pass stay small whatever the batch."""

    CHUNK = 8192  # states per numpy pass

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
        """(static, movable, labels) of a slice of states."""
        raise NotImplementedError  # pragma: no cover - abstract
