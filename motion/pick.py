"""Pick and place end to end: a theory with `at(O,P)` / `holding(O)`, a world with movable
objects, the layered roadmap, the combined solve, decoding and the exact replay (docs/pick.md).

    problem = load_pick_problem("examples/kitchen/kitchen.sc", "examples/kitchen/world.toml")
    result = plan(problem)                   # motion.cpmp.CpmpResult, fewest actions first
    decoded = decode(problem, result)        # a Trajectory and the layer of each situation
    report = validate(problem, decoded)      # replayed in pybullet, held objects included

The stages are those of `motion.cpmp` (docs/cpmp.md) with the roadmap replaced by the layers
of `motion.picklayers`: their regions (prefixed by the layer: `r3` is the free layer's,
`h1_r3` the first held layer's) and the grasp/release transitions between them are the motion
facts; `encodings/pick.lp` combines them with the theory and ties the theory's `at(O,P)` to
those transitions.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import sitcalc
from sitcalc.errors import CpmpError
from sitcalc.frozen import frozen
from sitcalc.program import Program
from sitcalc.resources import encoding_parts
from sitcalc.result import Status
from sitcalc.theory import Theory

from . import facts as F
from .cpmp import CpmpResult, Diagnostics, decode_motion, present_rules, resolve_goal
from .errors import MotionError, ValidationError, WorldError
from .extract import Extraction, asp_atom, asp_name, asp_string, extract
from .picklayers import LayeredRoadmap, build_layers
from .pickworld import PickWorld, load_pick_world
from .roadmap import Settings
from .trajectory import Held, Trajectory, Waypoint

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
    from sitcalc.evaluate import initial_state

    from .validate import shared_atoms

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
    vocabulary with ids prefixed by the layer and `motion.facts.PICK`."""
    world = layered.layers[0].layer.world
    out: list[str] = []
    for m in pick.movables:
        out.append(F.LABELED.fact(f"holding({m.name})"))
        out.extend(F.POSE_OF.fact(m.name, p.name) for p in pick.poses_of(m))
    for o in world.movable_obstacles:
        out.append(F.MOVABLE.fact(asp_name(o.name)))
        out.append(F.OBSTACLE_WHEN.fact(asp_name(o.name), asp_string(o.condition_text or "")))
    for lr, ex in zip(layered.layers, extractions, strict=True):
        p = lr.layer.name
        extra = [] if lr.layer.label is None else [asp_atom(lr.layer.label)]
        for r in ex.regions:
            out.append(F.REGION.fact(f"{p}{r.id}"))
            out.extend(F.REGION_LABEL.fact(f"{p}{r.id}", a)
                       for a in sorted(set(r.label) | set(extra)))
            out.extend(F.REGION_BLOCKED.fact(f"{p}{r.id}", asp_name(o))
                       for o in sorted(r.blocked))
        for link in ex.links:
            out.append(F.LINK.fact(f"{p}{link.a}", f"{p}{link.b}", f"{p}{link.id}"))
            out.append(F.LINK.fact(f"{p}{link.b}", f"{p}{link.a}", f"{p}{link.id}"))
            out.extend(F.LINK_NEEDS_CLEAR.fact(f"{p}{link.id}", asp_name(o))
                       for o in sorted(link.needs_clear))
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


# --------------------------------------------------------------------------- solving


