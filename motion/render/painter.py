"""Frames: the static scene drawn once per set of present obstacles, the arm per frame,
composited by depth, the annotations pasted."""

from __future__ import annotations

import numpy as np

from motion.decoding.trajectory import Trajectory
from motion.errors import MotionError
from motion.render.annotate import (
    Tag,
    caption_bar,
    layout_sizes,
    layout_tags,
    make_tags,
    paste_image,
)
from motion.render.framing import fit_camera, framed_points
from motion.render.plan import FramePlan, frame_plan, present_obstacles, step_caption
from motion.render.scene import Scene
from motion.render.style import MAX_FRAMES, SIZE
from motion.world import World
from sitcalc.check.theory import Theory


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
        self.bar, self.px, tag_px = layout_sizes(size, annotate)
        width, height = size
        self.view_size = (width, height - self.bar)
        self.scene = Scene(world)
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
            self.tags: list[Tag] = []
            self.corners: list[tuple[int, int]] = []
            if annotate:
                bounds = framed_points(world, plan.qs)
                box = np.array([bounds.min(axis=0), bounds.max(axis=0)])
                self.tags = make_tags(world, self.camera, box, tag_px, self._seen())
                self.corners = layout_tags(self.tags, self.view_size)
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
            paste_image(view, tag.image(state), x, y)
        line1, line2 = self.caption(f)
        n = len(self.traj.plan)
        step = int(self.plan.step[f])
        progress = 1.0 if n == 0 else min(max(step, 0), n) / n
        key = (line1, line2, progress)
        bar = self.bars.get(key)
        if bar is None:
            bar = caption_bar(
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


def make_painter(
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
    painter = make_painter(traj, world, size, max_frames, theory, annotate, composite)
    try:
        out: list[np.ndarray] = []
        for f, hold in enumerate(painter.plan.hold.tolist()):
            out.extend([painter.frame(f)] * hold)
        return out
    finally:
        painter.close()


