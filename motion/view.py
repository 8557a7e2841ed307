"""`cpmp view TRAJ.json`: a trajectory in 3D, in the browser.

The viewer is viser (a Python web server with a three.js client shipped in its wheel): the
robot (its URDF's collision geometry, or the generated arm's capsules and hand), the static
obstacles, the movable ones (shown only in the situations where their `present_while` holds),
the buttons and switches (lit while a label that refers to them holds) with their names, the
`hand_in` regions, the movable objects of a pick-and-place world (resting where the theory's
`at(O,P)` puts them, or in the hand by the grasp the trajectory records), and a panel with
the caption of the current frame (plan step, action, time, the shared fluents that hold), a
timeline slider over the frames, a step slider over the plan's steps, and a play switch.

Two parts: `ViewModel` is plain data (the frames, with their configuration, step and
situation; captions; which obstacles are present and which objects are lit), computed from
the trajectory, the world and the theory with the semantics the validator replays
(`motion.validate.situations`); `serve` shows a model with viser.

    cpmp view TRAJ.json [--world WORLD.toml] [--theory THEORY.sc] [--host H] [--port N]
              [--step K] [--seconds S] [--open]

The theory and the world are the ones the trajectory names (as written, else next to the
file), unless given. Registered through the entry-point group `cpmp.commands`
(`view = "motion.view:register"`).
"""

from __future__ import annotations

import argparse
import math
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sitcalc.errors import CpmpError
from sitcalc.frozen import frozen

FRAME_SECONDS = 0.05  # a timed trajectory: one frame every 50 ms of its time
FRAME_RADIANS = 0.05  # an untimed one: one frame every 0.05 rad of the largest joint move
MAX_FRAMES = 4000  # frames are spread more thinly beyond this

ROBOT_COLOR = (240, 130, 20)
HAND_COLOR = (200, 60, 20)
STATIC_COLOR = (170, 170, 180)
FLOOR_COLOR = (215, 215, 220)
MOVABLE_COLOR = (40, 170, 170)  # teal: apart from the robot's orange and the objects
OBJECT_COLOR = (60, 110, 220)
LIT_COLOR = (40, 200, 80)
REGION_COLOR = (120, 120, 255)


@frozen
class Frame:
    """One moment of the trajectory: the configuration `q`, the plan step being done (0: the
    start), the situation the world is in, the time (None: untimed), and `waypoint` when the
    frame is exactly at one (else the segment's end waypoint is `segment`)."""

    q: tuple[float, ...]
    step: int
    situation: int
    t: float | None
    segment: int
    waypoint: int | None


# --------------------------------------------------------------------------- the model


def _resolve(path: str, traj_file: Path, what: str, option: str) -> Path:
    """A file the trajectory names: as written (relative to the working directory), else
    next to the trajectory file."""
    if not path:
        raise CpmpError(f"{traj_file}: the trajectory names no {what}; give {option}")
    candidates = [Path(path), traj_file.parent / path, traj_file.parent / Path(path).name]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise CpmpError(
        f"{traj_file}: the {what} it names, {path!r}, is not found (relative to the "
        f"working directory or to the trajectory); give {option}"
    )


