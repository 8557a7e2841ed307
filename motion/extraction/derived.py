"""The cache of what is derived from a cached roadmap alone: its extraction
(motion/extraction/extract.py).

Extracting the motion facts of the phone's 80,000-vertex roadmap takes a quarter of a second
of numpy, every run, for the same answer. Next to a cached roadmap (`motion/roadmaps/cache.py`) the
extraction is stored as `<cache>/derived/<key>.npz` (arrays, and the rest as a JSON byte
array; no pickles) with a sidecar `<key>.json` holding its size and SHA-256, as the roadmaps
are. The key is a SHA-256 over the roadmap's cache key (world, settings, backend, roadmap
code), the obstacles' presence conditions and the world's label atoms (the extraction's
other inputs), this format and the source of motion/extraction/extract.py and of this module:
changing any of them makes a new key.

A missing file is computed and written; a corrupt one (size or checksum mismatch, unreadable,
inconsistent) is reported with a warning on stderr and recomputed; an unwritable directory is a
warning. The extraction read back equals the computed one (tests/test_motion_cache.py), except
`stats.seconds`, which says how long the read took (`{"cache": s}`).
"""

from __future__ import annotations

import hashlib
import json
import time
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from motion.extraction.extract import (
    Extraction,
    ExtractionMap,
    ExtractStats,
    LabeledGraph,
    Link,
    Region,
    Transition,
    extract,
)
from motion.roadmaps.cache import (
    CacheInfo,
    CorruptCache,
    source_digest,
    verify_checked,
    warn,
    write_checked,
)
from sitcalc.compile.resources import cache_root

FORMAT = 1


@lru_cache(maxsize=1)
def _code() -> str:
    digest = hashlib.sha256(f"derived format {FORMAT}".encode())
    modules = ("motion.extraction.extract", "motion.extraction.derived")
    digest.update(source_digest(modules).encode())
    return digest.hexdigest()[:16]


def extraction_key(roadmap_key: str, obstacles: Sequence[tuple[str, str]],
                   atoms: Iterable[str]) -> str:
    data = {"roadmap": roadmap_key, "obstacles": sorted([list(o) for o in obstacles]),
            "atoms": sorted(atoms), "code": _code(), "format": FORMAT}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:40]


def paths_for(key: str, root: Path | None = None) -> tuple[Path, Path]:
    directory = (root or cache_root()) / "derived"
    return directory / f"{key}.npz", directory / f"{key}.json"


def cached_extract(graph: LabeledGraph, info: CacheInfo | None,
                   obstacles: Sequence[tuple[str, str]], atoms: Sequence[str],
                   root: Path | None = None) -> tuple[Extraction, str]:
    """`extract(graph, obstacles, atoms)`, read from the cache when the roadmap came from (or
    went into) the cache; also the cache status ("hit", "built", "rebuilt" or "off")."""
    if info is None or info.key is None:
        return extract(graph, obstacles, atoms), "off"
    key = extraction_key(info.key, obstacles, atoms)
    npz, _ = paths_for(key, root)
    status = "built"
    t0 = time.perf_counter()
    try:
        found = load(key, root)
        if found is not None and len(found.map.vertex_region) != graph.num_vertices:
            raise CorruptCache("it belongs to a roadmap of another size")
    except CorruptCache as error:
        warn(f"extraction cache {npz} is unusable ({error}); recomputing it")
        found, status = None, "rebuilt"
    if found is not None:
        seconds = (("cache", time.perf_counter() - t0),)
        return replace(found, stats=replace(found.stats, seconds=seconds)), "hit"
    extraction = extract(graph, obstacles, atoms)
    try:
        save(extraction, key, root)
    except OSError as error:
        warn(f"cannot write the extraction cache under {npz.parent}: {error}")
    return extraction, status


# --------------------------------------------------------------------------- the file


def _flat(groups: Sequence[Sequence[Any]]) -> tuple[list[Any], list[int]]:
    flat: list[Any] = []
    bounds = [0]
    for group in groups:
        flat.extend(group)
        bounds.append(len(flat))
    return flat, bounds