def plan(problem: PickProblem, goal: Any = None, *,
         on_stage: Callable[[str], None] | None = None, **solve_options: Any) -> CpmpResult:
    """A shortest plan of the theory the robot can realize, objects moved by pick and place.
    `solve_options` are those of `sitcalc.solve_program`."""
    from sitcalc.solver import goal_formula

    seconds: list[tuple[str, float]] = []
    t0 = time.perf_counter()
    formula = resolve_goal(problem.theory, goal)
    program = pick_program(problem, formula)
    seconds.append(("compile", time.perf_counter() - t0))
    if on_stage:
        on_stage("solving")
    t0 = time.perf_counter()
    result = sitcalc.solve_program(program, theory=problem.theory,
                                   goal=goal_formula(problem.theory, formula),
                                   keep_atoms=F.DECODE_ATOMS, **solve_options)
    seconds.append(("solve", time.perf_counter() - t0))
    start = problem.extractions[0].start_region
    if result.status is not Status.PLAN_FOUND or result.plan is None:
        diagnostics = Diagnostics()
        if result.status is not Status.TIMEOUT:
            t0 = time.perf_counter()
            diagnostics = _explain(problem, program, formula, solve_options)
            seconds.append(("logic_only", time.perf_counter() - t0))
        return CpmpResult(result.status, None, result, start, diagnostics=diagnostics,
                          seconds=tuple(seconds))
    t0 = time.perf_counter()
    steps, present, valuations = decode_motion(result.atoms[0], result.plan, start)
    seconds.append(("decode_regions", time.perf_counter() - t0))
    return CpmpResult(result.status, result.plan, result, start, steps, present, valuations,
                      seconds=tuple(seconds))


def _explain(problem: PickProblem, program: Program, formula: Any,
             options: dict[str, Any]) -> Diagnostics:
    """No plan with motion: the theory alone is solved; when it has a plan, the first step of
    it the robot cannot realize is named (the plan fixed, grounded step by step)."""
    from sitcalc.solver import Session

    from .cpmp import fix_plan

    keep = {k: v for k, v in options.items()
            if k in ("max_horizon", "min_horizon", "timeout", "clingo_args", "threads")}
    logic = sitcalc.solve(problem.theory, formula, **keep)
    if logic.status is not Status.PLAN_FOUND or logic.plan is None:
        return Diagnostics(logic_status=logic.status.value,
                           message=f"the theory alone has no plan either ({logic.status.value})")
    session = Session(fix_plan(program, logic.plan))
    session.ground([("base", [])])
    blocked = None
    for t in range(1, len(logic.plan) + 1):
        session.ground([("step", [t])])
        if session.solve(models=1, keep=()).result == "UNSAT":
            blocked = t
            break
    message = (f"the theory alone has a plan of {len(logic.plan)} actions; the motion side "
               "blocks it")
    action = None
    if blocked is not None:
        action = logic.plan[blocked - 1]
        message += f": step {blocked}, {action}, cannot be realized by the robot"
    return Diagnostics(logic_status=logic.status.value, logic_plan=tuple(logic.plan),
                       blocked_step=blocked, blocked_action=action, message=message)


# --------------------------------------------------------------------------- decoding


@frozen
class Decoded:
    """A decoded plan: the trajectory and, for each situation 0..n, the layer the robot is in
    (which object it holds, by which grasp)."""

    trajectory: Trajectory
    layers: tuple[int, ...]
    present: tuple[frozenset[str], ...]
    raw_waypoints: int
    removed_edges: int


