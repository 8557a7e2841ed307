"""Pictures of a trajectory: a GIF (or PNG frames) from pybullet's headless TinyRenderer, or
pybullet's GUI window.

`render_gif(traj, world, path)` places the world in a private pybullet client (DIRECT mode,
`ER_TINY_RENDERER`, no display needed): static obstacles in grey, movable-state obstacles
(doors) in brown while their `present_while` formula holds in the robot's current situation
(they vanish once open), objects as boxes (labeled buttons in blue, turning yellow while the
hand touches them, i.e. while their label holds; unlabeled objects in light grey) and the arm
in orange, moving along the trajectory. The camera looks at the bounding box of the
obstacles, the objects and the robot's reach (ground slabs below the base are drawn but not
framed), from the side the touchable faces look to, slightly above.

Situations: the plan is executed with the theory (`theory=` or, when the trajectory names a
readable theory file, that file); without a theory every obstacle is drawn all the time.
Frames are spread evenly along the joint-space path (at most `max_frames`, one every
`FRAME_STEP` radians of the largest joint move otherwise; see `frame_plan`).

`show_gui(traj, world)` plays the same scene in pybullet's GUI where a display exists.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sitcalc.errors import CpmpError, MotionError
from sitcalc.frozen import frozen
from sitcalc.theory import Theory

from .geometry import LabelFunctions
from .quiet import import_pybullet, silenced
from .robot import Kinematics, matrix_quaternion, robot_urdf_path, rpy_matrix
from .trajectory import Trajectory
from .world import Obstacle, Shape, World

FRAME_STEP = 0.04  # radians of the largest joint move between frames (before max_frames)
FOV = 50.0

GREY = (0.62, 0.62, 0.65, 1.0)
FLOOR = (0.82, 0.84, 0.80, 1.0)
DOOR = (0.55, 0.35, 0.18, 1.0)
BUTTON = (0.15, 0.35, 0.85, 1.0)
PRESSED = (1.0, 0.85, 0.05, 1.0)
OBJECT = (0.85, 0.85, 0.85, 1.0)
ARM = (0.95, 0.5, 0.1, 1.0)
HAND = (0.85, 0.15, 0.1, 1.0)
AWAY = (0.0, 0.0, -1000.0)  # where hidden bodies go


@frozen
class FramePlan:
    """The configurations of the frames: `qs[f]` lies on segment `segment[f]` (waypoint
    `segment[f]` to `segment[f] + 1`, -1 for a single-waypoint trajectory) at fraction
    `t[f]`; `situation[f]` is the robot's situation index there."""

    qs: np.ndarray
    segment: np.ndarray
    t: np.ndarray
    situation: np.ndarray

    def __len__(self) -> int:
        return len(self.qs)


def waypoint_situations(traj: Trajectory) -> list[int]:
    """The situation index of each waypoint: step 0 in s0; a waypoint of step k in s(k-1) up
    to the step's transition and in s(k) after it (motion/trajectory.py)."""
    after = {step: j for step, _i, j in traj.transitions}
    n = len(traj.plan)
    out = []
    for index, w in enumerate(traj.waypoints):
        if w.step <= 0:
            out.append(0)
        elif w.step > n:
            out.append(n)
        elif w.step in after and index >= after[w.step]:
            out.append(w.step)
        else:
            out.append(w.step - 1)
    return out


def frame_plan(traj: Trajectory, max_frames: int = 300) -> FramePlan:
    """Frames evenly spaced along the path: `ceil(length / FRAME_STEP) + 1` of them (the
    length is the sum over segments of the largest joint move), at most `max_frames`, at
    least 2 (1 for a trajectory that does not move). First and last waypoint included."""
    if max_frames < 1:
        raise MotionError(f"max_frames must be at least 1, not {max_frames}")
    if not traj.waypoints:
        raise MotionError("the trajectory has no waypoints to render")
    q = np.array([w.q for w in traj.waypoints], dtype=float)
    sits = waypoint_situations(traj)
    transition_segments = {i for _s, i, _j in traj.transitions}
    lengths = np.max(np.abs(np.diff(q, axis=0)), axis=1) if len(q) > 1 else np.zeros(0)
    total = float(lengths.sum())
    if total <= 0:
        return FramePlan(q[:1].copy(), np.array([-1]), np.zeros(1), np.array([sits[-1]]))
    count = min(max_frames, max(2, math.ceil(total / FRAME_STEP) + 1))
    if count == 1:
        return FramePlan(q[:1].copy(), np.array([-1]), np.zeros(1), np.array([sits[0]]))
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    along = np.linspace(0.0, total, count)
    qs = np.empty((count, q.shape[1]))
    segment = np.empty(count, dtype=np.int64)
    ts = np.empty(count)
    situation = np.empty(count, dtype=np.int64)
    for f, s in enumerate(along):
        i = int(np.searchsorted(cumulative, s, side="right") - 1)
        i = min(max(i, 0), len(lengths) - 1)
        while i < len(lengths) - 1 and lengths[i] == 0:
            i += 1
        t = 0.0 if lengths[i] == 0 else min(max((s - cumulative[i]) / lengths[i], 0.0), 1.0)
        qs[f] = q[i] + t * (q[i + 1] - q[i])
        segment[f] = i
        ts[f] = t
        if i in transition_segments and t < 1.0:
            # before the label change: the situation before the step's action
            situation[f] = min(max(traj.waypoints[i + 1].step - 1, 0), len(traj.plan))
        else:
            situation[f] = sits[i + 1]
    return FramePlan(qs, segment, ts, situation)


