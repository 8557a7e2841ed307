"""A CPMP problem: a theory, a world, the world's roadmap (built or from the cache), its
extracted motion facts and their analysis with the theory (analysis.py)."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import sitcalc
from motion.errors import WorldError
from motion.planning.analysis import MotionAnalysis, analyse
from sitcalc.check.theory import Theory
from sitcalc.errors import CpmpError

if TYPE_CHECKING:
    from motion.extraction.extract import Extraction
    from motion.roadmaps.cache import CacheInfo
    from motion.roadmaps.roadmap import Roadmap
    from motion.world import World


@dataclass(frozen=True, eq=False)
class CpmpProblem:
    """A theory, a world, the world's roadmap, its extracted motion facts and their
    analysis with the theory (the abstraction clingo reads)."""

    theory: Theory
    world: World
    roadmap: Roadmap
    extraction: Extraction
    analysis: MotionAnalysis
    cache: CacheInfo | None = None
    backend: str = "fast"
    seconds: tuple[tuple[str, float], ...] = ()  # load / roadmap / extract / abstract
    coverage: Mapping[str, Any] = field(default_factory=dict)
    extraction_cache: str = "off"  # the extraction from the cache (motion/extraction/derived.py)?

    def roadmap_stats(self) -> dict[str, Any]:
        stats = self.extraction.stats
        return {
            "vertices": self.roadmap.num_vertices,
            "edges": self.roadmap.num_edges,
            "regions": stats.regions,
            "links": stats.links,
            "transitions": stats.transitions,
            "transition_edges": stats.transition_edges,
            "ambiguous_edges": stats.ambiguous_edges,
            "pruned_regions": stats.pruned_regions,
            "start_region": self.extraction.start_region,
            "abstraction": self.analysis.to_json(),
            "cache": None if self.cache is None else self.cache.status,
            "extraction_cache": self.extraction_cache,
            "settings": self.roadmap.settings.to_json(),
            "backend": self.backend,
        }


def load_problem(
    theory_path: str | Path,
    world_path: str | Path,
    *,
    backend: str = "fast",
    use_cache: bool = True,
    vertices: int | None = None,
    seed: int | None = None,
    progress: bool | None = None,
    quotient: bool = True,
) -> CpmpProblem:
    """Load the theory and the world, build or load the roadmap, extract the motion facts
    and analyse them with the theory."""
    from motion.world import load_world

    t0 = time.perf_counter()
    if not Path(theory_path).is_file():
        raise CpmpError(f"{theory_path}: no such file")
    theory = sitcalc.load(theory_path)
    t_theory = time.perf_counter() - t0
    t0 = time.perf_counter()
    if not Path(world_path).is_file():
        raise WorldError(f"no world file {str(world_path)!r}")
    world = load_world(world_path)
    t_world = time.perf_counter() - t0
    problem = make_problem(
        theory,
        world,
        backend=backend,
        use_cache=use_cache,
        vertices=vertices,
        seed=seed,
        progress=progress,
        quotient=quotient,
    )
    return replace(
        problem, seconds=(("load_theory", t_theory), ("load_world", t_world)) + problem.seconds
    )


def make_problem(
    theory: Theory,
    world: World,
    *,
    backend: str = "fast",
    use_cache: bool = True,
    vertices: int | None = None,
    seed: int | None = None,
    progress: bool | None = None,
    quotient: bool = True,
) -> CpmpProblem:
    """The problem of a loaded theory and world (the roadmap from the cache when it is there).
    Raises WorldError when the world does not label every shared atom of the theory."""
    from motion.checkers import make_checker
    from motion.extraction.derived import cached_extract
    from motion.extraction.shared import check_coverage
    from motion.roadmaps.cache import load_or_build
    from motion.roadmaps.roadmap import Settings

    coverage = check_coverage(theory, world)  # unlabeled shared atoms: an error, named
    settings = Settings.from_world(world, vertices=vertices, seed=seed)
    t0 = time.perf_counter()
    roadmap, info = load_or_build(
        world,
        lambda: make_checker(world, backend),
        settings,
        backend=backend,
        use_cache=use_cache,
        progress=progress,
    )
    t_roadmap = time.perf_counter() - t0
    t0 = time.perf_counter()
    obstacles = [(o.name, o.condition_text or "") for o in world.movable_obstacles]
    extraction, extraction_cache = cached_extract(roadmap.graph(), info, obstacles,
                                                  world.label_atoms)
    t_extract = time.perf_counter() - t0
    analysis = analyse(theory, extraction, quotient=quotient)
    return CpmpProblem(
        theory,
        world,
        roadmap,
        extraction,
        analysis,
        info,
        backend,
        (("roadmap", t_roadmap), ("extract", t_extract), ("abstract", analysis.seconds)),
        coverage,
        extraction_cache,
    )


def reanalyse(problem: CpmpProblem, *, quotient: bool = True, reduce: bool = True) -> CpmpProblem:
    """The same problem analysed again (`analyse`): with `quotient=False` or `reduce=False`
    the plans are the same, only the abstraction clingo reads is larger."""
    analysis = analyse(problem.theory, problem.extraction, quotient=quotient, reduce=reduce)
    return replace(problem, analysis=analysis)
