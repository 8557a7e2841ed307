"""Collision checking: the three backends agree, the hand-contact rule, labels, batches, FK."""

from __future__ import annotations

import math
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from motion.checkers import make_checker
from motion.checkers.collision import CollisionChecker, Contact, ContactArrays, interpolate
from motion.errors import MotionError
from motion.world import World, load_world
from motion.world.robot import Kinematics, arm_segments

ROOT = Path(__file__).resolve().parent.parent
PHONE = ROOT / "examples" / "phone"
EXAMPLES = [
    PHONE / "world.toml",
    *(PHONE / f"world_j{n}.toml" for n in (2, 3, 4, 6, 7, 8, 9)),
    PHONE / "world_out_of_reach.toml",
    ROOT / "examples" / "glasshouse" / "world.toml",
]
BACKENDS = ("fast", "fcl", "pybullet")

# A generated arm on a tilted, shifted base among every kind of solid, with a movable one.
PRIMITIVES = """\
[robot]
joints = 4
link_lengths = [0.25, 0.35, 0.3, 0.2]
link_radius = [0.04, 0.03, 0.025, 0.02]
hand_radius = 0.03
base = [0.1, -0.2, 0.05]
base_rpy = [0.1, -0.05, 0.4]

[[obstacle]]
shape = "box"
size = [0.3, 0.6, 0.4]
pos = [0.55, 0.0, 0.35]
rpy = [0.2, 0.1, 0.5]

[[obstacle]]
shape = "sphere"
radius = 0.15
pos = [-0.45, 0.3, 0.5]

[[obstacle]]
shape = "cylinder"
radius = 0.08
length = 0.7
pos = [0.0, -0.65, 0.35]
rpy = [0.4, 0.0, 0.3]

[[obstacle]]
shape = "mesh"
mesh = "duck_vhacd.obj"           # five convex parts (pybullet_data)
scale = 0.2
pos = [-0.3, -0.35, 0.6]
rpy = [1.5707963, 0.0, 0.0]

[[obstacle]]
shape = "mesh"
mesh = "cube.obj"
scale = [0.2, 0.1, 0.3]
pos = [0.3, 0.5, 0.9]
rpy = [0.0, 0.3, 0.0]

[[obstacle]]
name = "gate"
shape = "cylinder"
radius = 0.1
length = 0.6
pos = [-0.5, -0.1, 0.3]
present_while = "~open(gate)"

[[obstacle]]
name = "hatch"
shape = "box"
size = [0.4, 0.4, 0.05]
pos = [0.1, -0.2, 1.0]
present_while = "~open(hatch)"

[[object]]
name = "b1"
pos = [0.1, 0.3, 0.45]
size = [0.12, 0.02, 0.12]
normal = [0.0, -1.0, 0.0]

[[label]]
atom = "touching(b1)"
object = "b1"
distance = 0.03
"""

URDF_WORLD = """\
[robot]
urdf = "{urdf}"
hand = "{hand}"
hand_offset = [0.0, 0.0, 0.05]
hand_radius = 0.03

[[obstacle]]
shape = "box"
size = [0.3, 0.6, 0.4]
pos = [0.6, 0.0, 0.4]
rpy = [0.0, 0.0, 0.3]

[[obstacle]]
shape = "sphere"
radius = 0.15
pos = [-0.5, 0.3, 0.6]

[[obstacle]]
name = "door"
shape = "cylinder"
radius = 0.1
length = 0.8
pos = [0.0, -0.6, 0.4]
rpy = [0.3, 0.0, 0.0]
present_while = "~door_open(d1)"

[[obstacle]]
shape = "mesh"
mesh = "cube.obj"
scale = 0.2
pos = [-0.4, -0.4, 0.9]

[[object]]
name = "button"
pos = [0.0, 0.6, 0.8]
size = [0.1, 0.02, 0.1]
normal = [0.0, -1.0, 0.0]

[[label]]
atom = "touching(button)"
object = "button"
"""