# --------------------------------------------------------------------------- situations


def _load_theory(traj: Trajectory, theory: Theory | None) -> Theory | None:
    if theory is not None:
        return theory
    if traj.theory and Path(traj.theory).is_file():
        try:
            import sitcalc

            return sitcalc.load(traj.theory)
        except CpmpError:
            return None
    return None


def present_obstacles(
    traj: Trajectory, world: World, theory: Theory | None
) -> list[frozenset[str]]:
    """Per situation s0..sn, the movable-state obstacles present (all of them without a
    theory, or when the plan does not execute)."""
    everything = frozenset(world.movable_names)
    n = len(traj.plan)
    theory = _load_theory(traj, theory)
    if theory is None or not world.movable_obstacles:
        return [everything] * (n + 1)
    from sitcalc.evaluate import execute, holds

    from .validate import obstacle_conditions

    try:
        conditions = obstacle_conditions(theory, world)
        run = execute(theory, list(traj.plan))
    except CpmpError:
        return [everything] * (n + 1)
    if not run.ok:
        return [everything] * (n + 1)
    return [
        frozenset(name for name, phi in conditions.items() if holds(theory, phi, state))  # type: ignore[arg-type]
        for state in run.states
    ]


# --------------------------------------------------------------------------- the scene


def _box_bounds(shape: Shape, xyz: Sequence[float], rpy: Sequence[float]) -> np.ndarray:
    """(2, 3) world AABB of a shape (meshes: a 1 m cube guess unless loadable)."""
    rot = rpy_matrix(rpy)
    if shape.kind == "box":
        half = np.asarray(shape.size) / 2
    elif shape.kind == "sphere":
        half = np.full(3, shape.radius)
        rot = np.eye(3)
    elif shape.kind == "cylinder":
        half = np.array([shape.radius, shape.radius, shape.length / 2])
    else:
        try:
            from .robot import load_mesh

            vertices, _ = load_mesh(shape.mesh or "")
            vertices = vertices * np.asarray(shape.scale)
            pts = vertices @ rot.T + np.asarray(xyz)
            return np.array([pts.min(axis=0), pts.max(axis=0)])
        except (CpmpError, OSError, ValueError):
            half = np.full(3, 0.5)
    extent = np.abs(rot) @ half
    centre = np.asarray(xyz, dtype=float)
    return np.array([centre - extent, centre + extent])


def scene_bounds(world: World, samples: int = 256, seed: int = 0) -> np.ndarray:
    """(2, 3) box around the obstacles, the objects and the robot's reach (link origins at
    random configurations); slabs entirely below the robot's base (floors) do not count."""
    kin = Kinematics(world.robot)
    rng = np.random.default_rng(seed)
    lower = np.asarray(world.robot.lower)
    upper = np.asarray(world.robot.upper)
    qs = lower + rng.random((samples, len(lower))) * (upper - lower)
    frames = kin.link_transforms(qs)
    points = [frames[:, :, :3, 3].reshape(-1, 3), kin.hand_points(qs)]
    base_z = world.robot.base.xyz[2]
    for obstacle in world.obstacles:
        box = _box_bounds(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy)
        if box[1, 2] <= base_z + 1e-3:
            continue  # the floor
        points.append(box)
    for obj in world.objects:
        points.append(_box_bounds(Shape("box", size=obj.size), obj.pose.xyz, obj.pose.rpy))
    allpts = np.concatenate(points, axis=0)
    return np.array([allpts.min(axis=0), allpts.max(axis=0)])


