"""Pictures of a plan: a GIF (or PNG frames) from pybullet's headless TinyRenderer, or
pybullet's GUI window.

`render_gif(traj, world, path)` draws the world in a private pybullet client (DIRECT mode,
`ER_TINY_RENDERER`, no display needed): static obstacles in grey, movable-state obstacles
(doors) in brown while their `present_while` formula holds in the robot's current situation
(they vanish once open), objects as boxes (labeled buttons in blue, turning yellow while the
hand touches them, i.e. while their label holds; unlabeled objects in light grey) and the arm
in orange with a red hand, moving along the trajectory.

What a frame explains (`annotate=True`, the default):

* a caption bar above the scene: the plan step and its action (`step 5/17  push(unlock)`,
  `start` before the first action), the shared atoms true at the frame (`touching(unlock)`),
  the world's name and a progress bar over the steps;
* a name tag on every object, every movable obstacle (`d1`, `d1 (absent)` once it is gone)
  and every `hand_in` region (at the middle of its box, clipped to the framed space); a tag
  turns yellow while its label holds.

Frames (`frame_plan`): one at the start, then along every segment of the path
`ceil(move / FRAME_STEP)` of them (`move` the segment's largest joint move; at least one per
segment that moves), the step size growing until at most `max_frames` distinct frames are
drawn. The frame at each label change (the end of a step's transition, where a touch begins
or ends) is held for `HOLD` frames of the animation, so every touch is seen; a step that does
not move the robot (opening a door by a theory action alone) gets a held frame of its own;
the start is held `START_HOLD` frames, the end `END_HOLD`. A held frame is drawn once: in a
GIF it is one image with a longer duration.

The camera looks from the side the objects' touchable faces look to (turned 15 degrees sideways,
so that the arm hides less of what it touches), 35 degrees above the horizon or higher until no
static obstacle hides the shoulder or the hand along the plan, and is fitted to the robot's
reach along the plan (its links at every frame), the objects and the movable obstacles:
they fill the picture up to a margin. Static obstacles (floors, walls) are drawn but not
framed.

Speed: the static scene (everything but the arm) is drawn once per set of present obstacles,
with the buttons plain and lit (a lit button's pixels are taken from the lit drawing); each
frame draws the arm alone, in the window of the picture its links' bounding boxes project
to, and puts its pixels in front of the scene's by their depth. Without shadows this is the
picture a full drawing gives. Captions and tags are drawn once per text and pasted; the GIF
is quantized to one palette.

Situations: the plan is executed with the theory (`theory=` or, when the trajectory names a
readable theory file, that file); without a theory every obstacle is drawn all the time.

`show_gui(traj, world)` plays the same scene in pybullet's GUI where a display exists.
"""

from __future__ import annotations

import functools
import io
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sitcalc.errors import CpmpError
from sitcalc.frozen import frozen
from sitcalc.theory import Theory

from .errors import MotionError
from .geometry import LabelFunctions
from .quiet import import_pybullet, silenced
from .robot import Kinematics, matrix_quaternion, robot_urdf_path, rpy_matrix
from .trajectory import Trajectory
from .world import Obstacle, Shape, World

SIZE = (800, 600)  # the picture, caption bar included
FPS = 20
FRAME_STEP = 0.12  # radians of the largest joint move between frames (before max_frames)
MAX_FRAMES = 300  # distinct frames drawn at most (held frames count once)
HOLD = 10  # animation frames the frame at a label change (or of a still step) lasts
START_HOLD = 15
END_HOLD = 40
FOV = 45.0  # vertical field of view, degrees
SIDE_ANGLE = 15.0  # degrees the camera turns sideways from the objects' faces
ELEVATIONS = (35, 45, 55, 70, 85)  # degrees above the horizon, tried in turn
AZIMUTHS = (0, 30, -30, 60, -60, 90, -90, 135, -135, 180)  # degrees turned, tried in turn
MARGIN = 0.04  # of the picture's width and height, on each side, around the framed points

GREY = (0.62, 0.62, 0.65, 1.0)
FLOOR = (0.82, 0.84, 0.80, 1.0)
DOOR = (0.55, 0.35, 0.18, 1.0)
BUTTON = (0.15, 0.35, 0.85, 1.0)
PRESSED = (1.0, 0.85, 0.05, 1.0)
OBJECT = (0.85, 0.85, 0.85, 1.0)
ARM = (0.95, 0.5, 0.1, 1.0)
HAND = (0.85, 0.15, 0.1, 1.0)
AWAY = (0.0, 0.0, -1000.0)  # where hidden bodies go
LIGHT = [-0.4, -0.6, 1.0]

# the annotations (8-bit RGB)
BAR = (34, 38, 46)
BAR_TEXT = (255, 255, 255)
BAR_DIM = (178, 190, 204)
PROGRESS = (255, 217, 13)
TAG = (255, 255, 255)
TAG_LIT = (255, 217, 13)
TAG_GONE = (196, 196, 196)
TAG_REGION = (214, 232, 250)
TAG_TEXT = (20, 20, 24)
TAG_EDGE = (60, 60, 70)


@frozen
class FramePlan:
    """The distinct frames of an animation: frame `f` shows configuration `qs[f]`, on segment
    `segment[f]` (waypoint `segment[f]` to `segment[f] + 1`; -1 for the start) at fraction
    `t[f]`, in situation `situation[f]`, during plan step `step[f]` (0 before the first
    action, `len(plan) + 1` after the last), and lasts `hold[f]` frames of the animation."""

    qs: np.ndarray
    segment: np.ndarray
    t: np.ndarray
    situation: np.ndarray
    step: np.ndarray
    hold: np.ndarray

    def __len__(self) -> int:
        return len(self.qs)

    @property
    def frames(self) -> int:
        """Frames of the animation (held frames counted as often as they show)."""
        return int(self.hold.sum())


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


def _segment_counts(lengths: np.ndarray, moving: list[int], size: float) -> list[int]:
    return [max(1, math.ceil(float(lengths[i]) / size - 1e-9)) for i in moving]


