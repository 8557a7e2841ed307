"""A pick-and-place problem: the theory, the pick world, its layered roadmap, each layer's
extracted facts and the compact abstraction of all of them (`load_pick_problem`), and the
facts clingo reads (`pick_facts`)."""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

import sitcalc
from motion.errors import WorldError
from motion.extraction import facts as F
from motion.extraction.abstraction import Abstraction, abstract
from motion.extraction.extract import (
    Extraction,
    ExtractionMap,
    ExtractStats,
    Transition,
    asp_atom,
    asp_name,
    asp_string,
    extract,
)
from motion.pickplace.layers import LayeredRoadmap, build_layers
from motion.pickplace.world import PickWorld, load_pick_world
from motion.planning.cpmp import present_rules
from motion.roadmaps.roadmap import Settings
from sitcalc.check.theory import Theory
from sitcalc.compile.program import Program
from sitcalc.compile.resources import encoding_parts
from sitcalc.errors import CpmpError
from sitcalc.timers import timing

DEFAULT_RESOLUTION = 0.01  # rad: the fine check of decoded segments and of the replay


# --------------------------------------------------------------------------- the problem


@dataclass(frozen=True, eq=False)
class PickProblem:
    theory: Theory
    pick: PickWorld
    layered: LayeredRoadmap
    extractions: tuple[Extraction, ...]  # one per layer
    abstraction: Abstraction  # of all layers, the grasps tagged (`pick_abstraction`)
    backend: str = "fast"
    seconds: tuple[tuple[str, float], ...] = ()

    @property
    def world(self) -> Any:
        """The free layer's world: the robot, the obstacles, every (object, pose) obstacle."""
        return self.layered.layers[0].layer.world

    def stats(self) -> dict[str, Any]:
        out = layer_stats(self.pick, self.layered, self.extractions)
        out["abstraction"] = self.abstraction.stats.to_json()
        return out


def layer_stats(pick: PickWorld, layered: LayeredRoadmap,
                extractions: tuple[Extraction, ...]) -> dict[str, Any]:
    """The sizes of a pick world's layers (`cpmp plan --json`'s and `cpmp roadmap`'s)."""
    return {
        "layers": [
            {"layer": lr.layer.name or "free", "object": lr.layer.object,
             "grasp": lr.layer.grasp, "vertices": lr.roadmap.num_vertices,
             "edges": lr.roadmap.num_edges, "regions": len(ex.regions),
             "links": len(ex.links)}
            for lr, ex in zip(layered.layers, extractions, strict=True)
        ],
        "regions": sum(len(ex.regions) for ex in extractions),
        "transitions": 2 * len(layered.grasps),  # a grasp and a release each
        "poses": [p.name for p in pick.poses],
        "grasp_configurations": len(layered.grasps),
        "rejected_grasps": dict(layered.rejected),
        "cache": layered.cache,
        "seconds": dict(layered.seconds),
    }


def load_pick_problem(theory_path: str | Path, world_path: str | Path, *,
                      backend: str = "fast", use_cache: bool = True,
                      vertices: int | None = None, seed: int | None = None,
                      progress: bool | None = None) -> PickProblem:
    """Load the theory and the pick world, build (or load) the layers, extract their facts."""
    seconds: list[tuple[str, float]] = []
    with timing("load_theory", seconds):
        if not Path(theory_path).is_file():
            raise CpmpError(f"{theory_path}: no such file")
        theory = sitcalc.load(theory_path)
    with timing("load_world", seconds):
        pick = read_pick_world(world_path)
    check_theory(theory, pick)
    layered, extractions = build_pick_layers(pick, backend=backend, use_cache=use_cache,
                                             vertices=vertices, seed=seed, progress=progress,
                                             seconds=seconds)
    check_start_labels(theory, pick, extractions[0])
    with timing("abstract", seconds):
        abstraction = pick_abstraction(pick, layered, extractions, theory)
    return PickProblem(theory, pick, layered, extractions, abstraction, backend,
                       tuple(seconds))


def read_pick_world(world_path: str | Path) -> PickWorld:
    """The pick world of `world_path` (its robot, obstacles and movable objects)."""
    if not Path(world_path).is_file():
        raise WorldError(f"no world file {str(world_path)!r}")
    return load_pick_world(world_path)