class _Decoder:
    def __init__(self, problem: PickProblem, resolution: float, smooth: bool) -> None:
        self.problem = problem
        self.resolution = resolution
        self.smooth = smooth
        self.checkers: dict[int, Any] = {}
        self.raw = 0
        self.removed = 0

    def checker(self, layer: int) -> Any:
        if layer not in self.checkers:
            from .collision import make_checker

            world = self.problem.layered.layers[layer].layer.world
            self.checkers[layer] = make_checker(world, self.problem.backend)
        return self.checkers[layer]

    def close(self) -> None:
        for checker in self.checkers.values():
            checker.close()

    def usable(self, layer: int, valuation: frozenset[str], present: frozenset[str]
               ) -> np.ndarray:
        """Per vertex of the layer: its region is usable (label and obstacles)."""
        lr = self.problem.layered.layers[layer]
        ex = self.problem.extractions[layer]
        extra = set() if lr.layer.label is None else {asp_atom(lr.layer.label)}
        held = {asp_atom(a) for a in valuation if a.startswith("holding(")}
        ok = np.array([set(r.label) | extra == held and not (set(r.blocked) & present)
                       for r in ex.regions] + [False], dtype=bool)
        return ok[ex.map.vertex_region]  # -1 (pruned) picks the final False

    def segment_ok(self, layer: int, qa: np.ndarray, qb: np.ndarray,
                   present: frozenset[str]) -> bool:
        contact = self.checker(layer).edge_contacts(qa, qb, self.resolution)
        return not contact.static and not (set(contact.movable) & present)

    def path(self, layer: int, source: int, target: int, usable: np.ndarray,
             present: frozenset[str]) -> list[int]:
        """Shortest joint-space path in the layer (local ids) whose edges pass the fine
        check; edges that fail it are removed and the search repeated."""
        rm = self.problem.layered.layers[layer].roadmap
        bits = {name: 1 << i for i, name in enumerate(rm.movable_names)}
        mask = sum(bits.get(name, 0) for name in present)
        edges = rm.edges
        keep = (usable[edges[:, 0]] & usable[edges[:, 1]] & (rm.edge_changes == 0)
                & ((rm.edge_movable & mask) == 0))
        pairs = edges[keep]
        weight = np.linalg.norm(rm.vertices[pairs[:, 0]] - rm.vertices[pairs[:, 1]], axis=1)
        removed: set[tuple[int, int]] = set()
        while True:
            route = _dijkstra(rm.num_vertices, pairs, weight, source, target, removed)
            if route is None:
                raise MotionError(f"decoding: no path in layer {layer} from vertex {source} to "
                                  f"{target} (the facts promised one)")
            bad = next(((a, b) for a, b in zip(route, route[1:], strict=False)
                        if not self.segment_ok(layer, rm.vertices[a], rm.vertices[b], present)),
                       None)
            if bad is None:
                return route
            removed.add((min(bad), max(bad)))
            self.removed += 1

    def shortcut(self, layer: int, points: list[np.ndarray], present: frozenset[str]
                 ) -> list[np.ndarray]:
        if not self.smooth or len(points) < 3:
            return points
        out = [points[0]]
        i = 0
        while i < len(points) - 1:
            j = len(points) - 1
            while j > i + 1 and not self.segment_ok(layer, points[i], points[j], present):
                j -= 1
            out.append(points[j])
            i = j
        return out


def _dijkstra(n: int, pairs: np.ndarray, weight: np.ndarray, source: int, target: int,
              removed: set[tuple[int, int]]) -> list[int] | None:
    """Shortest path over undirected edges `pairs` (weights `weight`), without `removed`."""
    both = np.concatenate([pairs, pairs[:, ::-1]])
    w = np.concatenate([weight, weight])
    order = np.argsort(both[:, 0], kind="stable")
    heads, w = both[order, 1].tolist(), w[order].tolist()
    start = np.searchsorted(both[order, 0], np.arange(n + 1)).tolist()
    dist = [math.inf] * n
    prev = [-1] * n
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, u = heapq.heappop(heap)
        if u == target:
            route = [u]
            while route[-1] != source:
                route.append(prev[route[-1]])
            return route[::-1]
        if d > dist[u]:
            continue
        for k in range(start[u], start[u + 1]):
            v = heads[k]
            if (min(u, v), max(u, v)) in removed:
                continue
            nd = d + w[k]
            if nd < dist[v]:
                dist[v] = nd
                prev[v] = u
                heapq.heappush(heap, (nd, v))
    return None


def _held(problem: PickProblem, layer: int) -> Held | None:
    """What the hand holds in roadmap layer `layer` (0: the free layer, nothing)."""
    spec = problem.layered.layers[layer].layer
    if spec.object is None:
        return None
    grasp = next(g for g in problem.pick.movable(spec.object).grasps if g.name == spec.grasp)
    return Held(spec.object, grasp.name, grasp.xyz, grasp.rpy)


