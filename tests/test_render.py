"""Rendering (motion/render/): GIFs and PNG frames from the headless TinyRenderer, with
captions, name tags, held frames at label changes and a fitted camera."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import sitcalc
from motion import render
from motion.decoding.trajectory import Trajectory, Waypoint
from motion.errors import MotionError
from motion.render import (
    END_HOLD,
    HOLD,
    START_HOLD,
    annotate,
    fit_camera,
    frame_plan,
    framed_points,
    framing,
    render_frames,
    render_gif,
    show_gui,
    step_caption,
)
from motion.world import World, load_world
from tests.test_validate import AT_B1, AT_B3, START, THEORY, WORLD

ROOT = Path(__file__).resolve().parent.parent
SMALL = (240, 180)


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


NEAR_B1 = (0.0, 1.05, 0.0)  # on the way to b1, not touching it yet


def _press_release() -> Trajectory:
    """press(b1) (start -> near b1 -> touching b1), release(b1), open(d1) (no motion),
    press(b3): three label changes and one step that does not move."""
    return _traj(
        ("press(b1)", "release(b1)", "open(d1)", "press(b3)"),
        [(START, 0), (NEAR_B1, 1), (AT_B1, 1), (NEAR_B1, 2), (AT_B3, 4)],
        ((1, 1, 2), (2, 2, 3), (4, 3, 4)),
    )


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> World:
    path = tmp_path_factory.mktemp("render") / "world.toml"
    path.write_text(WORLD, encoding="utf-8")
    return load_world(path)


@pytest.fixture(scope="module")
def theory() -> sitcalc.Theory:
    return sitcalc.loads(THEORY, "render_test.sc")


def _shown_at(plan, f: int) -> int:  # type: ignore[no-untyped-def]
    """The index in the animation where distinct frame `f` first shows."""
    return int(plan.hold[:f].sum())


def _first_touch(plan) -> int:  # type: ignore[no-untyped-def]
    """The distinct frame where the first transition (segment 1: touching b1) ends."""
    return next(f for f in range(len(plan)) if plan.segment[f] == 1 and plan.t[f] == 1.0)


def _yellow(f: np.ndarray) -> np.ndarray:
    return (f[:, :, 0] > 200) & (f[:, :, 1] > 170) & (f[:, :, 2] < 80)


# --------------------------------------------------------------------------- frame plans


def test_frames_are_held_at_every_label_change_and_still_step() -> None:
    traj = _press_release()
    plan = frame_plan(traj)
    held = {int(f): int(plan.hold[f]) for f in np.nonzero(plan.hold > 1)[0]}
    # the start, the three label changes (ends of the transitions), open(d1) and the end
    assert held[0] == START_HOLD
    arrivals = [  # where each transition (segments 1, 2 and 3) ends
        next(f for f in range(len(plan)) if plan.segment[f] == seg and plan.t[f] == 1.0)
        for seg in (1, 2, 3)
    ]
    assert [int(plan.step[f]) for f in arrivals] == [1, 2, 4]
    assert [held[f] for f in arrivals[:2]] == [HOLD, HOLD]
    assert held[arrivals[2]] == max(HOLD, END_HOLD) and arrivals[2] == len(plan) - 1
    # open(d1) moves nothing: a frame of its own, held, at the pose release(b1) left
    (still,) = [f for f in range(len(plan)) if plan.step[f] == 3]
    assert held[still] == HOLD and plan.situation[still] == 3
    assert np.allclose(plan.qs[still], NEAR_B1)
    assert set(held) == {0, *arrivals, still}
    # every moving frame shows once; the animation counts the held frames as often
    assert plan.frames == int(plan.hold.sum()) == len(plan) - len(held) + sum(held.values())


def test_frame_plan_steps_and_situations() -> None:
    traj = _press_release()
    plan = frame_plan(traj)
    assert np.all(np.diff(plan.step) >= 0)  # the steps come in order
    assert set(plan.step.tolist()) == {0, 1, 2, 3, 4}
    assert np.allclose(plan.qs[0], START) and np.allclose(plan.qs[-1], AT_B3)
    for f in range(len(plan)):
        step, t, seg = int(plan.step[f]), float(plan.t[f]), int(plan.segment[f])
        if seg in (1, 2, 3) and t < 1.0:  # inside a transition: before its action
            assert plan.situation[f] == step - 1
        if seg == 0:  # moving to b1 before touching it
            assert plan.situation[f] == 0 and step == 1
    assert plan.situation[-1] == 4


def test_frame_plan_spacing_and_budget() -> None:
    traj = _traj(("press(b1)",), [(START, 0), (AT_B1, 1)], ((1, 0, 1),))
    plan = frame_plan(traj, frame_step=0.1)
    assert len(plan) == 1 + 12  # the start, then 1.2 rad in steps of 0.1
    assert np.allclose(np.diff(plan.qs[:, 1]), 0.1)
    assert len(frame_plan(traj, max_frames=7)) == 7
    # the budget never drops a segment that moves: every touch keeps its frame
    plan = frame_plan(_press_release(), max_frames=2)
    assert len(plan) == 1 + 4 + 1 and sorted(set(plan.segment.tolist())) == [-1, 0, 1, 2, 3]
    still = _traj((), [(START, 0)], ())
    assert len(frame_plan(still)) == 1
    with pytest.raises(MotionError, match="max_frames"):
        frame_plan(traj, max_frames=0)


def test_captions_name_the_step_and_action() -> None:
    traj = _press_release()
    assert step_caption(traj, 0) == "start  (4 actions to go)"
    assert step_caption(traj, 2) == "step 2/4  release(b1)"
    assert step_caption(traj, 5) == "after the plan"


# --------------------------------------------------------------------------- pictures


def test_gif_holds_the_label_changes(world: World, theory: sitcalc.Theory, tmp_path: Path) -> None:
    traj = _press_release()
    out = render_gif(traj, world, tmp_path / "out.gif", size=SMALL, fps=10, theory=theory)
    plan = frame_plan(traj)
    assert out == tmp_path / "out.gif"
    with Image.open(out) as gif:
        assert gif.size == SMALL
        durations = []
        for index in range(gif.n_frames):
            gif.seek(index)
            durations.append(gif.info["duration"])
    # one GIF frame per distinct frame, a held one lasting its hold (100 ms a frame at 10 fps)
    assert gif.n_frames == len(plan)
    assert durations == [100 * int(h) for h in plan.hold]


def test_every_frame_is_captioned_with_its_step(world: World, theory: sitcalc.Theory) -> None:
    traj = _press_release()
    plan = frame_plan(traj)
    frames = render_frames(traj, world, size=SMALL, theory=theory)
    assert len(frames) == plan.frames and frames[0].shape == (SMALL[1], SMALL[0], 3)
    bar, px, _ = annotate.layout_sizes(SMALL, True)
    distinct = []
    f = 0
    for index in range(len(plan)):
        distinct.append(frames[f])
        # a held frame is the same picture, shown hold times
        assert all(frames[f + k] is frames[f] for k in range(int(plan.hold[index])))
        f += int(plan.hold[index])
    for index, frame in enumerate(distinct):
        step = int(plan.step[index])
        top = frame[:bar]
        expected = annotate.caption_bar(
            SMALL[0],
            bar,
            step_caption(traj, step),
            _holds_line(world, plan, index),
            world.name,
            min(step, 4) / 4,
            px,
        )
        assert np.array_equal(top, expected), f"frame {index}: not the caption of step {step}"
        assert np.all(top > 200, axis=2).sum() > 20  # white text on the dark bar
    # the captions differ where the actions do
    first = {int(plan.step[i]): distinct[i][:bar] for i in range(len(plan))}
    assert not np.array_equal(first[1], first[2])


def _holds_line(world: World, plan, index: int) -> str:  # type: ignore[no-untyped-def]
    """The caption's second line for frame `index`: the labels true at its configuration."""
    from motion.checkers.geometry import LabelFunctions
    from motion.world.robot import Kinematics

    labels = LabelFunctions(world)
    truth = labels.truth(Kinematics(world.robot).hand_points(plan.qs[index][None, :]))[0]
    atoms = [a for a, v in zip(labels.atoms, truth, strict=True) if v]
    return "holds: " + ", ".join(atoms) if atoms else ""