def frame_plan(
    traj: Trajectory,
    max_frames: int = MAX_FRAMES,
    *,
    frame_step: float = FRAME_STEP,
    hold: int = HOLD,
    start_hold: int = START_HOLD,
    end_hold: int = END_HOLD,
) -> FramePlan:
    """The frames of the trajectory (module docstring). At most `max_frames` distinct frames,
    except that the start, every segment that moves and every step get one each."""
    if max_frames < 1:
        raise MotionError(f"max_frames must be at least 1, not {max_frames}")
    if frame_step <= 0:
        raise MotionError(f"frame_step must be positive, not {frame_step}")
    if min(hold, start_hold, end_hold) < 1:
        raise MotionError("hold counts must be at least 1")
    if not traj.waypoints:
        raise MotionError("the trajectory has no waypoints to render")
    waypoints = traj.waypoints
    q = np.array([w.q for w in waypoints], dtype=float)
    n = len(traj.plan)
    sits = waypoint_situations(traj)
    transition_of_segment = {i: step for step, i, _j in traj.transitions}
    arrivals = {j for _step, _i, j in traj.transitions}
    with_transition = {step for step, _i, _j in traj.transitions}
    last_of_step: dict[int, int] = {}
    for index, w in enumerate(waypoints):
        last_of_step[w.step] = index

    def held_at(j: int) -> bool:
        """Whether the frame at waypoint j is held: a label change, or the end of a step
        that changes no label."""
        if j in arrivals:
            return True
        step = waypoints[j].step
        return 1 <= step <= n and step not in with_transition and last_of_step[step] == j

    lengths = np.max(np.abs(np.diff(q, axis=0)), axis=1) if len(q) > 1 else np.zeros(0)
    moving = [i for i in range(len(lengths)) if lengths[i] > 0 or held_at(i + 1)]
    moving_set = set(moving)
    still_steps = set(range(1, n + 1)) - {w.step for w in waypoints[1:]}
    if waypoints[0].step >= 1:
        still_steps.discard(waypoints[0].step)
    budget = max(max_frames - 1 - len(still_steps), len(moving))
    size = frame_step
    counts = _segment_counts(lengths, moving, size)
    while sum(counts) > budget:
        size *= 1.05
        counts = _segment_counts(lengths, moving, size)
    count_of = dict(zip(moving, counts, strict=True))

    qs: list[np.ndarray] = [q[0]]
    segment, ts, situation, steps, holds = [-1], [0.0], [sits[0]], [waypoints[0].step], [start_hold]
    done = max(waypoints[0].step, 0)

    def still(upto: int) -> None:
        """Held frames for the steps after `done` up to `upto` that do not move the robot."""
        for s in range(done + 1, min(upto, n) + 1):
            if s in still_steps:
                qs.append(qs[-1])
                segment.append(segment[-1])
                ts.append(1.0)
                situation.append(s)
                steps.append(s)
                holds.append(hold)

    for i in range(len(lengths)):
        k = waypoints[i + 1].step
        if k > done:
            still(k - 1)
            done = k
        if i not in moving_set:
            continue
        c = count_of[i]
        for m in range(1, c + 1):
            t = m / c
            qs.append(q[i] + t * (q[i + 1] - q[i]))
            segment.append(i)
            ts.append(t)
            if i in transition_of_segment and t < 1.0:
                # before the label change: the situation before the step's action
                situation.append(min(max(waypoints[i + 1].step - 1, 0), n))
            else:
                situation.append(sits[i + 1])
            steps.append(k)
            holds.append(hold if m == c and held_at(i + 1) else 1)
    still(n)
    holds[-1] = max(holds[-1], end_hold)
    return FramePlan(
        np.array(qs, dtype=float),
        np.array(segment, dtype=np.int64),
        np.array(ts, dtype=float),
        np.array(situation, dtype=np.int64),
        np.array(steps, dtype=np.int64),
        np.array(holds, dtype=np.int64),
    )


def step_caption(traj: Trajectory, step: int) -> str:
    """The caption's first line for a frame of plan step `step`."""
    n = len(traj.plan)
    if step <= 0:
        return f"start  ({n} action{'s' if n != 1 else ''} to go)"
    if step > n:
        return "after the plan"
    return f"step {step}/{n}  {traj.plan[step - 1]}"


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


# --------------------------------------------------------------------------- the camera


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


