"""The roadmap: OMPL's PRM / PRM* graph at a fixed vertex count, as plain numpy arrays.

`build_roadmap(world, checker)` returns a `Roadmap` (see its docstring for the arrays).

How the graph is built (and why it is still PRM):

* OMPL's `PRM` (or `PRMstar`) grows a roadmap with `growRoadmapPtc` until it has exactly
  `vertices` milestones: it samples, finds the k nearest milestones (its GNAT) and adds an
  edge to each one its motion validator accepts. Nothing else is added (no `solve`, so no
  expansion step).
* Samples: uniform candidates (numpy, seeded by `[roadmap] seed`) are checked 4096 at a time
  with one `checker.contact_arrays` call and the valid ones (`not static`) are taken in
  drawing order. This is rejection sampling, the distribution of OMPL's
  `UniformValidStateSampler`, with the validity checks batched. The start configuration
  comes first, so it is vertex 0.
* Edge checks are deferred: every candidate edge is accepted and all edges are checked
  afterwards, in numpy batches over the interpolated states of many edges at once
  (`motion.collision.interpolate`'s states). PRM connects each new milestone to its k nearest
  earlier milestones whatever their edges are, so deferring the check gives exactly the graph
  that checking each edge inside the validator gives.
* With the checks deferred the graph depends on the vertices and their order only, so it is
  computed in batch (`motion.prm`: each vertex joined to its k nearest predecessors, k-d
  trees in blocks) rather than by OMPL one milestone at a time through Python callbacks; the
  arrays are OMPL's (tests/test_prm.py compares them with OMPL's growth, and
  `edge_check="inline"` lets OMPL grow the graph with its validator checking each edge, which
  tests/test_motion_roadmap.py compares with the default). The OMPL objects of that path live
  only inside `grow_with_ompl` and are released before it returns, so the bindings print no
  reference-leak warnings at exit.
* `lazyprm` (OMPL's LazyPRM is not in the Python bindings) is emulated honestly: the graph
  is grown over `vertices` samples that are not checked at all (vertices or edges), then
  everything is checked in batches and invalid vertices and edges are removed, which is
  LazyPRM's roadmap once fully validated. It has fewer than `vertices` valid vertices.

* Every collision check runs on fixed batches (samples, vertex labels, edge chunks), here or
  on `Shards` (`motion.distributed`: Ray tasks, `cpmp roadmap --ray`), which run the same
  per-batch functions; the builder draws, orders and assembles, so the graph is the same.

A vertex is valid when its contact is not `static`; movable-state obstacles do not invalidate
it (the arrays record which ones it meets). An edge is valid when no interpolated state is
`static`; its movable obstacles (end points included) and its label changes are recorded.
"""

from __future__ import annotations

import contextlib
import gc
import itertools
import math
import multiprocessing
import os
import traceback
from collections import deque
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from sitcalc.frozen import frozen
from sitcalc.timers import timing

from .errors import MotionError
from .extract import LabeledGraph
from .prm import neighbour_counts, prior_neighbour_edges
from .progress import Progress

if TYPE_CHECKING:
    from .collision import CollisionChecker
    from .world import World

PLANNERS = ("prm", "prmstar", "lazyprm")
SAMPLE_BATCH = 4096
LABEL_BATCH = 16384  # vertices per batch when the roadmap's vertices are labelled
EDGE_BATCH_STATES = 131072  # interpolated states per collision batch (memory bound)
MAX_AHEAD = 64  # sample batches on the shards at most (see _SampleSource._ahead)
MAX_CHANGES = 2  # edge_changes saturates here: 2 means "two or more"


@frozen
class Settings:
    """The roadmap settings that determine the graph (a cache key part)."""

    planner: str = "prm"
    vertices: int = 1000
    seed: int = 0
    resolution: float = 0.05
    neighbours: int = 10
    split: bool = True  # split edges that brush a label (see split_label_edges)

    @classmethod
    def from_world(cls, world: World, **overrides: Any) -> Settings:
        rm = world.roadmap
        values: dict[str, Any] = {
            "planner": rm.planner,
            "vertices": rm.vertices,
            "seed": rm.seed,
            "resolution": rm.resolution,
            "neighbours": rm.neighbours,
            "split": bool(getattr(rm, "split", True)),
        }
        values.update({k: v for k, v in overrides.items() if v is not None})
        settings = cls(**values)
        settings.validate()
        return settings

    def validate(self) -> None:
        if self.planner not in PLANNERS:
            raise MotionError(
                f"unknown planner {self.planner!r} (choose one of {', '.join(PLANNERS)})"
            )
        if self.vertices < 1:
            raise MotionError(f"a roadmap needs at least one vertex, not {self.vertices}")
        if not self.resolution > 0:
            raise MotionError(f"edge resolution must be positive, not {self.resolution}")
        if self.neighbours < 1:
            raise MotionError(f"neighbours must be at least 1, not {self.neighbours}")

    def to_json(self) -> dict[str, Any]:
        return {
            "planner": self.planner,
            "vertices": self.vertices,
            "seed": self.seed,
            "resolution": self.resolution,
            "neighbours": self.neighbours,
            "split": self.split,
        }