def build_pick_layers(pick: PickWorld, *, backend: str = "fast", use_cache: bool = True,
                      vertices: int | None = None, seed: int | None = None,
                      planner: str | None = None, progress: bool | None = None,
                      seconds: list[tuple[str, float]] | None = None,
                      ) -> tuple[LayeredRoadmap, tuple[Extraction, ...]]:
    """Build (or load) the layered roadmap of `pick` and extract each layer's facts; the
    stages' seconds are appended to `seconds`."""
    settings = Settings.from_world(pick.world, vertices=vertices, seed=seed, planner=planner)
    t0 = time.perf_counter()
    layered = build_layers(pick, settings, backend=backend, use_cache=use_cache,
                           progress=progress)
    t1 = time.perf_counter()
    extractions = []
    for lr in layered.layers:
        obstacles = [(o.name, o.condition_text or "") for o in lr.layer.world.movable_obstacles]
        extractions.append(extract(lr.roadmap.graph(), obstacles, (), prune=False))
    if seconds is not None:
        seconds.extend([("roadmap", t1 - t0), ("extract", time.perf_counter() - t1)])
    return layered, tuple(extractions)


def check_theory(theory: Theory, pick: PickWorld) -> None:
    """The theory's shared atoms must be the world's (`at(O,P)`, `holding(O)`, its
    `[[label]]` atoms), and s0 must put every object at its world pose with the hand empty;
    otherwise a `WorldError`."""
    from motion.validation.validate import shared_atoms
    from sitcalc.progression.evaluate import initial_state

    labeled = {asp_atom(a) for a in pick.atoms()}
    needed = [asp_atom(a) for a in shared_atoms(theory)]
    missing = [a for a in needed if a not in labeled]
    if missing:
        raise WorldError(f"{pick.world.file}: the world does not label {', '.join(missing)} "
                         f"(shared in {theory.path}); a pick world labels at(O,P) for every "
                         "object O and pose P it may rest at, holding(O), and the atoms of "
                         "its [[label]] entries")
    for name in ("at", "holding"):
        if not any(sig.name == name for sig in theory.shared):
            raise WorldError(f"{theory.path}: a pick-and-place theory declares "
                             f"'shared {name}(...)' (the world labels at(O,P) and holding(O))")
    state = initial_state(theory)
    objects = {asp_atom(a) for a in pick.atoms() if a.startswith(("at(", "holding("))}
    true = {asp_atom(_atom(n, a)) for n, a in state.true} & objects
    expected = {asp_atom(f"at({m.name},{m.start})") for m in pick.movables}
    if true != expected:
        raise WorldError(f"s0 of {theory.path} does not fit {pick.world.file}: the world has "
                         f"{{{', '.join(sorted(expected))}}}, s0 {{{', '.join(sorted(true))}}}")


def check_start_labels(theory: Theory, pick: PickWorld, free: Extraction) -> None:
    """The world's `[[label]]` atoms true at the robot's start configuration (its start
    region's label) must be those s0 makes true; otherwise a `WorldError`."""
    from sitcalc.progression.evaluate import initial_state

    world = {asp_atom(a) for a in pick.world.label_atoms}
    if not world:
        return
    state = initial_state(theory)
    true = {asp_atom(_atom(n, a)) for n, a in state.true} & world
    start = next(r for r in free.regions if r.id == free.start_region)
    at_start = set(start.label) & world
    if true != at_start:
        raise WorldError(f"s0 of {theory.path} does not fit {pick.world.file}: at the robot's "
                         f"start configuration the world labels {{{', '.join(sorted(at_start))}}}"
                         f" true, s0 {{{', '.join(sorted(true))}}}")


def _atom(name: str, args: Iterable[Any]) -> str:
    args = tuple(args)
    if not args:
        return name
    return f"{name}({','.join(str(getattr(a, 'name', a)) for a in args)})"


# --------------------------------------------------------------------------- facts


def pick_facts(problem: PickProblem) -> str:
    """The facts clingo reads beside encodings/cpmp.lp and encodings/pick.lp: the compact
    abstraction of all layers (grasps tagged) and the poses (docs/pick.md)."""
    return layer_facts(problem.pick, problem.abstraction)


def layer_facts(pick: PickWorld, abstraction: Abstraction) -> str:
    """`pick_facts` of a pick world's layers and their abstraction: the vocabulary of
    docs/cpmp.md (`motion.extraction.facts.COMPACT`) and `motion.extraction.facts.PICK`."""
    out: list[str] = list(abstraction.facts())
    for m in pick.movables:
        out.extend(F.POSE_OF.fact(m.name, p.name) for p in pick.poses_of(m))
    for o in (*pick.world.movable_obstacles, *pick.pose_obstacles()):
        out.append(F.MOVABLE.fact(asp_name(o.name)))
        out.append(F.OBSTACLE_WHEN.fact(asp_name(o.name), asp_string(o.condition_text or "")))
    return "".join(f"{fact}.\n" for fact in out)


def grasp_tag(obj: str, pose: str, kind: str) -> str:
    """The tag of a grasp (`kind` "pick") or release ("place") transition: what
    encodings/pick.lp's pose rules read of a move (`move_tag(M, grasp(B,P,pick))`)."""
    return f"grasp({obj},{pose},{kind})"