def _find(image: np.ndarray, template: np.ndarray) -> bool:
    """Whether `template` occurs in `image` pixel for pixel."""
    h, w = template.shape[:2]
    first = np.all(
        image[: image.shape[0] - h + 1, : image.shape[1] - w + 1] == template[0, 0], axis=2
    )
    for y, x in zip(*np.nonzero(first), strict=True):
        if np.array_equal(image[y : y + h, x : x + w], template):
            return True
    return False


def test_objects_and_doors_are_tagged_by_name(world: World, theory: sitcalc.Theory) -> None:
    size = (480, 360)
    traj = _press_release()
    frames = render_frames(traj, world, size=size, max_frames=8, theory=theory)
    bare = render_frames(traj, world, size=size, max_frames=8, theory=theory, annotate=False)
    _, _, tag_px = annotate.layout_sizes(size, True)
    font = annotate.tag_font(tag_px)
    plan = frame_plan(traj, 8)
    start, touch = frames[0], frames[_shown_at(plan, _first_touch(plan))]
    for name in ("b1", "b2", "b3", "d1"):
        assert _find(start, annotate.tag_image(name, font, render.TAG, True)), name
    # at the touch, b1's tag is yellow; once open(d1) is done the door's tag says so
    assert _find(touch, annotate.tag_image("b1", font, render.TAG_LIT, True))
    assert not _find(touch, annotate.tag_image("b1", font, render.TAG, True))
    assert _find(frames[-1], annotate.tag_image("d1 (absent)", font, render.TAG_GONE, True))
    # without annotations: no caption bar, no tags
    assert not _find(bare[0], annotate.tag_image("b1", font, render.TAG, True))
    assert bare[0].shape == start.shape