def _corners(box: np.ndarray) -> np.ndarray:
    """(8, 3) corners of a (2, 3) box."""
    return np.array(
        [[box[i, 0], box[j, 1], box[k, 2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)]
    )


def _is_floor(world: World, box: np.ndarray) -> bool:
    return bool(box[1, 2] <= world.robot.base.xyz[2] + 1e-3)


def _geom_points(geom: Any) -> tuple[np.ndarray, float]:
    """Points (P, 3) in the link frame and a radius: the collision element lies within the
    radius of their hull (a box's or a mesh's corners, a sphere's centre, the two ends of a
    cylinder's or a capsule's axis)."""
    centre = np.asarray(geom.xyz, dtype=float)
    rot = rpy_matrix(geom.rpy)
    if geom.kind == "box":
        half = np.asarray(geom.size, dtype=float) / 2
        return _corners(np.array([-half, half])) @ rot.T + centre, 0.0
    if geom.kind == "sphere":
        return centre[None, :], float(geom.radius)
    if geom.kind in ("cylinder", "capsule"):
        axis = rot[:, 2] * geom.length / 2
        return np.array([centre - axis, centre + axis]), float(geom.radius)
    try:
        from .robot import load_mesh

        vertices, _ = load_mesh(geom.mesh or "")
        points = (vertices * np.asarray(geom.scale)) @ rot.T + centre
        return _corners(np.array([points.min(axis=0), points.max(axis=0)])), 0.0
    except (CpmpError, OSError, ValueError):
        return centre[None, :], 0.1


def _robot_points(world: World, qs: np.ndarray) -> np.ndarray:
    """Points of the robot at configurations `qs`: of every collision element of every link
    (`_geom_points`, padded by the radius along each axis) and of the hand sphere."""
    kin = Kinematics(world.robot)
    model = kin.model
    frames = kin.link_transforms(qs)  # (B, 1 + links, 4, 4)
    parts = [(0, *_geom_points(g)) for g in model.root_geoms]
    for j, geoms in enumerate(model.geoms):
        parts += [(j + 1, *_geom_points(g)) for g in geoms]
    parts.append((-1, np.zeros((1, 3)), world.robot.hand_radius))
    hand = kin.hand_points(qs)
    out = []
    for link, local, radius in parts:
        if link < 0:
            placed = hand[:, None, :]
        else:
            placed = (
                local @ np.swapaxes(frames[:, link, :3, :3], 1, 2) + frames[:, link, None, :3, 3]
            )
        out.append(placed.reshape(-1, 3))
        if radius > 0:
            for k in range(3):
                out.append((placed + radius * np.eye(3)[k]).reshape(-1, 3))
                out.append((placed - radius * np.eye(3)[k]).reshape(-1, 3))
    out.append(frames[:, :, :3, 3].reshape(-1, 3))
    return np.concatenate(out, axis=0)


def _reach_configurations(world: World, samples: int = 256, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lower = np.asarray(world.robot.lower)
    upper = np.asarray(world.robot.upper)
    return lower + rng.random((samples, len(lower))) * (upper - lower)


def framed_points(world: World, qs: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) points the camera frames: the robot at `qs` (at random configurations of its
    reach when None), the objects' and the movable obstacles' corners."""
    if qs is None or len(qs) == 0:
        qs = _reach_configurations(world)
    points = [_robot_points(world, np.atleast_2d(qs))]
    for obstacle in world.movable_obstacles:
        points.append(_corners(_box_bounds(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy)))
    for obj in world.objects:
        points.append(
            _corners(_box_bounds(Shape("box", size=obj.size), obj.pose.xyz, obj.pose.rpy))
        )
    return np.concatenate(points, axis=0)


def scene_bounds(world: World, samples: int = 256, seed: int = 0) -> np.ndarray:
    """(2, 3) box around the obstacles, the objects and the robot's reach (link origins at
    random configurations); slabs entirely below the robot's base (floors) do not count."""
    points = [framed_points(world, _reach_configurations(world, samples, seed))]
    for obstacle in world.obstacles:
        box = _box_bounds(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy)
        if not _is_floor(world, box):
            points.append(box)
    allpts = np.concatenate(points, axis=0)
    return np.array([allpts.min(axis=0), allpts.max(axis=0)])


@frozen
class Camera:
    """A pinhole camera for pybullet: `view` and `projection` as pybullet's column-major
    16-tuples, for pictures of `size` (width, height)."""

    view: tuple[float, ...]
    projection: tuple[float, ...]
    size: tuple[int, int]

    def matrix(self) -> np.ndarray:
        """(4, 4) world -> clip coordinates."""
        view = np.asarray(self.view, dtype=float).reshape(4, 4).T
        projection = np.asarray(self.projection, dtype=float).reshape(4, 4).T
        return projection @ view

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 2) pixel coordinates (column, row; row 0 at the top) of world points, and
        whether each lies in front of the camera."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        clip = np.concatenate([pts, np.ones((len(pts), 1))], axis=1) @ self.matrix().T
        w = clip[:, 3]
        front = w > 1e-9
        safe = np.where(front, w, 1.0)
        width, height = self.size
        col = (clip[:, 0] / safe + 1.0) / 2.0 * width
        row = (1.0 - clip[:, 1] / safe) / 2.0 * height
        return np.stack([col, row], axis=1), front

    def window(self, x0: int, y0: int, w: int, h: int) -> list[float]:
        """The projection that draws the pixels [x0, x0+w) x [y0, y0+h) of this camera's
        picture into a picture of w x h (the same rays, depth and rasterization)."""
        width, height = self.size
        scale = np.eye(4)
        scale[0, 0] = width / w
        scale[0, 3] = (width - 2 * x0) / w - 1.0
        scale[1, 1] = height / h
        scale[1, 3] = 1.0 - (height - 2 * y0) / h
        projection = np.asarray(self.projection, dtype=float).reshape(4, 4).T
        return (scale @ projection).T.reshape(-1).tolist()


def _view_direction(world: World) -> np.ndarray:
    """Horizontal unit vector from the framed space towards the eye: the side the objects'
    faces look to, turned `SIDE_ANGLE` degrees sideways."""
    direction = np.array([-1.0, -0.6, 0.0])
    if world.objects:
        normals = np.mean([np.asarray(o.normal, dtype=float) for o in world.objects], axis=0)
        normals[2] = 0.0
        if np.linalg.norm(normals) > 1e-6:
            normals = normals / np.linalg.norm(normals)
            side = np.array([-normals[1], normals[0], 0.0])
            direction = normals + math.tan(math.radians(SIDE_ANGLE)) * side
    direction[2] = 0.0
    if np.linalg.norm(direction) < 1e-9:
        direction = np.array([-1.0, -0.6, 0.0])
    return direction / np.linalg.norm(direction)