class ViewModel:
    """What the viewer shows, frame by frame (the module docstring)."""

    def __init__(self, traj: Any, world: Any, theory: Any, pick: Any = None) -> None:
        from .validate import shared_atoms, situations

        self.traj = traj
        self.world = world
        self.theory = theory
        self.pick = pick  # motion.pickworld.PickWorld, or None
        if not traj.waypoints:
            raise CpmpError("the trajectory has no waypoints")
        if len(traj.waypoints[0].q) != world.robot.dof:
            raise CpmpError(
                f"the trajectory has {len(traj.waypoints[0].q)} joints, the world's "
                f"robot {world.robot.dof}"
            )
        atoms = frozenset(world.label_atoms) | frozenset(pick.atoms() if pick else ())
        labeled = frozenset(shared_atoms(theory)) & atoms
        self.sit = situations(theory, world, traj.plan, labeled)
        self.n = len(traj.plan)
        self.frames = tuple(self._frames())
        self.first_frame = self._first_frames()
        self._kin: Any = None
        if pick is not None:
            self._check_held()

    # ------------------------------------------------------------------ frames

    def _frames(self) -> list[Frame]:
        import numpy as np

        traj = self.traj
        q = np.array([w.q for w in traj.waypoints], dtype=float)
        times = traj.times
        sits = traj.situations()
        arcs = {(i, j) for _s, i, j in traj.transitions}
        counts = []
        for i in range(len(q) - 1):
            if times:
                span = times[i + 1] - times[i]
                counts.append(max(1, math.ceil(span / FRAME_SECONDS - 1e-9)))
            else:
                move = float(np.max(np.abs(q[i + 1] - q[i]))) if len(q) > 1 else 0.0
                counts.append(max(1, math.ceil(move / FRAME_RADIANS - 1e-9)))
        total = sum(counts)
        if total > MAX_FRAMES:  # thin out evenly, keeping a frame a segment at least
            counts = [max(1, c * MAX_FRAMES // total) for c in counts]
        sampler = _Sampler(traj) if times and traj.timing.samples else None
        frames = [Frame(tuple(q[0].tolist()), 0, 0, 0.0 if times else None, 0, 0)]
        done_step = 0
        for i, count in enumerate(counts):
            end = traj.waypoints[i + 1]
            # steps without motion between the last step and this one: a frame each
            for k in range(done_step + 1, end.step):
                frames.append(self._hold(frames[-1], k))
            done_step = max(done_step, end.step)
            inside = sits[i + 1] - (1 if (i, i + 1) in arcs else 0)
            for j in range(1, count + 1):
                u = j / count
                at_end = j == count
                if times:
                    t = times[i] + u * (times[i + 1] - times[i])
                    if at_end:
                        point = q[i + 1]
                    elif sampler is not None:
                        point = sampler.at(t)
                    else:
                        point = q[i] + u * (q[i + 1] - q[i])
                else:
                    t = None
                    point = q[i + 1] if at_end else q[i] + u * (q[i + 1] - q[i])
                frames.append(
                    Frame(
                        q=tuple(float(x) for x in point),
                        step=end.step,
                        situation=sits[i + 1] if at_end else inside,
                        t=None if t is None else float(t),
                        segment=i + 1,
                        waypoint=i + 1 if at_end else None,
                    )
                )
        for k in range(done_step + 1, self.n + 1):  # steps without motion at the end
            frames.append(self._hold(frames[-1], k))
        return frames

    @staticmethod
    def _hold(last: Frame, step: int) -> Frame:
        """A step whose action does not move the robot: it stands where it is in s(step)."""
        return Frame(last.q, step, step, last.t, last.segment, last.waypoint)

    def _first_frames(self) -> tuple[int, ...]:
        """For each step 0..n the first frame of it (the frame before, for a step without
        frames)."""
        out: list[int] = []
        for k in range(self.n + 1):
            found = next((i for i, f in enumerate(self.frames) if f.step >= k), None)
            out.append(len(self.frames) - 1 if found is None else found)
        return tuple(out)

    # ------------------------------------------------------------------ what holds

    def holding(self, index: int) -> frozenset[str]:
        """The shared atoms true in the frame's situation."""
        return self.sit.valuations[self.frames[index].situation]

    def present(self, index: int) -> frozenset[str]:
        """The movable obstacles present in the frame's situation."""
        return self.sit.present[self.frames[index].situation]

    def lit(self, index: int) -> frozenset[str]:
        """The objects a `hand_near` label that holds refers to."""
        atoms = self.holding(index)
        return frozenset(
            la.object for la in self.world.labels if la.kind == "hand_near" and la.atom in atoms
        )

    # ------------------------------------------------------------------ pick and place

    def _check_held(self) -> None:
        """A pick-and-place trajectory must say what the hand holds wherever the theory
        holds something (the grasp is not in the theory)."""
        names = {m.name for m in self.pick.movables}
        for index, w in enumerate(self.traj.waypoints):
            holding = {a[len("holding("):-1] for a in self.traj.labels[index]
                       if a.startswith("holding(")} if self.traj.labels else set()
            held = self.traj.held[index] if self.traj.held else None
            if holding and (held is None or held.object not in holding):
                raise CpmpError(
                    f"waypoint {index} (step {w.step}): the hand holds "
                    f"{', '.join(sorted(holding))}, but the trajectory does not record the "
                    "grasp (a file written before `held` was recorded: plan it again)")
            if held is not None and held.object not in names:
                raise CpmpError(f"waypoint {index}: the trajectory holds {held.object!r}, "
                                "which is not a movable object of the world")

    def object_poses(self, index: int) -> dict[str, Any]:
        """The 4x4 world transform of every movable object in frame `index`: in the hand
        (the hand link's frame times the recorded grasp) or resting at the pose the frame's
        situation gives it (`at(O,P)`); an object neither held nor at a pose is left out."""
        from .robot import Kinematics, transform

        if self.pick is None:
            return {}
        frame = self.frames[index]
        at = frame.waypoint if frame.waypoint is not None else frame.segment
        held = self.traj.held[at] if self.traj.held else None
        out: dict[str, Any] = {}
        if held is not None:
            if self._kin is None:
                self._kin = Kinematics(self.world.robot)
            import numpy as np

            kin = self._kin
            hand = kin.link_transforms(np.asarray(frame.q)[None, :])[0, kin.hand_index + 1]
            out[held.object] = hand @ transform(held.xyz, held.rpy)
        atoms = self.holding(index)
        for movable in self.pick.movables:
            if movable.name in out:
                continue
            for pose in self.pick.poses_of(movable):
                if f"at({movable.name},{pose.name})" in atoms:
                    out[movable.name] = self.pick.object_matrix(movable, pose)
                    break
        return out

    def caption(self, index: int) -> str:
        """The frame's caption (Markdown): the step and its action, where in time, what
        holds."""
        frame = self.frames[index]
        if frame.step == 0:
            head = "**Start** (situation s0)"
        elif frame.step <= self.n:
            head = f"**Step {frame.step} of {self.n}: `{self.traj.plan[frame.step - 1]}`**"
        else:
            head = f"**After the plan** (step {frame.step})"
        where = []
        if frame.t is not None:
            where.append(f"t = {frame.t:.2f} s of {self.traj.timing.duration:.2f} s")
        count = len(self.traj.waypoints)
        if frame.waypoint is not None:
            where.append(f"waypoint {frame.waypoint} of {count - 1}")
        else:
            where.append(f"between waypoints {frame.segment - 1} and {frame.segment}")
        atoms = sorted(self.holding(index))
        holds = ", ".join(f"`{a}`" for a in atoms) if atoms else "none"
        present = sorted(self.present(index))
        lines = [head, " · ".join(where), f"shared fluents true: {holds}"]
        if self.world.movable_obstacles:
            lines.append("present: " + (", ".join(f"`{o}`" for o in present) or "none"))
        return "\n\n".join(lines)

    def step_text(self, step: int) -> str:
        if step == 0:
            return "start"
        return self.traj.plan[step - 1] if step <= self.n else "after the plan"


class _Sampler:
    """Positions of a timed trajectory between its samples (linear in time between two
    samples: at 100 Hz far finer than a frame)."""

    def __init__(self, traj: Any) -> None:
        import numpy as np

        samples = traj.timing.samples
        self.t = np.array([s.t for s in samples], dtype=float)
        self.q = np.array([s.q for s in samples], dtype=float)

    def at(self, t: float) -> Any:
        import numpy as np

        return np.array([np.interp(t, self.t, self.q[:, j]) for j in range(self.q.shape[1])])


def load_model(
    traj_path: str | Path, world_path: str | None = None, theory_path: str | None = None
) -> ViewModel:
    """Read the trajectory, its world and theory, and make the model."""
    import sitcalc

    from .pickworld import has_movables, load_pick_world
    from .trajectory import read_trajectory
    from .world import load_world

    traj_file = Path(traj_path)
    traj = read_trajectory(traj_file)
    world_file = (
        Path(world_path)
        if world_path
        else _resolve(traj.world, traj_file, "world", "--world WORLD.toml")
    )
    theory_file = (
        Path(theory_path)
        if theory_path
        else _resolve(traj.theory, traj_file, "theory", "--theory THEORY.sc")
    )
    if not theory_file.is_file():
        raise CpmpError(f"{theory_file}: no such file")
    world = load_world(world_file)
    theory = sitcalc.load(str(theory_file))
    pick = load_pick_world(world_file, world) if has_movables(world_file) else None
    return ViewModel(traj, world, theory, pick)


# --------------------------------------------------------------------------- geometry


def _wxyz(rot: Any) -> tuple[float, float, float, float]:
    from .robot import matrix_quaternion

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
    import numpy as np
    import trimesh

    if kind == "box":
        solid = trimesh.creation.box(extents=[max(float(s), 1e-6) for s in size])
    elif kind == "sphere":
        solid = trimesh.creation.icosphere(subdivisions=2, radius=radius)
    elif kind == "cylinder":
        solid = trimesh.creation.cylinder(radius=radius, height=length, sections=24)
    elif kind == "capsule":
        solid = trimesh.creation.capsule(height=length, radius=radius, count=[12, 12])
    elif kind == "mesh" and mesh is not None:
        from .robot import load_mesh

        vertices, faces = load_mesh(mesh)
        return np.asarray(vertices, dtype=float) * np.asarray(scale, dtype=float), faces
    else:
        raise CpmpError(f"cannot show a {kind!r} shape")
    return np.asarray(solid.vertices, dtype=float), np.asarray(solid.faces)


def _box_edges(low: Any, high: Any) -> Any:
    """The 12 edges (12, 2, 3) of the axis-aligned box `[low, high]`."""
    import itertools

    import numpy as np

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
    import numpy as np

    points = [vertices for vertices, _faces in placed]
    points += [np.asarray([o.pose.xyz], dtype=float) for o in world.objects]
    cloud = np.vstack(points) if points else np.zeros((1, 3))
    return cloud.min(axis=0), cloud.max(axis=0)


def _camera(model: ViewModel) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(position, look_at) that frame the robot's workspace and the objects."""
    import numpy as np

    from .robot import Kinematics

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
        import contextlib
        import io

        import numpy as np
        import viser

        from .robot import Kinematics, transform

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
        import numpy as np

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
        import contextlib
        import io

        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()


# --------------------------------------------------------------------------- the command


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"a port is 1 to 65535, not {value}")
    return value


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text}")
    return value