def _segment_hits_box(a: np.ndarray, b: np.ndarray, box: np.ndarray) -> bool:
    """Whether the segment a-b meets the axis-aligned box (slab test)."""
    d = b - a
    t0, t1 = 0.0, 1.0
    for k in range(3):
        if abs(d[k]) < 1e-12:
            if a[k] < box[0, k] or a[k] > box[1, k]:
                return False
            continue
        lo = (box[0, k] - a[k]) / d[k]
        hi = (box[1, k] - a[k]) / d[k]
        if lo > hi:
            lo, hi = hi, lo
        t0, t1 = max(t0, lo), min(t1, hi)
        if t0 > t1:
            return False
    return True


def camera(world: World, size: tuple[int, int]) -> tuple[list[float], list[float]]:
    """View and projection matrices framing `scene_bounds` (see the module docstring): from
    the side the objects' touchable faces look to, 28 degrees above the horizon, or higher
    (up to 85 degrees) until no obstacle hides the robot's shoulder and start hand point."""
    p = import_pybullet()
    bounds = scene_bounds(world)
    target = bounds.mean(axis=0)
    radius = float(np.linalg.norm(bounds[1] - bounds[0])) / 2
    direction = np.array([-1.0, -0.6, 0.0])
    if world.objects:
        normals = np.mean([np.asarray(o.normal, dtype=float) for o in world.objects], axis=0)
        if np.linalg.norm(normals[:2]) > 1e-6:
            side = np.array([-normals[1], normals[0], 0.0])
            direction = normals / np.linalg.norm(normals) + 0.5 * side / np.linalg.norm(side)
    direction[2] = 0.0
    if np.linalg.norm(direction) < 1e-9:
        direction = np.array([-1.0, -0.6, 0.0])
    direction = direction / np.linalg.norm(direction)
    aspect = size[0] / size[1]
    half_fov = math.radians(FOV) / 2
    fit = min(half_fov, math.atan(math.tan(half_fov) * aspect))
    distance = 0.95 * radius / math.tan(fit)
    kin = Kinematics(world.robot)
    from .roadmap import start_configuration

    start = start_configuration(world)[None, :]
    frames = kin.link_transforms(start)[0]
    looks = [frames[min(2, len(frames) - 1), :3, 3], kin.hand_points(start)[0]]
    boxes = [
        _box_bounds(o.shape, o.pose.xyz, o.pose.rpy)
        for o in world.obstacles
        if _box_bounds(o.shape, o.pose.xyz, o.pose.rpy)[1, 2] > world.robot.base.xyz[2] + 1e-3
    ]
    eye = target
    for elevation in (28, 40, 55, 70, 85):
        e = math.radians(elevation)
        eye = target + (direction * math.cos(e) + np.array([0.0, 0.0, math.sin(e)])) * distance
        if not any(_segment_hits_box(eye, look, box) for look in looks for box in boxes):
            break
    view = p.computeViewMatrix(eye.tolist(), target.tolist(), [0.0, 0.0, 1.0])
    projection = p.computeProjectionMatrixFOV(
        FOV, aspect, max(distance - 3 * radius, 0.01), distance + 3 * radius
    )
    return list(view), list(projection)