def combined_extraction(pick: PickWorld, layered: LayeredRoadmap,
                        extractions: tuple[Extraction, ...]
                        ) -> tuple[Extraction, dict[str, str]]:
    """Every layer's regions, links and label transitions as one extraction (ids prefixed by
    the layer, a held layer's regions labelled `holding(O)` too), with a grasp transition
    `gp<i>` and a release `gr<i>` per grasp configuration between the free layer's region
    there and the held layer's; and the grasps' tags (`grasp_tag`). It has no roadmap map of
    its own: decoding reads each layer's extraction."""
    regions, links, transitions = [], [], []
    for lr, ex in zip(layered.layers, extractions, strict=True):
        name = lr.layer.name
        extra = frozenset() if lr.layer.label is None else frozenset({asp_atom(lr.layer.label)})
        regions += [replace(r, id=f"{name}{r.id}", label=frozenset(r.label) | extra)
                    for r in ex.regions]
        links += [replace(k, id=f"{name}{k.id}", a=f"{name}{k.a}", b=f"{name}{k.b}")
                  for k in ex.links]
        transitions += [replace(x, id=f"{name}{x.id}", source=f"{name}{x.source}",
                                target=f"{name}{x.target}") for x in ex.transitions]
    tags: dict[str, str] = {}
    for i, (g, v) in enumerate(zip(layered.grasps, layered.grasp_vertex, strict=True)):
        free = extractions[0].map.region_of(v)
        lr = layered.layers[g.layer]
        local = int(lr.local[v])
        held = extractions[g.layer].map.region_of(local) if local >= 0 else None
        if free is None or held is None:
            continue
        held = f"{lr.layer.name}{held}"
        atom = frozenset({asp_atom(f"holding({g.object})")})
        none: frozenset[str] = frozenset()
        transitions.append(Transition(f"gp{i}", free, held, atom, none, none, 1))
        transitions.append(Transition(f"gr{i}", held, free, none, atom, none, 1))
        tags[f"gp{i}"] = grasp_tag(g.object, g.pose, "pick")
        tags[f"gr{i}"] = grasp_tag(g.object, g.pose, "place")
    atoms = tuple(dict.fromkeys([asp_atom(f"holding({m.name})") for m in pick.movables]
                                + [asp_atom(a) for a in pick.world.label_atoms]))
    ids = tuple(r.id for r in regions)
    first = extractions[0]
    stats = ExtractStats(
        vertices=first.stats.vertices, edges=sum(e.stats.edges for e in extractions),
        regions=len(regions), links=len(links), link_edges=sum(k.edges for k in links),
        transitions=len(transitions), transition_edges=sum(x.edges for x in transitions),
        internal_edges=sum(e.stats.internal_edges for e in extractions),
        ambiguous_edges=sum(e.stats.ambiguous_edges for e in extractions),
        pruned_regions=sum(e.stats.pruned_regions for e in extractions), per_atom=(),
        seconds=())
    empty = ExtractionMap(ids, np.full(0, -1, dtype=np.int64), {}, {}, {})
    combined = Extraction(tuple(regions), tuple(links), tuple(transitions), first.start_region,
                          atoms, first.obstacles, empty, stats)
    return combined, tags


def pick_abstraction(pick: PickWorld, layered: LayeredRoadmap,
                     extractions: tuple[Extraction, ...], theory: Theory | None = None
                     ) -> Abstraction:
    """The compact abstraction (docs/cpmp.md) of all layers together (`combined_extraction`),
    moves over grasps and releases kept apart by their tags (object, pose, pick or place):
    with `theory`, the regions whose labels hold an atom it does not share are unusable."""
    from motion.validation.validate import shared_atoms

    combined, tags = combined_extraction(pick, layered, extractions)
    usable = None
    if theory is not None:
        usable = set(shared_atoms(theory)) & set(combined.atoms)
    return abstract(combined, usable_atoms=usable, tags=tags)


def pick_program(problem: PickProblem, goal: Any = None) -> Program:
    """The compiled theory + present/2 rules + the facts (`pick_facts`) + encodings/cpmp.lp
    (the combination over the abstraction, as for every world) + encodings/pick.lp (the
    poses)."""
    from sitcalc.compile import Compiler

    compiler = Compiler(problem.theory)
    program = compiler.compile(goal)
    program = program.merge(present_rules(problem.theory, problem.world, compiler))
    program = program.add("base", pick_facts(problem))
    for name in ("cpmp.lp", "pick.lp"):
        for part, text in encoding_parts(name).items():
            program = program.add(part, text)
    return program
