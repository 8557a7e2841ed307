"""Writing frames out: a GIF (one palette) or PNG frames; pybullet's GUI window."""

from __future__ import annotations

import io
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from motion.decoding.trajectory import Trajectory
from motion.errors import MotionError
from motion.render.framing import scene_bounds
from motion.render.painter import make_painter
from motion.render.plan import frame_plan, present_obstacles
from motion.render.scene import Scene
from motion.render.style import FPS, MAX_FRAMES, SIZE
from motion.world import World
from sitcalc.check.theory import Theory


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

    painter = make_painter(traj, world, size, max_frames, theory, annotate)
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
    scene = Scene(world, mode="gui")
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