# Three joints: q = (0, pi/2, 0) stretches the arm along +x at z = 0.3, the tip at x = 0.7;
# q = (pi/2, pi/2, 0) along +y, link 2 under `elbow_button`; q = (-pi/2, pi/2, 0) along -y,
# the hand inside `block` (an obstacle, not an object).
HAND_WORLD = """\
[robot]
joints = 3
link_lengths = [0.3, 0.4, 0.3]
link_radius = 0.02
hand_radius = 0.03

[[obstacle]]
name = "block"
shape = "box"
size = [0.05, 0.05, 0.05]
pos = [0.0, -0.72, 0.3]

[[object]]
name = "tip_button"
pos = [{tip_x}, 0.0, 0.3]
size = [0.02, 0.1, 0.1]
normal = [-1.0, 0.0, 0.0]

[[object]]
name = "elbow_button"
pos = [0.0, 0.2, 0.325]
size = [0.05, 0.05, 0.02]
normal = [0.0, 0.0, 1.0]

[[label]]
atom = "touching(tip_button)"
object = "tip_button"
distance = 0.02

[[label]]
atom = "touching(elbow_button)"
object = "elbow_button"
distance = 0.02
"""


def write(tmp_path: Path, text: str, name: str = "world.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def checkers() -> Iterator[list[CollisionChecker]]:
    made: list[CollisionChecker] = []
    yield made
    for checker in made:
        checker.close()


def sample_states(world: World, count: int, seed: int) -> np.ndarray:
    """Uniform states plus, when the world has them, free and labeled states found by the
    fast (or fcl) checker, so that labels and movable obstacles are exercised too."""
    rng = np.random.default_rng(seed)
    lower, upper = np.asarray(world.robot.lower), np.asarray(world.robot.upper)
    uniform = rng.uniform(lower, upper, size=(count, len(lower)))
    if world.robot.generated is None:
        return uniform
    pool = rng.uniform(lower, upper, size=(20000, len(lower)))
    with make_checker(world, "fast") as fast:  # type: ignore[attr-defined]
        arrays = fast.contact_arrays(pool)
    interesting = np.flatnonzero((arrays.labels != 0) | (arrays.movable != 0))
    free = np.flatnonzero(~arrays.static)
    chosen = np.concatenate([interesting[: count // 4], free[: count // 4]])
    return np.concatenate([uniform, pool[chosen]])


def assert_agree(
    world: World, states: np.ndarray, backends: tuple[str, ...], band_backend: str, eps: float
) -> dict[str, ContactArrays]:
    """Every backend gives the same answer on each state outside a band of +-eps around
    contact (the band: the states whose answer changes when the links grow or shrink by eps).
    """
    results: dict[str, ContactArrays] = {}
    for backend in backends:
        with make_checker(world, backend) as checker:  # type: ignore[attr-defined]
            results[backend] = checker.contact_arrays(states)
    with make_checker(world, band_backend, margin=-eps) as thin:  # type: ignore[attr-defined]
        inner = thin.contact_arrays(states)
    with make_checker(world, band_backend, margin=eps) as thick:  # type: ignore[attr-defined]
        outer = thick.contact_arrays(states)
    robust = (inner.static == outer.static) & (inner.movable == outer.movable)
    assert robust.mean() > 0.9, "the band should hold few states"
    reference = results[backends[0]]
    for backend, arrays in results.items():
        # labels come from one numpy function: identical everywhere, band or not
        assert np.array_equal(arrays.labels, reference.labels), backend
        differ = (arrays.static != reference.static) | (arrays.movable != reference.movable)
        assert not np.any(differ & robust), (
            f"{backend} disagrees with {backends[0]} on {np.flatnonzero(differ & robust)[:5]}"
        )
    return results


# --------------------------------------------------------------------------- agreement


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.parent.name + "/" + p.name)
def test_backends_agree_on_example_worlds(path: Path) -> None:
    world = load_world(path)
    states = sample_states(world, 200, seed=7)
    assert len(states) >= 200
    results = assert_agree(world, states, BACKENDS, "fast", 1e-3)
    arrays = results["fast"]
    assert 0 < arrays.static.sum() < len(states)  # both kinds of states were tested


def test_backends_agree_on_primitives_and_meshes(tmp_path: Path) -> None:
    world = load_world(write(tmp_path, PRIMITIVES))
    states = sample_states(world, 400, seed=3)
    results = assert_agree(world, states, BACKENDS, "fast", 1e-3)
    fast = results["fast"]
    assert set(np.unique(fast.movable).tolist()) >= {0, 1, 2}  # both movable ones were met
    assert fast.labels.any()


@pytest.mark.parametrize(
    ("urdf", "hand"),
    [("kuka_iiwa/model.urdf", "lbr_iiwa_link_7"), ("franka_panda/panda.urdf", "panda_hand")],
)
def test_backends_agree_on_urdf_robots(tmp_path: Path, urdf: str, hand: str) -> None:
    world = load_world(write(tmp_path, URDF_WORLD.format(urdf=urdf, hand=hand)))
    states = sample_states(world, 200, seed=5)
    # pybullet pads convex hulls by its collision margin (about 1 mm each): a wider band.
    # The fast backend (spheres, with a clearance) is tested in tests/test_sphere_backend.py.
    assert_agree(world, states, ("pybullet", "fcl"), "pybullet", 3e-3)


# --------------------------------------------------------------------------- hand contact


@pytest.mark.parametrize("backend", BACKENDS)
def test_hand_may_touch_objects_other_links_may_not(tmp_path: Path, backend: str) -> None:
    # the tip button's face 5 mm in front of the hand's surface (0.7 + 0.03)
    world = load_world(write(tmp_path, HAND_WORLD.format(tip_x=0.745)))
    half = math.pi / 2
    with make_checker(world, backend) as checker:  # type: ignore[attr-defined]
        touching = checker.contact([0.0, half, 0.0])
        assert touching == Contact(False, frozenset(), frozenset({"touching(tip_button)"}))
        elbow = checker.contact([half, half, 0.0])
        assert elbow.static  # link 2 meets elbow_button: a collision
        assert "touching(elbow_button)" not in elbow.labels
        assert checker.contact([-half, half, 0.0]).static  # the hand in an obstacle
        assert checker.contact([0.0, 0.0, 0.0]) == Contact(False, frozenset(), frozenset())


@pytest.mark.parametrize("backend", BACKENDS)
def test_hand_pressing_into_a_button_is_no_collision(tmp_path: Path, backend: str) -> None:
    # the button's face 1 cm behind the hand's surface: the hand sphere is inside the button
    world = load_world(write(tmp_path, HAND_WORLD.format(tip_x=0.73)))
    with make_checker(world, backend) as checker:  # type: ignore[attr-defined]
        contact = checker.contact([0.0, math.pi / 2, 0.0])
        assert not contact.static
        assert contact.labels == frozenset({"touching(tip_button)"})


@pytest.mark.parametrize(("gap", "expected"), [(0.0195, True), (0.0205, False)])
def test_label_distance_threshold(tmp_path: Path, gap: float, expected: bool) -> None:
    # the face at hand surface + gap; the label's distance is 0.02
    face = 0.7 + 0.03 + gap
    world = load_world(write(tmp_path, HAND_WORLD.format(tip_x=face + 0.01)))
    for backend in BACKENDS:
        with make_checker(world, backend) as checker:  # type: ignore[attr-defined]
            contact = checker.contact([0.0, math.pi / 2, 0.0])
            assert ("touching(tip_button)" in contact.labels) is expected, backend
            assert not contact.static


def test_label_false_behind_the_object(tmp_path: Path) -> None:
    """The label wants the hand at the touchable face, not behind the object."""
    text = HAND_WORLD.format(tip_x=0.68).replace(
        "normal = [-1.0, 0.0, 0.0]", "normal = [1.0, 0.0, 0.0]", 1
    )
    world = load_world(write(tmp_path, text))
    with make_checker(world, "fast") as checker:  # type: ignore[attr-defined]
        # the hand (x = 0.7) is 1 cm beyond the face at x = 0.69 that looks to +x: touching
        assert "touching(tip_button)" in checker.contact([0.0, math.pi / 2, 0.0]).labels
        # straight up, the hand is far from everything
        assert checker.contact([0.0, 0.0, 0.0]).labels == frozenset()


def test_hand_in_regions_and_doors() -> None:
    world = load_world(ROOT / "examples" / "glasshouse" / "world.toml")
    half = math.pi / 2
    through_d1 = [half, half, 0.0, 0.0, half]  # the arm reaches north through door d1
    up = [half, 0.0, 0.0, 0.0, 0.0]
    for backend in BACKENDS:
        with make_checker(world, backend) as checker:  # type: ignore[attr-defined]
            assert checker.contact(up) == Contact(False, frozenset(), frozenset({"hand_in(main)"}))
            assert checker.contact(through_d1) == Contact(
                False, frozenset({"d1"}), frozenset({"hand_in(bean)"})
            )
            edge = checker.edge_contacts(up, through_d1, 0.05)
            assert not edge.static and edge.movable == frozenset({"d1"})
            assert edge.labels_seen[0] == {"hand_in(main)"}
            assert edge.labels_seen[-1] == {"hand_in(bean)"}
            assert checker.segment_clear(up, through_d1, 0.05) is False
            assert checker.segment_clear(up, through_d1, 0.05, frozenset({"d1"})) is True


# --------------------------------------------------------------------------- batches, edges


@pytest.mark.parametrize("backend", BACKENDS)
def test_batch_equals_single(backend: str) -> None:
    world = load_world(ROOT / "examples" / "glasshouse" / "world.toml")
    half = math.pi / 2
    states = np.vstack([sample_states(world, 30, seed=11), [[half, half, 0.0, 0.0, half]]])
    with make_checker(world, backend) as checker:  # type: ignore[attr-defined]
        batch = checker.contacts(states)
        single = [checker.contact(q) for q in states]
        arrays = checker.contact_arrays(states)
    assert batch == single
    assert [arrays.contact(i) for i in range(len(states))] == batch
    assert any(c.movable for c in batch) and any(c.static for c in batch)


def test_fast_chunks_give_the_same_answers() -> None:
    world = load_world(PHONE / "world.toml")
    states = sample_states(world, 3000, seed=2)
    with make_checker(world, "fast") as checker:  # type: ignore[attr-defined]
        whole = checker.contact_arrays(states)
        checker.CHUNK = 7  # type: ignore[attr-defined]
        pieces = checker.contact_arrays(states)
    assert np.array_equal(whole.static, pieces.static)
    assert np.array_equal(whole.labels, pieces.labels)


def test_interpolate() -> None:
    states = interpolate([0.0, 0.0], [0.1, -0.25], 0.05)
    assert len(states) == 6
    assert np.allclose(states[0], [0.0, 0.0]) and np.allclose(states[-1], [0.1, -0.25])
    assert np.max(np.abs(np.diff(states, axis=0))) <= 0.05 + 1e-12
    assert len(interpolate([1.0], [1.0], 0.1)) == 2  # a zero-length edge: both end points
    with pytest.raises(MotionError):
        interpolate([0.0], [1.0], 0.0)


def test_edge_contacts_match_states() -> None:
    world = load_world(PHONE / "world.toml")
    rng = np.random.default_rng(4)
    with make_checker(world, "fast") as checker:  # type: ignore[attr-defined]
        for _ in range(20):
            q1, q2 = rng.uniform(-1.5, 1.5, size=(2, 5))
            edge = checker.edge_contacts(q1, q2, 0.1)
            states = checker.contacts(interpolate(q1, q2, 0.1))
            assert edge.labels_seen == tuple(c.labels for c in states)
            assert edge.static == any(c.static for c in states)
            assert checker.segment_clear(q1, q2, 0.1) == (not edge.static and not edge.movable)


def test_joint_limits_are_static(tmp_path: Path) -> None:
    text = HAND_WORLD.format(tip_x=0.745).replace(
        "hand_radius = 0.03", "hand_radius = 0.03\nupper = 1.0"
    )
    world = load_world(write(tmp_path, text))
    for backend in BACKENDS:
        with make_checker(world, backend) as checker:  # type: ignore[attr-defined]
            assert checker.upper == (1.0, 1.0, 1.0)
            assert checker.contact([0.0, 1.2, 0.0]).static
            assert not checker.contact([0.0, 0.9, 0.0]).static


def test_margin_is_monotone() -> None:
    world = load_world(PHONE / "world.toml")
    states = sample_states(world, 2000, seed=9)
    static = [
        make_checker(world, "fast", margin=m).contact_arrays(states).static
        for m in (-0.01, 0.0, 0.01)
    ]
    assert np.all(static[0] <= static[1]) and np.all(static[1] <= static[2])
    assert static[2].sum() > static[0].sum()


def test_checker_errors() -> None:
    world = load_world(PHONE / "world.toml")
    with pytest.raises(MotionError, match="unknown collision backend"):
        make_checker(world, "ode")
    with make_checker(world, "fast") as checker:  # type: ignore[attr-defined]
        with pytest.raises(MotionError, match="5 joint values"):
            checker.contact([0.0, 0.0])
        assert isinstance(checker, CollisionChecker)


def test_fast_is_the_sphere_backend_for_urdf(tmp_path: Path) -> None:
    from motion.checkers.sphere_backend import SphereChecker

    text = URDF_WORLD.format(urdf="kuka_iiwa/model.urdf", hand="lbr_iiwa_link_7")
    world = load_world(write(tmp_path, text))
    with make_checker(world, "fast") as checker:  # type: ignore[attr-defined]
        assert isinstance(checker, SphereChecker) and checker.dof == 7


def test_mesh_hulls_are_cached_on_disk(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A mesh's convex hulls are computed once and read back from the cache (a cached run
    imports no scipy for them); another scale or changed file bytes compute them anew, and a
    damaged cache file is recomputed."""
    from motion.checkers import fcl_backend

    monkeypatch.setenv("CPMP_CACHE_DIR", str(tmp_path / "cache"))
    mesh = tmp_path / "tet.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 0.1 0.1 0.1\n"
                    "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    monkeypatch.setattr(fcl_backend, "_HULLS", {})
    first = fcl_backend.convex_hulls(str(mesh), (2.0, 2.0, 2.0))
    assert len(first[0][0]) == 4  # the inner vertex is not on the hull
    stored = list((tmp_path / "cache" / "hulls").glob("*.npz"))
    assert len(stored) == 1

    def no_hulls(*_args: object) -> None:
        raise AssertionError("recomputed")

    monkeypatch.setattr(fcl_backend, "_HULLS", {})
    with monkeypatch.context() as mp:
        mp.setattr(fcl_backend, "_compute_hulls", no_hulls)
        again = fcl_backend.convex_hulls(str(mesh), (2.0, 2.0, 2.0))
    assert [(v.tolist(), t.tolist()) for v, t in again] == [
        (v.tolist(), t.tolist()) for v, t in first]
    fcl_backend.convex_hulls(str(mesh), (1.0, 1.0, 1.0))  # another scale: another file
    assert len(list((tmp_path / "cache" / "hulls").glob("*.npz"))) == 2
    stored[0].write_bytes(b"not an npz file")
    monkeypatch.setattr(fcl_backend, "_HULLS", {})
    assert np.allclose(fcl_backend.convex_hulls(str(mesh), (2.0, 2.0, 2.0))[0][0], first[0][0])


# --------------------------------------------------------------------------- kinematics


@pytest.mark.parametrize("joints", [2, 5, 9])
def test_fk_matches_pybullet_for_generated_arms(tmp_path: Path, joints: int) -> None:
    from motion.checkers.pybullet_backend import PybulletChecker

    source = (PHONE / f"world_j{joints}.toml").read_text(encoding="utf-8")
    text = source.replace('extends = "world.toml"', f'extends = "{PHONE / "world.toml"}"')
    if "[robot]" not in text:
        text += "\n[robot]\n"
    text = text.replace("[robot]", "[robot]\nbase = [0.2, -0.1, 0.3]\nbase_rpy = [0.3, 0.2, 1.0]")
    world = load_world(write(tmp_path, text))
    kin = Kinematics(world.robot)
    arm = world.robot.generated
    assert arm is not None
    rng = np.random.default_rng(joints)
    states = rng.uniform(world.robot.lower, world.robot.upper, size=(10, joints))
    frames = kin.link_transforms(states)
    starts, ends = arm_segments(arm, kin.base, states)
    checker = PybulletChecker(world)
    try:
        for i, q in enumerate(states):
            theirs = checker.link_frames(q)
            assert np.allclose(theirs, frames[i, 1:], atol=1e-5)
            # the closed-form segments start at the link frames and end at the next one
            assert np.allclose(starts[i, :joints], frames[i, 1 : joints + 1, :3, 3], atol=1e-9)
            assert np.allclose(ends[i, -1], frames[i, -1, :3, 3], atol=1e-9)  # the hand
    finally:
        checker.close()
    assert np.allclose(kin.hand_points(states), ends[:, -1])


def test_fk_matches_pybullet_for_kuka(tmp_path: Path) -> None:
    from motion.checkers.pybullet_backend import PybulletChecker

    text = URDF_WORLD.format(urdf="kuka_iiwa/model.urdf", hand="lbr_iiwa_link_7")
    text = text.replace("[robot]", "[robot]\nbase = [0.1, 0.2, 0.0]\nbase_yaw = 0.7")
    world = load_world(write(tmp_path, text))
    kin = Kinematics(world.robot)
    states = np.random.default_rng(1).uniform(world.robot.lower, world.robot.upper, (5, 7))
    checker = PybulletChecker(world)
    try:
        for q in states:
            assert np.allclose(
                checker.link_frames(q), kin.link_transforms(q[None])[0, 1:], atol=1e-5
            )
    finally:
        checker.close()
    hand = kin.hand_points(states)
    frames = kin.link_transforms(states)[:, kin.hand_index + 1]
    assert np.allclose(hand, frames[:, :3, 3] + 0.05 * frames[:, :3, 2])


# --------------------------------------------------------------------------- quiet


_OMPL_LEAK = """
from ompl import base as ob, geometric as og


class Validator(ob.MotionValidator):  # a Python subclass held by C++: leaks at exit
    def __init__(self, si):
        super().__init__(si)
        self.si = si

    def checkMotion(self, s1, s2):
        return True


space = ob.RealVectorStateSpace(2)
bounds = ob.RealVectorBounds(2)
bounds.setLow(0)
bounds.setHigh(1)
space.setBounds(bounds)
si = ob.SpaceInformation(space)
si.setMotionValidator(Validator(si))
si.setStateValidityChecker(lambda s: True)
si.setup()
planner = og.PRM(si)
"""


def _run(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )


def test_pybullet_prints_nothing() -> None:
    code = (
        "from motion.world import load_world\n"
        "from motion.checkers import make_checker\n"
        "w = load_world('examples/phone/world.toml')\n"
        "c = make_checker(w, 'pybullet')\n"
        "c.contact([0.0] * 5)\n"
        "c.close()\n"
        "import pybullet\n"
        "print('done')\n"
    )
    done = _run(code)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "done\n"  # no build banner
    assert done.stderr == ""


def test_ompl_leak_report_silenced_at_exit() -> None:
    loud = _run(_OMPL_LEAK)
    assert "nanobind: leaked" in loud.stderr  # the problem is real
    quiet = _run("from motion.quiet import silence_at_exit\nsilence_at_exit()\n" + _OMPL_LEAK)
    assert quiet.returncode == 0
    assert quiet.stdout == "" and quiet.stderr == ""


def test_silenced_restores_descriptors(capfd: pytest.CaptureFixture[str]) -> None:
    import os

    from motion.quiet import silenced

    with silenced((1,)):
        os.write(1, b"hidden\n")
    os.write(1, b"shown\n")
    assert capfd.readouterr().out == "shown\n"
