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
  (`motion.checkers.collision.interpolate`'s states). PRM connects each new milestone to its k
  nearest earlier milestones whatever their edges are, so deferring the check gives exactly the
  graph that checking each edge inside the validator gives.
* With the checks deferred the graph depends on the vertices and their order only, so it is
  computed in batch (`motion.roadmaps.prm`: each vertex joined to its k nearest predecessors, k-d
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

* Every collision check runs here or on `Shards` (`motion.roadmaps.distributed`: Ray tasks, `cpmp
  roadmap --ray`), which run the same per-batch functions; the builder draws, orders and
  assembles. On shards each check is sent as soon as it can be made (`_grow_on_shards`): the
  graph block by block while sampling goes on, each piece of a block's vertices joined to
  their predecessors, checked and its label-brushing edges' splits planned by a shard in one
  call, the vertices' labels taken from their sample checks. Each state's, vertex's and
  edge's answer depends on it alone, not on the batch it is computed in, so the graph and its
  arrays are the same.

A vertex is valid when its contact is not `static`; movable-state obstacles do not invalidate
it (the arrays record which ones it meets). An edge is valid when no interpolated state is
`static`; its movable obstacles (end points included) and its label changes are recorded.
"""

from __future__ import annotations

import contextlib
import math
from collections import deque
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from motion.errors import MotionError
from motion.extraction.extract import LabeledGraph
from motion.progress import Progress
from motion.roadmaps.edges import apply_splits, check_edges, split_label_edges
from motion.roadmaps.feed import GraphFeed
from motion.roadmaps.ompl_prm import grow_with_ompl
from motion.roadmaps.prm import blocks, neighbour_counts, prior_neighbour_edges
from sitcalc.frozen import frozen
from sitcalc.timers import timing

if TYPE_CHECKING:
    from motion.checkers.collision import CollisionChecker
    from motion.roadmaps.edges import EdgePiece, Splits
    from motion.roadmaps.feed import GraphPiece, PieceAnswer
    from motion.world import World

PLANNERS = ("prm", "prmstar", "lazyprm")
SAMPLE_BATCH = 4096
LABEL_BATCH = 16384  # vertices per batch when the roadmap's vertices are labelled
MAX_AHEAD = 64  # sample batches on the shards at most (see SampleSource._ahead)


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
    """Somewhere else to run the roadmap's collision checks (`motion.roadmaps.distributed`: Ray
    tasks).

    The builder decides everything that shapes the graph (the random draws, the batches, the
    blocks and pieces of vertices, the order of the edges); a shard only runs the per-batch
    functions of this module, `motion.roadmaps.edges` and `motion.roadmaps.feed` (`draw`,
    `contact_columns`, `check_piece`, `check_graph_piece`) on what it is given, so the roadmap
    is the same array for array as the local build's. A handle is whatever `submit_*`
    returns; `ready` says which have their answer."""

    window: int  # tasks worth keeping in flight (sample batches ahead, graph pieces)

    def submit_samples(self, state: dict[str, Any], lower: np.ndarray, upper: np.ndarray,
                       count: int) -> Any: ...  # `draw` from that generator state, checked

    def submit_states(self, states: np.ndarray) -> Any: ...

    def states_result(self, handle: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`contact_columns` of the states (labels and movable masks are 0 where static)."""
        ...

    def submit_edges(self, part: EdgePiece) -> Any: ...

    def edges_result(self, handle: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`check_piece` of the piece."""
        ...

    def share(self, rows: np.ndarray, labels: np.ndarray, movable: np.ndarray) -> Any:
        """Keep the next vertices of the build (with their labels and movable masks) where
        every shard can read them; the handle names them in `submit_graph`."""
        ...

    def submit_graph(self, shared: list[Any], piece: GraphPiece, states: int) -> Any:
        """`check_graph_piece` of the piece over the vertices of `shared` (the handles of
        `share` in order, holding at least `piece.stop` vertices); `states`: a guess of the
        interior states it checks (for the balance)."""
        ...

    def graph_result(self, handle: Any) -> PieceAnswer:
        """`check_graph_piece`'s answer."""
        ...

    def ready(self, handles: list[Any], wait: bool) -> list[Any]:
        """The handles whose answers are in (at least one when `wait`)."""
        ...

    def close(self) -> None:
        """The build is done with them (called for the shards of a `sharded` factory)."""
        ...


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
    q0 = start_configuration(world) if start is None else np.asarray(start, dtype=float)
    if q0.shape != (dof,):
        raise MotionError(f"start configuration {q0.tolist()} does not have {dof} joint values")
    first = checker.contact_arrays(q0[None, :])
    if bool(first.static[0]):
        raise MotionError(
            f"the start configuration {[round(x, 4) for x in q0.tolist()]} is in collision "
            "(a static obstacle, self-collision, a non-hand contact or outside the joint limits)"
        )
    if shards is None and (factory := _SHARDS.get()) is not None:
        made = factory(world, checker, backend, settings)
        if made is not None:
            try:
                return _build(world, checker, settings, backend, progress, edge_check, q0,
                              first, workers, split, made)
            finally:
                made.close()
    return _build(world, checker, settings, backend, progress, edge_check, q0, first, workers,
                  split, shards)


def _build(world: World, checker: CollisionChecker, settings: Settings, backend: str,
           progress: bool | None, edge_check: str, q0: np.ndarray, first: Any,
           workers: int | None, split: bool | None, shards: Shards | None) -> Roadmap:
    """`build_roadmap` once its arguments are checked, with `shards` or here."""
    lower = np.asarray(checker.lower, dtype=float)
    upper = np.asarray(checker.upper, dtype=float)
    seconds: dict[str, float] = {}
    lazy = settings.planner == "lazyprm"
    source = SampleSource(checker, lower, upper, q0, settings.seed, filter_valid=not lazy,
                           shards=shards, wanted=settings.vertices)

    inline: Callable[[np.ndarray, np.ndarray], bool] | None = None
    if edge_check == "inline" and not lazy:
        def inline(a: np.ndarray, b: np.ndarray) -> bool:
            return not checker.edge_contacts(a, b, settings.resolution).static

    splitting = settings.split if split is None else split
    if shards is not None and inline is None and not lazy:
        # every check on the shards, each as soon as it can be made (see _grow_on_shards)
        grown = _grow_on_shards(settings, source, shards, first, progress, seconds, splitting)
    else:
        grown = _grow_and_check(checker, settings, source, shards, inline, progress, workers,
                                seconds)
    (vertices, vlab, vmov, edges, estatic, emov, echanges, states, samples, rejected_samples,
     planned) = grown
    attempted = len(edges)
    rejected_edges = int(np.count_nonzero(estatic))
    keep_edges = ~estatic
    edges, emov, echanges = edges[keep_edges], emov[keep_edges], echanges[keep_edges]

    split_edges = split_vertices = 0
    if splitting:
        with timing("split", seconds):
            before = len(vertices)
            if planned is None:
                vertices, vlab, vmov, edges, emov, echanges, split_edges = split_label_edges(
                    checker, vertices, vlab, vmov, edges, emov, echanges, settings.resolution
                )
            else:  # planned on the shards with the edges
                vertices, vlab, vmov, edges, emov, echanges, split_edges = apply_splits(
                    vertices, vlab, vmov, edges, emov, echanges, planned)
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


Grown = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
              np.ndarray, int, int, int, "Splits | None"]
# vertices, their labels and movable masks, edges, per edge static / movable / changes,
# interior states checked, samples drawn, samples rejected, the splits planned on shards


def _grow_and_check(checker: CollisionChecker, settings: Settings, source: SampleSource,
                    shards: Shards | None, inline: Callable[[np.ndarray, np.ndarray], bool]
                    | None, progress: bool | None, workers: int | None,
                    seconds: dict[str, float]) -> Grown:
    """The graph (`_grow`), then the vertices' labels, then every edge (`check_edges`)."""
    dof = int(checker.dof)
    lazy = settings.planner == "lazyprm"
    with timing("sample", seconds):
        vertices, edges = _grow(dof, source.lower, source.upper, settings, source, inline,
                                progress)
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
    return (vertices, vlab, vmov, edges, estatic, emov, echanges, states, samples,
            rejected_samples, None)


def _grow_on_shards(settings: Settings, source: SampleSource, shards: Shards, first: Any,
                    progress: bool | None, seconds: dict[str, float], split: bool) -> Grown:
    """`_grow_and_check` with the checks and the graph on `shards`, each sent as soon as it
    can be: the sample batches ahead of their use (their checks also give the vertices'
    labels and movable masks, so the vertices are not checked again), the valid samples
    shared with the shards as they are taken, and each block of `motion.roadmaps.prm.blocks`
    as soon as its vertices are in (its edges depend on them alone), in pieces whose edges a
    shard computes and checks in one call (`GraphFeed`), while the driver samples on. Every
    answer is a function of its own state or edge, so the arrays are `_grow_and_check`'s
    (tests/test_ray.py compares hashes). With `split`, the shards also plan the splits of
    the edges they check (`motion.roadmaps.edges.plan_splits`)."""
    target = settings.vertices
    dof = len(source.lower)
    ks = neighbour_counts(target, settings.planner, settings.neighbours, dof)
    points = np.empty((target, dof), dtype=np.float64)
    labels = np.empty(target, dtype=np.int64)
    movable = np.empty(target, dtype=np.int64)
    points[0] = source.next()
    labels[0] = int(np.asarray(first.labels)[0])
    movable[0] = int(np.asarray(first.movable)[0])
    count = 1
    feed = GraphFeed(shards, ks, settings.planner, settings.neighbours, settings.resolution,
                     split, dof)
    feed.share(points[:1], labels[:1], movable[:1])
    todo = deque(blocks(target))
    with timing("sample", seconds):
        bar = Progress(target, "roadmap: sampling", progress, unit="vertex")
        try:
            while True:
                while todo and todo[0][1] <= count:
                    feed.add_block(*todo.popleft())
                if count >= target:
                    break
                # take in the pieces answered while the next sample batch is checked, so
                # that the workers always have pieces waiting
                batch = source.next_handle()
                while not feed.collect(wait=True, also=batch):
                    pass
                qs, lab, mov = source.next_rows()
                take = min(len(qs), target - count)
                points[count:count + take] = qs[:take]
                labels[count:count + take] = lab[:take]
                movable[count:count + take] = mov[:take]
                feed.share(qs[:take], lab[:take], mov[:take])
                count += take
                bar.set(count)
        finally:
            bar.close()
    with timing("edges", seconds):
        edges, static, emov, changes, states, splits = feed.finish(progress)
    return (points, labels, movable, edges, static, emov, changes, states, source.drawn,
            source.rejected, splits)


def draw(rng: np.random.Generator, lower: np.ndarray, upper: np.ndarray,
         count: int) -> np.ndarray:
    """A batch of `count` uniform candidates (what `SampleSource` draws)."""
    return rng.uniform(lower, upper, size=(count, len(lower)))


def draw_from(state: dict[str, Any], lower: np.ndarray, upper: np.ndarray,
              count: int) -> np.ndarray:
    """`draw` with a generator in `state` (`rng.bit_generator.state`): the batch the
    generator drew from there, without sending it (a shard draws its batch itself)."""
    bits = getattr(np.random, str(state["bit_generator"]))()
    bits.state = state
    return draw(np.random.Generator(bits), lower, upper, count)


class SampleSource:
    """Serves the start configuration, then uniform samples (only valid ones unless lazy):
    one at a time (`next`) or a batch's valid ones at once with their labels and movable
    masks (`next_rows`, on shards)."""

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
        self.taken = 0  # states served so far
        self.batch: tuple[np.ndarray, np.ndarray | None, np.ndarray | None] | None = None
        self.drawn = 1
        self.rejected = 0

    def next(self) -> list[float]:
        while not self.buffer:
            self._refill()
            assert self.batch is not None
            self.buffer = self.batch[0][::-1].tolist()  # pop() serves them in drawing order
        q = self.buffer.pop()
        self.served.append(q)
        self.taken += 1
        return q

    def next_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The valid states of the next batch with their labels and movable masks (from the
        shards' checks; once the start configuration has been served by `next`)."""
        assert not self.buffer and self.shards is not None
        self._refill()
        assert self.batch is not None
        qs, labels, movable = self.batch
        assert labels is not None and movable is not None
        self.taken += len(qs)
        return qs, labels, movable

    def _ahead(self) -> int:
        """Batches to keep on the shards: the window when the vertices wanted are not
        known, else as many as the vertices still wanted need at the acceptance rate seen
        so far and one more (MAX_AHEAD at most): a round trip per few batches costs more
        than checking a batch that is never used, but the workers have edges to check
        meanwhile, so more than that is waste."""
        assert self.shards is not None
        if self.wanted is None:
            return max(1, self.shards.window)
        rate = (self.drawn - self.rejected) / self.drawn if self.drawn > 1 else 0.5
        missing = self.wanted - self.taken
        needed = math.ceil(missing / (max(rate, 0.01) * SAMPLE_BATCH))
        return max(1, min(MAX_AHEAD, needed + 1))

    def next_handle(self) -> Any:
        """The shards' handle of the batch `next_rows` serves next (sent now if it was not)."""
        assert self.shards is not None
        self._send_ahead()
        return self.ahead[0][1]

    def _send_ahead(self) -> None:
        # the same draws in the same order, checked ahead of their use
        assert self.shards is not None
        while len(self.ahead) < self._ahead():
            state = dict(self.rng.bit_generator.state)
            batch = draw(self.rng, self.lower, self.upper, SAMPLE_BATCH)
            handle = self.shards.submit_samples(state, self.lower, self.upper, len(batch))
            self.ahead.append((batch, handle))

    def _refill(self) -> None:
        labels = movable = None
        if self.shards is not None:
            self._send_ahead()
            qs, handle = self.ahead.popleft()
        else:
            qs = draw(self.rng, self.lower, self.upper, SAMPLE_BATCH)
        self.drawn += len(qs)
        if self.filter_valid:
            if self.shards is not None:
                static, labels, movable = self.shards.states_result(handle)
            else:
                static = np.asarray(self.checker.contact_arrays(qs).static, dtype=bool)
            self.rejected += int(np.count_nonzero(static))
            qs = qs[~static]
            if labels is not None and movable is not None:
                labels, movable = labels[~static], movable[~static]
            if self.drawn > 200 * SAMPLE_BATCH and self.taken + len(qs) <= 1:
                raise MotionError(
                    f"no collision-free configuration in {self.drawn} samples: the robot "
                    "collides everywhere (check the obstacles, limits and self-collision)"
                )
        self.batch = (qs, labels, movable)


def _grow(
    dof: int,
    lower: np.ndarray,
    upper: np.ndarray,
    settings: Settings,
    source: SampleSource,
    inline: Callable[[np.ndarray, np.ndarray], bool] | None,
    progress: bool | None,
) -> tuple[np.ndarray, np.ndarray]:
    """PRM's graph over the first `settings.vertices` states `source` serves: vertices in
    serving order (start first) and edges `i < j` sorted lexicographically.

    With deferred edge checks (`inline` is None) the graph is computed in batch
    (`motion.roadmaps.prm`: each vertex joined to its k nearest predecessors, exactly what OMPL's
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