def decode(problem: PickProblem, result: CpmpResult, *, resolution: float = DEFAULT_RESOLUTION,
           smooth: bool = True, theory_path: str | None = None,
           world_path: str | None = None) -> Decoded:
    """The trajectory of a found plan: for each step that grasps or releases, a path in the
    current layer to the grasp configuration (fine-checked, shortcut), then the layer
    change there (two waypoints with the same configuration: the transition)."""
    if result.plan is None:
        raise MotionError("there is no plan to decode")
    layered = problem.layered
    decoder = _Decoder(problem, resolution, smooth)
    grasp_of = {f"gp{i}": i for i in range(len(layered.grasps))}
    grasp_of.update({f"gr{i}": i for i in range(len(layered.grasps))})
    grasp_vertices = set(layered.grasp_vertex)
    try:
        current = 0  # shared vertex id (the start configuration is vertex 0)
        verts = layered.layers[0].roadmap.vertices
        waypoints = [Waypoint(tuple(float(x) for x in verts[0]), 0, None)]
        labels = [tuple(sorted(result.valuations[0]))]
        transitions: list[tuple[int, int, int]] = []
        layers = [0]
        held = [_held(problem, 0)]
        for motion in result.steps:
            k = motion.step
            layer = layers[-1]
            if motion.transition is None:
                layers.append(layer)
                continue
            if motion.transition not in grasp_of:
                raise MotionError(f"decoding: transition {motion.transition} is not a grasp")
            index = grasp_of[motion.transition]
            target = layered.grasp_vertex[index]
            lr = layered.layers[layer]
            usable = decoder.usable(layer, result.valuations[k - 1], result.present[k - 1])
            route = decoder.path(layer, int(lr.local[current]), int(lr.local[target]), usable,
                                 result.present[k - 1])
            decoder.raw += len(route) - 1
            points = [lr.roadmap.vertices[v] for v in route]
            # The approach (pre-grasp -> grasp) and the retreat from the last grasp are kept
            # as they are: the shortcut smooths the path between them.
            head = 1 if current in grasp_vertices and len(points) > 2 else 0
            tail = 1 if len(points) - head > 2 else 0
            middle = decoder.shortcut(layer, points[head:len(points) - tail],
                                      result.present[k - 1])
            points = points[:head] + middle + points[len(points) - tail:]
            for q in points[1:] or points[-1:]:
                waypoints.append(Waypoint(tuple(float(x) for x in q), k, motion.action))
                labels.append(tuple(sorted(result.valuations[k - 1])))
                held.append(_held(problem, layer))
            waypoints.append(Waypoint(waypoints[-1].q, k, motion.action))
            labels.append(tuple(sorted(result.valuations[k])))
            transitions.append((k, len(waypoints) - 2, len(waypoints) - 1))
            current = target
            layers.append(layer_of_region(motion.region))
            held.append(_held(problem, layers[-1]))
        traj = Trajectory(
            joint_names=tuple(problem.world.robot.joint_names), waypoints=tuple(waypoints),
            plan=tuple(result.plan), theory=theory_path or str(problem.theory.path),
            world=world_path or str(problem.pick.world.file),
            transitions=tuple(transitions), labels=tuple(labels),
            held=tuple(held) if any(h is not None for h in held) else ())
        return Decoded(traj, tuple(layers), tuple(result.present), decoder.raw,
                       decoder.removed)
    finally:
        decoder.close()


# --------------------------------------------------------------------------- replay


@frozen
class PickReport:
    states: int  # interpolated states replayed
    segments: int
    grasps: int  # grasp and release transitions checked
    max_grasp_error: float  # metres: the held object's replayed pose against its pose