class _Scene:
    """The world in one pybullet client, drawn for a given configuration and situation."""

    def __init__(self, world: World, mode: str = "direct") -> None:
        self.p = import_pybullet()
        p = self.p
        self.world = world
        with silenced((1, 2)):
            self.client = p.connect(p.GUI if mode == "gui" else p.DIRECT)
        if self.client < 0:
            raise MotionError(f"pybullet cannot open a {mode.upper()} client")
        try:
            self._load()
        except Exception:
            self.close()
            raise

    def _load(self) -> None:
        p = self.p
        cid = self.client
        robot = self.world.robot
        self.kin = Kinematics(robot)
        with silenced((1, 2)):
            self.robot = p.loadURDF(
                str(robot_urdf_path(robot)),
                basePosition=robot.base.xyz,
                baseOrientation=matrix_quaternion(rpy_matrix(robot.base.rpy)),
                useFixedBase=True,
                flags=p.URDF_USE_IMPLICIT_CYLINDER,
                physicsClientId=cid,
            )
        if self.robot < 0:
            raise MotionError("pybullet cannot load the robot's URDF for rendering")
        self.joint_ids = list(self.kin.model.movable)
        hand_links = self.kin.hand_links
        for link in range(-1, p.getNumJoints(self.robot, physicsClientId=cid)):
            colour = HAND if link in hand_links else ARM
            p.changeVisualShape(self.robot, link, rgbaColor=colour, physicsClientId=cid)
        self.movable: dict[str, tuple[int, Obstacle]] = {}
        base_z = robot.base.xyz[2]
        for obstacle in self.world.obstacles:
            box = _box_bounds(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy)
            colour = DOOR if obstacle.movable else FLOOR if box[1, 2] <= base_z + 1e-3 else GREY
            body = self._body(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy, colour)
            if obstacle.movable:
                self.movable[obstacle.name] = (body, obstacle)
        labeled = {la.object: la.atom for la in self.world.labels if la.kind == "hand_near"}
        self.buttons: dict[str, tuple[int, int]] = {}  # atom -> (body, label column)
        atoms = self.world.label_atoms
        for obj in self.world.objects:
            atom = labeled.get(obj.name)
            colour = BUTTON if atom is not None else OBJECT
            body = self._body(Shape("box", size=obj.size), obj.pose.xyz, obj.pose.rpy, colour)
            if atom is not None:
                self.buttons[atom] = (body, atoms.index(atom))
        self.labels = LabelFunctions(self.world)
        self.shown: dict[str, bool] = {name: True for name in self.movable}
        self.lit: dict[str, bool] = {atom: False for atom in self.buttons}

    def _body(
        self, shape: Shape, xyz: Sequence[float], rpy: Sequence[float], colour: tuple[float, ...]
    ) -> int:
        p = self.p
        cid = self.client
        if shape.kind == "box":
            vis = p.createVisualShape(
                p.GEOM_BOX,
                halfExtents=[s / 2 for s in shape.size],
                rgbaColor=colour,
                physicsClientId=cid,
            )
        elif shape.kind == "sphere":
            vis = p.createVisualShape(
                p.GEOM_SPHERE, radius=shape.radius, rgbaColor=colour, physicsClientId=cid
            )
        elif shape.kind == "cylinder":
            vis = p.createVisualShape(
                p.GEOM_CYLINDER,
                radius=shape.radius,
                length=shape.length,
                rgbaColor=colour,
                physicsClientId=cid,
            )
        else:
            with silenced((1, 2)):
                vis = p.createVisualShape(
                    p.GEOM_MESH,
                    fileName=shape.mesh,
                    meshScale=list(shape.scale),
                    rgbaColor=colour,
                    physicsClientId=cid,
                )
        if vis < 0:
            raise MotionError(f"pybullet cannot create a {shape.kind} visual shape")
        return p.createMultiBody(
            baseMass=0.0,
            baseVisualShapeIndex=vis,
            basePosition=list(xyz),
            baseOrientation=matrix_quaternion(rpy_matrix(rpy)),
            physicsClientId=cid,
        )

    def pose(self, q: np.ndarray, present: frozenset[str]) -> None:
        """Put the arm at `q`, show the movable obstacles in `present`, light the buttons
        whose label holds."""
        p = self.p
        cid = self.client
        for value, joint in zip(np.asarray(q, dtype=float).tolist(), self.joint_ids, strict=True):
            p.resetJointState(self.robot, joint, value, physicsClientId=cid)
        for name, (body, obstacle) in self.movable.items():
            show = name in present
            if show != self.shown[name]:
                xyz = obstacle.pose.xyz if show else AWAY
                p.resetBasePositionAndOrientation(
                    body,
                    xyz,
                    matrix_quaternion(rpy_matrix(obstacle.pose.rpy)),
                    physicsClientId=cid,
                )
                self.shown[name] = show
        truth = self.labels.truth(self.kin.hand_points(np.asarray(q, dtype=float)[None, :]))[0]
        for atom, (body, column) in self.buttons.items():
            lit = bool(truth[column])
            if lit != self.lit[atom]:
                p.changeVisualShape(
                    body, -1, rgbaColor=PRESSED if lit else BUTTON, physicsClientId=cid
                )
                self.lit[atom] = lit

    def image(
        self, size: tuple[int, int], view: list[float], projection: list[float]
    ) -> np.ndarray:
        p = self.p
        width, height = size
        result = p.getCameraImage(
            width,
            height,
            view,
            projection,
            renderer=p.ER_TINY_RENDERER,
            shadow=0,
            lightDirection=[-0.4, -0.6, 1.0],
            physicsClientId=self.client,
        )
        rgba = np.reshape(np.asarray(result[2], dtype=np.uint8), (height, width, 4))
        return rgba[:, :, :3].copy()

    def close(self) -> None:
        if self.client >= 0:
            try:
                self.p.disconnect(physicsClientId=self.client)
            except Exception:  # noqa: BLE001 - already gone
                pass
            self.client = -1