@frozen
class BuildStats:
    planner: str
    backend: str
    samples: int  # candidates drawn and checked (in batches); lazyprm: vertices sampled
    rejected_samples: int  # of which static (not added; lazyprm: removed afterwards)
    attempted_edges: int  # candidate edges OMPL proposed
    rejected_edges: int  # of which static along the edge (removed)
    edge_states: int  # interpolated states checked for the edges
    seconds: tuple[tuple[str, float], ...]
    split_edges: int = 0  # edges whose label changed more than once, split into chains
    split_vertices: int = 0  # vertices added by splitting them (after the sampled ones)

    def to_json(self) -> dict[str, Any]:
        return {
            "planner": self.planner,
            "backend": self.backend,
            "samples": self.samples,
            "rejected_samples": self.rejected_samples,
            "attempted_edges": self.attempted_edges,
            "rejected_edges": self.rejected_edges,
            "edge_states": self.edge_states,
            "split_edges": self.split_edges,
            "split_vertices": self.split_vertices,
            "seconds": dict(self.seconds),
        }


@dataclass(frozen=True, eq=False)
class Roadmap:
    """A roadmap as plain arrays. Vertex 0 is the start configuration.

    `vertex_labels[v]` / `edge` masks are bit masks: bit j of `vertex_labels[v]` says that
    `label_atoms[j]` holds at vertex v; bit j of `vertex_movable[v]` / `edge_movable[e]` that
    `movable_names[j]` is met there (for an edge: anywhere along it, end points included).
    `edges` holds `i < j` pairs sorted lexicographically; `edge_changes[e]` counts the label
    changes along edge e at the checking resolution (0, 1, or 2 for "two or more").
    """

    settings: Settings
    vertices: np.ndarray  # float64 [V, dof]
    edges: np.ndarray  # int64 [E, 2]
    vertex_labels: np.ndarray  # int64 [V]
    vertex_movable: np.ndarray  # int64 [V]
    edge_movable: np.ndarray  # int64 [E]
    edge_changes: np.ndarray  # int8 [E]
    label_atoms: tuple[str, ...]
    movable_names: tuple[str, ...]
    stats: BuildStats
    start: int = 0

    @property
    def dof(self) -> int:
        return int(self.vertices.shape[1])

    @property
    def num_vertices(self) -> int:
        return int(len(self.vertices))

    @property
    def num_edges(self) -> int:
        return int(len(self.edges))

    def labels_of(self, vertex: int) -> frozenset[str]:
        return _names(int(self.vertex_labels[vertex]), self.label_atoms)

    def movable_of(self, vertex: int) -> frozenset[str]:
        return _names(int(self.vertex_movable[vertex]), self.movable_names)

    def edge_index(self, i: int, j: int) -> int:
        """The id of edge {i, j}, or -1."""
        a, b = (i, j) if i < j else (j, i)
        key = a * self.num_vertices + b
        keys = self.edges[:, 0] * self.num_vertices + self.edges[:, 1]
        pos = int(np.searchsorted(keys, key))
        return pos if pos < len(keys) and int(keys[pos]) == key else -1

    def adjacency(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CSR form `(indptr, neighbour, edge_id)`: vertex v's neighbours are
        `neighbour[indptr[v]:indptr[v+1]]`, reached through edges `edge_id[...]`."""
        n = self.num_vertices
        ends = np.concatenate([self.edges[:, 0], self.edges[:, 1]])
        other = np.concatenate([self.edges[:, 1], self.edges[:, 0]])
        ids = np.concatenate([np.arange(self.num_edges)] * 2)
        order = np.lexsort((other, ends))
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(ends, minlength=n), out=indptr[1:])
        return indptr, other[order], ids[order]

    def graph(self) -> LabeledGraph:
        """The labeled graph extraction works on (masks interned to set tables)."""
        label_masks, vlab, elab = _intern(self.vertex_labels, np.zeros(0, np.int64))
        obstacle_masks, vmov, emov = _intern(self.vertex_movable, self.edge_movable)
        return LabeledGraph(
            vertex_label=vlab,
            vertex_movable=vmov,
            edges=self.edges,
            edge_movable=emov,
            edge_changes=self.edge_changes,
            label_sets=tuple(_names(int(m), self.label_atoms) for m in label_masks),
            obstacle_sets=tuple(_names(int(m), self.movable_names) for m in obstacle_masks),
            start=self.start,
        )


def _names(mask: int, names: tuple[str, ...]) -> frozenset[str]:
    return frozenset(name for j, name in enumerate(names) if mask >> j & 1)


def _intern(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distinct masks of `a` and `b` (0 first) and both arrays as indices into them."""
    both = np.concatenate([np.zeros(1, np.int64), a.astype(np.int64), b.astype(np.int64)])
    top = int(both.max())
    if int(both.min()) >= 0 and top <= 4 * len(both) + 65536:
        # small masks (the usual case): a table over 0..top instead of a sort, same answer
        used = np.zeros(top + 1, dtype=bool)
        used[both] = True
        masks = np.flatnonzero(used)
        inverse = (np.cumsum(used) - 1)[both]
    else:
        masks, inverse = np.unique(both, return_inverse=True)
        inverse = inverse.reshape(-1)
    return masks, inverse[1:1 + len(a)], inverse[1 + len(a):]


# --------------------------------------------------------------------------- shards


class Shards(Protocol):
    """Somewhere else to run the roadmap's collision checks (`motion.distributed`: Ray tasks).

    The builder decides everything that shapes the graph (the random draws, the batches, the
    chunks of edges, the order OMPL sees the samples in); a shard only runs the per-batch
    functions of this module (`contact_columns`, `_check_chunk`) on the states it is given,
    so the roadmap is the same array for array as the local build's."""

    window: int  # sample batches kept in flight ahead of OMPL

    def submit_states(self, states: np.ndarray) -> Any: ...  # -> a handle

    def states_result(self, handle: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def edge_chunks(
        self, job: _EdgeJob, chunks: list[tuple[int, int]]
    ) -> Iterator[tuple[int, int, np.ndarray, np.ndarray, np.ndarray]]: ...


ShardFactory = Callable[["World", "CollisionChecker", str, Settings], "Shards | None"]
_SHARDS: ContextVar[ShardFactory | None] = ContextVar("cpmp_roadmap_shards", default=None)


@contextlib.contextmanager
def sharded(factory: ShardFactory) -> Iterator[None]:
    """Inside the block, every `build_roadmap` without its own `shards` gets
    `factory(world, checker, backend, settings)` (None: build here), which is how `cpmp
    roadmap --ray` reaches the builder through the cache and the planner without changing
    their signatures."""
    token = _SHARDS.set(factory)
    try:
        yield
    finally:
        _SHARDS.reset(token)


def contact_columns(
    checker: CollisionChecker, states: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`(static, labels, movable)` of a batch of states, as plain arrays."""
    arrays = checker.contact_arrays(states)
    return (np.asarray(arrays.static, dtype=bool), np.asarray(arrays.labels, dtype=np.int64),
            np.asarray(arrays.movable, dtype=np.int64))


def _columns(
    checker: CollisionChecker, states: np.ndarray, shards: Shards | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`contact_columns` of many states in pieces of LABEL_BATCH (the same pieces with or
    without shards, so that the answers cannot depend on where they were computed)."""
    pieces = [states[k:k + LABEL_BATCH] for k in range(0, len(states), LABEL_BATCH)]
    if len(pieces) <= 1:
        return contact_columns(checker, states)
    if shards is None:
        parts = [contact_columns(checker, piece) for piece in pieces]
    else:
        handles = [shards.submit_states(piece) for piece in pieces]
        parts = [shards.states_result(h) for h in handles]
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))  # type: ignore[return-value]


# --------------------------------------------------------------------------- start


def start_configuration(world: World) -> np.ndarray:
    """`[robot] start` when the world gives one, else zeros (the arm straight up), else the
    middle of the joint limits when zero is outside them."""
    lower = np.asarray(world.robot.lower, dtype=float)
    upper = np.asarray(world.robot.upper, dtype=float)
    given = getattr(world.robot, "start", None)
    if given is not None and len(given) > 0:
        start = np.asarray(given, dtype=float)
        if start.shape != lower.shape:
            raise MotionError(
                f"the start configuration has {start.size} joint values, the robot {lower.size}"
            )
        return start
    zeros = np.zeros_like(lower)
    if np.all(zeros >= lower) and np.all(zeros <= upper):
        return zeros
    return (lower + upper) / 2


# --------------------------------------------------------------------------- building


def build_roadmap(
    world: World,
    checker: CollisionChecker,
    settings: Settings | None = None,
    *,
    backend: str = "",
    progress: bool | None = None,
    edge_check: str = "deferred",
    start: np.ndarray | None = None,
    workers: int | None = None,
    split: bool | None = None,
    shards: Shards | None = None,
) -> Roadmap:
    """Grow, extract and check the roadmap of `world` (see the module docstring).

    `edge_check`: "deferred" (default, batched after the growth) or "inline" (each edge
    checked by the OMPL motion validator as PRM proposes it; slow, for comparison).
    `workers`: processes for the edge checks (see `check_edges`). `split` (default:
    `settings.split`): replace edges whose label changes more than once by chains through new
    vertices (`split_label_edges`). `shards`: run the sample, vertex and edge checks there
    (default: the factory of the enclosing `sharded` block, if any); the result is the same.
    """
    settings = settings or Settings.from_world(world)
    settings.validate()
    if edge_check not in ("deferred", "inline"):
        raise MotionError(f"unknown edge_check {edge_check!r}")
    dof = int(checker.dof)
    lower = np.asarray(checker.lower, dtype=float)
    upper = np.asarray(checker.upper, dtype=float)
    q0 = start_configuration(world) if start is None else np.asarray(start, dtype=float)
    if q0.shape != (dof,):
        raise MotionError(f"start configuration {q0.tolist()} does not have {dof} joint values")
    first = checker.contact_arrays(q0[None, :])
    if bool(first.static[0]):
        raise MotionError(
            f"the start configuration {[round(x, 4) for x in q0.tolist()]} is in collision "
            "(a static obstacle, self-collision, a non-hand contact or outside the joint limits)"
        )
    seconds: dict[str, float] = {}
    if shards is None and (factory := _SHARDS.get()) is not None:
        shards = factory(world, checker, backend, settings)
    lazy = settings.planner == "lazyprm"
    source = _SampleSource(checker, lower, upper, q0, settings.seed, filter_valid=not lazy,
                           shards=shards, wanted=settings.vertices)

    inline: Callable[[np.ndarray, np.ndarray], bool] | None = None
    if edge_check == "inline" and not lazy:
        def inline(a: np.ndarray, b: np.ndarray) -> bool:
            return not checker.edge_contacts(a, b, settings.resolution).static

    with timing("sample", seconds):
        vertices, edges = _grow(dof, lower, upper, settings, source, inline, progress)
    attempted = len(edges)

    with timing("label", seconds):
        static, vlab, vmov = _columns(checker, vertices, shards)
        samples, rejected_samples = source.drawn, source.rejected
        if lazy:
            samples = len(vertices)
            rejected_samples = int(np.count_nonzero(static))
            keep = ~static
            index = np.full(len(vertices), -1, dtype=np.int64)
            index[keep] = np.arange(int(np.count_nonzero(keep)))
            edges = index[edges]
            edges = edges[(edges >= 0).all(axis=1)] if len(edges) else edges
            vertices, vlab, vmov = vertices[keep], vlab[keep], vmov[keep]
        elif static.any():  # pragma: no cover - the sampler only serves valid states
            raise MotionError("internal error: a roadmap vertex is in collision")

    with timing("edges", seconds):
        estatic, emov, echanges, states = check_edges(
            checker, vertices, edges, vlab, vmov, settings.resolution, progress, workers, shards
        )
        keep_edges = ~estatic
        rejected_edges = int(np.count_nonzero(estatic))
        edges, emov, echanges = edges[keep_edges], emov[keep_edges], echanges[keep_edges]

    split_edges = split_vertices = 0
    if settings.split if split is None else split:
        with timing("split", seconds):
            before = len(vertices)
            vertices, vlab, vmov, edges, emov, echanges, split_edges = split_label_edges(
                checker, vertices, vlab, vmov, edges, emov, echanges, settings.resolution
            )
            split_vertices = len(vertices) - before
    stats = BuildStats(
        planner=settings.planner,
        backend=backend,
        samples=samples,
        rejected_samples=rejected_samples,
        attempted_edges=attempted,
        rejected_edges=rejected_edges,
        edge_states=states,
        seconds=tuple(seconds.items()),
        split_edges=split_edges,
        split_vertices=split_vertices,
    )
    return Roadmap(
        settings=settings,
        vertices=np.ascontiguousarray(vertices, dtype=np.float64),
        edges=np.ascontiguousarray(edges, dtype=np.int64).reshape(-1, 2),
        vertex_labels=vlab,
        vertex_movable=vmov,
        edge_movable=emov,
        edge_changes=echanges,
        label_atoms=tuple(first.label_atoms),
        movable_names=tuple(first.movable_names),
        stats=stats,
        start=0,
    )


class _SampleSource:
    """Serves the start configuration, then uniform samples (only valid ones unless lazy)."""

    def __init__(self, checker: CollisionChecker, lower: np.ndarray, upper: np.ndarray,
                 start: np.ndarray, seed: int, filter_valid: bool,
                 shards: Shards | None = None, wanted: int | None = None) -> None:
        self.checker = checker
        self.wanted = wanted  # vertices the build will take (None: unknown)
        self.shards = shards if filter_valid else None
        self.ahead: deque[tuple[np.ndarray, Any]] = deque()  # batches on the shards
        self.lower = lower
        self.upper = upper
        self.rng = np.random.default_rng(seed)
        self.filter_valid = filter_valid
        self.buffer: list[list[float]] = [start.tolist()]
        self.served: list[list[float]] = []
        self.drawn = 1
        self.rejected = 0

    def next(self) -> list[float]:
        while not self.buffer:
            self._refill()
        q = self.buffer.pop()
        self.served.append(q)
        return q

    def _draw(self) -> np.ndarray:
        return self.rng.uniform(self.lower, self.upper, size=(SAMPLE_BATCH, len(self.lower)))

    def _ahead(self) -> int:
        """Batches to keep on the shards: the window, or as many as the vertices still
        wanted need at the acceptance rate seen so far (a round trip per few batches costs
        more than checking a batch that is never used)."""
        assert self.shards is not None
        window = max(1, self.shards.window)
        if self.wanted is None:
            return window
        rate = (self.drawn - self.rejected) / self.drawn if self.drawn > 1 else 0.5
        missing = self.wanted - len(self.served)
        return max(window, min(MAX_AHEAD, math.ceil(missing / (max(rate, 0.01) * SAMPLE_BATCH))))

    def _refill(self) -> None:
        if self.shards is not None:
            # the same draws in the same order, checked ahead of their use
            while len(self.ahead) < self._ahead():
                batch = self._draw()
                self.ahead.append((batch, self.shards.submit_states(batch)))
            qs, handle = self.ahead.popleft()
        else:
            qs = self._draw()
        self.drawn += len(qs)
        if self.filter_valid:
            if self.shards is not None:
                static = self.shards.states_result(handle)[0]
            else:
                static = np.asarray(self.checker.contact_arrays(qs).static, dtype=bool)
            self.rejected += int(np.count_nonzero(static))
            qs = qs[~static]
            if self.drawn > 200 * SAMPLE_BATCH and len(self.served) + len(qs) <= 1:
                raise MotionError(
                    f"no collision-free configuration in {self.drawn} samples: the robot "
                    "collides everywhere (check the obstacles, limits and self-collision)"
                )
        self.buffer = qs[::-1].tolist()  # pop() serves them in drawing order


def _ompl_seed(seed: int) -> int:
    """OMPL ignores seed 0; map any integer to 1..2^31-1."""
    return seed % 2147483646 + 1


def _grow_ompl(
    keep: dict[str, Any],
    failure: list[BaseException],
    dof: int,
    lower: np.ndarray,
    upper: np.ndarray,
    settings: Settings,
    source: _SampleSource,
    inline: Callable[[np.ndarray, np.ndarray], bool] | None,
    progress: bool | None,
) -> tuple[np.ndarray, list[tuple[int, int]], int]:
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    target = settings.vertices
    ou.setLogLevel(ou.LOG_NONE)  # setSeed complains when an earlier build drew numbers
    ou.RNG.setSeed(_ompl_seed(settings.seed))
    ou.setLogLevel(ou.LOG_WARN)

    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for k in range(dof):
        bounds.setLow(k, float(lower[k]))
        bounds.setHigh(k, float(upper[k]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    keep.update(space=space, bounds=bounds, si=si)

    checker = source.checker

    def is_valid(state: Any) -> bool:  # used only if OMPL asks outside the sampler
        q = np.array([state[k] for k in range(dof)])
        return not bool(checker.contact_arrays(q[None, :]).static[0])

    class BufferSampler(ob.ValidStateSampler):
        def sample(self, state: Any) -> bool:
            if failure:
                return False
            try:
                q = source.next()
            except BaseException as error:  # re-raised after the growth stops
                failure.append(error)
                return False
            for k in range(dof):
                state[k] = q[k]
            return True

        def sampleNear(self, state: Any, near: Any, distance: float) -> bool:  # noqa: N802
            return False

    class Validator(ob.MotionValidator):
        def checkMotion(self, s1: Any, s2: Any) -> bool:  # noqa: N802
            if inline is None or failure:
                return True
            try:
                a = np.array([s1[k] for k in range(dof)])
                b = np.array([s2[k] for k in range(dof)])
                return inline(a, b)
            except BaseException as error:
                failure.append(error)
                return False

    samplers: list[Any] = []

    def allocate(info: Any) -> Any:
        sampler = BufferSampler(info)
        samplers.append(sampler)
        return sampler

    si.setStateValidityChecker(is_valid)
    si.setValidStateSamplerAllocator(allocate)
    validator = Validator(si)
    si.setMotionValidator(validator)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    if settings.planner == "prmstar":
        planner = og.PRMstar(si)
    else:
        planner = og.PRM(si)
        planner.setMaxNearestNeighbors(settings.neighbours)
    planner.setProblemDefinition(pdef)
    planner.setup()
    keep.update(validator=validator, pdef=pdef, planner=planner, samplers=samplers)

    bar = Progress(target, "roadmap: sampling", progress, unit="vertex")
    keep["bar"] = bar

    def done() -> bool:
        count = planner.milestoneCount()
        if count & 255 == 0:
            bar.set(count)
        return bool(failure) or count >= target

    ptc = ob.PlannerTerminationCondition(done)
    keep["ptc"] = ptc
    planner.growRoadmapPtc(ptc)
    bar.set(planner.milestoneCount())
    bar.close()
    if failure:
        raise failure[0]
    if planner.milestoneCount() != target:  # pragma: no cover - defensive
        raise MotionError(
            f"OMPL stopped at {planner.milestoneCount()} of {target} roadmap vertices"
        )

    data = ob.PlannerData(si)
    keep["data"] = data
    planner.getPlannerData(data)
    count = data.numVertices()
    coords = np.empty((count, dof))
    for i in range(count):
        state = data.getVertex(i).getState()
        coords[i] = [state[k] for k in range(dof)]
    pairs: list[tuple[int, int]] = []
    for i in range(count):
        pairs.extend((i, j) for j in data.getEdges(i) if i < j)
    return coords, pairs, count


def _grow(
    dof: int,
    lower: np.ndarray,
    upper: np.ndarray,
    settings: Settings,
    source: _SampleSource,
    inline: Callable[[np.ndarray, np.ndarray], bool] | None,
    progress: bool | None,
) -> tuple[np.ndarray, np.ndarray]:
    """PRM's graph over the first `settings.vertices` states `source` serves: vertices in
    serving order (start first) and edges `i < j` sorted lexicographically.

    With deferred edge checks (`inline` is None) the graph is computed in batch
    (`motion.prm`: each vertex joined to its k nearest predecessors, exactly what OMPL's
    growth offers); with inline checks OMPL grows it and its motion validator checks each
    edge as PRM proposes it (`grow_with_ompl`).
    """
    if inline is not None:
        return grow_with_ompl(dof, lower, upper, settings, source, inline, progress)
    target = settings.vertices
    bar = Progress(target, "roadmap: sampling", progress, unit="vertex")
    try:
        for count in range(target):
            source.next()
            if count & 4095 == 0:
                bar.set(count)
        bar.set(target)
    finally:
        bar.close()
    served = np.asarray(source.served, dtype=float).reshape(-1, dof)
    counts = neighbour_counts(len(served), settings.planner, settings.neighbours, dof)
    return served, prior_neighbour_edges(served, counts)


def grow_with_ompl(
    dof: int,
    lower: np.ndarray,
    upper: np.ndarray,
    settings: Settings,
    source: _SampleSource,
    inline: Callable[[np.ndarray, np.ndarray], bool] | None,
    progress: bool | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Run OMPL's PRM growth; return vertices in serving order (start first) and edges
    `i < j` in that numbering.

    Every OMPL object is released before returning, on errors too: the objects live in
    `_grow_ompl`'s frame and in `keep`; an exception's traceback would keep that frame (and
    through the sampler, the planner) alive, so its frames' locals are cleared (the line
    information stays) before it propagates.
    """
    from ompl import util as ou

    target = settings.vertices
    failure: list[BaseException] = []
    keep: dict[str, Any] = {}
    previous_level = ou.getLogLevel()
    try:
        coords, pairs, count = _grow_ompl(keep, failure, dof, lower, upper, settings, source,
                                          inline, progress)
    except BaseException as error:
        traceback.clear_frames(error.__traceback__)
        raise
    finally:
        for failed in failure:
            traceback.clear_frames(failed.__traceback__)
        failure.clear()
        bar = keep.get("bar")
        if bar is not None:
            bar.close()
        keep.clear()
        gc.collect()
        ou.setLogLevel(previous_level)

    served = np.asarray(source.served, dtype=float).reshape(-1, dof)
    if len(served) != target or count != target:
        raise MotionError(
            f"internal error: OMPL returned {count} vertices for {len(served)} samples"
        )
    # PlannerData numbers vertices in its own order: map them back to the serving order.
    order = {row.tobytes(): k for k, row in enumerate(served)}
    if len(order) != len(served):  # pragma: no cover - equal random floats
        raise MotionError("internal error: two roadmap samples are identical")
    try:
        index = np.array([order[row.tobytes()] for row in coords], dtype=np.int64)
    except KeyError:  # pragma: no cover - defensive
        raise MotionError("internal error: OMPL returned a state that was never sampled") from None
    edges = index[np.asarray(pairs, dtype=np.int64).reshape(-1, 2)]
    edges = np.sort(edges, axis=1)
    edges = edges[np.lexsort((edges[:, 1], edges[:, 0]))]
    return served, edges


# --------------------------------------------------------------------------- edge checks


def check_edges(
    checker: CollisionChecker,
    vertices: np.ndarray,
    edges: np.ndarray,
    vertex_labels: np.ndarray,
    vertex_movable: np.ndarray,
    resolution: float,
    progress: bool | None = None,
    workers: int | None = None,
    shards: Shards | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Check every edge at `resolution` in batches of interpolated states.

    The states of edge (i, j) are those of `motion.collision.interpolate`: `n + 1` evenly
    spaced states with `n = max(1, ceil(max |q_j - q_i| / resolution))`; the end points are
    the vertices (already checked), so only the `n - 1` interior states are checked here.
    Returns `(static[E], movable_mask[E], changes[E], interior states checked)`.

    Large jobs are split over `workers` forked processes (default: `$CPMP_WORKERS`, else the
    usable CPUs, at most 2, when there are at least `PARALLEL_STATES` states); each batch is
    checked by the same code either way, so the result does not depend on the split. With
    `shards` the chunks run there instead (`Shards.edge_chunks`).
    """
    count = len(edges)
    static = np.zeros(count, dtype=bool)
    movable = np.zeros(count, dtype=np.int64)
    changes = np.zeros(count, dtype=np.int8)
    if count == 0:
        return static, movable, changes, 0
    u, v = edges[:, 0], edges[:, 1]
    movable[:] = vertex_movable[u] | vertex_movable[v]
    span = np.max(np.abs(vertices[v] - vertices[u]), axis=1)
    steps = np.maximum(1, np.ceil(span / resolution - 1e-12)).astype(np.int64)
    interior = steps - 1
    total_states = int(interior.sum())
    # Edges without interior states: the label changes at most once, between the ends.
    changes[:] = (vertex_labels[u] != vertex_labels[v]).astype(np.int8)
    cumulative = np.cumsum(interior)
    chunks: list[tuple[int, int]] = []
    start = 0
    while start < count:
        # a run of edges whose interior states fit in one batch (at least one edge)
        base = int(cumulative[start - 1]) if start else 0
        stop = int(np.searchsorted(cumulative, base + EDGE_BATCH_STATES, side="right"))
        stop = min(max(stop, start + 1), count)
        chunks.append((start, stop))
        start = stop
    job = _EdgeJob(checker, vertices, u, v, steps, interior, vertex_labels)
    if shards is not None:
        results = shards.edge_chunks(job, chunks)
    else:
        results = _run_chunks(job, chunks, _workers(workers, total_states))
    with Progress(total_states, "roadmap: edges", progress, unit="state") as bar:
        for first, stop, s_static, s_movable, s_changes in results:
            ids = slice(first, stop)
            static[ids] = s_static
            movable[ids] |= s_movable
            changes[ids] = np.where(interior[ids] > 0, s_changes, changes[ids])
            bar.update(int(interior[ids].sum()))
    return static, movable, changes, total_states


PARALLEL_STATES = 1_000_000


def _workers(requested: int | None, states: int) -> int:
    if requested is None:
        env = os.environ.get("CPMP_WORKERS", "").strip()
        if env:
            try:
                requested = max(1, int(env))
            except ValueError:
                raise MotionError(f"CPMP_WORKERS must be a whole number, not {env!r}") from None
        elif states >= PARALLEL_STATES:
            try:
                requested = min(2, len(os.sched_getaffinity(0)))
            except AttributeError:  # pragma: no cover - not Linux
                requested = min(2, os.cpu_count() or 1)
        else:
            requested = 1
    if requested > 1 and "fork" not in multiprocessing.get_all_start_methods():
        return 1  # pragma: no cover - no fork (Windows): serial
    return max(1, requested)


@dataclass(frozen=True, eq=False)
class _EdgeJob:
    checker: Any
    vertices: np.ndarray
    u: np.ndarray
    v: np.ndarray
    steps: np.ndarray
    interior: np.ndarray
    labels: np.ndarray


_JOB: _EdgeJob | None = None  # the job forked workers inherit


def _run_chunks(
    job: _EdgeJob, chunks: list[tuple[int, int]], workers: int
) -> Iterator[tuple[int, int, np.ndarray, np.ndarray, np.ndarray]]:
    if workers <= 1 or len(chunks) < 2:
        for first, stop in chunks:
            yield (first, stop, *_check_chunk(job, first, stop))
        return
    global _JOB
    from concurrent.futures import ProcessPoolExecutor

    _JOB = job
    try:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            yield from pool.map(_forked_chunk, chunks)
    finally:
        _JOB = None


def _forked_chunk(bounds: tuple[int, int]) -> tuple[int, int, np.ndarray, np.ndarray, np.ndarray]:
    assert _JOB is not None
    first, stop = bounds
    return (first, stop, *_check_chunk(_JOB, first, stop))


def _check_chunk(job: _EdgeJob, first: int, stop: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(static, movable mask, label changes) of edges first..stop-1 from their interior
    states (all False / 0 / 0 for edges without interior states).

    The states are checked coarse to fine (`bisection_ranks`: every edge's middle state
    first, then the quarter points, ...), in rounds of one batch each over all the edges
    still free (`ROUNDS`: ranks 0, 1-3, 4-15, then the rest). An edge drops out
    as soon as one of its states is found static, so a colliding edge usually costs a few
    states; an edge found free has had every state checked, and its movable mask and label
    changes are those of all its states. For an edge found static they are 0 (every caller
    drops such edges)."""
    size = stop - first
    static = np.zeros(size, dtype=bool)
    movable = np.zeros(size, dtype=np.int64)
    changes = np.zeros(size, dtype=np.int8)
    local = np.flatnonzero(job.interior[first:stop] > 0)
    if len(local) == 0:
        return static, movable, changes
    ids = local + first
    u, v = job.u[ids], job.v[ids]
    counts = job.interior[ids]
    owner = np.repeat(np.arange(len(ids)), counts)  # chunk-local edge of each state
    offsets = np.zeros(len(ids), dtype=np.int64)
    np.cumsum(counts[:-1], out=offsets[1:])
    k = np.arange(len(owner)) - offsets[owner] + 1  # 1 .. n-1 within its edge
    steps = job.steps[ids]
    rank = bisection_ranks(steps)[steps[owner], k]
    t = k * (1.0 / steps[owner])  # as np.linspace computes them
    a = job.vertices[u][owner]
    b = job.vertices[v][owner]
    states = a + t[:, None] * (b - a)
    s_movable = np.zeros(len(owner), dtype=np.int64)
    s_labels = np.zeros(len(owner), dtype=np.int64)
    hit = np.zeros(len(ids), dtype=bool)  # edges found static so far
    order = np.argsort(rank, kind="stable")  # coarse to fine, edges in order within a rank
    bounds = np.searchsorted(rank[order], ROUNDS + (int(rank.max()) + 1,))
    for lo, hi in itertools.pairwise(bounds.tolist()):
        pick = order[lo:hi]
        pick = pick[~hit[owner[pick]]]
        if len(pick):
            arrays = job.checker.contact_arrays(states[pick])
            s_movable[pick] = np.asarray(arrays.movable, dtype=np.int64)
            s_labels[pick] = np.asarray(arrays.labels, dtype=np.int64)
            hit[owner[pick[np.asarray(arrays.static, dtype=bool)]]] = True
    static[local] = hit
    movable[local] = np.where(hit, 0, np.bitwise_or.reduceat(s_movable, offsets))
    # label sequence: label(u), interior states..., label(v); count the changes
    previous = np.empty_like(s_labels)
    previous[1:] = s_labels[:-1]
    previous[offsets] = job.labels[u]
    flips = (s_labels != previous).astype(np.int64)
    last = s_labels[offsets + counts - 1]
    total = np.add.reduceat(flips, offsets) + (last != job.labels[v])
    changes[local] = np.where(hit, 0, np.minimum(total, MAX_CHANGES)).astype(np.int8)
    return static, movable, changes


ROUNDS = (0, 1, 4, 16)  # the first rank of each round of `_check_chunk` (the last: the rest)


def bisection_ranks(steps: np.ndarray) -> np.ndarray:
    """`ranks[n, k]` for 1 <= k < n <= max(steps): the position of interior state k of an
    edge of n steps in coarse-to-fine order (the middle state first, then the middles of the
    two halves, ..., breadth first; ties to the lower half)."""
    top = int(steps.max())
    ranks = np.zeros((top + 1, max(top, 1)), dtype=np.int64)
    for n in np.unique(steps).tolist():
        queue = [(0, n)]  # open intervals (lo, hi) of states not yet ranked
        order = []
        while queue:
            nxt: list[tuple[int, int]] = []
            for lo, hi in queue:
                if hi - lo < 2:
                    continue
                mid = (lo + hi) // 2
                order.append(mid)
                nxt.extend(((lo, mid), (mid, hi)))
            queue = nxt
        ranks[n, order] = np.arange(len(order))
    return ranks


def split_label_edges(
    checker: CollisionChecker,
    vertices: np.ndarray,
    vlab: np.ndarray,
    vmov: np.ndarray,
    edges: np.ndarray,
    emov: np.ndarray,
    echanges: np.ndarray,
    resolution: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Split every valid edge whose label changes more than once along it.

    Such an edge passes through a valuation that neither end point has (the hand brushes a
    button on the way), so no single action explains it. Its checked states are grouped in
    runs of equal labels; the middle state of every run between the first and the last one
    becomes a new vertex, and the edge is replaced by the chain through them. Every new vertex
    is a checked, collision-free state of the edge; the new edges are checked again at
    `resolution` (their own interpolation), and one that still changes its label more than
    once stays in the graph marked so (extraction drops it). New vertices get ids after the
    existing ones, in edge order; edges are re-sorted.
    """
    from .collision import interpolate

    ambiguous = np.flatnonzero(echanges >= MAX_CHANGES)
    if len(ambiguous) == 0:
        return vertices, vlab, vmov, edges, emov, echanges, 0
    paths = [interpolate(vertices[edges[e, 0]], vertices[edges[e, 1]], resolution)
             for e in ambiguous]
    interior = np.concatenate([p[1:-1] for p in paths])
    labels = np.asarray(checker.contact_arrays(interior).labels, dtype=np.int64)
    new_states: list[np.ndarray] = []
    chains: list[tuple[int, ...]] = []
    offset = 0
    next_id = len(vertices)
    for e, path in zip(ambiguous.tolist(), paths, strict=True):
        count = len(path) - 2
        u, v = int(edges[e, 0]), int(edges[e, 1])
        sequence = [int(vlab[u]), *labels[offset:offset + count].tolist(), int(vlab[v])]
        offset += count
        starts = [0] + [k for k in range(1, len(sequence)) if sequence[k] != sequence[k - 1]]
        ends = starts[1:] + [len(sequence)]
        chain = [u]
        for first, stop in list(zip(starts, ends, strict=True))[1:-1]:
            new_states.append(path[(first + stop - 1) // 2])
            chain.append(next_id)
            next_id += 1
        chain.append(v)
        chains.append(tuple(chain))
    if not new_states:  # pragma: no cover - an ambiguous edge always has a middle run
        return vertices, vlab, vmov, edges, emov, echanges, 0
    added = np.asarray(new_states, dtype=float)
    arrays = checker.contact_arrays(added)
    keep_added = ~np.asarray(arrays.static, dtype=bool)  # checked states: always True
    vertices = np.concatenate([vertices, added])
    vlab = np.concatenate([vlab, np.asarray(arrays.labels, dtype=np.int64)])
    vmov = np.concatenate([vmov, np.asarray(arrays.movable, dtype=np.int64)])
    pairs = np.asarray(
        [(min(a, b), max(a, b)) for chain in chains for a, b in itertools.pairwise(chain)],
        dtype=np.int64,
    )
    bad = np.flatnonzero(~keep_added) + len(vertices) - len(added)
    if len(bad):  # pragma: no cover - defensive: drop edges to a state found static
        pairs = pairs[~np.isin(pairs, bad).any(axis=1)]
    p_static, p_mov, p_changes, _ = check_edges(checker, vertices, pairs, vlab, vmov, resolution,
                                                workers=1)
    pairs, p_mov, p_changes = pairs[~p_static], p_mov[~p_static], p_changes[~p_static]
    keep = np.ones(len(edges), dtype=bool)
    keep[ambiguous] = False
    edges = np.concatenate([edges[keep], pairs])
    emov = np.concatenate([emov[keep], p_mov])
    echanges = np.concatenate([echanges[keep], p_changes])
    order = np.lexsort((edges[:, 1], edges[:, 0]))
    return vertices, vlab, vmov, edges[order], emov[order], echanges[order], len(ambiguous)


def ompl_version() -> str:
    """The installed OMPL's version, read from its package metadata (importing OMPL takes
    tens of milliseconds, and its module has no `__version__`)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ompl")
    except PackageNotFoundError:  # pragma: no cover - built without package metadata
        return "unknown"
