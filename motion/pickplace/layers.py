"""Free space that depends on what the hand holds: one roadmap layer per held object and grasp.

The configuration space of a pick-and-place world is the robot's joints times the objects'
poses. It is split here into *layers*:

* the **free layer** (hand empty): the world's robot; every object at every pose it may rest
  at is a movable-state obstacle present while `at(O, P)` (`PickWorld.pose_obstacles`);
* a **held layer** per object `O` and grasp `G`: the robot with `O` attached to its hand by
  `G` (a URDF written to the cache with one more link, fixed to the hand link), so the held
  object is checked exactly like a link of the robot against the obstacles, the other
  objects' poses and the robot's own links; `O`'s own poses are not obstacles there.

Grasp and release are transitions between the free layer and a held layer at a *grasp
configuration*: the hand holding `O` at pose `P` by `G`, found by inverse kinematics
(pybullet's `calculateInverseKinematics`, restarted from seeded random configurations,
the result's forward kinematics checked to 0.5 mm / 0.005 rad), free of collision in both
layers (the open fingers must not touch the object), with a *pre-grasp* configuration
`approach` metres back along the grasp's approach joined to it by a checked straight segment.

All layers share one vertex set: the free layer's PRM roadmap plus the pre-grasp and grasp
configurations (joined: grasp - pre-grasp - the k nearest roadmap vertices). A held layer
re-checks those vertices and edges for the held object (against the scene and the arm; the
robot's own contacts are the free layer's) and keeps the valid ones, so a vertex id means the
same configuration in every layer and a grasp transition is a vertex id.
Layers, grasp configurations and the re-checked roadmaps are cached like roadmaps.
"""

from __future__ import annotations

import hashlib
import json
import re
import time
from dataclasses import field, replace
from pathlib import Path
from typing import Any

import numpy as np

from motion.errors import MotionError
from motion.pickplace.world import Grasp, Movable, PickWorld
from motion.roadmaps.cache import source_digest
from motion.roadmaps.roadmap import BuildStats, Roadmap, Settings, check_edges, start_configuration
from motion.world import Shape, World
from motion.world.robot import matrix_quaternion, parse_urdf, resolve_urdf_resource, transform
from sitcalc.compile.resources import cache_root
from sitcalc.frozen import frozen
from sitcalc.timers import timing

CODE_MODULES = ("motion.pickplace.world", "motion.pickplace.layers")


# --------------------------------------------------------------------------- layers


@frozen
class Layer:
    """A layer: `name` (the prefix of its region ids: "" for the free layer, `h1_`, ...),
    the held object and grasp (None for the free layer), and the world it is checked in."""

    name: str
    object: str | None
    grasp: str | None
    world: World
    held_link: str | None = None

    @property
    def label(self) -> str | None:
        """The shared atom true in every region of the layer (`holding(O)`)."""
        return None if self.object is None else f"holding({self.object})"


def _geometry_xml(shape: Shape) -> str:
    if shape.kind == "box":
        return '<box size="{} {} {}"/>'.format(*shape.size)
    if shape.kind == "sphere":
        return f'<sphere radius="{shape.radius}"/>'
    if shape.kind == "cylinder":
        return f'<cylinder radius="{shape.radius}" length="{shape.length}"/>'
    return '<mesh filename="{}" scale="{} {} {}"/>'.format(shape.mesh, *shape.scale)