# --------------------------------------------------------------------------- output


def _targets(path: Path | str) -> tuple[str, Path]:
    """("gif", file) or ("png", pattern) for an output path (module docstring)."""
    text = str(path)
    if text.endswith(("/", os.sep)) or (Path(text).is_dir() and not text.endswith(".gif")):
        return "png", Path(text) / "frame_%04d.png"
    if text.lower().endswith(".png"):
        target = Path(text)
        if "%" in target.name:
            return "png", target
        return "png", target.with_name(f"{target.stem}_%04d.png")
    return "gif", Path(text)


def render_frames(
    traj: Trajectory,
    world: World,
    *,
    size: tuple[int, int] = (480, 360),
    max_frames: int = 300,
    theory: Theory | None = None,
) -> list[np.ndarray]:
    """The frames (H, W, 3 uint8) of the trajectory (see the module docstring)."""
    if size[0] < 16 or size[1] < 16:
        raise MotionError(f"the image size must be at least 16x16, not {size[0]}x{size[1]}")
    if len(traj.joint_names) and len(traj.joint_names) != world.robot.dof:
        raise MotionError(
            f"the trajectory has {len(traj.joint_names)} joints, the world's robot "
            f"{world.robot.dof}"
        )
    plan = frame_plan(traj, max_frames)
    present = present_obstacles(traj, world, theory)
    scene = _Scene(world)
    try:
        view, projection = camera(world, size)
        frames = []
        for f in range(len(plan)):
            scene.pose(plan.qs[f], present[int(plan.situation[f])])
            frames.append(scene.image(size, view, projection))
        return frames
    finally:
        scene.close()


def render_gif(
    traj: Trajectory,
    world: World,
    path: str | Path,
    *,
    fps: int = 15,
    size: tuple[int, int] = (480, 360),
    max_frames: int = 300,
    theory: Theory | None = None,
) -> Path:
    """Write the trajectory as a GIF (or PNG frames when `path` ends with '/' or '.png');
    returns the GIF's path or the directory holding the frames."""
    if fps < 1:
        raise MotionError(f"fps must be at least 1, not {fps}")
    kind, target = _targets(path)
    frames = render_frames(traj, world, size=size, max_frames=max_frames, theory=theory)
    from PIL import Image

    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        if kind == "png":
            for index, frame in enumerate(frames):
                Image.fromarray(frame).save(str(target) % index)
            return target.parent
        images = [Image.fromarray(frame) for frame in frames]
        images[0].save(
            target,
            save_all=True,
            append_images=images[1:],
            duration=max(int(round(1000 / fps)), 20),
            loop=0,
            optimize=False,
        )
    except OSError as exc:
        raise MotionError(f"cannot write {str(target)!r}: {exc.strerror or exc}") from None
    return target


def has_display() -> bool:
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def show_gui(
    traj: Trajectory,
    world: World,
    *,
    theory: Theory | None = None,
    speed: float = 1.0,
    loop: bool = False,
) -> None:
    """Play the trajectory in pybullet's GUI window (until the window is closed when `loop`,
    else once, leaving the window open until it is closed)."""
    if not has_display():
        raise MotionError(
            "--gui needs a display, but DISPLAY is not set; use --render OUT.gif to write "
            "a GIF instead"
        )
    plan = frame_plan(traj, max_frames=100000)
    present = present_obstacles(traj, world, theory)
    scene = _Scene(world, mode="gui")
    p = scene.p
    try:
        bounds = scene_bounds(world)
        target = bounds.mean(axis=0)
        radius = float(np.linalg.norm(bounds[1] - bounds[0])) / 2
        p.resetDebugVisualizerCamera(
            2.2 * radius, -60, -25, target.tolist(), physicsClientId=scene.client
        )
        delay = FRAME_STEP / max(speed, 1e-3)
        while True:
            for f in range(len(plan)):
                if not p.isConnected(scene.client):
                    return
                scene.pose(plan.qs[f], present[int(plan.situation[f])])
                time.sleep(delay)
            if not loop:
                break
        while p.isConnected(scene.client):
            time.sleep(0.1)
    finally:
        scene.close()
