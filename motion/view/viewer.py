"""`Viewer`: a `ViewModel` shown by a viser server (meshes, labels, the panel, the sliders)."""

from __future__ import annotations

import contextlib
import io
import itertools
import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import trimesh
import viser

from motion.view.model import FRAME_SECONDS, ViewModel
from motion.world.robot import Kinematics, load_mesh, matrix_quaternion, transform
from sitcalc.errors import CpmpError

ROBOT_COLOR = (240, 130, 20)
HAND_COLOR = (200, 60, 20)
STATIC_COLOR = (170, 170, 180)
FLOOR_COLOR = (215, 215, 220)
MOVABLE_COLOR = (40, 170, 170)  # teal: apart from the robot's orange and the objects
OBJECT_COLOR = (60, 110, 220)
LIT_COLOR = (40, 200, 80)
REGION_COLOR = (120, 120, 255)


def _wxyz(rot: Any) -> tuple[float, float, float, float]:
    x, y, z, w = matrix_quaternion(rot)
    return (w, x, y, z)


def _mesh(
    kind: str,
    size: Sequence[float] = (0, 0, 0),
    radius: float = 0.0,
    length: float = 0.0,
    mesh: str | None = None,
    scale: Sequence[float] = (1, 1, 1),
) -> tuple[Any, Any]:
    """Vertices and faces of a solid centred on its frame (URDF conventions)."""


    if kind == "box":
        solid = trimesh.creation.box(extents=[max(float(s), 1e-6) for s in size])
    elif kind == "sphere":
        solid = trimesh.creation.icosphere(subdivisions=2, radius=radius)
    elif kind == "cylinder":
        solid = trimesh.creation.cylinder(radius=radius, height=length, sections=24)
    elif kind == "capsule":
        solid = trimesh.creation.capsule(height=length, radius=radius, count=[12, 12])
    elif kind == "mesh" and mesh is not None:


        vertices, faces = load_mesh(mesh)
        return np.asarray(vertices, dtype=float) * np.asarray(scale, dtype=float), faces
    else:
        raise CpmpError(f"cannot show a {kind!r} shape")
    return np.asarray(solid.vertices, dtype=float), np.asarray(solid.faces)


def _box_edges(low: Any, high: Any) -> Any:
    """The 12 edges (12, 2, 3) of the axis-aligned box `[low, high]`."""

    corners = {
        c: np.where(np.array(c, dtype=bool), high, low) for c in itertools.product((0, 1), repeat=3)
    }
    edges = [
        (a, b)
        for a in corners
        for b in corners
        if a < b and sum(x != y for x, y in zip(a, b, strict=True)) == 1
    ]
    return np.array([[corners[a], corners[b]] for a, b in edges], dtype=float)


def _scene_box(world: Any, placed: list[tuple[Any, Any]]) -> tuple[Any, Any]:
    """The box around the obstacles and objects (world frame): labels' regions are clipped
    to it (a `hand_in` region may reach 10 m out, as the glasshouse's do)."""
    points = [vertices for vertices, _faces in placed]
    points += [np.asarray([o.pose.xyz], dtype=float) for o in world.objects]
    cloud = np.vstack(points) if points else np.zeros((1, 3))
    return cloud.min(axis=0), cloud.max(axis=0)


