"""The camera: fitted to the robot's reach along the plan, the objects and the movable
obstacles, from the side their faces look to, high enough that nothing static hides the arm."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from motion.quiet import import_pybullet
from motion.render.style import AZIMUTHS, ELEVATIONS, FOV, MARGIN, SIDE_ANGLE
from motion.world import Shape, World
from motion.world.robot import Kinematics, rpy_matrix
from sitcalc.errors import CpmpError
from sitcalc.frozen import frozen


def box_bounds(shape: Shape, xyz: Sequence[float], rpy: Sequence[float]) -> np.ndarray:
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
            from motion.world.robot import load_mesh

            vertices, _ = load_mesh(shape.mesh or "")
            vertices = vertices * np.asarray(shape.scale)
            pts = vertices @ rot.T + np.asarray(xyz)
            return np.array([pts.min(axis=0), pts.max(axis=0)])
        except (CpmpError, OSError, ValueError):
            half = np.full(3, 0.5)
    extent = np.abs(rot) @ half
    centre = np.asarray(xyz, dtype=float)
    return np.array([centre - extent, centre + extent])


def box_corners(box: np.ndarray) -> np.ndarray:
    """(8, 3) corners of a (2, 3) box."""
    return np.array(
        [[box[i, 0], box[j, 1], box[k, 2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)]
    )


def is_floor(world: World, box: np.ndarray) -> bool:
    return bool(box[1, 2] <= world.robot.base.xyz[2] + 1e-3)


def _geom_points(geom: Any) -> tuple[np.ndarray, float]:
    """Points (P, 3) in the link frame and a radius: the collision element lies within the
    radius of their hull (a box's or a mesh's corners, a sphere's centre, the two ends of a
    cylinder's or a capsule's axis)."""
    centre = np.asarray(geom.xyz, dtype=float)
    rot = rpy_matrix(geom.rpy)
    if geom.kind == "box":
        half = np.asarray(geom.size, dtype=float) / 2
        return box_corners(np.array([-half, half])) @ rot.T + centre, 0.0
    if geom.kind == "sphere":
        return centre[None, :], float(geom.radius)
    if geom.kind in ("cylinder", "capsule"):
        axis = rot[:, 2] * geom.length / 2
        return np.array([centre - axis, centre + axis]), float(geom.radius)
    try:
        from motion.world.robot import load_mesh

        vertices, _ = load_mesh(geom.mesh or "")
        points = (vertices * np.asarray(geom.scale)) @ rot.T + centre
        return box_corners(np.array([points.min(axis=0), points.max(axis=0)])), 0.0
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
        points.append(box_corners(box_bounds(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy)))
    for obj in world.objects:
        points.append(
            box_corners(box_bounds(Shape("box", size=obj.size), obj.pose.xyz, obj.pose.rpy))
        )
    return np.concatenate(points, axis=0)


def scene_bounds(world: World, samples: int = 256, seed: int = 0) -> np.ndarray:
    """(2, 3) box around the obstacles, the objects and the robot's reach (link origins at
    random configurations); slabs entirely below the robot's base (floors) do not count."""
    points = [framed_points(world, _reach_configurations(world, samples, seed))]
    for obstacle in world.obstacles:
        box = box_bounds(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy)
        if not is_floor(world, box):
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


def hidden_points(eye: np.ndarray, looks: np.ndarray, boxes: np.ndarray) -> int:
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
    from motion.roadmaps.roadmap import start_configuration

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
            if not is_floor(world, box := box_bounds(o.shape, o.pose.xyz, o.pose.rpy))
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
        hidden = hidden_points(target + back * distance, looks_array, boxes)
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


