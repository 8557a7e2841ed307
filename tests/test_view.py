"""`cpmp view` (motion/view.py): the frames, captions and visibility the viewer shows, and the
viewer itself in a real headless Chromium (Debian's chromium and chromedriver, driven by
selenium): a screenshot shows the robot and the current step's caption, and moving the step
slider with the keyboard changes the caption and makes the opened door vanish.

The trajectory is the glasshouse's, planned by `cpmp plan` as a user runs it (doors d1 and d2
are movable obstacles: d1 opens at step 5)."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent.parent
GLASS = ROOT / "examples" / "glasshouse"
CPMP = [sys.executable, "-m", "sitcalc"]

pytestmark = pytest.mark.usefixtures("cache_dir")  # tests/conftest.py


@pytest.fixture(scope="module")
def glass_traj(cache_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("view") / "glasshouse.json"
    proc = subprocess.run(
        [
            *CPMP,
            "plan",
            str(GLASS / "glasshouse.sc"),
            str(GLASS / "world.toml"),
            "--vertices",
            "5000",
            "--out",
            str(out),
            "-q",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.fixture(scope="module")
def model(glass_traj: Path) -> Any:
    from motion.view.model import load_model

    return load_model(glass_traj)


def test_frames_follow_the_plan_and_the_doors_vanish_when_opened(model: Any) -> None:
    plan = model.traj.plan
    assert plan[4] == "open(d1)"
    frames = model.frames
    assert frames[0].step == 0 and frames[0].situation == 0
    assert [f.step for f in frames] == sorted(f.step for f in frames)
    assert frames[-1].step == len(plan)
    # d1 is present up to the situation where it is opened, and never after
    opened = next(i for i, f in enumerate(frames) if f.situation >= 5)
    assert all("d1" in model.present(i) for i in range(opened))
    assert all("d1" not in model.present(i) for i in range(opened, len(frames)))
    assert all("d2" in model.present(i) for i in range(len(frames)))
    # every step has a frame of its own, open(d1) included (the robot does not move for it)
    assert [frames[model.first_frame[k]].step for k in range(len(plan) + 1)] == list(
        range(len(plan) + 1)
    )
    # a timed trajectory: frame times run from 0 to its duration
    assert frames[0].t == 0 and frames[-1].t == pytest.approx(model.traj.timing.duration)


def test_the_caption_names_the_step_the_action_and_what_holds(model: Any) -> None:
    k = model.first_frame[6]
    text = model.caption(k)
    assert "**Step 6 of 7: `go(bean)`**" in text
    assert "t = " in text and "present: `d2`" in text
    assert model.caption(0).startswith("**Start**")
    final = model.caption(len(model.frames) - 1)
    assert "`hand_in(bean)`" in final and "Step 7 of 7: `switch_on(light)`" in final


def test_an_untimed_version_1_file_is_shown_too(glass_traj: Path, tmp_path: Path) -> None:
    import json

    from motion.view.model import FRAME_RADIANS, load_model

    data = json.loads(glass_traj.read_text())
    old = {
        "format": "cpmp-trajectory",
        "version": 1,
        "theory": str(GLASS / "glasshouse.sc"),
        "world": str(GLASS / "world.toml"),
        "joint_names": data["joint_names"],
        "plan": data["plan"],
        "waypoints": [{k: w[k] for k in ("q", "step", "action")} for w in data["waypoints"]],
        "transitions": [[t["step"], t["from"], t["to"]] for t in data["transitions"]],
    }
    path = tmp_path / "old.json"
    path.write_text(json.dumps(old))
    untimed = load_model(path)
    assert all(f.t is None for f in untimed.frames)
    # frames at most FRAME_RADIANS apart (in the largest joint)
    import numpy as np

    q = np.array([f.q for f in untimed.frames])
    assert float(np.max(np.abs(np.diff(q, axis=0)))) <= FRAME_RADIANS + 1e-9


def test_missing_files_are_clear_errors(glass_traj: Path, tmp_path: Path) -> None:
    moved = tmp_path / "alone.json"
    text = glass_traj.read_text().replace(str(GLASS / "world.toml"), "nowhere/world.toml")
    text = text.replace('"world": "examples/glasshouse/world.toml"', '"world": "nowhere.toml"')
    moved.write_text(text)
    proc = subprocess.run(
        [*CPMP, "view", str(moved)], capture_output=True, text=True, timeout=120, cwd=tmp_path
    )
    assert proc.returncode == 2
    assert "is not found" in proc.stderr and "--world WORLD.toml" in proc.stderr
    assert "Traceback" not in proc.stderr
    proc = subprocess.run(
        [*CPMP, "view", str(GLASS / "world.toml")], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2 and "a world file (.toml) was given where a trajectory" in (
        proc.stderr
    )


# --------------------------------------------------------------------------- in Chromium

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
needs_chromium = pytest.mark.skipif(
    not (os.access(CHROMIUM, os.X_OK) and os.access(CHROMEDRIVER, os.X_OK)),
    reason="Debian's chromium and chromium-driver are not installed (.ci/run installs them)",
)

# as /work/.library/env/machines/python.md's "Known to work", plus software WebGL
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1280,800",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _pixels(png: Path, test: Any) -> int:
    """How many pixels of the screenshot's 3D view (the panel on the right left out) pass
    `test(r, g, b)`."""
    import numpy as np
    from PIL import Image

    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    view = rgb[:, : int(rgb.shape[1] * 0.72)]
    r, g, b = view[..., 0], view[..., 1], view[..., 2]
    return int(np.count_nonzero(test(r, g, b)))


def orange(r: Any, g: Any, b: Any) -> Any:  # the robot (motion.view.viewer.ROBOT_COLOR, shaded)
    return (r > 120) & (r - b > 90) & (g > 0.3 * r) & (g < 0.8 * r)


def teal(r: Any, g: Any, b: Any) -> Any:  # movable obstacles (motion.view.viewer.MOVABLE_COLOR)
    return (g - r > 50) & (b - r > 50) & (abs(g - b) < 35)


@needs_chromium
def test_the_viewer_in_chromium_shows_the_robot_and_the_caption(
    glass_traj: Path, tmp_path: Path
) -> None:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import WebDriverWait

    server = subprocess.Popen(
        [
            *CPMP,
            "view",
            str(glass_traj),
            "--port",
            str(_free_port()),
            "--step",
            "4",
            "--seconds",
            "300",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    driver = None
    try:
        line = server.stdout.readline()  # type: ignore[union-attr]
        assert line.startswith("cpmp view: http://"), (line, server.stderr.read())  # type: ignore[union-attr]
        url = line.split()[2]
        options = webdriver.ChromeOptions()
        options.binary_location = CHROMIUM
        for flag in CHROMIUM_FLAGS:
            options.add_argument(flag)
        options.add_argument(f"--user-data-dir={tempfile.mkdtemp(dir=tmp_path)}")
        driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
        driver.get(url)
        wait = WebDriverWait(driver, 90, poll_frequency=0.5)
        body = lambda d: d.find_element(By.TAG_NAME, "body").text  # noqa: E731
        wait.until(lambda d: "Step 4 of 7: go(main)" in body(d))
        time.sleep(3)  # the scene's meshes arrive and render
        before = tmp_path / "step4.png"
        wait.until(lambda d: d.save_screenshot(str(before)) and _pixels(before, orange) > 300)
        assert "present: d1 , d2" in body(driver).replace("\n", " ") or "d1" in body(driver)
        robot, doors = _pixels(before, orange), _pixels(before, teal)
        assert robot > 300 and doors > 1000, (robot, doors, before)

        # as a person would: the step slider's handle, two steps on with the arrow key
        handles = driver.find_elements(By.CSS_SELECTOR, "[role=slider]")
        assert len(handles) >= 2
        handles[1].click()
        handles[1].send_keys(Keys.ARROW_RIGHT, Keys.ARROW_RIGHT)
        wait.until(lambda d: "Step 6 of 7: go(bean)" in body(d))
        time.sleep(3)
        after = tmp_path / "step6.png"
        wait.until(lambda d: d.save_screenshot(str(after)) and _pixels(after, teal) < 0.8 * doors)
        assert "d1" not in body(driver).split("present:")[1].split("frame")[0]
        assert _pixels(after, orange) > 300
        print(f"screenshots: {before} {after}")
    finally:
        if driver is not None:
            driver.quit()
        server.terminate()
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