def save(extraction: Extraction, key: str, root: Path | None = None) -> Path:
    """Write the extraction atomically (temporary files renamed into place)."""
    npz, sidecar = paths_for(key, root)
    npz.parent.mkdir(parents=True, exist_ok=True)
    ex, m = extraction, extraction.map
    link_ids = [link.id for link in ex.links]
    trans_ids = [x.id for x in ex.transitions]
    link_flat, link_bounds = _flat([m.link_edges.get(i, ()) for i in link_ids])
    edge_flat, edge_bounds = _flat([m.transition_edges.get(i, ()) for i in trans_ids])
    arc_flat, arc_bounds = _flat([m.transition_arcs.get(i, ()) for i in trans_ids])
    stats = ex.stats
    meta = {
        "format": FORMAT,
        "key": key,
        "regions": [[r.id, sorted(r.label), sorted(r.blocked), r.size] for r in ex.regions],
        "links": [[k.id, k.a, k.b, sorted(k.needs_clear), k.edges] for k in ex.links],
        "transitions": [[x.id, x.source, x.target, sorted(x.on), sorted(x.off),
                         sorted(x.needs_clear), x.edges] for x in ex.transitions],
        "start_region": ex.start_region,
        "atoms": list(ex.atoms),
        "obstacles": [list(o) for o in ex.obstacles],
        "region_ids": list(m.region_ids),
        "stats": [stats.vertices, stats.edges, stats.regions, stats.links, stats.link_edges,
                  stats.transitions, stats.transition_edges, stats.internal_edges,
                  stats.ambiguous_edges, stats.pruned_regions, [list(p) for p in stats.per_atom]],
    }
    arrays: dict[str, Any] = {
        "vertex_region": np.asarray(m.vertex_region, dtype=np.int64),
        "link_edges": np.asarray(link_flat, dtype=np.int64),
        "link_bounds": np.asarray(link_bounds, dtype=np.int64),
        "transition_edges": np.asarray(edge_flat, dtype=np.int64),
        "transition_bounds": np.asarray(edge_bounds, dtype=np.int64),
        "transition_arcs": np.asarray(arc_flat, dtype=np.int64).reshape(-1, 2),
        "arc_bounds": np.asarray(arc_bounds, dtype=np.int64),
    }
    write_checked(npz, sidecar, key, meta, arrays, FORMAT)
    return npz


def load(key: str, root: Path | None = None) -> Extraction | None:
    """The cached extraction, None when there is none; raises `CorruptCache` when the file is
    there but unusable."""
    npz, sidecar = paths_for(key, root)
    if not npz.exists():
        return None
    verify_checked(npz, sidecar, key, FORMAT)
    try:
        with np.load(npz, allow_pickle=False) as data:
            meta = json.loads(bytes(data["meta"]).decode())
            arrays = {name: np.array(data[name]) for name in data.files if name != "meta"}
        return _from_file(meta, arrays, key)
    except (zipfile.BadZipFile, KeyError, ValueError, TypeError, IndexError, OSError,
            EOFError) as error:
        raise CorruptCache(f"it cannot be read: {error}") from None


def _groups(flat: list[Any], bounds: list[int], count: int) -> list[tuple[Any, ...]]:
    if len(bounds) != count + 1 or bounds[-1] != len(flat):
        raise ValueError("inconsistent group bounds")
    return [tuple(flat[bounds[k]:bounds[k + 1]]) for k in range(count)]


def _from_file(meta: dict[str, Any], arrays: dict[str, np.ndarray], key: str) -> Extraction:
    if meta["format"] != FORMAT or meta["key"] != key:
        raise ValueError("its metadata does not match its key")
    regions = tuple(Region(id=i, label=frozenset(lab), blocked=frozenset(blk), size=int(n))
                    for i, lab, blk, n in meta["regions"])
    links = tuple(Link(id=i, a=a, b=b, needs_clear=frozenset(nc), edges=int(n))
                  for i, a, b, nc, n in meta["links"])
    transitions = tuple(Transition(id=i, source=s, target=t, on=frozenset(on),
                                   off=frozenset(off), needs_clear=frozenset(nc), edges=int(n))
                        for i, s, t, on, off, nc, n in meta["transitions"])
    link_edges = _groups(arrays["link_edges"].tolist(), arrays["link_bounds"].tolist(),
                         len(links))
    trans_edges = _groups(arrays["transition_edges"].tolist(),
                          arrays["transition_bounds"].tolist(), len(transitions))
    arcs = [tuple(p) for p in arrays["transition_arcs"].reshape(-1, 2).tolist()]
    trans_arcs = _groups(arcs, arrays["arc_bounds"].tolist(), len(transitions))
    vertices, edges, n_regions, n_links, n_link_edges, n_trans, n_trans_edges, internal, \
        ambiguous, pruned, per_atom = meta["stats"]
    stats = ExtractStats(
        vertices=int(vertices), edges=int(edges), regions=int(n_regions), links=int(n_links),
        link_edges=int(n_link_edges), transitions=int(n_trans),
        transition_edges=int(n_trans_edges), internal_edges=int(internal),
        ambiguous_edges=int(ambiguous), pruned_regions=int(pruned),
        per_atom=tuple((str(a), int(c)) for a, c in per_atom), seconds=())
    region_ids = tuple(meta["region_ids"])
    if len(region_ids) != len(regions) or len(regions) != stats.regions:
        raise ValueError("inconsistent regions")
    return Extraction(
        regions=regions,
        links=links,
        transitions=transitions,
        start_region=str(meta["start_region"]),
        atoms=tuple(meta["atoms"]),
        obstacles=tuple((str(a), str(b)) for a, b in meta["obstacles"]),
        map=ExtractionMap(
            region_ids=region_ids,
            vertex_region=arrays["vertex_region"].astype(np.int64, copy=False),
            link_edges={link.id: e for link, e in zip(links, link_edges, strict=True)},
            transition_edges={x.id: e for x, e in zip(transitions, trans_edges, strict=True)},
            transition_arcs={x.id: a for x, a in zip(transitions, trans_arcs, strict=True)},
        ),
        stats=stats,
    )