def _camera(model: ViewModel) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(position, look_at) that frame the robot's workspace and the objects."""


    world = model.world
    kin = Kinematics(world.robot)
    qs = np.array([f.q for f in model.frames[:: max(1, len(model.frames) // 200)]])
    frames = kin.link_transforms(qs)
    points = [frames[:, :, :3, 3].reshape(-1, 3)]
    points.append(np.array([o.pose.xyz for o in world.objects]).reshape(-1, 3))
    points.append(np.array([o.pose.xyz for o in world.movable_obstacles]).reshape(-1, 3))
    cloud = np.vstack([p for p in points if len(p)])
    low, high = cloud.min(axis=0), cloud.max(axis=0)
    centre = (low + high) / 2
    radius = max(float(np.linalg.norm(high - low)) / 2, 0.3)
    direction = np.array([-0.6, -0.5, 0.75])  # from above and behind: walls hide less
    direction /= np.linalg.norm(direction)
    position = centre + direction * radius * 2.2
    px, py, pz = position.tolist()
    cx, cy, cz = centre.tolist()
    return (px, py, pz), (cx, cy, cz)


# --------------------------------------------------------------------------- the server


class Viewer:
    """A model shown by a viser server (`serve`)."""

    def __init__(self, model: ViewModel, host: str = "127.0.0.1", port: int = 8080) -> None:
        self.model = model
        with contextlib.redirect_stdout(io.StringIO()):  # viser's banner: we print our own
            self.server = viser.ViserServer(host=host, port=port, verbose=False)
        server = self.server
        world = model.world
        scene = server.scene
        scene.set_up_direction("+z")
        position, look_at = _camera(model)
        server.initial_camera.position = position
        server.initial_camera.look_at = look_at
        server.initial_camera.up = (0.0, 0.0, 1.0)
        # lights of our own: viser's default environment map is an image it would fetch
        # from the network, and without it the scene renders washed out
        scene.configure_environment_map(None)
        scene.configure_default_lights(False)
        scene.add_light_ambient("/light/ambient", intensity=0.8)
        scene.add_light_directional(
            "/light/sun", intensity=2.0, position=(position[0], position[1], position[2] + 2.0)
        )

        self.movable: dict[str, Any] = {}
        placed: list[tuple[Any, Any]] = []  # the obstacles' vertices in the world frame
        for index, obstacle in enumerate(world.obstacles):
            shape = obstacle.shape
            vertices, faces = _mesh(
                shape.kind, shape.size, shape.radius, shape.length, shape.mesh, shape.scale
            )
            tf = transform(obstacle.pose.xyz, obstacle.pose.rpy)
            placed.append((vertices @ tf[:3, :3].T + tf[:3, 3], faces))
            floor = obstacle.name == "floor"
            color = MOVABLE_COLOR if obstacle.movable else (FLOOR_COLOR if floor else STATIC_COLOR)
            # see-through walls: the robot is never hidden behind one
            opacity = None if floor else (0.85 if obstacle.movable else 0.55)
            handle = scene.add_mesh_simple(
                f"/world/obstacle_{index}",
                vertices,
                faces,
                color=color,
                opacity=opacity,
                position=tuple(tf[:3, 3]),
                wxyz=_wxyz(tf[:3, :3]),
                flat_shading=True,
            )
            if obstacle.movable:
                self.movable[obstacle.name] = handle
                scene.add_label(
                    f"/world/obstacle_{index}_label",
                    obstacle.name,
                    position=tuple(tf[:3, 3]),
                    anchor="bottom-center",
                )
        self.objects: dict[str, tuple[Any, Any]] = {}
        for index, obj in enumerate(world.objects):
            vertices, faces = _mesh("box", obj.size)
            tf = transform(obj.pose.xyz, obj.pose.rpy)
            kwargs: dict[str, Any] = dict(
                position=tuple(tf[:3, 3]), wxyz=_wxyz(tf[:3, :3]), flat_shading=True
            )
            plain = scene.add_mesh_simple(
                f"/world/object_{index}", vertices, faces, color=OBJECT_COLOR, **kwargs
            )
            lit = scene.add_mesh_simple(
                f"/world/object_{index}_lit",
                vertices,
                faces,
                color=LIT_COLOR,
                visible=False,
                **kwargs,
            )
            self.objects[obj.name] = (plain, lit)
            above = np.asarray(obj.pose.xyz) + np.asarray(obj.normal) * 0.04
            scene.add_label(
                f"/world/object_{index}_label",
                obj.name,
                position=tuple(above),
                anchor="bottom-center",
            )
        for index, label in enumerate(world.labels):
            if label.kind != "hand_in" or label.region_min is None or label.region_max is None:
                continue
            box_low, box_high = _scene_box(world, placed)
            low = np.maximum(np.asarray(label.region_min), box_low)
            high = np.minimum(np.asarray(label.region_max), box_high)
            if np.any(high <= low):
                continue
            scene.add_line_segments(
                f"/world/region_{index}", _box_edges(low, high), REGION_COLOR, thickness=0.004
            )
            scene.add_label(
                f"/world/region_{index}_label",
                label.atom,
                position=tuple((low + high) / 2),
                anchor="center-center",
            )

        self.movables: dict[str, Any] = {}
        for index, movable in enumerate(model.pick.movables if model.pick else ()):
            shape = movable.shape
            vertices, faces = _mesh(
                shape.kind, shape.size, shape.radius, shape.length, shape.mesh, shape.scale
            )
            red, green, blue = (int(round(255 * c)) for c in movable.color[:3])
            self.movables[movable.name] = scene.add_mesh_simple(
                f"/world/movable_{index}", vertices, faces, color=(red, green, blue),
                flat_shading=True,
                visible=False,
            )

        self.kin = Kinematics(world.robot)
        robot_model = self.kin.model
        self.links: list[Any] = []
        hand = set(self.kin.hand_links)
        for link in range(-1, len(robot_model.links)):
            frame = scene.add_frame(f"/robot/link{link + 1}", show_axes=False)
            self.links.append(frame)
            for g, geom in enumerate(robot_model.link_geoms(link)):
                vertices, faces = _mesh(
                    geom.kind, geom.size, geom.radius, geom.length, geom.mesh, geom.scale
                )
                tf = transform(geom.xyz, geom.rpy)
                scene.add_mesh_simple(
                    f"/robot/link{link + 1}/geom{g}",
                    vertices,
                    faces,
                    color=HAND_COLOR if link in hand else ROBOT_COLOR,
                    position=tuple(tf[:3, 3]),
                    wxyz=_wxyz(tf[:3, :3]),
                )

        gui = server.gui
        n = model.n
        self.caption = gui.add_markdown(model.caption(0))
        self.frame_slider = gui.add_slider(
            "frame", min=0, max=max(len(model.frames) - 1, 1), step=1, initial_value=0
        )
        self.step_slider = gui.add_slider("step", min=0, max=max(n, 1), step=1, initial_value=0)
        self.play = gui.add_checkbox("play", False)
        self.speed = gui.add_slider("speed", min=0.25, max=4.0, step=0.25, initial_value=1.0)
        self._lock = threading.RLock()
        self._syncing = False
        self.shown = -1

        @self.frame_slider.on_update
        def _(_event: Any) -> None:
            self.show(int(self.frame_slider.value))

        @self.step_slider.on_update
        def _(_event: Any) -> None:
            if not self._syncing:
                self.frame_slider.value = model.first_frame[int(self.step_slider.value)]  # type: ignore[misc]  # viser's setter, unseen by mypy

        self.show(0)

    @property
    def url(self) -> str:
        host = self.server.get_host()
        host = "127.0.0.1" if host in ("0.0.0.0", "") else host
        return f"http://{host}:{self.server.get_port()}/"

    def show(self, index: int) -> None:
        """Put the scene and the panel in frame `index`."""
        model = self.model
        index = min(max(index, 0), len(model.frames) - 1)
        with self._lock:
            frame = model.frames[index]
            transforms = self.kin.link_transforms(np.asarray(frame.q)[None, :])[0]
            with self.server.atomic():
                for handle, tf in zip(self.links, transforms, strict=True):
                    handle.position = tuple(tf[:3, 3])
                    handle.wxyz = _wxyz(tf[:3, :3])
                present = model.present(index)
                for name, handle in self.movable.items():
                    handle.visible = name in present
                lit = model.lit(index)
                for name, (plain, on) in self.objects.items():
                    plain.visible = name not in lit
                    on.visible = name in lit
                poses = model.object_poses(index)
                for name, handle in self.movables.items():
                    tf = poses.get(name)
                    handle.visible = tf is not None
                    if tf is not None:
                        handle.position = tuple(tf[:3, 3])
                        handle.wxyz = _wxyz(tf[:3, :3])
                self.caption.content = model.caption(index)
            self._syncing = True
            try:
                self.frame_slider.value = index  # type: ignore[misc]  # viser's setter, unseen by mypy
                self.step_slider.value = frame.step  # type: ignore[misc]  # viser's setter, unseen by mypy
            finally:
                self._syncing = False
            self.shown = index

    def run(self, seconds: float | None = None) -> None:
        """Serve until Ctrl-C (or for `seconds`), advancing the frame while "play" is on."""
        model = self.model
        started = time.monotonic()
        tick = FRAME_SECONDS
        try:
            while seconds is None or time.monotonic() - started < seconds:
                time.sleep(tick / max(float(self.speed.value), 0.25))
                if self.play.value:
                    following = self.shown + 1
                    if following >= len(model.frames):
                        following = 0
                    self.frame_slider.value = following  # type: ignore[misc]  # viser's setter, unseen by mypy
        except KeyboardInterrupt:
            pass

    def stop(self) -> None:
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()