class _Replay:
    """The free layer's world in pybullet (`motion.validate.PybulletReplay`: the robot, the
    obstacles, one body per object and pose) plus one body per object for when it is held,
    put at the hand's pose times the grasp in every replayed state."""

    def __init__(self, problem: PickProblem) -> None:
        from .validate import PybulletReplay

        self.base = PybulletReplay(problem.world)
        self.p = self.base.p
        self.cid = self.base.checker.client
        self.robot = self.base.checker.body
        checker = self.base.checker
        self.hand_links = set(checker.hand_links)
        self.held: dict[str, int] = {}
        for m in problem.pick.movables:
            self.held[m.name] = checker._static_body(m.shape, _Away())
        self.kind = {body: (kind, name) for body, kind, name, _c in self.base.bodies}
        self.links = [-1, *range(len(self.base.link_names))]

    def _overlapping(self, body: int, link: int) -> set[int]:
        """The bodies whose bounding boxes meet the link's (pybullet's broad phase; its boxes
        include the collision margin, so every contact is among them)."""
        lo, hi = self.p.getAABB(body, link, physicsClientId=self.cid)
        found = self.p.getOverlappingObjects(lo, hi, physicsClientId=self.cid) or ()
        return {b for b, _link in found}

    def meets(self) -> list[tuple[str, str, str]]:
        """What `PybulletReplay.meets` finds, asking `getClosestPoints` only about the pairs
        whose bounding boxes overlap: (link, kind, name) for a body, (link, "self", link)."""
        p, robot, cid = self.p, self.robot, self.cid
        found: list[tuple[str, str, str]] = []
        boxes = {link: p.getAABB(robot, link, physicsClientId=cid) for link in self.links}
        for link in self.links:
            for body in self._overlapping(robot, link):
                if body not in self.kind:
                    continue
                points = p.getClosestPoints(robot, body, 0.0, linkIndexA=link,
                                            physicsClientId=cid)
                if any(point[8] <= 0.0 for point in points):
                    kind, name = self.kind[body]
                    found.append((self.base.link_name(link), kind, name))
        for a, b in self.base.checker.pairs:
            (alo, ahi), (blo, bhi) = boxes[a], boxes[b]
            if any(alo[k] > bhi[k] or blo[k] > ahi[k] for k in range(3)):
                continue
            points = p.getClosestPoints(robot, robot, 0.0, linkIndexA=a, linkIndexB=b,
                                        physicsClientId=cid)
            if any(point[8] <= 0.0 for point in points):
                found.append((self.base.link_name(a), "self", self.base.link_name(b)))
        return found

    def hand(self) -> np.ndarray:
        index = self.base.hand_index
        state = self.p.getLinkState(self.robot, index, computeForwardKinematics=True,
                                    physicsClientId=self.cid)
        mat = np.eye(4)
        mat[:3, :3] = np.asarray(self.p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        mat[:3, 3] = state[4]
        return mat

    def place(self, name: str, mat: np.ndarray) -> None:
        from .robot import matrix_quaternion

        self.p.resetBasePositionAndOrientation(self.held[name], mat[:3, 3].tolist(),
                                               matrix_quaternion(mat[:3, :3]),
                                               physicsClientId=self.cid)

    def held_meets(self, name: str, present: frozenset[str]) -> list[str]:
        """What the held object touches: static obstacles, present objects, robot links
        other than the hand and its fingers."""
        body = self.held[name]
        out = []
        near = self._overlapping(body, -1)
        for other, kind, oname, _c in self.base.bodies:
            if other not in near or (kind == "movable" and oname not in present):
                continue
            points = self.p.getClosestPoints(body, other, 0.0, physicsClientId=self.cid)
            if any(point[8] <= 0.0 for point in points):
                out.append(f"the obstacle {oname!r}")
        if self.robot in near:
            for point in self.p.getClosestPoints(body, self.robot, 0.0,
                                                 physicsClientId=self.cid):
                if point[8] <= 0.0 and point[4] not in self.hand_links:
                    out.append(f"the robot's {self.base.link_name(point[4])}")
        return out

    def close(self) -> None:
        self.base.close()


class _Away:
    xyz = (0.0, 0.0, -1000.0)
    rpy = (0.0, 0.0, 0.0)


def validate(problem: PickProblem, decoded: Decoded, *,
             resolution: float = DEFAULT_RESOLUTION) -> PickReport:
    """Replay the trajectory in pybullet, held objects included (docs/pick.md, "Replay").

    The plan must be executable in the theory; each situation's layer must hold what the
    theory says is held. Every segment is replayed at `resolution` in its situation: no robot
    link meets a static obstacle, an object the theory puts down, or another link; the held
    object, a body of its own put at the hand's pose times the grasp in every state, meets no
    obstacle, no object put down and no robot link but the hand's. At every grasp and release
    the held object's pose must equal the pose the action names within 1 mm, so it is taken
    from, and put down, where the theory says. Raises `ValidationError` at the first failure."""
    from .collision import interpolate
    from .robot import transform
    from .validate import situations

    traj = decoded.trajectory
    pick, layered = problem.pick, problem.layered
    sit = situations(problem.theory, problem.world, traj.plan, frozenset(pick.atoms()))
    n = len(traj.plan)
    if len(decoded.layers) != n + 1:
        raise ValidationError("the decoded layers do not cover the plan's situations")
    grip: list[tuple[str, np.ndarray] | None] = []
    for s in range(n + 1):
        layer = layered.layers[decoded.layers[s]].layer
        held = {a for a in sit.valuations[s] if a.startswith("holding(")}
        want = set() if layer.label is None else {layer.label}
        if held != want:
            raise ValidationError(f"situation s{s}: the theory holds {sorted(held) or 'nothing'}"
                                  f", the robot's layer {sorted(want) or 'nothing'}")
        if layer.object is None:
            grip.append(None)
        else:
            grasp = next(g for g in pick.movable(layer.object).grasps if g.name == layer.grasp)
            grip.append((layer.object, transform(grasp.xyz, grasp.rpy)))
    sits = traj.situations()
    arcs = {(i, j): step for step, i, j in traj.transitions}
    states = grasps = 0
    worst = 0.0
    lower = np.asarray(problem.world.robot.lower) - 1e-9
    upper = np.asarray(problem.world.robot.upper) + 1e-9
    replay = _Replay(problem)
    try:
        qs = np.asarray([w.q for w in traj.waypoints], dtype=float)
        for i in range(1, len(qs)):
            if (i - 1, i) in arcs:
                step = arcs[(i - 1, i)]
                if not np.allclose(qs[i - 1], qs[i], atol=1e-12):
                    raise ValidationError(f"step {step}: the robot moves while it grasps")
                worst = max(worst, _check_grasp(problem, sit, grip, step, qs[i], replay))
                grasps += 1
                continue
            s = sits[i]
            present = sit.present[s]
            where = f"segment {i - 1}-{i} (step {traj.waypoints[i].step}, s{s})"
            for q in interpolate(qs[i - 1], qs[i], resolution):
                states += 1
                if np.any(q < lower) or np.any(q > upper):
                    raise ValidationError(f"{where}: outside the joint limits")
                replay.base.set(q)
                for link, kind, name in replay.meets():
                    if kind == "static":
                        raise ValidationError(f"{where}: {link} meets the obstacle {name!r}")
                    if kind == "self":
                        raise ValidationError(f"{where}: self-collision {link} - {name}")
                    if kind == "movable" and name in present:
                        raise ValidationError(f"{where}: {link} meets {name!r}, present in s{s}")
                    if kind == "object":
                        raise ValidationError(f"{where}: {link} touches the object {name!r}")
                if grip[s] is not None:
                    obj, hand_obj = grip[s]  # type: ignore[misc]
                    replay.place(obj, replay.hand() @ hand_obj)
                    met = replay.held_meets(obj, present)
                    if met:
                        raise ValidationError(f"{where}: the held {obj} meets {met[0]}")
    finally:
        replay.close()
    return PickReport(states, len(traj.waypoints) - 1, grasps, worst)


def _check_grasp(problem: PickProblem, sit: Any, grip: list[tuple[str, np.ndarray] | None],
                 step: int, q: np.ndarray, replay: _Replay) -> float:
    """The held object's pose at the grasp (or release) of `step` against the pose the
    theory takes it from (or puts it at)."""
    pick = problem.pick
    before, after = grip[step - 1], grip[step]
    if (before is None) == (after is None):
        raise ValidationError(f"step {step}: a transition that neither grasps nor releases")
    obj, hand_obj = after if after is not None else before  # type: ignore[misc]
    movable = pick.movable(obj)
    moved = [p for p in pick.poses_of(movable)
             if (f"at({obj},{p.name})" in sit.valuations[step - 1])
             != (f"at({obj},{p.name})" in sit.valuations[step])]
    if len(moved) != 1:
        raise ValidationError(f"step {step}: the theory does not move {obj} from or to one pose")
    replay.base.set(q)
    got = replay.hand() @ hand_obj
    want = pick.object_matrix(movable, moved[0])
    pos_err = float(np.linalg.norm(got[:3, 3] - want[:3, 3]))
    ang = float(np.arccos(np.clip((np.trace(got[:3, :3].T @ want[:3, :3]) - 1) / 2, -1, 1)))
    if pos_err > 1e-3 or ang > 1e-2:
        raise ValidationError(f"step {step}: the hand holds {obj} {pos_err * 1000:.1f} mm / "
                              f"{ang:.3f} rad away from its pose {moved[0].name}")
    return pos_err


# --------------------------------------------------------------------------- rendering


def render_gif(problem: PickProblem, decoded: Decoded, path: str | Path, *,
               size: tuple[int, int] = (640, 480), max_frames: int = 200) -> Path:
    """A GIF of the trajectory (`motion.render`'s frames, caption bar and camera): each frame
    drawn in its situation's layer, so the held object travels in the hand as a link of the
    robot there; the resting objects where the theory puts them, each in its colour."""
    from PIL import Image

    from .render import FPS, fit_camera, frame_plan, step_caption
    from .render.annotate import caption_bar, layout_sizes
    from .render.scene import Scene

    traj = decoded.trajectory
    plan_frames = frame_plan(traj, max_frames)
    bar, px, _tag = layout_sizes(size, True)
    view_size = (size[0], size[1] - bar)
    cam = fit_camera(problem.world, view_size, plan_frames.qs)
    n = len(traj.plan)
    scenes: dict[int, Any] = {}
    images = []
    try:
        for f in range(len(plan_frames)):
            s = int(plan_frames.situation[f])
            layer = decoded.layers[s]
            if layer not in scenes:
                scenes[layer] = _colour(problem, layer, Scene(
                    problem.layered.layers[layer].layer.world))
            scene = scenes[layer]
            scene.pose(plan_frames.qs[f], decoded.present[s])
            view = scene.image(view_size, cam.view, cam.projection)
            step = int(plan_frames.step[f])
            held = problem.layered.layers[layer].layer.label
            caption = caption_bar(size[0], bar, step_caption(traj, step),
                                   f"holds: {held}" if held else "the hand is empty",
                                   problem.pick.world.name, min(max(step, 0), n) / max(n, 1),
                                   px)
            images.append(Image.fromarray(np.concatenate([caption, view], axis=0)))
    finally:
        for scene in scenes.values():
            scene.close()
    target = Path(path)
    durations = [max(int(round(1000 / FPS * h)), 20) for h in plan_frames.hold.tolist()]
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        images[0].save(target, save_all=True, append_images=images[1:], duration=durations,
                       loop=0)
    except OSError as exc:
        raise MotionError(f"cannot write {str(target)!r}: {exc.strerror or exc}") from None
    return target


def _colour(problem: PickProblem, layer: int, scene: Any) -> Any:
    """Each object in its own colour, resting or held."""
    pick = problem.pick
    colours = {pick.obstacle_name(m, p): m.color for m in pick.movables for p in pick.poses}
    for name, (body, _obstacle) in scene.movable.items():
        if name in colours:
            scene.p.changeVisualShape(body, -1, rgbaColor=colours[name],
                                      physicsClientId=scene.client)
    held = problem.layered.layers[layer].layer
    if held.object is not None and held.held_link is not None:
        link = scene.kin.model.links.index(held.held_link)
        scene.p.changeVisualShape(scene.robot, link, rgbaColor=pick.movable(held.object).color,
                                  physicsClientId=scene.client)
    return scene


__all__ = ["Decoded", "PickProblem", "PickReport", "check_theory", "decode", "layer_of_region",
           "load_pick_problem", "pick_facts", "pick_program", "plan", "render_gif",
           "validate"]