def test_the_arm_and_the_touch_are_in_the_picture(world: World) -> None:
    traj = _traj(("press(b1)",), [(START, 0), (AT_B1, 1)], ((1, 0, 1),))
    frames = render_frames(traj, world, size=(160, 120), max_frames=2, annotate=False)
    first, last = frames[0], frames[-1]
    orange = (first[:, :, 0] > 200) & (first[:, :, 1] > 90) & (first[:, :, 1] < 170)
    orange &= first[:, :, 2] < 80
    assert orange.sum() > 20  # the arm's orange links are seen by the camera
    # the touched button lights up (yellow) at the end, not at the start
    assert _yellow(first).sum() == 0 and _yellow(last).sum() > 0


def test_composited_frames_equal_whole_drawings(world: World, theory: sitcalc.Theory) -> None:
    traj = _press_release()
    fast = render_frames(traj, world, size=SMALL, max_frames=10, theory=theory, annotate=False)
    whole = render_frames(
        traj, world, size=SMALL, max_frames=10, theory=theory, annotate=False, composite=False
    )
    assert len(fast) == len(whole)
    for a, b in zip(fast, whole, strict=True):
        assert np.any(a != b, axis=2).sum() <= 3  # rasterization ties at the arm's edge
    plan = frame_plan(traj, 10)
    assert _yellow(fast[_shown_at(plan, _first_touch(plan))]).sum() > 0  # the lit button


URDF_WORLD = """\
[robot]
urdf = "kuka_iiwa/model.urdf"
hand = "lbr_iiwa_link_7"
hand_offset = [0.0, 0.0, 0.05]
hand_radius = 0.03

[[obstacle]]
name = "table"
shape = "box"
size = [0.3, 0.6, 0.4]
pos = [0.6, 0.0, 0.2]

[[object]]
name = "knob"
pos = [0.6, 0.0, 0.45]
size = [0.06, 0.06, 0.1]
normal = [0.0, 0.0, 1.0]

[[label]]
atom = "touching(knob)"
object = "knob"
"""


