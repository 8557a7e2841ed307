"""Roadmap collision checks as Ray tasks: `cpmp roadmap WORLD --ray [ADDRESS]`.

    from motion.roadmaps.distributed import ray_roadmaps
    with ray_roadmaps(address=""):          # "" = a local Ray instance, or $RAY_ADDRESS
        roadmap, info = load_or_build(world, make_checker, settings)

Inside the block every roadmap build (`motion.roadmaps.roadmap.build_roadmap`, reached
through the cache and the planner) sends its collision checks and its PRM graph to Ray
(`RayShards`), each as soon as it can be made (`motion.roadmaps.roadmap._grow_on_shards`):
the batches of sample candidates (kept ahead of their use, as many as the vertices still
wanted need), and the graph block by block while the driver samples on, in pieces of
vertices whose edges a worker computes, checks and (for those that brush a label) plans
the splits of, in one call (`motion.roadmaps.feed.check_graph_piece`). The builder draws
every random number, fixes every batch, block and piece and assembles the arrays; a worker
only runs the per-batch functions of `motion.roadmaps.roadmap` / `motion.roadmaps.feed` on
what it is given, and every answer is a function of its own state, vertex or edge, so the
roadmap is the local build's, array for array (a test compares their hashes). The cache is
read and written by the driver only.

What is sent to the workers: once per build, a `WorldPackage` (the loaded `World`, the
collision backend and margin, and the bytes of every file the world names: the robot's URDF,
its collision meshes, obstacle meshes); per sample batch the generator's state (the worker
draws the batch itself, the same floats as the driver); each run of valid samples the driver
takes, once, into Ray's object store (`RayShards.share`: the states, labels and movable
masks; each worker fetches each run once and keeps it); per graph piece its bounds (a few
numbers) and the references of the runs it needs. Answers come back compact: static flags
bit-packed, masks and the edges' other ends in the narrowest unsigned type, and the
splits' new vertices and chain checks. A worker whose file system does not hold the
world's files at the same paths with the same bytes (another machine) writes them to a
temporary folder and loads the world from there. Each worker (a `Checker` actor) makes its
checker once per world and keeps it.

Ray is optional (`pip install 'cpmp[ray]'`) and imported only here and in `sitcalc.tools.sweep`,
inside functions.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import os
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from motion.errors import MotionError
from motion.roadmaps import roadmap as R
from motion.roadmaps.edges import EdgePiece, Splits, check_piece
from motion.roadmaps.feed import GraphPiece, PieceAnswer, check_graph_piece
from sitcalc.errors import CpmpError
from sitcalc.frozen import frozen
from sitcalc.tools.sweep import cluster_cpus, connect

if TYPE_CHECKING:
    from motion.checkers.collision import CollisionChecker
    from motion.world import World

WINDOW_PER_CPU = 2  # checks in flight per CPU of the cluster (edge pieces; samples when
# the vertices wanted are not known)
REFRESH_SECONDS = 0.02  # how often a submission looks for calls done (for the balance)


@frozen
class WorldPackage:
    """What a worker needs to check states of `world` as the driver does."""

    world: World
    backend: str
    margin: float
    files: tuple[tuple[str, bytes], ...]  # (absolute path on the driver, its bytes)
    key: str  # identifies world, backend, margin and files

    @classmethod
    def of(cls, world: World, backend: str = "fast", margin: float = 0.0) -> WorldPackage:
        names = world_files(world)
        files = tuple((name, Path(name).read_bytes()) for name in names)
        digest = hashlib.sha256(world.content_key().encode())
        digest.update(f"{backend}|{margin!r}".encode())
        return cls(world, backend, float(margin), files, digest.hexdigest()[:24])


def world_files(world: World) -> tuple[str, ...]:
    """Every file the world's geometry reads: the URDF, its meshes, obstacle meshes."""
    names: list[str] = []
    if world.robot.urdf is not None:
        from motion.world.robot import parse_urdf

        names.append(world.robot.urdf)
        model = parse_urdf(world.robot.urdf)
        for geoms in (model.root_geoms, *model.geoms):
            names.extend(g.mesh for g in geoms if g.mesh is not None)
    for obstacle in world.obstacles:
        if obstacle.shape.mesh is not None:
            names.append(obstacle.shape.mesh)
    return tuple(sorted(set(names)))


