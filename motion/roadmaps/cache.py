"""The on-disk roadmap cache.

A roadmap is stored as `<cache>/roadmaps/<key>.npz` (the arrays, plus the metadata as a JSON
byte array; no pickles) with a sidecar `<key>.json` holding the format, the key, the file size
and its SHA-256. `<cache>` is `$CPMP_CACHE_DIR`, else `$XDG_CACHE_HOME/cpmp`, else
`~/.cache/cpmp` (the same directory the robot models use).

The key is a SHA-256 over `World.content_key()` (the geometry), the roadmap settings, the
collision backend and the code version: a hash of the source of the modules that decide what
a roadmap contains (`CODE_MODULES`: the roadmap builder, the collision backends, robot models,
world loading) and the OMPL version. Changing any of them makes a new key; stale files are simply
never read again.

A second run with the same key loads the file. A truncated or corrupt file (size or checksum
mismatch, a broken zip, missing or inconsistent arrays, a missing sidecar) is reported with a
warning on stderr and rebuilt. An unwritable cache directory is a warning, not an error.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import sys
import time
import zipfile
from collections.abc import Callable, Sequence
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from motion.roadmaps.ompl_prm import ompl_version
from motion.roadmaps.roadmap import BuildStats, Roadmap, Settings, build_roadmap
from sitcalc.compile.resources import cache_root
from sitcalc.frozen import frozen

if TYPE_CHECKING:
    from motion.checkers.collision import CollisionChecker
    from motion.world import World

FORMAT = 1
# The modules that decide what a roadmap contains (sampling, checking, geometry, models). Other
# motion modules (extraction, planning, rendering, the command line) do not, and editing them
# must not throw the cache away.
CODE_MODULES = ("motion.roadmaps.roadmap", "motion.roadmaps.prm", "motion.roadmaps.edges",
                "motion.roadmaps.ompl_prm", "motion.checkers", "motion.checkers.collision",
                "motion.checkers.geometry", "motion.checkers.fast_backend",
                "motion.world.robot", "motion.world", "motion.world.model", "motion.world.reader",
                "motion.world.load", "motion.checkers.fcl_backend",
                "motion.checkers.pybullet_backend", "motion.checkers.sphere_backend",
                "motion.checkers.sphere_kernel", "motion.checkers.spheres")
_ARRAYS = ("vertices", "edges", "vertex_labels", "vertex_movable", "edge_movable",
           "edge_changes")


def source_digest(modules: Sequence[str]) -> str:
    """SHA-256 over the source files of the named modules (a cache key's code part). A module
    that is not there is an error, not a silent gap in the key."""
    digest = hashlib.sha256()
    for name in modules:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None or not Path(spec.origin).is_file():
            raise ModuleNotFoundError(f"cache key: no source file for module {name}")
        digest.update(name.encode())
        digest.update(hashlib.sha256(Path(spec.origin).read_bytes()).digest())
    return digest.hexdigest()


@lru_cache(maxsize=1)
def code_version() -> str:
    """Hash of the motion modules that decide a roadmap's content, and of OMPL's version."""
    digest = hashlib.sha256(f"format {FORMAT}; ompl {ompl_version()}".encode())
    digest.update(source_digest(CODE_MODULES).encode())
    return digest.hexdigest()[:16]


def cache_key(world: World, settings: Settings, backend: str) -> str:
    data = {
        "world": world.content_key(),
        "settings": settings.to_json(),
        "backend": backend,
        "start": _start_key(world),
        "code": code_version(),
        "format": FORMAT,
    }
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:40]


def _start_key(world: World) -> list[float] | None:
    start = getattr(world.robot, "start", None)
    return None if start is None else [float(x) for x in start]


@frozen
class CacheInfo:
    """How a roadmap was obtained: `status` is "hit", "built" (a miss), "rebuilt" (the file
    was corrupt) or "off" (caching disabled)."""

    status: str
    path: str | None
    seconds: float
    warning: str | None = None
    key: str | None = None  # the cache key (None: caching disabled)

    @property
    def hit(self) -> bool:
        return self.status == "hit"


class CorruptCache(Exception):
    """The cached file is unusable (the message says why)."""


def paths_for(key: str, root: Path | None = None) -> tuple[Path, Path]:
    directory = (root or cache_root()) / "roadmaps"
    return directory / f"{key}.npz", directory / f"{key}.json"


def file_sha256(path: Path) -> tuple[str, int]:
    digest = hashlib.sha256()
    size = 0
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
            size += len(block)
    return digest.hexdigest(), size


def save(roadmap: Roadmap, key: str, root: Path | None = None) -> Path:
    """Write the roadmap atomically (temporary files renamed into place); returns the path."""
    npz, sidecar = paths_for(key, root)
    npz.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        "format": FORMAT,
        "key": key,
        "settings": roadmap.settings.to_json(),
        "stats": roadmap.stats.to_json(),
        "label_atoms": list(roadmap.label_atoms),
        "movable_names": list(roadmap.movable_names),
        "start": roadmap.start,
    }
    write_checked(npz, sidecar, key, meta, {name: getattr(roadmap, name) for name in _ARRAYS})
    return npz


def write_checked(npz: Path, sidecar: Path, key: str, meta: dict[str, Any],
                  arrays: dict[str, Any], fmt: int = FORMAT) -> None:
    """Write `meta` and `arrays` to `npz` and its size and SHA-256 to `sidecar`, each file
    atomically (a temporary file replaced), so a reader never sees half a file."""
    tmp = npz.with_name(f".{npz.stem}.{os.getpid()}.tmp.npz")
    np.savez(tmp, meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8), **arrays)
    digest, size = file_sha256(tmp)
    os.replace(tmp, npz)
    tmp_side = sidecar.with_name(f".{sidecar.stem}.{os.getpid()}.tmp.json")
    tmp_side.write_text(
        json.dumps({"format": fmt, "key": key, "size": size, "sha256": digest}),
        encoding="utf-8",
    )
    os.replace(tmp_side, sidecar)


def load(key: str, root: Path | None = None) -> Roadmap | None:
    """The cached roadmap, None when there is none; raises `CorruptCache` when the file is
    there but unusable."""
    npz, sidecar = paths_for(key, root)
    if not npz.exists():
        return None
    verify_checked(npz, sidecar, key)
    try:
        with np.load(npz, allow_pickle=False) as data:
            meta = json.loads(bytes(data["meta"]).decode())
            arrays = {name: np.array(data[name]) for name in _ARRAYS}
    except (zipfile.BadZipFile, KeyError, ValueError, OSError, EOFError) as error:
        raise CorruptCache(f"it cannot be read: {error}") from None
    return _from_arrays(meta, arrays, key)


def verify_checked(npz: Path, sidecar: Path, key: str, fmt: int = FORMAT) -> None:
    """Raise `CorruptCache` unless `sidecar` names `key` and `npz`'s size and SHA-256."""
    try:
        side = json.loads(sidecar.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CorruptCache("its checksum file is missing") from None
    except (OSError, ValueError) as error:
        raise CorruptCache(f"its checksum file is unreadable: {error}") from None
    if not isinstance(side, dict) or side.get("format") != fmt or side.get("key") != key:
        raise CorruptCache("its checksum file does not match")
    digest, size = file_sha256(npz)
    if size != side.get("size"):
        raise CorruptCache(f"it is truncated ({size} of {side.get('size')} bytes)")
    if digest != side.get("sha256"):
        raise CorruptCache("its checksum does not match")


def _from_arrays(meta: dict[str, Any], arrays: dict[str, np.ndarray], key: str) -> Roadmap:
    try:
        if meta["format"] != FORMAT or meta["key"] != key:
            raise CorruptCache("its metadata does not match its key")
        settings = Settings(**meta["settings"])
        raw = meta["stats"]
        stats = BuildStats(
            planner=raw["planner"],
            backend=raw["backend"],
            samples=int(raw["samples"]),
            rejected_samples=int(raw["rejected_samples"]),
            attempted_edges=int(raw["attempted_edges"]),
            rejected_edges=int(raw["rejected_edges"]),
            edge_states=int(raw["edge_states"]),
            seconds=tuple((str(k), float(v)) for k, v in raw["seconds"].items()),
            split_edges=int(raw.get("split_edges", 0)),
            split_vertices=int(raw.get("split_vertices", 0)),
        )
        roadmap = Roadmap(
            settings=settings,
            vertices=arrays["vertices"].astype(np.float64, copy=False),
            edges=arrays["edges"].astype(np.int64, copy=False).reshape(-1, 2),
            vertex_labels=arrays["vertex_labels"].astype(np.int64, copy=False),
            vertex_movable=arrays["vertex_movable"].astype(np.int64, copy=False),
            edge_movable=arrays["edge_movable"].astype(np.int64, copy=False),
            edge_changes=arrays["edge_changes"].astype(np.int8, copy=False),
            label_atoms=tuple(meta["label_atoms"]),
            movable_names=tuple(meta["movable_names"]),
            stats=stats,
            start=int(meta["start"]),
        )
    except (KeyError, TypeError, ValueError) as error:
        raise CorruptCache(f"its metadata is incomplete: {error}") from None
    v, e = roadmap.num_vertices, roadmap.num_edges
    if (
        roadmap.vertices.ndim != 2
        or len(roadmap.vertex_labels) != v
        or len(roadmap.vertex_movable) != v
        or len(roadmap.edge_movable) != e
        or len(roadmap.edge_changes) != e
        or (e and (roadmap.edges.min() < 0 or roadmap.edges.max() >= v))
        or not 0 <= roadmap.start < max(v, 1)
    ):
        raise CorruptCache("its arrays are inconsistent")
    return roadmap


def warn(message: str) -> None:
    sys.stderr.write(f"cpmp: warning: {message}\n")
    sys.stderr.flush()


def load_or_build(
    world: World,
    make_checker: Callable[[], CollisionChecker],
    settings: Settings | None = None,
    *,
    backend: str = "fast",
    use_cache: bool = True,
    progress: bool | None = None,
    root: Path | None = None,
) -> tuple[Roadmap, CacheInfo]:
    """The roadmap of `world` from the cache, or built (and cached). `make_checker` is called
    only when a build is needed; the checker is closed afterwards."""
    settings = settings or Settings.from_world(world)
    settings.validate()
    t0 = time.perf_counter()
    key = cache_key(world, settings, backend) if use_cache else None
    warning: str | None = None
    if key is not None:
        npz, _ = paths_for(key, root)
        try:
            found = load(key, root)
        except CorruptCache as error:
            warning = f"roadmap cache {npz} is unusable ({error}); rebuilding it"
            warn(warning)
            found = None
        if found is not None:
            return found, CacheInfo("hit", str(npz), time.perf_counter() - t0, key=key)
    checker = make_checker()
    try:
        roadmap = build_roadmap(world, checker, settings, backend=backend, progress=progress)
    finally:
        checker.close()
    path: str | None = None
    status = "off"
    if key is not None:
        status = "rebuilt" if warning else "built"
        try:
            path = str(save(roadmap, key, root))
        except OSError as error:
            warn(f"cannot write the roadmap cache under {(root or cache_root())}: {error}")
    return roadmap, CacheInfo(status, path, time.perf_counter() - t0, warning, key)