def test_a_urdf_robot_composites_like_a_whole_drawing(tmp_path: Path) -> None:
    path = tmp_path / "kuka.toml"
    path.write_text(URDF_WORLD, encoding="utf-8")
    kuka = load_world(path)
    names = tuple(f"j{k}" for k in range(7))
    traj = Trajectory(
        names,
        (Waypoint((0.0,) * 7, 0, None), Waypoint((0.8, 0.9, 0.0, -1.2, 0.0, 0.6, 0.0), 1, "go")),
        ("go",),
        "",
        "",
        (),
    )
    fast = render_frames(traj, kuka, size=SMALL, max_frames=4, annotate=False)
    whole = render_frames(traj, kuka, size=SMALL, max_frames=4, annotate=False, composite=False)
    for a, b in zip(fast, whole, strict=True):
        assert np.any(a != b, axis=2).sum() <= 3
    assert len(np.unique(fast[-1].reshape(-1, 3), axis=0)) > 5


def test_doors_vanish_once_open(world: World, theory: sitcalc.Theory) -> None:
    closed = _traj(("press(b3)",), [(START, 0), (AT_B3, 1)], ((1, 0, 1),))
    opened = _traj(("open(d1)", "press(b3)"), [(START, 0), (AT_B3, 2)], ((2, 0, 1),))
    kwargs = {"size": (160, 120), "max_frames": 2, "theory": theory, "annotate": False}
    a = render_frames(closed, world, **kwargs)  # type: ignore[arg-type]
    b = render_frames(opened, world, **kwargs)  # type: ignore[arg-type]

    def brown(f: np.ndarray) -> int:
        r, g, bl = (f[:, :, k].astype(int) for k in range(3))
        return int(((r > 90) & (r < 170) & (g > 40) & (g < 110) & (bl < 70) & (r > g + 30)).sum())

    # the arm stands the same in both last frames: only the door (closed in the first plan,
    # open in the second) differs, and it is brown
    assert a[-1].shape == b[-1].shape
    assert np.any(a[-1] != b[-1], axis=2).sum() > 30
    assert brown(a[-1]) - brown(b[-1]) > 30
    assert brown(a[0]) > 30  # present at the start of both plans
    assert brown(b[0]) > 30


def test_the_camera_frames_the_robot_and_the_objects(world: World) -> None:
    traj = _press_release()
    plan = frame_plan(traj)
    size = (320, 200)
    cam = fit_camera(world, size, plan.qs)
    pixels, front = cam.project(framed_points(world, plan.qs))
    assert front.all()
    assert pixels.min() >= 0 and np.all(pixels.max(axis=0) <= np.array(size))
    # fitted, not merely inside: the framed points span the picture up to the margin
    span = (pixels.max(axis=0) - pixels.min(axis=0)) / np.array(size)
    assert span.max() > 1 - 2 * render.MARGIN - 0.02


def test_the_camera_looks_past_walls(tmp_path: Path) -> None:
    # a tall wall on the side the button faces: the default view would look through it
    text = WORLD.replace(
        '[[obstacle]]\nname = "pillar"',
        '[[obstacle]]\nname = "screen"\nshape = "box"\nsize = [0.05, 3.0, 1.6]\n'
        'pos = [-0.9, 0.0, 0.8]\n\n[[obstacle]]\nname = "pillar"',
    )
    path = tmp_path / "walled.toml"
    path.write_text(text, encoding="utf-8")
    walled = load_world(path)
    cam = fit_camera(walled, (320, 240))
    view = np.asarray(cam.view).reshape(4, 4).T
    eye = -view[:3, :3].T @ view[:3, 3]
    wall = np.array([[-0.925, -1.5, 0.0], [-0.875, 1.5, 1.6]])
    looks = np.array([o.face()[0] for o in walled.objects], dtype=float)
    assert framing.hidden_points(eye, looks, wall[None]) == 0
    assert framing.hidden_points(np.array([-2.0, 0.0, 0.5]), looks[:1], wall[None]) == 1