def _same_bytes(name: str, data: bytes) -> bool:
    try:
        return Path(name).read_bytes() == data
    except OSError:
        return False


def materialize(package: WorldPackage, root: Path | None = None, force: bool = False) -> World:
    """The package's world, loadable here: as it is when every file is at its path with the
    same bytes (and not `force`), else with its files written under `root` (default a
    folder of the temporary directory named by the package's key) in the same layout
    (relative to their common folder, so that a URDF finds its meshes) and the world's paths
    pointing there."""
    if not package.files or (not force and all(_same_bytes(n, d) for n, d in package.files)):
        return package.world
    base = Path(root) if root is not None else Path(tempfile.gettempdir()) / (
        f"cpmp-ray-{package.key}")
    common = Path(os.path.commonpath([str(Path(n).parent) for n, _ in package.files]))
    moved: dict[str, str] = {}
    for name, data in package.files:
        target = base / Path(name).relative_to(common)
        if not _same_bytes(str(target), data):
            target.parent.mkdir(parents=True, exist_ok=True)
            partial = target.with_name(target.name + f".{os.getpid()}.part")
            partial.write_bytes(data)
            partial.replace(target)  # atomic: two workers of one node may write it at once
        moved[name] = str(target)
    world = package.world
    robot = world.robot
    if robot.urdf is not None:
        robot = dataclasses.replace(robot, urdf=moved[robot.urdf])
    obstacles = tuple(
        dataclasses.replace(o, shape=dataclasses.replace(o.shape, mesh=moved[o.shape.mesh]))
        if o.shape.mesh is not None else o
        for o in world.obstacles
    )
    return dataclasses.replace(world, robot=robot, obstacles=obstacles)


_CHECKERS: dict[str, Any] = {}  # per worker process: package key -> checker


def worker_checker(key: str, box: list[Any]) -> CollisionChecker:
    """This process's checker for the package of `key` (`box` holds a reference to the
    package in Ray's object store; it is fetched only the first time, then kept)."""
    checker = _CHECKERS.get(key)
    if checker is None:
        import ray

        from motion.checkers import make_checker

        package = box[0] if isinstance(box[0], WorldPackage) else ray.get(box[0])
        checker = make_checker(materialize(package), package.backend, margin=package.margin)
        _CHECKERS[key] = checker
    return checker


# --------------------------------------------------------------------------- the tasks


# Each task also returns its CPU seconds (the checker's construction included), the shard
# times `RayShards.report` sums up. Answers travel compact (`pack_columns`, `pack_edges`):
# static flags bit-packed, masks in the narrowest unsigned type that holds them.


def narrow(masks: np.ndarray) -> np.ndarray:
    """Non-negative int64 masks in the smallest unsigned type that holds them all."""
    top = int(masks.max(initial=0))
    if int(masks.min(initial=0)) < 0:
        return masks
    for kind in (np.uint8, np.uint16, np.uint32):
        if top <= np.iinfo(kind).max:
            return masks.astype(kind)
    return masks


def pack_columns(static: np.ndarray, labels: np.ndarray, movable: np.ndarray
                 ) -> tuple[Any, ...]:
    """`contact_columns`' answer in few bytes: the labels and masks of the valid states."""
    keep = ~static
    return np.packbits(static), len(static), narrow(labels[keep]), narrow(movable[keep])