def _step(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a step number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a step >= 0, got {value}")
    return value


def register(subparsers: Any) -> None:
    """Add the `view` subcommand (entry point of the group `cpmp.commands`)."""
    from sitcalc.cli import HELP_FORMAT, examples

    p = subparsers.add_parser(
        "view",
        help="look at a trajectory in 3D in the browser",
        description="Serve an interactive 3D view of a trajectory (viser): the robot, the "
        "obstacles and objects, movable obstacles appearing and vanishing with the state, a "
        "timeline over the frames and the plan's steps, and the current step's caption. Open "
        "the address it prints in a browser; Ctrl-C stops it.",
        formatter_class=HELP_FORMAT,
        epilog=examples(
            "cpmp view out/phone.json", "cpmp view out/glasshouse.json --step 3 --port 8081"
        ),
    )
    p.add_argument("trajectory", metavar="TRAJ.json", help="a trajectory (cpmp plan --out)")
    p.add_argument(
        "--world", metavar="WORLD.toml", help="the world (default: the one the trajectory names)"
    )
    p.add_argument(
        "--theory", metavar="THEORY.sc", help="the theory (default: the one the trajectory names)"
    )
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="the address to serve on (default 127.0.0.1, this machine only)",
    )
    p.add_argument(
        "--port",
        type=_port,
        default=8080,
        help="the port to serve on (default 8080; the next free one if taken)",
    )
    p.add_argument(
        "--step",
        type=_step,
        default=0,
        metavar="K",
        help="show plan step K first (default 0, the start)",
    )
    p.add_argument(
        "--seconds",
        type=_positive,
        default=None,
        metavar="S",
        help="stop after S seconds (default: serve until Ctrl-C)",
    )
    p.add_argument(
        "--open", action="store_true", help="open the address in the default web browser"
    )
    p.set_defaults(run=run_view)


