"""Rendering (motion/render.py): GIFs and PNG frames from the headless TinyRenderer."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import sitcalc
from motion.render import frame_plan, render_frames, render_gif, show_gui
from motion.trajectory import Trajectory, Waypoint
from motion.world import load_world
from sitcalc.errors import MotionError
from tests.test_validate import AT_B1, AT_B3, START, THEORY, WORLD

ROOT = Path(__file__).resolve().parent.parent


def _traj(
    plan: tuple[str, ...],
    points: list[tuple[tuple[float, ...], int]],
    transitions: tuple[tuple[int, int, int], ...],
) -> Trajectory:
    return Trajectory(
        ("joint_1", "joint_2", "joint_3"),
        tuple(Waypoint(q, s, plan[s - 1] if 1 <= s <= len(plan) else None) for q, s in points),
        plan,
        "",
        "",
        transitions,
    )


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    path = tmp_path_factory.mktemp("render") / "world.toml"
    path.write_text(WORLD, encoding="utf-8")
    return load_world(path)


def test_frame_plan_spreads_frames_along_the_path() -> None:
    traj = _traj(("press(b1)",), [(START, 0), (AT_B1, 1)], ((1, 0, 1),))
    plan = frame_plan(traj, max_frames=1000)
    assert len(plan) == math.ceil(1.2 / 0.04) + 1
    assert np.allclose(plan.qs[0], START) and np.allclose(plan.qs[-1], AT_B1)
    assert plan.situation[0] == 0 and plan.situation[-1] == 1
    assert len(frame_plan(traj, max_frames=7)) == 7
    still = _traj((), [(START, 0)], ())
    assert len(frame_plan(still)) == 1


def test_gif_has_the_frames_and_shows_the_robot(world, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    traj = _traj(("press(b1)",), [(START, 0), (AT_B1, 1)], ((1, 0, 1),))
    out = render_gif(traj, world, tmp_path / "out.gif", size=(160, 120), max_frames=6)
    assert out == tmp_path / "out.gif" and out.stat().st_size > 0
    with Image.open(out) as gif:
        assert gif.n_frames == 6
        assert gif.size == (160, 120)
        frames = []
        for index in range(gif.n_frames):
            gif.seek(index)
            frames.append(np.asarray(gif.convert("RGB")))
    # not one colour, and the arm moves: consecutive frames differ
    assert len(np.unique(frames[0].reshape(-1, 3), axis=0)) > 5
    assert not np.array_equal(frames[0], frames[-1])


def test_the_arm_is_in_the_picture(world) -> None:  # type: ignore[no-untyped-def]
    traj = _traj(("press(b1)",), [(START, 0), (AT_B1, 1)], ((1, 0, 1),))
    frames = render_frames(traj, world, size=(160, 120), max_frames=2)
    orange = (frames[0][:, :, 0] > 200) & (frames[0][:, :, 1] > 90) & (frames[0][:, :, 1] < 170)
    orange &= frames[0][:, :, 2] < 80
    assert orange.sum() > 20  # the arm's orange links are seen by the camera

    # the touched button lights up (yellow) at the end, not at the start
    def yellow(f: np.ndarray) -> int:
        return int(((f[:, :, 0] > 200) & (f[:, :, 1] > 180) & (f[:, :, 2] < 80)).sum())

    assert yellow(frames[0]) == 0 and yellow(frames[-1]) > 0


def test_doors_vanish_once_open(world, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    theory = sitcalc.loads(THEORY, "render_test.sc")
    closed = _traj(("press(b3)",), [(START, 0), (AT_B3, 1)], ((1, 0, 1),))
    opened = _traj(("open(d1)", "press(b3)"), [(START, 0), (AT_B3, 2)], ((2, 0, 1),))
    a = render_frames(closed, world, size=(160, 120), max_frames=2, theory=theory)
    b = render_frames(opened, world, size=(160, 120), max_frames=2, theory=theory)

    def brown(f: np.ndarray) -> int:
        r, g, bl = (f[:, :, k].astype(int) for k in range(3))
        return int(((r > 90) & (r < 170) & (g > 40) & (g < 110) & (bl < 70) & (r > g + 30)).sum())

    # the arm stands the same in both last frames: only the door (closed in the first plan,
    # open in the second) differs, and it is brown
    assert a[-1].shape == b[-1].shape
    differ = np.any(a[-1] != b[-1], axis=2)
    assert differ.sum() > 30
    assert brown(a[-1]) - brown(b[-1]) > 30
    assert brown(a[0]) - brown(b[0]) > 30


def test_png_frames(world, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    traj = _traj(("press(b1)",), [(START, 0), (AT_B1, 1)], ((1, 0, 1),))
    out = render_gif(traj, world, f"{tmp_path}/frames/", size=(64, 48), max_frames=3)
    assert sorted(p.name for p in out.iterdir()) == [
        "frame_0000.png",
        "frame_0001.png",
        "frame_0002.png",
    ]
    out = render_gif(traj, world, tmp_path / "shot.png", size=(64, 48), max_frames=2)
    assert sorted(p.name for p in out.glob("shot_*.png")) == ["shot_0000.png", "shot_0001.png"]


def test_gui_without_a_display_is_a_clear_error(world, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    traj = _traj((), [(START, 0)], ())
    with pytest.raises(MotionError, match="needs a display"):
        show_gui(traj, world)


def test_phone_world_renders(tmp_path: Path) -> None:
    world = load_world(ROOT / "examples" / "phone" / "world.toml")
    names = tuple(f"joint_{k}" for k in range(1, 6))
    traj = Trajectory(
        names,
        (Waypoint((0.0,) * 5, 0, None), Waypoint((0.0, 1.0, 0.5, 0.3, 0.2), 1, "push(key1)")),
        ("push(key1)",),
        "",
        "",
        (),
    )
    frames = render_frames(traj, world, size=(96, 72), max_frames=2)
    assert len(frames) == 2 and frames[0].shape == (72, 96, 3)
    assert len(np.unique(frames[1].reshape(-1, 3), axis=0)) > 5