def unpack_columns(packed: tuple[Any, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    bits, count, valid_labels, valid_movable = packed
    static = np.unpackbits(bits, count=count).astype(bool)
    labels = np.zeros(count, dtype=np.int64)
    movable = np.zeros(count, dtype=np.int64)
    labels[~static] = valid_labels
    movable[~static] = valid_movable
    return static, labels, movable


def pack_edges(static: np.ndarray, movable: np.ndarray, changes: np.ndarray
               ) -> tuple[Any, ...]:
    return np.packbits(static), len(static), narrow(movable), changes


def unpack_edges(packed: tuple[Any, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    bits, count, movable, changes = packed
    return (np.unpackbits(bits, count=count).astype(bool), movable.astype(np.int64),
            changes)


def pack_graph(cols: np.ndarray, static: np.ndarray, movable: np.ndarray, changes: np.ndarray,
               states: int, splits: Splits | None) -> tuple[Any, ...]:
    return (narrow(cols), *pack_edges(static, movable, changes), states, splits)


def unpack_graph(packed: tuple[Any, ...]) -> PieceAnswer:
    cols, *edges, states, splits = packed
    static, movable, changes = unpack_edges(tuple(edges))
    return cols.astype(np.int64), static, movable, changes, int(states), splits


class Checker:
    """The Ray actor of `RayShards` (one per CPU of the cluster, each in a worker process of
    its own): it holds the checker of one world package and answers the checks. Calls to an
    actor go to its process directly and wait there in order, so an actor starts its next
    check as soon as it has answered one, without a round trip to the driver between them.
    Every call names the world package (`key`, and `box`, its reference in a list: fetched
    only at the actor's first check, see `worker_checker`; an actor started again after its
    process died fetches it again). A graph piece names the runs of vertices it needs (their
    references, in order): the actor fetches the runs it has not seen and keeps them for its
    next pieces (one started again fetches them all again). Each answer also carries the CPU
    seconds it took (the checker's construction included), the shard times
    `RayShards.report` sums up; answers travel compact (`pack_columns`, `pack_edges`,
    `pack_graph`)."""

    def __init__(self) -> None:
        self.runs: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # shared vertices
        self.arrays = (np.empty((0, 0)), np.empty(0, np.int64), np.empty(0, np.int64))
        self.trees: dict[int, Any] = {}  # the last block's prefix tree (`block_edges`)

    def samples(self, key: str, box: list[Any], state: dict[str, Any], lower: np.ndarray,
                upper: np.ndarray, count: int) -> tuple[Any, ...]:
        t0 = time.process_time()
        checker = worker_checker(key, box)
        columns = R.contact_columns(checker, R.draw_from(state, lower, upper, count))
        return pack_columns(*columns), time.process_time() - t0

    def states(self, key: str, box: list[Any], states: np.ndarray) -> tuple[Any, ...]:
        t0 = time.process_time()
        columns = R.contact_columns(worker_checker(key, box), states)
        return pack_columns(*columns), time.process_time() - t0

    def edges(self, key: str, box: list[Any], part: EdgePiece) -> tuple[Any, ...]:
        t0 = time.process_time()
        answer = check_piece(worker_checker(key, box), part)
        return pack_edges(*answer), time.process_time() - t0

    def graph(self, key: str, box: list[Any], shared: list[Any], piece: GraphPiece
              ) -> tuple[Any, ...]:
        t0 = time.process_time()
        checker = worker_checker(key, box)
        points, labels, movable = self._vertices(shared)
        answer = check_graph_piece(checker, points, labels, movable, piece, self.trees)
        return pack_graph(*answer), time.process_time() - t0

    def _vertices(self, shared: list[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The build's vertices of the runs `shared` (references in the object store, in
        order): each run fetched once by this actor, the arrays kept and extended."""
        if len(shared) > len(self.runs):
            import ray

            self.runs.extend(ray.get(shared[len(self.runs):]))
            self.arrays = (np.concatenate([run[0] for run in self.runs]),
                           np.concatenate([run[1] for run in self.runs]).astype(np.int64),
                           np.concatenate([run[2] for run in self.runs]).astype(np.int64))
        return self.arrays


class RayShards:
    """`motion.roadmaps.roadmap.Shards` on Ray: a `Checker` actor per CPU of the cluster,
    each check sent to the actor with the least work waiting (in states to check). An actor whose
    process dies is started again and its calls run again (`retries` times); the answers do
    not depend on which actor computes them."""

    def __init__(self, world: World, backend: str = "fast", margin: float = 0.0,
                 address: str = "", workers: int | None = None, retries: int = 3) -> None:
        self.ray = ray = connect(address, workers)
        self.cpus = cluster_cpus(ray)
        self.window = WINDOW_PER_CPU * self.cpus
        package = WorldPackage.of(world, backend, margin)
        self.key = package.key
        self.box = [ray.put(package)]  # in a list: tasks fetch it only when they need it
        self.tasks = 0
        self.task_cpu = 0.0  # CPU seconds the tasks took, summed over the workers
        self.driver_cpu0 = time.thread_time()  # the builder's thread (not Ray's threads)
        self.process_cpu0 = time.process_time()
        actor = ray.remote(num_cpus=1, max_restarts=retries, max_task_retries=retries)(Checker)
        self.actors = [actor.remote() for _ in range(self.cpus)]
        self.waiting = [0] * self.cpus  # states sent to each actor, not known to be done
        self.running: dict[Any, tuple[int, int]] = {}  # call -> (actor, states)
        self.refreshed = 0.0  # when `running` was last checked for calls done

    def _call(self, method: str, states: int, *args: Any) -> Any:
        now = time.perf_counter()
        if now - self.refreshed > REFRESH_SECONDS:  # not at every call of a burst
            self._seen(list(self.running), 0)
            self.refreshed = now
        index = min(range(len(self.actors)), key=self.waiting.__getitem__)
        ref = getattr(self.actors[index], method).remote(self.key, self.box, *args)
        self.waiting[index] += states
        self.running[ref] = (index, states)
        return ref

    def _seen(self, refs: list[Any], timeout: float | None) -> list[Any]:
        """The calls of `refs` that are done (waiting up to `timeout` for the first)."""
        if not refs:
            return []
        done: list[Any] = []
        if timeout is None:
            done, refs = self.ray.wait(refs, num_returns=1)
        if refs:
            more, _ = self.ray.wait(refs, num_returns=len(refs), timeout=0)
            done.extend(more)
        for ref in done:
            index, states = self.running.pop(ref, (0, 0))
            self.waiting[index] -= states
        return done

    def submit_samples(self, state: dict[str, Any], lower: np.ndarray, upper: np.ndarray,
                       count: int) -> Any:
        return self._call("samples", count, state, lower, upper, count)

    def submit_states(self, states: np.ndarray) -> Any:
        return self._call("states", len(states), np.ascontiguousarray(states))

    def states_result(self, handle: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return unpack_columns(self._answer(handle))

    def submit_edges(self, part: EdgePiece) -> Any:
        return self._call("edges", int((part.steps - 1).sum()), part)

    def edges_result(self, handle: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return unpack_edges(self._answer(handle))

    def share(self, rows: np.ndarray, labels: np.ndarray, movable: np.ndarray) -> Any:
        return self.ray.put((np.ascontiguousarray(rows), narrow(labels), narrow(movable)))

    def submit_graph(self, shared: list[Any], piece: GraphPiece, states: int) -> Any:
        return self._call("graph", states, shared, piece)

    def graph_result(self, handle: Any) -> PieceAnswer:
        return unpack_graph(self._answer(handle))

    def ready(self, handles: list[Any], wait: bool) -> list[Any]:
        return self._seen(handles, None if wait else 0)

    def close(self) -> None:
        """Stop the actors (the build is done): their CPUs are the cluster's again."""
        for actor in self.actors:
            self.ray.kill(actor)
        self.actors = []

    def _answer(self, handle: Any) -> Any:
        packed, cpu = self._get(handle)
        index, states = self.running.pop(handle, (0, 0))
        self.waiting[index] -= states
        self.tasks += 1
        self.task_cpu += cpu
        return packed

    def _get(self, ref: Any) -> Any:
        """A task's answer; a task that failed on every try is a `MotionError` (or the
        `CpmpError` it raised), with one line saying why, not Ray's remote traceback."""
        try:
            return self.ray.get(ref)
        except self.ray.exceptions.RayError as error:
            cause = getattr(error, "cause", None)
            if isinstance(cause, CpmpError):
                raise cause from None
            reason = str(cause if isinstance(cause, BaseException) else error).strip()
            raise MotionError("a roadmap check on Ray failed: "
                              f"{type(cause or error).__name__}: "
                              f"{reason.splitlines()[0] if reason else ''}") from None

    def report(self) -> dict[str, Any]:
        """Shard times of the build: tasks run, their CPU seconds summed over the workers,
        and the CPU seconds of the builder's thread on the driver since the shards were made
        (drawing, sharing the vertices, sending and receiving, assembling the arrays and the
        split edges), and of the whole driver process (Ray's own threads too)."""
        return {"cpus": self.cpus, "tasks": self.tasks,
                "task_cpu_seconds": round(self.task_cpu, 3),
                "driver_cpu_seconds": round(time.thread_time() - self.driver_cpu0, 3),
                "driver_process_cpu_seconds": round(time.process_time() - self.process_cpu0,
                                                    3)}


def _backend_of(checker: CollisionChecker, backend: str) -> str:
    if backend:
        return backend
    name = type(checker).__name__
    return {"FastChecker": "fast", "FclChecker": "fcl", "PybulletChecker": "pybullet"}.get(
        name, "fast")


MIN_VERTICES = 10_000  # smaller roadmaps are built here: Ray's start costs more than it saves


def min_vertices() -> int:
    """`$CPMP_RAY_MIN_VERTICES`, else MIN_VERTICES: the smallest roadmap sent to Ray."""
    text = os.environ.get("CPMP_RAY_MIN_VERTICES", "").strip()
    if not text:
        return MIN_VERTICES
    try:
        return max(0, int(text))
    except ValueError:
        raise MotionError(f"CPMP_RAY_MIN_VERTICES must be a whole number, not {text!r}") from None


@contextlib.contextmanager
def ray_roadmaps(address: str = "", workers: int | None = None) -> Iterator[None]:
    """Build every roadmap inside the block with its checks on Ray (module docstring).
    `address`: "" starts a local instance (`workers` CPUs, default all) unless
    `$RAY_ADDRESS` is set; else the cluster to join. Connects at the first build of at
    least `min_vertices()` vertices; a smaller one is built here, as without Ray (the
    forked edge checks included), and `last_report()` says so."""

    def factory(world: World, checker: CollisionChecker, backend: str,
                settings: R.Settings) -> RayShards | None:
        smallest = min_vertices()
        if settings.vertices < smallest:
            BUILDS.append({"used": False, "reason": f"{settings.vertices} vertices < "
                           f"{smallest} (CPMP_RAY_MIN_VERTICES): built here"})
            return None
        shards = RayShards(world, _backend_of(checker, backend),
                           float(getattr(checker, "margin", 0.0) or 0.0), address, workers)
        BUILDS.append(shards)
        return shards

    with R.sharded(factory):
        yield


# every build made inside `ray_roadmaps`, in order: its shards, or why it was built here
BUILDS: list[RayShards | dict[str, Any]] = []


def last_report() -> dict[str, Any] | None:
    """`RayShards.report()` (with `used: True`) of the last build made inside
    `ray_roadmaps`, or why it did not use Ray; None when no build was made."""
    if not BUILDS:
        return None
    last = BUILDS[-1]
    return last if isinstance(last, dict) else {"used": True, **last.report()}