def run_view(args: argparse.Namespace) -> int:
    from sitcalc.cli import expect_file

    if not Path(args.trajectory).is_file():
        raise CpmpError(f"{args.trajectory}: no such file")
    usage = "cpmp view TRAJ.json [--world WORLD.toml] [--theory THEORY.sc]"
    expect_file(args.trajectory, "trajectory", usage)
    if args.world:
        expect_file(args.world, "world", usage)
    if args.theory:
        expect_file(args.theory, "theory", usage)
    try:
        import viser  # noqa: F401
    except ImportError:
        raise CpmpError(
            "cpmp view needs viser: pip install viser (or the project's 'view' extra)"
        ) from None
    model = load_model(args.trajectory, args.world, args.theory)
    if args.step > model.n:
        raise CpmpError(f"--step {args.step}: the plan has {model.n} steps")
    viewer = Viewer(model, args.host, args.port)
    try:
        viewer.show(model.first_frame[args.step])
        sys.stdout.write(
            f"cpmp view: {viewer.url}  ({len(model.frames)} frames, "
            f"{model.n} steps; Ctrl-C stops)\n"
        )
        sys.stdout.flush()
        if args.open:
            import webbrowser

            webbrowser.open(viewer.url)
        viewer.run(args.seconds)
    finally:
        viewer.stop()
    return 0