def _fit(
    points: np.ndarray, back: np.ndarray, tan_x: float, tan_y: float
) -> tuple[np.ndarray, float]:
    """A target and a distance along `back` (unit, target -> eye) at which every point lies
    inside the frustum of half-angle tangents `tan_x`, `tan_y`, the points' extent centred."""
    forward = -back
    right = np.cross(forward, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-9:
        right = np.array([1.0, 0.0, 0.0])
    right = right / np.linalg.norm(right)
    up = np.cross(right, forward)
    target = (points.min(axis=0) + points.max(axis=0)) / 2
    distance = 1.0
    for _ in range(6):
        rel = points - target
        x, y, z = rel @ right, rel @ up, rel @ forward
        distance = float(max(np.max(np.abs(x) / tan_x - z), np.max(np.abs(y) / tan_y - z), 0.05))
        depth = np.maximum(distance + z, 1e-6)
        nx, ny = x / (depth * tan_x), y / (depth * tan_y)
        shift_x = (nx.max() + nx.min()) / 2 * distance * tan_x
        shift_y = (ny.max() + ny.min()) / 2 * distance * tan_y
        if abs(shift_x) + abs(shift_y) < 1e-6:
            break
        target = target + shift_x * right + shift_y * up
    rel = points - target
    x, y, z = rel @ right, rel @ up, rel @ forward
    distance = float(max(np.max(np.abs(x) / tan_x - z), np.max(np.abs(y) / tan_y - z), 0.05))
    return target, distance


def _hidden(eye: np.ndarray, looks: np.ndarray, boxes: np.ndarray) -> int:
    """How many of the points `looks` (L, 3) the boxes (B, 2, 3) hide from `eye` (slab
    test of every segment eye-look against every box)."""
    if len(boxes) == 0 or len(looks) == 0:
        return 0
    d = looks - eye  # (L, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        lo = (boxes[None, :, 0, :] - eye) * inv[:, None, :]  # (L, B, 3)
        hi = (boxes[None, :, 1, :] - eye) * inv[:, None, :]
    flat = np.abs(d) < 1e-12
    inside = (eye >= boxes[:, 0, :]) & (eye <= boxes[:, 1, :])  # (B, 3)
    t_lo = np.where(flat[:, None, :], np.where(inside[None], -np.inf, np.inf), np.minimum(lo, hi))
    t_hi = np.where(flat[:, None, :], np.where(inside[None], np.inf, -np.inf), np.maximum(lo, hi))
    enter = np.maximum(t_lo.max(axis=2), 0.0)
    leave = np.minimum(t_hi.min(axis=2), 1.0)
    return int((enter <= leave).any(axis=1).sum())


def _rotate(direction: np.ndarray, degrees: float) -> np.ndarray:
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    return np.array([c * direction[0] - s * direction[1], s * direction[0] + c * direction[1], 0.0])


def fit_camera(world: World, size: tuple[int, int], qs: np.ndarray | None = None) -> Camera:
    """The camera of the module docstring for pictures of `size`, framing the robot at the
    configurations `qs` (its reach when None), the objects and the movable obstacles.

    Of the views from `ELEVATIONS` and from the preferred side turned by `AZIMUTHS` (tried
    nearest first: by the sum of the two ranks, then the lower), the first that sees the
    shoulder, the hand along the plan and the objects' faces past every static obstacle;
    else the nearest of those that see most of them."""
    p = import_pybullet()
    if qs is not None and len(qs):
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
    points = framed_points(world, qs)
    direction = _view_direction(world)
    aspect = size[0] / size[1]
    tan_y = math.tan(math.radians(FOV) / 2)
    tan_x = tan_y * aspect
    fit_x, fit_y = tan_x * (1 - 2 * MARGIN), tan_y * (1 - 2 * MARGIN)
    kin = Kinematics(world.robot)
    from .roadmap import start_configuration

    configurations = [start_configuration(world)]
    if qs is not None and len(qs):
        picks = np.linspace(0, len(qs) - 1, min(len(qs), 24)).round().astype(int)
        configurations += list(qs[picks])
    some = np.array(configurations, dtype=float)
    shoulder = kin.link_transforms(some[:1])[0]
    looks = [shoulder[min(2, len(shoulder) - 1), :3, 3], *kin.hand_points(some)]
    for obj in world.objects:
        centre, normal, *_ = obj.face()
        looks.append(np.asarray(centre, dtype=float) + 0.01 * np.asarray(normal, dtype=float))
    looks_array = np.array(looks, dtype=float)
    boxes = np.array(
        [
            box
            for o in world.static_obstacles
            if not _is_floor(world, box := _box_bounds(o.shape, o.pose.xyz, o.pose.rpy))
        ]
    ).reshape(-1, 2, 3)
    rough = framed_points(world, some[1:] if len(some) > 1 else None)
    candidates = sorted(
        (
            (e_rank + a_rank, e_rank, elevation, azimuth)
            for e_rank, elevation in enumerate(ELEVATIONS)
            for a_rank, azimuth in enumerate(AZIMUTHS)
        ),
    )
    best: tuple[tuple[int, int], np.ndarray] | None = None
    for rank, _e_rank, elevation, azimuth in candidates:
        e = math.radians(elevation)
        back = _rotate(direction, azimuth) * math.cos(e) + np.array([0.0, 0.0, math.sin(e)])
        target, distance = _fit(rough, back, fit_x, fit_y)
        hidden = _hidden(target + back * distance, looks_array, boxes)
        if best is None or (hidden, rank) < best[0]:
            best = ((hidden, rank), back)
        if hidden == 0:
            break
    assert best is not None
    back = best[1]
    target, distance = _fit(points, back, fit_x, fit_y)
    eye = target + back * distance
    bounds = scene_bounds(world)
    extent = float(np.linalg.norm(bounds[1] - bounds[0]))
    depths = (points - eye) @ -back
    near = max(0.02, 0.5 * float(depths.min()))
    far = float(depths.max()) + 2.0 * extent + 1.0
    view = p.computeViewMatrix(eye.tolist(), target.tolist(), [0.0, 0.0, 1.0])
    projection = p.computeProjectionMatrixFOV(FOV, aspect, near, far)
    return Camera(tuple(view), tuple(projection), (int(size[0]), int(size[1])))


def camera(world: World, size: tuple[int, int]) -> tuple[list[float], list[float]]:
    """View and projection matrices (pybullet's lists) framing the robot's reach, the
    objects and the movable obstacles (`fit_camera` without a plan)."""
    cam = fit_camera(world, size)
    return list(cam.view), list(cam.projection)


# --------------------------------------------------------------------------- the scene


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
        self.robot_pose = (
            list(robot.base.xyz),
            matrix_quaternion(rpy_matrix(robot.base.rpy)),
        )
        with silenced((1, 2)):
            self.robot = p.loadURDF(
                str(robot_urdf_path(robot)),
                basePosition=robot.base.xyz,
                baseOrientation=self.robot_pose[1],
                useFixedBase=True,
                flags=p.URDF_USE_IMPLICIT_CYLINDER,
                physicsClientId=cid,
            )
        if self.robot < 0:
            raise MotionError("pybullet cannot load the robot's URDF for rendering")
        self.joint_ids = list(self.kin.model.movable)
        hand_links = self.kin.hand_links
        self.robot_links = list(range(-1, p.getNumJoints(self.robot, physicsClientId=cid)))
        for link in self.robot_links:
            colour = HAND if link in hand_links else ARM
            p.changeVisualShape(self.robot, link, rgbaColor=colour, physicsClientId=cid)
        # links drawn but without a collision shape have no bounding box to window them by
        visual_links = {v[1] for v in p.getVisualShapeData(self.robot, physicsClientId=cid)}
        self.boxed_links = [
            link
            for link in self.robot_links
            if p.getCollisionShapeData(self.robot, link, physicsClientId=cid)
        ]
        self.windowable = visual_links <= set(self.boxed_links)
        self.movable: dict[str, tuple[int, Obstacle]] = {}
        self.statics: dict[int, tuple[list[float], tuple[float, ...]]] = {}  # body -> pose
        for obstacle in self.world.obstacles:
            box = _box_bounds(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy)
            colour = DOOR if obstacle.movable else FLOOR if _is_floor(self.world, box) else GREY
            body = self._body(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy, colour)
            self.statics[body] = (
                list(obstacle.pose.xyz),
                matrix_quaternion(rpy_matrix(obstacle.pose.rpy)),
            )
            if obstacle.movable:
                self.movable[obstacle.name] = (body, obstacle)
        self.labels = LabelFunctions(self.world)
        atoms = list(self.labels.atoms)
        self.buttons: dict[str, tuple[int, tuple[int, ...]]] = {}  # object -> (body, columns)
        self.object_bodies: dict[str, int] = {}
        for obj in self.world.objects:
            columns = tuple(
                atoms.index(la.atom)
                for la in self.world.labels
                if la.kind == "hand_near" and la.object == obj.name
            )
            colour = BUTTON if columns else OBJECT
            body = self._body(Shape("box", size=obj.size), obj.pose.xyz, obj.pose.rpy, colour)
            self.object_bodies[obj.name] = body
            self.statics[body] = (list(obj.pose.xyz), matrix_quaternion(rpy_matrix(obj.pose.rpy)))
            if columns:
                self.buttons[obj.name] = (body, columns)
        self.shown: dict[str, bool] = {name: True for name in self.movable}
        self.lit: dict[str, bool] = {name: False for name in self.buttons}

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

    def lit_objects(self, qs: np.ndarray) -> list[frozenset[str]]:
        """Per configuration, the objects one of whose `hand_near` labels holds."""
        truth = self.labels.truth(self.kin.hand_points(np.atleast_2d(qs)))
        return [
            frozenset(
                name for name, (_b, cols) in self.buttons.items() if any(row[c] for c in cols)
            )
            for row in truth
        ]

    def set_joints(self, q: np.ndarray) -> None:
        p = self.p
        for value, joint in zip(np.asarray(q, dtype=float).tolist(), self.joint_ids, strict=True):
            p.resetJointState(self.robot, joint, value, physicsClientId=self.client)

    def show(self, present: frozenset[str]) -> None:
        """Show the movable obstacles in `present`, hide the others."""
        p = self.p
        for name, (body, obstacle) in self.movable.items():
            visible = name in present
            if visible != self.shown[name]:
                xyz = obstacle.pose.xyz if visible else AWAY
                p.resetBasePositionAndOrientation(
                    body, xyz, self.statics[body][1], physicsClientId=self.client
                )
                self.shown[name] = visible

    def light(self, lit: frozenset[str]) -> None:
        """Colour the buttons in `lit` as pressed, the others plain."""
        for name, (body, _cols) in self.buttons.items():
            on = name in lit
            if on != self.lit[name]:
                self.p.changeVisualShape(
                    body, -1, rgbaColor=PRESSED if on else BUTTON, physicsClientId=self.client
                )
                self.lit[name] = on

    def pose(self, q: np.ndarray, present: frozenset[str]) -> None:
        """Put the arm at `q`, show the movable obstacles in `present`, light the buttons
        whose label holds."""
        self.set_joints(q)
        self.show(present)
        self.light(self.lit_objects(np.asarray(q, dtype=float)[None, :])[0])

    def place_robot(self, here: bool) -> None:
        xyz = self.robot_pose[0] if here else list(AWAY)
        self.p.resetBasePositionAndOrientation(
            self.robot, xyz, self.robot_pose[1], physicsClientId=self.client
        )

    def place_statics(self, here: bool) -> None:
        """Put every body but the robot back (the movable ones as `show` left them), or away."""
        movable_bodies = {body: name for name, (body, _o) in self.movable.items()}
        for body, (xyz, orn) in self.statics.items():
            name = movable_bodies.get(body)
            at = xyz if here and (name is None or self.shown[name]) else list(AWAY)
            self.p.resetBasePositionAndOrientation(body, at, orn, physicsClientId=self.client)

    def draw(
        self,
        size: tuple[int, int],
        view: Sequence[float],
        projection: Sequence[float],
        segmentation: bool = True,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """(rgb (H, W, 3) uint8, depth (H, W) float32 (1.0 where nothing is drawn),
        segmentation (H, W) int32 body ids (-1: nothing), None unless asked)."""
        p = self.p
        width, height = size
        result = p.getCameraImage(
            width,
            height,
            list(view),
            list(projection),
            renderer=p.ER_TINY_RENDERER,
            shadow=0,
            lightDirection=LIGHT,
            flags=0 if segmentation else p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=self.client,
        )
        rgba = np.reshape(np.asarray(result[2], dtype=np.uint8), (height, width, 4))
        depth = np.reshape(np.asarray(result[3], dtype=np.float32), (height, width))
        seg = None
        if segmentation:
            seg = np.reshape(np.asarray(result[4], dtype=np.int32), (height, width))
        return rgba[:, :, :3].copy(), depth, seg

    def image(
        self, size: tuple[int, int], view: Sequence[float], projection: Sequence[float]
    ) -> np.ndarray:
        return self.draw(size, view, projection)[0]

    def robot_window(self, cam: Camera) -> tuple[int, int, int, int] | None:
        """The pixels (x0, y0, w, h) the robot's links' bounding boxes project to (with a
        margin), the whole picture when they cannot be bounded, None when out of sight."""
        width, height = cam.size
        if not self.windowable:
            return (0, 0, width, height)
        boxes = [
            np.asarray(self.p.getAABB(self.robot, link, physicsClientId=self.client), dtype=float)
            for link in self.boxed_links
        ]
        pixels, front = cam.project(np.concatenate([_corners(b) for b in boxes]))
        if not front.all():
            return (0, 0, width, height)
        x0 = max(int(math.floor(pixels[:, 0].min())) - 3, 0)
        y0 = max(int(math.floor(pixels[:, 1].min())) - 3, 0)
        x1 = min(int(math.ceil(pixels[:, 0].max())) + 3, width)
        y1 = min(int(math.ceil(pixels[:, 1].max())) + 3, height)
        if x1 <= x0 or y1 <= y0:
            return None
        return (x0, y0, x1 - x0, y1 - y0)

    def close(self) -> None:
        if self.client >= 0:
            try:
                self.p.disconnect(physicsClientId=self.client)
            except Exception:  # noqa: BLE001 - already gone
                pass
            self.client = -1


# --------------------------------------------------------------------------- annotations


@functools.lru_cache(maxsize=16)
def _font(px: int) -> Any:
    """Pillow's bundled scalable font at `px` pixels (no system fonts needed); its bitmap
    font on a Pillow older than 10.1."""
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=px)
    except (TypeError, OSError, AttributeError):  # pragma: no cover - Pillow < 10.1
        return ImageFont.load_default()


def _text_size(font: Any, text: str) -> tuple[int, int, int, int]:
    """(left, top, width, height) of the ink box of `text` drawn at (0, 0)."""
    left, top, right, bottom = font.getbbox(text)
    return int(left), int(top), int(math.ceil(right - left)), int(math.ceil(bottom - top))


def _tag_image(text: str, font: Any, background: tuple[int, int, int], edge: bool) -> np.ndarray:
    from PIL import Image, ImageDraw

    left, top, w, h = _text_size(font, text)
    ascent = _text_size(font, "Ag")
    pad = max(2, h // 5)
    height = ascent[3] + 2 * pad
    image = Image.new("RGB", (w + 2 * pad + 2, height + 2), background)
    draw = ImageDraw.Draw(image)
    if edge:
        draw.rectangle([0, 0, image.width - 1, image.height - 1], outline=TAG_EDGE)
    draw.text((1 + pad - left, 1 + pad - ascent[1]), text, font=font, fill=TAG_TEXT)
    return np.asarray(image, dtype=np.uint8).copy()


@frozen
class _Tag:
    """A name tag: its anchor box in the picture and its drawings per state."""

    name: str
    kind: str  # "object" | "obstacle" | "region"
    anchor: tuple[float, float, float, float]  # x0, y0, x1, y1 of the thing's projection
    images: tuple[tuple[str, np.ndarray], ...]  # state -> RGB image

    def image(self, state: str) -> np.ndarray:
        for key, value in self.images:
            if key == state:
                return value
        return self.images[0][1]


def _projected_box(cam: Camera, box: np.ndarray) -> tuple[float, float, float, float] | None:
    pixels, front = cam.project(_corners(box))
    if not front.all():
        return None
    x0, y0 = pixels.min(axis=0)
    x1, y1 = pixels.max(axis=0)
    width, height = cam.size
    if x1 < 0 or y1 < 0 or x0 > width or y0 > height:
        return None
    return float(x0), float(y0), float(x1), float(y1)


def _tags(
    world: World,
    cam: Camera,
    bounds: np.ndarray,
    px: int,
    seen: dict[str, tuple[float, float, float, float]],
) -> list[_Tag]:
    """The name tags of the objects, the movable obstacles and the `hand_in` regions; a
    thing's tag goes by the part of it the picture shows (`seen`: name -> pixel box), by
    its whole projection when hidden."""
    font = _font(px)
    tags: list[_Tag] = []
    for obj in world.objects:
        box = _box_bounds(Shape("box", size=obj.size), obj.pose.xyz, obj.pose.rpy)
        anchor = seen.get(obj.name) or _projected_box(cam, box)
        if anchor is not None:
            images = (
                ("plain", _tag_image(obj.name, font, TAG, True)),
                ("lit", _tag_image(obj.name, font, TAG_LIT, True)),
            )
            tags.append(_Tag(obj.name, "object", anchor, images))
    for obstacle in world.movable_obstacles:
        box = _box_bounds(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy)
        anchor = seen.get(obstacle.name) or _projected_box(cam, box)
        if anchor is not None:
            images = (
                ("plain", _tag_image(obstacle.name, font, TAG, True)),
                ("gone", _tag_image(f"{obstacle.name} (absent)", font, TAG_GONE, True)),
            )
            tags.append(_Tag(obstacle.name, "obstacle", anchor, images))
    for label in world.labels:
        if label.kind != "hand_in":
            continue
        lo = np.maximum(np.asarray(label.region_min, dtype=float), bounds[0])
        hi = np.minimum(np.asarray(label.region_max, dtype=float), bounds[1])
        if np.any(hi < lo):
            continue
        centre = (lo + hi) / 2
        pixels, front = cam.project(centre[None, :])
        if not front[0]:
            continue
        x, y = pixels[0]
        images = (
            ("plain", _tag_image(label.atom, font, TAG_REGION, False)),
            ("lit", _tag_image(label.atom, font, TAG_LIT, False)),
        )
        tags.append(_Tag(label.atom, "region", (x, y, x, y), images))
    return tags


def _overlap(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> int:
    """Pixels two boxes (x0, y0, x1, y1) share."""
    return max(0, min(a[2], b[2]) - max(a[0], b[0])) * max(0, min(a[3], b[3]) - max(a[1], b[1]))


def _layout(tags: list[_Tag], size: tuple[int, int]) -> list[tuple[int, int]]:
    """Top-left corners of the tags, placed one by one: below their thing, above, right,
    left, or a tag's height further below or above, whichever covers the fewest pixels of
    the tags placed before (first) and of the other things (second), preferring that
    order; inside the picture when it fits."""
    width, height = size
    things = [
        (
            int(t.anchor[0]),
            int(t.anchor[1]),
            int(math.ceil(t.anchor[2])),
            int(math.ceil(t.anchor[3])),
        )
        for t in tags
    ]
    placed: list[tuple[int, int, int, int]] = []
    corners = []
    for index, tag in enumerate(tags):
        h = max(img.shape[0] for _s, img in tag.images)
        w = max(img.shape[1] for _s, img in tag.images)
        x0, y0, x1, y1 = tag.anchor
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        gap = 2
        if tag.kind != "object":  # at the middle of a region or of a door's visible part
            options = [(cx - w / 2, cy - h / 2), (cx - w / 2, cy + gap), (cx - w / 2, cy - h - gap)]
        else:
            options = [
                (cx - w / 2, y1 + gap),
                (cx - w / 2, y0 - h - gap),
                (x1 + gap, cy - h / 2),
                (x0 - w - gap, cy - h / 2),
                (cx - w / 2, y1 + h + 2 * gap),
                (cx - w / 2, y0 - 2 * h - 2 * gap),
            ]
        best: tuple[tuple[int, int, int], tuple[int, int, int, int]] | None = None
        for rank, (ox, oy) in enumerate(options):
            x = min(max(int(round(ox)), 0), max(width - w, 0))
            y = min(max(int(round(oy)), 0), max(height - h, 0))
            box = (x, y, x + w, y + h)
            cost = (
                sum(_overlap(box, other) for other in placed),
                sum(_overlap(box, thing) for k, thing in enumerate(things) if k != index),
                rank,
            )
            if best is None or cost < best[0]:
                best = (cost, box)
        assert best is not None
        placed.append(best[1])
        corners.append((best[1][0], best[1][1]))
    return corners


def _paste(canvas: np.ndarray, image: np.ndarray, x: int, y: int) -> None:
    h, w = image.shape[:2]
    height, width = canvas.shape[:2]
    x0, y0 = max(x, 0), max(y, 0)
    x1, y1 = min(x + w, width), min(y + h, height)
    if x1 > x0 and y1 > y0:
        canvas[y0:y1, x0:x1] = image[y0 - y : y1 - y, x0 - x : x1 - x]


def _caption_bar(
    width: int, height: int, line1: str, line2: str, right: str, progress: float, px: int
) -> np.ndarray:
    """The caption bar: `line1` (bold white), `line2` (dim), `right` at the top right, and a
    progress bar along the bottom edge (`progress` in [0, 1])."""
    from PIL import Image, ImageDraw

    image = Image.new("RGB", (width, height), BAR)
    draw = ImageDraw.Draw(image)
    big, small = _font(px), _font(max(8, px - 3))
    pad = max(3, px // 3)
    draw.text((pad, pad), line1, font=big, fill=BAR_TEXT, stroke_width=0)
    if right:
        w = _text_size(small, right)[2]
        draw.text((width - pad - w, pad + 2), right, font=small, fill=BAR_DIM)
    if line2:
        draw.text((pad, pad + px + max(2, px // 4)), line2, font=small, fill=BAR_DIM)
    thick = max(2, height // 16)
    if progress > 0:
        draw.rectangle(
            [0, height - thick, int(round(progress * width)) - 1, height - 1], fill=PROGRESS
        )
    return np.asarray(image, dtype=np.uint8).copy()


def _layout_sizes(size: tuple[int, int], annotate: bool) -> tuple[int, int, int]:
    """(caption bar height, caption font px, tag font px) for pictures of `size`."""
    width, height = size
    if not annotate:
        return 0, 0, 0
    px = max(9, min(round(height / 28), round(width / 36)))
    bar = min(2 * px + 3 * max(2, px // 4) + max(3, px // 3) + 2, height // 3)
    tag_px = max(8, min(round(height / 46), round(width / 60)))
    return bar, px, tag_px


# --------------------------------------------------------------------------- frames


class _Painter:
    """Draws the frames of a `FramePlan` (module docstring: static scene once, the arm in
    its window, annotations pasted)."""

    def __init__(
        self,
        traj: Trajectory,
        world: World,
        plan: FramePlan,
        present: list[frozenset[str]],
        size: tuple[int, int],
        annotate: bool,
        composite: bool = True,
    ) -> None:
        self.traj = traj
        self.composite = composite
        self.world = world
        self.plan = plan
        self.size = size
        self.annotate = annotate
        self.bar, self.px, tag_px = _layout_sizes(size, annotate)
        width, height = size
        self.view_size = (width, height - self.bar)
        self.scene = _Scene(world)
        try:
            self.camera = fit_camera(world, self.view_size, plan.qs)
            self.present = [present[int(s)] for s in plan.situation]
            self.lit = self.scene.lit_objects(plan.qs)
            truth = self.scene.labels.truth(self.scene.kin.hand_points(plan.qs))
            atoms = self.scene.labels.atoms
            self.true_atoms = [
                tuple(a for a, v in zip(atoms, row, strict=True) if v) for row in truth
            ]
            self._backgrounds()
            self.tags: list[_Tag] = []
            self.corners: list[tuple[int, int]] = []
            if annotate:
                bounds = framed_points(world, plan.qs)
                box = np.array([bounds.min(axis=0), bounds.max(axis=0)])
                self.tags = _tags(world, self.camera, box, tag_px, self._seen())
                self.corners = _layout(self.tags, self.view_size)
            if composite:
                self.scene.place_statics(False)
            self.scene.place_robot(True)
            self.bars: dict[tuple[str, str, float], np.ndarray] = {}
        except Exception:
            self.scene.close()
            raise

    def _backgrounds(self) -> None:
        """The static scene (no robot) per set of present obstacles: plain and lit."""
        scene = self.scene
        cam = self.camera
        scene.place_robot(False)
        self.background: dict[frozenset[str], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.lit_background: dict[frozenset[str], np.ndarray] = {}
        self.button_pixels: dict[frozenset[str], dict[str, tuple[np.ndarray, ...]]] = {}
        for present in dict.fromkeys(self.present):
            scene.show(present)
            scene.light(frozenset())
            rgb, depth, seg = scene.draw(self.view_size, cam.view, cam.projection)
            assert seg is not None
            self.background[present] = (rgb, depth, seg)
            if scene.buttons:
                scene.light(frozenset(scene.buttons))
                lit = scene.draw(self.view_size, cam.view, cam.projection, segmentation=False)
                self.lit_background[present] = lit[0]
                self.button_pixels[present] = {
                    name: np.nonzero(np.asarray(seg == body))
                    for name, (body, _c) in scene.buttons.items()
                }
        scene.light(frozenset())

    def _seen(self) -> dict[str, tuple[float, float, float, float]]:
        """Pixel boxes of the objects and the movable obstacles where the static scene shows
        them (in the first drawing that shows them)."""
        bodies = dict(self.scene.object_bodies)
        bodies.update({name: body for name, (body, _o) in self.scene.movable.items()})
        seen: dict[str, tuple[float, float, float, float]] = {}
        for _rgb, _depth, seg in self.background.values():
            for name, body in bodies.items():
                if name in seen:
                    continue
                rows, cols = np.nonzero(seg == body)
                if len(rows):
                    seen[name] = (cols.min(), rows.min(), cols.max() + 1.0, rows.max() + 1.0)
        return {k: tuple(float(x) for x in v) for k, v in seen.items()}  # type: ignore[misc]

    def close(self) -> None:
        self.scene.close()

    def scene_frame(self, f: int) -> np.ndarray:
        """The scene of frame `f` (no annotations), (H - bar, W, 3)."""
        present = self.present[f]
        if not self.composite:  # the whole scene drawn at once: the reference
            self.scene.pose(self.plan.qs[f], present)
            return self.scene.image(self.view_size, self.camera.view, self.camera.projection)
        rgb, depth, _seg = self.background[present]
        out = rgb.copy()
        lit = self.lit[f]
        if lit:
            pixels = self.button_pixels[present]
            source = self.lit_background[present]
            for name in lit:
                where = pixels[name]
                out[where] = source[where]
        scene = self.scene
        scene.set_joints(self.plan.qs[f])
        cam = self.camera
        width, height = self.view_size
        window = scene.robot_window(cam)
        while window is not None:
            x0, y0, w, h = window
            full = (x0, y0, w, h) == (0, 0, width, height)
            projection = cam.projection if full else cam.window(x0, y0, w, h)
            # the arm is all there is in this drawing: it is where the depth is nearer than far
            r_rgb, r_depth, _ = scene.draw((w, h), cam.view, projection, segmentation=False)
            mask = r_depth < 1.0
            if not full and (
                (x0 > 0 and mask[:, 0].any())
                or (y0 > 0 and mask[0, :].any())
                or (x0 + w < width and mask[:, -1].any())
                or (y0 + h < height and mask[-1, :].any())
            ):
                window = (0, 0, width, height)  # the arm reaches past its boxes: draw it all
                continue
            mask &= r_depth < depth[y0 : y0 + h, x0 : x0 + w]
            region = out[y0 : y0 + h, x0 : x0 + w]
            region[mask] = r_rgb[mask]
            break
        return out

    def caption(self, f: int) -> tuple[str, str]:
        """The caption's two lines for frame `f`."""
        line1 = step_caption(self.traj, int(self.plan.step[f]))
        atoms = self.true_atoms[f]
        line2 = "holds: " + ", ".join(atoms) if atoms else ""
        return line1, line2

    def frame(self, f: int) -> np.ndarray:
        """Frame `f`, annotated when asked, (H, W, 3) uint8."""
        view = self.scene_frame(f)
        if not self.annotate:
            return view
        lit = self.lit[f]
        present = self.present[f]
        true_atoms = set(self.true_atoms[f])
        for tag, (x, y) in zip(self.tags, self.corners, strict=True):
            if tag.kind == "object":
                state = "lit" if tag.name in lit else "plain"
            elif tag.kind == "obstacle":
                state = "plain" if tag.name in present else "gone"
            else:
                state = "lit" if tag.name in true_atoms else "plain"
            _paste(view, tag.image(state), x, y)
        line1, line2 = self.caption(f)
        n = len(self.traj.plan)
        step = int(self.plan.step[f])
        progress = 1.0 if n == 0 else min(max(step, 0), n) / n
        key = (line1, line2, progress)
        bar = self.bars.get(key)
        if bar is None:
            bar = _caption_bar(
                self.size[0], self.bar, line1, line2, self.world.name, progress, self.px
            )
            self.bars[key] = bar
        return np.concatenate([bar, view], axis=0)


def _check(traj: Trajectory, world: World, size: tuple[int, int]) -> None:
    if size[0] < 16 or size[1] < 16:
        raise MotionError(f"the image size must be at least 16x16, not {size[0]}x{size[1]}")
    if len(traj.joint_names) and len(traj.joint_names) != world.robot.dof:
        raise MotionError(
            f"the trajectory has {len(traj.joint_names)} joints, the world's robot "
            f"{world.robot.dof}"
        )


def _painter(
    traj: Trajectory,
    world: World,
    size: tuple[int, int],
    max_frames: int,
    theory: Theory | None,
    annotate: bool,
    composite: bool = True,
) -> _Painter:
    _check(traj, world, size)
    plan = frame_plan(traj, max_frames)
    present = present_obstacles(traj, world, theory)
    return _Painter(traj, world, plan, present, size, annotate, composite)


def render_frames(
    traj: Trajectory,
    world: World,
    *,
    size: tuple[int, int] = SIZE,
    max_frames: int = MAX_FRAMES,
    theory: Theory | None = None,
    annotate: bool = True,
    composite: bool = True,
) -> list[np.ndarray]:
    """The frames (H, W, 3 uint8) of the animation, a held frame repeated as often as it
    shows (the same array; module docstring). `composite=False` draws every frame's scene
    whole (slower; the reference the composited frames equal)."""
    painter = _painter(traj, world, size, max_frames, theory, annotate, composite)
    try:
        out: list[np.ndarray] = []
        for f, hold in enumerate(painter.plan.hold.tolist()):
            out.extend([painter.frame(f)] * hold)
        return out
    finally:
        painter.close()


# --------------------------------------------------------------------------- output


def _targets(path: Path | str) -> tuple[str, Path]:
    """("gif", file) or ("png", pattern) for an output path: a directory (a path ending
    with '/' or an existing directory) gets frame_0000.png ...; NAME.png gets NAME_0000.png
    ... (or the pattern itself when it holds a '%'); anything else is a GIF."""
    text = str(path)
    if text.endswith(("/", os.sep)) or (Path(text).is_dir() and not text.endswith(".gif")):
        return "png", Path(text) / "frame_%04d.png"
    if text.lower().endswith(".png"):
        target = Path(text)
        if "%" in target.name:
            return "png", target
        return "png", target.with_name(f"{target.stem}_%04d.png")
    return "gif", Path(text)


def _palette(samples: list[np.ndarray]) -> Any:
    """One 256-colour palette (a "P" image) for all frames, from sample frames."""
    from PIL import Image

    width = max(s.shape[1] for s in samples)
    rows = [np.pad(s, ((0, 0), (0, width - s.shape[1]), (0, 0)), mode="edge") for s in samples]
    mosaic = Image.fromarray(np.ascontiguousarray(np.concatenate(rows, axis=0)[::2, ::2]))
    return mosaic.quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)


def render_gif(
    traj: Trajectory,
    world: World,
    path: str | Path,
    *,
    fps: int = FPS,
    size: tuple[int, int] = SIZE,
    max_frames: int = MAX_FRAMES,
    theory: Theory | None = None,
    annotate: bool = True,
) -> Path:
    """Write the animation as a GIF (held frames as longer durations) or as PNG frames (a
    held frame written as often as it shows) when `path` ends with '/' or '.png'; returns
    the GIF's path or the directory holding the frames."""
    if fps < 1:
        raise MotionError(f"fps must be at least 1, not {fps}")
    kind, target = _targets(path)
    from PIL import Image

    painter = _painter(traj, world, size, max_frames, theory, annotate)
    try:
        holds = painter.plan.hold.tolist()
        target.parent.mkdir(parents=True, exist_ok=True)
        if kind == "png":
            index = 0
            for f, hold in enumerate(holds):
                buffer = io.BytesIO()
                Image.fromarray(painter.frame(f)).save(buffer, format="PNG")
                data = buffer.getvalue()
                for _ in range(hold):
                    Path(str(target) % index).write_bytes(data)
                    index += 1
            return target.parent
        count = len(holds)
        picks = sorted(set(np.linspace(0, count - 1, min(count, 6)).round().astype(int).tolist()))
        palette = _palette([painter.frame(f) for f in picks])
        images = [
            Image.fromarray(painter.frame(f)).quantize(palette=palette, dither=Image.Dither.NONE)
            for f in range(count)
        ]
        base = 1000.0 / fps
        durations = [max(int(round(base * hold)), 20) for hold in holds]
        images[0].save(
            target,
            save_all=True,
            append_images=images[1:],
            duration=durations,
            loop=0,
            optimize=False,
        )
    except OSError as exc:
        raise MotionError(f"cannot write {str(target)!r}: {exc.strerror or exc}") from None
    finally:
        painter.close()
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
    plan = frame_plan(traj, max_frames=100000, frame_step=0.04)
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
        delay = 0.04 / max(speed, 1e-3)
        while True:
            for f in range(len(plan)):
                if not p.isConnected(scene.client):
                    return
                scene.pose(plan.qs[f], present[int(plan.situation[f])])
                time.sleep(delay * int(plan.hold[f]))
            if not loop:
                break
        while p.isConnected(scene.client):
            time.sleep(0.1)
    finally:
        scene.close()