def test_png_frames_repeat_held_frames(world: World, tmp_path: Path) -> None:
    traj = _traj(("press(b1)",), [(START, 0), (AT_B1, 1)], ((1, 0, 1),))
    out = render_gif(traj, world, f"{tmp_path}/frames/", size=(64, 48), max_frames=2)
    names = sorted(p.name for p in out.iterdir())
    assert len(names) == START_HOLD + max(HOLD, END_HOLD)
    assert names[0] == "frame_0000.png" and names[-1] == f"frame_{len(names) - 1:04d}.png"
    first = np.asarray(Image.open(out / names[0]))
    assert np.array_equal(first, np.asarray(Image.open(out / names[START_HOLD - 1])))
    assert not np.array_equal(first, np.asarray(Image.open(out / names[START_HOLD])))
    out = render_gif(traj, world, tmp_path / "shot.png", size=(64, 48), max_frames=2)
    assert len(list(out.glob("shot_*.png"))) == len(names)


def test_bad_sizes_and_rates_are_clear_errors(world: World, tmp_path: Path) -> None:
    traj = _traj(("press(b1)",), [(START, 0), (AT_B1, 1)], ((1, 0, 1),))
    with pytest.raises(MotionError, match="at least 16x16"):
        render_frames(traj, world, size=(8, 8))
    with pytest.raises(MotionError, match="fps"):
        render_gif(traj, world, tmp_path / "x.gif", fps=0)
    wrong = Trajectory(("a", "b"), (Waypoint((0.0, 0.0), 0, None),), (), "", "", ())
    with pytest.raises(MotionError, match="2 joints"):
        render_frames(wrong, world)


def test_gui_without_a_display_is_a_clear_error(
    world: World, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    traj = _traj((), [(START, 0)], ())
    with pytest.raises(MotionError, match="needs a display"):
        show_gui(traj, world)


def test_phone_world_renders_with_every_button_tagged() -> None:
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
    frames = render_frames(traj, world, max_frames=2)
    assert frames[0].shape == (render.SIZE[1], render.SIZE[0], 3)
    _, _, tag_px = annotate.layout_sizes(render.SIZE, True)
    font = annotate.tag_font(tag_px)
    for obj in world.objects:
        assert _find(frames[-1], annotate.tag_image(obj.name, font, render.TAG, True)), obj.name


def test_cpmp_plan_renders_the_glasshouse_apart_from_the_solve(
    cache_dir: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
) -> None:
    from motion.decoding.trajectory import read_trajectory
    from tests.test_cpmp import GLASS, _cpmp

    gif, traj_file = tmp_path / "glass.gif", tmp_path / "glass.json"
    code, out, err = _cpmp(
        monkeypatch, capsys, "plan", str(GLASS / "glasshouse.sc"), str(GLASS / "world.toml"),
        "--vertices", "5000", "--out", str(traj_file), "--render", str(gif),
    )
    assert code == 0, err
    assert f"render: {gif}" in out
    (line,) = [s for s in out.splitlines() if s.startswith("seconds: ")]
    stages = dict(part.rsplit(" ", 1) for part in line[len("seconds: "):].split(", "))
    assert {"solve", "validate", "render", "total"} <= set(stages)  # its own figure
    traj = read_trajectory(traj_file)
    plan = frame_plan(traj)
    with Image.open(gif) as image:
        assert image.n_frames == len(plan) and image.size == render.SIZE
    # open(d1) is in the plan: the door is drawn before it and gone after it
    world = load_world(GLASS / "world.toml")
    theory = sitcalc.load(GLASS / "glasshouse.sc")
    present = render.present_obstacles(traj, world, theory)
    opened = traj.plan.index("open(d1)") + 1
    assert "d1" in present[opened - 1] and "d1" not in present[opened]
    assert "d1" not in present[-1]
