"""A pick-and-place problem: the theory, the pick world, its layered roadmap and each layer's
extracted facts (`load_pick_problem`), and the facts clingo reads (`pick_facts`)."""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sitcalc
from motion.errors import WorldError
from motion.extraction import facts as F
from motion.extraction.extract import Extraction, asp_atom, asp_name, asp_string, extract
from motion.pickplace.layers import LayeredRoadmap, build_layers
from motion.pickplace.world import PickWorld, load_pick_world
from motion.planning.cpmp import present_rules
from motion.roadmaps.roadmap import Settings
from sitcalc.check.theory import Theory
from sitcalc.compile.program import Program
from sitcalc.compile.resources import encoding_parts
from sitcalc.errors import CpmpError

DEFAULT_RESOLUTION = 0.01  # rad: the fine check of decoded segments and of the replay


# --------------------------------------------------------------------------- the problem


@dataclass(frozen=True, eq=False)
class PickProblem:
    theory: Theory
    pick: PickWorld
    layered: LayeredRoadmap
    extractions: tuple[Extraction, ...]  # one per layer
    backend: str = "fast"
    seconds: tuple[tuple[str, float], ...] = ()

    @property
    def world(self) -> Any:
        """The free layer's world: the robot, the obstacles, every (object, pose) obstacle."""
        return self.layered.layers[0].layer.world

    def stats(self) -> dict[str, Any]:
        return layer_stats(self.pick, self.layered, self.extractions)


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
    t0 = time.perf_counter()
    if not Path(theory_path).is_file():
        raise CpmpError(f"{theory_path}: no such file")
    theory = sitcalc.load(theory_path)
    seconds.append(("load_theory", time.perf_counter() - t0))
    t0 = time.perf_counter()
    pick = read_pick_world(world_path)
    seconds.append(("load_world", time.perf_counter() - t0))
    check_theory(theory, pick)
    layered, extractions = build_pick_layers(pick, backend=backend, use_cache=use_cache,
                                             vertices=vertices, seed=seed, progress=progress,
                                             seconds=seconds)
    return PickProblem(theory, pick, layered, extractions, backend, tuple(seconds))


def read_pick_world(world_path: str | Path) -> PickWorld:
    """The pick world of `world_path` (its robot, obstacles and movable objects)."""
    if not Path(world_path).is_file():
        raise WorldError(f"no world file {str(world_path)!r}")
    pick = load_pick_world(world_path)
    if pick.world.labels:
        raise WorldError(f"{world_path}: [[label]] beside [[movable]] objects is not supported "
                         "yet (the shared atoms of a pick world are at(O,P) and holding(O))",
                         pos=pick.world.labels[0].pos)
    return pick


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
    """The theory's shared atoms must be the world's (`at(O,P)`, `holding(O)`), and s0 must
    put every object at its world pose with the hand empty; otherwise a `WorldError`."""
    from motion.validation.validate import shared_atoms
    from sitcalc.progression.evaluate import initial_state

    labeled = {asp_atom(a) for a in pick.atoms()}
    needed = [asp_atom(a) for a in shared_atoms(theory)]
    missing = [a for a in needed if a not in labeled]
    if missing:
        raise WorldError(f"{pick.world.file}: the world does not label {', '.join(missing)} "
                         f"(shared in {theory.path}); a pick world labels at(O,P) for every "
                         "object O and pose P it may rest at, and holding(O)")
    for name in ("at", "holding"):
        if not any(sig.name == name for sig in theory.shared):
            raise WorldError(f"{theory.path}: a pick-and-place theory declares "
                             f"'shared {name}(...)' (the world labels at(O,P) and holding(O))")
    state = initial_state(theory)
    true = {asp_atom(_atom(n, a)) for n, a in state.true} & labeled
    expected = {asp_atom(f"at({m.name},{m.start})") for m in pick.movables}
    if true != expected:
        raise WorldError(f"s0 of {theory.path} does not fit {pick.world.file}: the world has "
                         f"{{{', '.join(sorted(expected))}}}, s0 {{{', '.join(sorted(true))}}}")


def _atom(name: str, args: Iterable[Any]) -> str:
    args = tuple(args)
    if not args:
        return name
    return f"{name}({','.join(str(getattr(a, 'name', a)) for a in args)})"


# --------------------------------------------------------------------------- facts


def layer_of_region(region: str) -> int:
    """The layer index of a prefixed region id (`r3`: 0, `h2_r3`: 2)."""
    if region.startswith("h"):
        return int(region[1:region.index("_")])
    return 0


def pick_facts(problem: PickProblem) -> str:
    """The motion facts of every layer (prefixed ids), the holding labels, the poses and the
    grasp/release transitions (docs/pick.md)."""
    return layer_facts(problem.pick, problem.layered, problem.extractions)


def layer_facts(pick: PickWorld, layered: LayeredRoadmap,
                extractions: tuple[Extraction, ...]) -> str:
    """`pick_facts` of a pick world's layers (no theory needed): the extraction's
    vocabulary with ids prefixed by the layer and `motion.extraction.facts.PICK`."""
    world = layered.layers[0].layer.world
    out: list[str] = []
    for m in pick.movables:
        out.append(F.LABELED.fact(f"holding({m.name})"))
        out.extend(F.POSE_OF.fact(m.name, p.name) for p in pick.poses_of(m))
    for o in world.movable_obstacles:
        out.append(F.MOVABLE.fact(asp_name(o.name)))
        out.append(F.OBSTACLE_WHEN.fact(asp_name(o.name), asp_string(o.condition_text or "")))
    for lr, ex in zip(layered.layers, extractions, strict=True):
        label = () if lr.layer.label is None else (asp_atom(lr.layer.label),)
        out.extend(ex.region_facts(lr.layer.name, label))
        out.extend(ex.link_facts(lr.layer.name))
    out.append(F.START_REGION.fact(extractions[0].start_region))
    for i, (g, v) in enumerate(zip(layered.grasps, layered.grasp_vertex, strict=True)):
        free = extractions[0].map.region_of(v)
        lr = layered.layers[g.layer]
        local = int(lr.local[v])
        held = extractions[g.layer].map.region_of(local) if local >= 0 else None
        if free is None or held is None:
            continue
        held = f"{lr.layer.name}{held}"
        atom = f"holding({g.object})"
        out.append(F.TRANSITION.fact(f"gp{i}", free, held))
        out.append(F.TRANS_ON.fact(f"gp{i}", atom))
        out.append(F.GRASP_TRANS.fact(f"gp{i}", g.object, g.pose, "pick"))
        out.append(F.TRANSITION.fact(f"gr{i}", held, free))
        out.append(F.TRANS_OFF.fact(f"gr{i}", atom))
        out.append(F.GRASP_TRANS.fact(f"gr{i}", g.object, g.pose, "place"))
    return "".join(f"{fact}.\n" for fact in out)


def pick_program(problem: PickProblem, goal: Any = None) -> Program:
    """The compiled theory + present/2 rules + the layered facts + encodings/pick.lp."""
    from sitcalc.compile import Compiler

    compiler = Compiler(problem.theory)
    program = compiler.compile(goal)
    program = program.merge(present_rules(problem.theory, problem.world, compiler))
    program = program.add("base", pick_facts(problem))
    for part, text in encoding_parts("pick.lp").items():
        program = program.add(part, text)
    return program