def held_urdf(world: World, movable: Movable, grasp: Grasp) -> tuple[Path, str]:
    """The robot's URDF with `movable` fixed to the hand by `grasp`, written to the cache
    (`urdf/held_<hash>.urdf`); mesh paths are made absolute. Returns (path, link name)."""
    if world.robot.urdf is None:
        raise MotionError("held objects need a URDF robot (a generated arm has no gripper)")
    source = Path(world.robot.urdf)
    text = source.read_text(encoding="utf-8")

    def absolute(match: re.Match[str]) -> str:
        return f'filename="{resolve_urdf_resource(match.group(1), source)}"'

    text = re.sub(r'filename="([^"]+)"', absolute, text)
    link = f"held_{movable.name}"
    geometry = _geometry_xml(movable.shape)
    # no material: the renderer colours the link (so a colour changes no cache key)
    extra = (
        f'  <link name="{link}">\n'
        f'    <visual><geometry>{geometry}</geometry></visual>\n'
        f'    <collision><geometry>{geometry}</geometry></collision>\n'
        f'    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" '
        f'iyz="0" izz="1e-4"/></inertial>\n'
        f'  </link>\n'
        f'  <joint name="{link}_joint" type="fixed">\n'
        f'    <parent link="{world.robot.hand}"/><child link="{link}"/>\n'
        f'    <origin xyz="{" ".join(repr(v) for v in grasp.xyz)}" '
        f'rpy="{" ".join(repr(v) for v in grasp.rpy)}"/>\n'
        f'  </joint>\n'
    )
    end = text.rfind("</robot>")
    if end < 0:
        raise MotionError(f"{source}: no </robot> in the URDF")
    text = text[:end] + extra + text[end:]
    digest = hashlib.sha256(text.encode()).hexdigest()[:20]
    path = cache_root() / "urdf" / f"held_{digest}.urdf"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    return path, link


def make_layers(pick: PickWorld) -> tuple[Layer, ...]:
    """The free layer, then one held layer per object and grasp, in world order."""
    world = pick.world
    free = replace(world, obstacles=world.obstacles + pick.pose_obstacles())
    layers = [Layer("", None, None, free)]
    model = parse_urdf(world.robot.urdf) if world.robot.urdf else None
    for movable in pick.movables:
        for grasp in movable.grasps:
            path, link = held_urdf(world, movable, grasp)
            hand_links: tuple[str, ...] = ()
            if model is not None:
                index = model.link_index(world.robot.hand)
                hand_links = tuple(model.root if i < 0 else model.links[i]
                                   for i in sorted(model.descendants(index)))
            ignore = world.robot.self_collision_ignore + tuple((link, h) for h in hand_links)
            robot = replace(world.robot, urdf=str(path), self_collision_ignore=ignore)
            held = replace(world, robot=robot,
                           obstacles=world.obstacles + pick.pose_obstacles(exclude=movable.name))
            layers.append(Layer(f"h{len(layers)}_", movable.name, grasp.name, held, link))
    return tuple(layers)


# --------------------------------------------------------------------------- grasps


@frozen
class GraspConfig:
    """The hand holding `object` at `pose` by `grasp`: configuration `q`, pre-grasp `pre`;
    `layer` is the held layer's index."""

    object: str
    pose: str
    grasp: str
    layer: int
    q: tuple[float, ...]
    pre: tuple[float, ...]


class _Ik:
    """pybullet's IK on the world's robot (DIRECT mode), with forward-kinematics checks."""

    def __init__(self, world: World) -> None:
        from motion.quiet import import_pybullet, silenced

        pybullet = import_pybullet()
        self.p = pybullet
        with silenced((1, 2)):
            self.client = pybullet.connect(pybullet.DIRECT)
        robot = world.robot
        quat = pybullet.getQuaternionFromEuler(robot.base.rpy)
        with silenced((1, 2)):
            self.body = pybullet.loadURDF(str(robot.urdf), robot.base.xyz, quat,
                                          useFixedBase=True, physicsClientId=self.client)
        count = pybullet.getNumJoints(self.body, physicsClientId=self.client)
        self.joints: list[int] = []
        self.hand = -1
        for j in range(count):
            info = pybullet.getJointInfo(self.body, j, physicsClientId=self.client)
            if info[2] != pybullet.JOINT_FIXED:
                self.joints.append(j)
            if info[12].decode() == robot.hand:
                self.hand = j
        if len(self.joints) != robot.dof or self.hand < 0:
            raise MotionError("internal: pybullet's joints do not match the world's robot")
        self.lower = np.asarray(robot.lower, dtype=float)
        self.upper = np.asarray(robot.upper, dtype=float)

    def set(self, q: np.ndarray) -> None:
        for j, value in zip(self.joints, q, strict=True):
            self.p.resetJointState(self.body, j, float(value), physicsClientId=self.client)

    def hand_pose(self) -> np.ndarray:
        state = self.p.getLinkState(self.body, self.hand, computeForwardKinematics=True,
                                    physicsClientId=self.client)
        mat = np.eye(4)
        mat[:3, :3] = np.asarray(self.p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        mat[:3, 3] = state[4]
        return mat

    def solve(self, target: np.ndarray, seed: np.ndarray, fixed: dict[int, float]
              ) -> np.ndarray | None:
        """A configuration within the limits whose hand frame is `target` (4x4), from `seed`."""
        pos = target[:3, 3].tolist()
        orn = matrix_quaternion(target[:3, :3])
        q = seed.copy()
        for _ in range(4):
            # plain IK (pybullet's null-space variant fails on the fingers' narrow ranges);
            # the limits are checked on the result
            self.set(q)
            values = self.p.calculateInverseKinematics(
                self.body, self.hand, pos, orn, maxNumIterations=200, residualThreshold=1e-7,
                physicsClientId=self.client)
            q = np.asarray(values, dtype=float)
            for k, v in fixed.items():
                q[k] = v
            self.set(q)
            got = self.hand_pose()
            dpos = float(np.linalg.norm(got[:3, 3] - target[:3, 3]))
            cos = (np.trace(got[:3, :3].T @ target[:3, :3]) - 1) / 2
            dang = float(np.arccos(np.clip(cos, -1.0, 1.0)))
            if dpos < 5e-4 and dang < 5e-3:
                inside = np.all(q >= self.lower - 1e-9) and np.all(q <= self.upper + 1e-9)
                return np.clip(q, self.lower, self.upper) if inside else None
        return None

    def close(self) -> None:
        self.p.disconnect(physicsClientId=self.client)


def grasp_configurations(pick: PickWorld, layers: tuple[Layer, ...],
                         checkers: list[Any], resolution: float
                         ) -> tuple[tuple[GraspConfig, ...], dict[str, int]]:
    """Every (object, pose, grasp) the robot can take: IK, then checks in both layers.
    Returns the configurations and counts of what was rejected, by reason."""
    world = pick.world
    ik = _Ik(world)
    rejected = {"ik": 0, "collision": 0, "pre_ik": 0, "approach": 0}
    fixed = {world.robot.joint_names.index(j): v for j, v in pick.gripper.fingers}
    start = start_configuration(world)
    rng = np.random.default_rng(world.roadmap.seed)
    seeds = [start] + [ik.lower + (ik.upper - ik.lower) * rng.random(len(start))
                       for _ in range(pick.gripper.ik_restarts - 1)]
    out: list[GraspConfig] = []
    free = checkers[0]
    try:
        for index, layer in enumerate(layers):
            if layer.object is None:
                continue
            movable = pick.movable(layer.object)
            grasp = next(g for g in movable.grasps if g.name == layer.grasp)
            held = checkers[index]
            hand_obj = transform(grasp.xyz, grasp.rpy)
            back = np.eye(4)
            back[:3, 3] = -np.asarray(grasp.approach) * pick.gripper.approach
            for pose in pick.poses_of(movable):
                own = pick.obstacle_name(movable, pose)
                target = pick.object_matrix(movable, pose) @ np.linalg.inv(hand_obj)
                found = _grasp_at(ik, target, target @ back, seeds, fixed, free, held, own,
                                  resolution, rejected)
                if found is not None:
                    q, pre = found
                    out.append(GraspConfig(movable.name, pose.name, grasp.name, index,
                                           tuple(float(v) for v in q),
                                           tuple(float(v) for v in pre)))
    finally:
        ik.close()
    return tuple(out), rejected


def _grasp_at(ik: _Ik, target: np.ndarray, pre_target: np.ndarray, seeds: list[np.ndarray],
              fixed: dict[int, float], free: Any, held: Any, own: str, resolution: float,
              rejected: dict[str, int]) -> tuple[np.ndarray, np.ndarray] | None:
    reason = "ik"
    for seed in seeds:
        q = ik.solve(target, seed, fixed)
        if q is None:
            continue
        c_free, c_held = free.contact(q), held.contact(q)
        if c_free.static or own in c_free.movable or c_held.static:
            reason = "collision"
            continue
        pre = ik.solve(pre_target, q, fixed)
        if pre is None or float(np.max(np.abs(pre - q))) > 1.0:
            reason = "pre_ik"
            continue
        e_free = free.edge_contacts(pre, q, resolution)
        e_held = held.edge_contacts(pre, q, resolution)
        if e_free.static or own in e_free.movable or e_held.static:
            reason = "approach"
            continue
        return q, pre
    rejected[reason] += 1
    return None


# --------------------------------------------------------------------------- roadmaps


@frozen
class LayerRoadmap:
    """One layer's roadmap: `roadmap` over its valid vertices; `base[i]` is the shared
    vertex id of its vertex `i`, `local[v]` the layer's id of shared vertex `v` (-1: the
    configuration is in collision in this layer)."""

    layer: Layer
    roadmap: Roadmap
    base: np.ndarray = field(compare=False, hash=False, repr=False)
    local: np.ndarray = field(compare=False, hash=False, repr=False)


@frozen
class LayeredRoadmap:
    layers: tuple[LayerRoadmap, ...]
    grasps: tuple[GraspConfig, ...]
    grasp_vertex: tuple[int, ...]  # shared vertex id of each grasp configuration
    pre_vertex: tuple[int, ...]
    rejected: tuple[tuple[str, int], ...]
    cache: str  # "hit", "built", "off"
    seconds: tuple[tuple[str, float], ...]


def _key(parts: list[Any]) -> str:
    digest = hashlib.sha256(source_digest(CODE_MODULES).encode())
    digest.update(json.dumps(parts, sort_keys=True, default=str).encode())
    return digest.hexdigest()


HELD_CHECKS = ("full", "attached")


def build_layers(pick: PickWorld, settings: Settings, *, backend: str = "fast",
                 use_cache: bool = True, progress: bool | None = None,
                 held_check: str = "attached") -> LayeredRoadmap:
    """The layered roadmap of a pick world (from the cache when it is there).

    `held_check`: how a held layer re-checks the shared roadmap. "attached" (the default):
    the held object alone, against the scene and against the arm; the robot's own contacts
    (with itself, the obstacles, the other objects) are the free layer's, which it shares.
    "full": the robot with the object attached, every link again. Both give the same layer
    (tests/test_pick.py compares them); benchmarks/kitchen.py measures the difference."""
    if held_check not in HELD_CHECKS:
        raise MotionError(f"unknown held_check {held_check!r} ({', '.join(HELD_CHECKS)})")
    from motion.checkers import make_checker
    from motion.roadmaps import cache

    seconds: dict[str, float] = {}
    with timing("layers", seconds):
        layers = make_layers(pick)
        free_world = layers[0].world
        base_key = cache.cache_key(free_world, settings, backend)
        key = _key([base_key, [lay.world.content_key() for lay in layers], pick.gripper,
                    [(m.name, m.grasps) for m in pick.movables], [p for p in pick.poses],
                    held_check])
    meta_path = cache_root() / "roadmaps" / f"pick_{key}.json"
    if use_cache and meta_path.is_file():
        t0 = time.perf_counter()
        found = _load(meta_path, layers, key)
        if found is not None:
            seconds["load"] = time.perf_counter() - t0
            return replace(found, seconds=tuple(seconds.items()))
    checkers: list[Any] = []
    try:
        with timing("checkers", seconds):
            checkers = [make_checker(lay.world, backend) for lay in layers]
        with timing("free_roadmap", seconds):
            base, _info = cache.load_or_build(free_world, lambda: make_checker(free_world, backend),
                                              settings, backend=backend, use_cache=use_cache,
                                              progress=progress)
        with timing("grasps", seconds):
            grasps, rejected = grasp_configurations(pick, layers, checkers, settings.resolution)
        with timing("seeds", seconds):
            free, grasp_vertex, pre_vertex = _augment(base, grasps, checkers[0], settings, progress)
        with timing("held_roadmaps", seconds):
            every = np.arange(free.num_vertices)
            out = [LayerRoadmap(layers[0], free, every, every)]
            for index in range(1, len(layers)):
                if held_check == "full":
                    out.append(_recheck(layers[index], free, checkers[index], settings, progress))
                else:
                    out.append(_recheck_attached(layers[index], free, settings, backend,
                                                 progress))
    finally:
        for checker in checkers:
            checker.close()
    result = LayeredRoadmap(tuple(out), grasps, grasp_vertex, pre_vertex,
                            tuple(sorted(rejected.items())), "built" if use_cache else "off",
                            tuple(seconds.items()))
    if use_cache:
        _save(meta_path, result, key)
    return result


def _augment(base: Roadmap, grasps: tuple[GraspConfig, ...], checker: Any, settings: Settings,
             progress: bool | None) -> tuple[Roadmap, tuple[int, ...], tuple[int, ...]]:
    """`base` with each grasp's pre-grasp and grasp configurations appended: grasp -
    pre-grasp, and pre-grasp to its `2 * neighbours` nearest roadmap vertices."""
    n = base.num_vertices
    seeds = []
    for g in grasps:
        seeds.append(g.pre)
        seeds.append(g.q)
    seeds_q = np.asarray(seeds, dtype=float).reshape(-1, base.dof)
    arrays = checker.contact_arrays(seeds_q) if len(seeds_q) else None
    vertices = np.vstack([base.vertices, seeds_q]) if len(seeds_q) else base.vertices
    # The new vertices' bit masks must use the base roadmap's name order.
    vlab = base.vertex_labels.copy()
    vmov = base.vertex_movable.copy()
    if arrays is not None:
        vlab = np.concatenate([vlab, _remask(arrays.labels, arrays.label_atoms, base.label_atoms)])
        vmov = np.concatenate([vmov, _remask(arrays.movable, arrays.movable_names,
                                             base.movable_names)])
    k = min(2 * settings.neighbours, n)
    new_edges: list[tuple[int, int]] = []
    grasp_vertex, pre_vertex = [], []
    for i in range(len(grasps)):
        pre, grasp = n + 2 * i, n + 2 * i + 1
        pre_vertex.append(pre)
        grasp_vertex.append(grasp)
        new_edges.append((pre, grasp))
        dist = np.linalg.norm(base.vertices - vertices[pre], axis=1)
        for j in np.argsort(dist, kind="stable")[:k]:
            new_edges.append((int(j), pre))
    edges = np.asarray(new_edges, dtype=np.int64).reshape(-1, 2)
    static, emov, echanges, _states = check_edges(checker, vertices, edges, vlab, vmov,
                                                  settings.resolution, progress)
    keep = ~static
    edges = np.vstack([base.edges, edges[keep]])
    roadmap = replace(
        base, vertices=np.ascontiguousarray(vertices), edges=edges,
        vertex_labels=vlab, vertex_movable=vmov,
        edge_movable=np.concatenate([base.edge_movable, emov[keep]]),
        edge_changes=np.concatenate([base.edge_changes,
                                     echanges[keep].astype(base.edge_changes.dtype)]),
    )
    return roadmap, tuple(grasp_vertex), tuple(pre_vertex)


def _remask(masks: np.ndarray, names: tuple[str, ...], order: tuple[str, ...]) -> np.ndarray:
    masks = np.asarray(masks, dtype=np.int64)
    out = np.zeros(len(masks), dtype=np.int64)
    for bit, name in enumerate(names):
        if name in order:
            out |= ((masks >> bit) & 1) << order.index(name)
    return out


def _recheck(layer: Layer, free: Roadmap, checker: Any, settings: Settings,
             progress: bool | None) -> LayerRoadmap:
    """The free roadmap's vertices and edges, checked again in `layer`."""
    arrays = checker.contact_arrays(free.vertices)
    valid = ~np.asarray(arrays.static, dtype=bool)
    base, local = _subset(free, valid)
    vertices = free.vertices[base]
    vlab = np.asarray(arrays.labels, dtype=np.int64)[base]
    vmov = np.asarray(arrays.movable, dtype=np.int64)[base]
    edges = local[free.edges]
    edges = edges[(edges >= 0).all(axis=1)] if len(edges) else edges.reshape(-1, 2)
    static, emov, echanges, states = check_edges(checker, vertices, edges, vlab, vmov,
                                                 settings.resolution, progress)
    return _layer_roadmap(layer, free, settings, valid, base, local, edges, vlab, vmov,
                          (static, emov, echanges, states), tuple(arrays.label_atoms),
                          tuple(arrays.movable_names))


def _subset(free: Roadmap, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The free roadmap's vertices still valid in a layer: their ids (`base`), and each free
    vertex's id in the layer (`local`, -1 where it is not valid)."""
    base = np.flatnonzero(valid)
    local = np.full(free.num_vertices, -1, dtype=np.int64)
    local[base] = np.arange(len(base))
    return base, local


def _layer_roadmap(layer: Layer, free: Roadmap, settings: Settings, valid: np.ndarray,
                   base: np.ndarray, local: np.ndarray, edges: np.ndarray, vlab: np.ndarray,
                   vmov: np.ndarray, checked: tuple[np.ndarray, np.ndarray, np.ndarray, int],
                   label_atoms: tuple[str, ...], names: tuple[str, ...]) -> LayerRoadmap:
    """A layer's roadmap from its vertex subset and its checked edges (`checked`: static,
    movable masks, label changes, states checked), the edges found static left out."""
    static, emov, echanges, states = checked
    keep = ~static
    stats = BuildStats(settings.planner, free.stats.backend, len(free.vertices),
                       int(np.count_nonzero(~valid)), len(edges), int(np.count_nonzero(static)),
                       states, ())
    start = int(local[free.start]) if local[free.start] >= 0 else 0
    roadmap = Roadmap(settings=settings, vertices=np.ascontiguousarray(free.vertices[base]),
                      edges=np.ascontiguousarray(edges[keep]), vertex_labels=vlab,
                      vertex_movable=vmov, edge_movable=emov[keep],
                      edge_changes=echanges[keep], label_atoms=label_atoms,
                      movable_names=names, stats=stats, start=start)
    return LayerRoadmap(layer, roadmap, base, local)


def _attached_only(layer: Layer) -> World:
    """The layer's world with collision geometry on the held object's link only (and no
    self-collision): the held object against the scene."""
    source = Path(layer.world.robot.urdf or "")
    text = source.read_text(encoding="utf-8")
    head, tail = text.split(f'<link name="{layer.held_link}">', 1)
    head = re.sub(r"<collision>.*?</collision>", "", head, flags=re.S)
    text = head + f'<link name="{layer.held_link}">' + tail
    digest = hashlib.sha256(text.encode()).hexdigest()[:20]
    path = cache_root() / "urdf" / f"attached_{digest}.urdf"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    robot = replace(layer.world.robot, urdf=str(path), self_collision=False)
    return replace(layer.world, robot=robot)


def _held_against_arm(layer: Layer) -> World:
    """The layer's robot alone (no obstacles) with every self-collision pair ignored but
    those of the held object's link: the held object against the arm."""
    model = parse_urdf(layer.world.robot.urdf or "")
    links = [model.root, *model.links]
    others = [name for name in links if name != layer.held_link]
    ignore = tuple((a, b) for i, a in enumerate(others) for b in others[i + 1:])
    robot = replace(layer.world.robot,
                    self_collision_ignore=layer.world.robot.self_collision_ignore + ignore)
    return replace(layer.world, robot=robot, obstacles=(), objects=(), labels=())


def _recheck_attached(layer: Layer, free: Roadmap, settings: Settings, backend: str,
                      progress: bool | None) -> LayerRoadmap:
    """The free roadmap re-checked for the held object alone: against the scene, and against
    the arm (the robot's own pairs and its contacts with the scene are the free layer's)."""
    from motion.checkers import make_checker

    checker = make_checker(_attached_only(layer), backend)
    arm = make_checker(_held_against_arm(layer), backend)
    try:
        arrays = checker.contact_arrays(free.vertices)
        names = tuple(arrays.movable_names)
        valid = ~(np.asarray(arrays.static, dtype=bool)
                  | np.asarray(arm.contact_arrays(free.vertices).static, dtype=bool))
        base, local = _subset(free, valid)
        vertices = free.vertices[base]
        vlab = np.asarray(arrays.labels, dtype=np.int64)[base]
        vmov = (np.asarray(arrays.movable, dtype=np.int64)
                | _remask(free.vertex_movable, free.movable_names, names))[base]
        keep_v = (local[free.edges] >= 0).all(axis=1)
        edges = local[free.edges[keep_v]]
        robot_emov = _remask(free.edge_movable[keep_v], free.movable_names, names)
        static, emov, echanges, states = check_edges(checker, vertices, edges, vlab, vmov,
                                                     settings.resolution, progress)
        zero = np.zeros(len(vertices), dtype=np.int64)
        arm_static, _mov, _chg, _n = check_edges(arm, vertices, edges, zero, zero,
                                                 settings.resolution, progress)
        static = static | arm_static
    finally:
        checker.close()
        arm.close()
    return _layer_roadmap(layer, free, settings, valid, base, local, edges, vlab, vmov,
                          (static, emov | robot_emov, echanges, states),
                          tuple(arrays.label_atoms), names)


# --------------------------------------------------------------------------- cache


def _save(meta_path: Path, layered: LayeredRoadmap, key: str) -> None:
    from motion.roadmaps import cache

    try:
        names = []
        for index, lr in enumerate(layered.layers):
            sub = hashlib.sha256(f"{key}/{index}".encode()).hexdigest()
            cache.save(lr.roadmap, sub)
            names.append(sub)
        meta = {
            "key": key,
            "roadmaps": names,
            "grasps": [[g.object, g.pose, g.grasp, g.layer, list(g.q), list(g.pre)]
                       for g in layered.grasps],
            "grasp_vertex": list(layered.grasp_vertex),
            "pre_vertex": list(layered.pre_vertex),
            "bases": [lr.base.tolist() for lr in layered.layers],
            "rejected": dict(layered.rejected),
        }
        tmp = meta_path.with_name(f".{meta_path.name}.tmp")
        tmp.write_text(json.dumps(meta), encoding="utf-8")
        tmp.replace(meta_path)
    except OSError as error:
        cache.warn(f"cannot write the pick-and-place cache: {error}")


def _load(meta_path: Path, layers: tuple[Layer, ...], key: str) -> LayeredRoadmap | None:
    from motion.roadmaps import cache

    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
        if meta.get("key") != key or len(meta["roadmaps"]) != len(layers):
            return None
        out = []
        total = None
        for layer, sub, base in zip(layers, meta["roadmaps"], meta["bases"], strict=True):
            roadmap = cache.load(sub)
            if roadmap is None:
                return None
            base_arr = np.asarray(base, dtype=np.int64)
            if total is None:
                total = roadmap.num_vertices
            local = np.full(total, -1, dtype=np.int64)
            local[base_arr] = np.arange(len(base_arr))
            out.append(LayerRoadmap(layer, roadmap, base_arr, local))
        grasps = tuple(GraspConfig(o, p, g, int(la), tuple(q), tuple(pre))
                       for o, p, g, la, q, pre in meta["grasps"])
        return LayeredRoadmap(tuple(out), grasps, tuple(meta["grasp_vertex"]),
                              tuple(meta["pre_vertex"]), tuple(sorted(meta["rejected"].items())),
                              "hit", ())
    except (OSError, ValueError, KeyError, TypeError, cache.CorruptCache) as error:
        cache.warn(f"the pick-and-place cache {meta_path} is unusable ({error}); rebuilding it")
        return None


__all__ = ["GraspConfig", "Layer", "LayerRoadmap", "LayeredRoadmap", "build_layers",
           "grasp_configurations", "held_urdf", "make_layers"]
