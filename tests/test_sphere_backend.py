"""The sphere backend for URDF robots: fitted spheres contain the links, the cache, and a
differential test against the exact backends (fcl and pybullet) on the example worlds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from motion.checkers import make_checker
from motion.checkers.spheres import FitSettings, convex_solids, covers, fit_robot, load_or_fit
from motion.errors import MotionError
from motion.world import World, load_world
from motion.world.robot import Kinematics

pytestmark = pytest.mark.usefixtures("cache_dir")

ROOT = Path(__file__).resolve().parent.parent
KUKA = ROOT / "examples" / "kuka" / "world.toml"
PANDA = ROOT / "examples" / "panda" / "world.toml"
WORLDS = [KUKA, PANDA]


def _ids(path: Path) -> str:
    return path.parent.name


# --------------------------------------------------------------------------- the fit


def _points_in(vertices: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """The vertices and random convex combinations of them (points of the hull)."""
    weights = rng.dirichlet(np.full(len(vertices), 0.3), size=count)
    return np.concatenate([vertices, weights @ vertices])


@pytest.mark.parametrize("path", WORLDS, ids=_ids)
def test_outer_spheres_contain_every_solid_and_inner_ones_lie_inside(path: Path) -> None:
    model = Kinematics(load_world(path).robot).model
    spheres = load_or_fit(model)
    rng = np.random.default_rng(0)
    for link in range(-1, len(model.links)):
        outer = spheres.outer_link == link
        inner = spheres.inner_link == link
        for part, solid in enumerate(convex_solids(model, link)):
            assert solid.kind == "hull"
            points = _points_in(solid.vertices, 3000, rng)
            assert covers(spheres.outer_centre[outer], spheres.outer_radius[outer], points).all()
            mine = inner & (spheres.inner_part == part)
            depth = -(spheres.inner_centre[mine] @ solid.planes[:, :3].T + solid.planes[:, 3])
            assert (depth.min(axis=1) >= spheres.inner_radius[mine] - 1e-9).all()
        assert np.count_nonzero(outer) <= 16 * len(convex_solids(model, link))


def test_fit_of_primitives(tmp_path: Path) -> None:
    (tmp_path / "r.urdf").write_text(
        """<robot name="r">
  <link name="base"><collision><geometry><box size="0.2 0.1 0.05"/></geometry></collision>
  </link>
  <link name="arm">
    <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.03" length="0.3"/>
    </geometry></collision>
    <collision><origin xyz="0 0 0.4"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.1 0 0.4" rpy="0 1.57 0"/>
      <geometry><capsule radius="0.02" length="0.1"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
</robot>""",
        encoding="utf-8",
    )
    from motion.world.robot import parse_urdf

    model = parse_urdf(tmp_path / "r.urdf")
    spheres = fit_robot(model, FitSettings(tolerance=0.005, limit=16))
    rng = np.random.default_rng(1)
    box = rng.uniform(-1, 1, (2000, 3)) * [0.1, 0.05, 0.025]
    base = spheres.outer_link == -1
    assert covers(spheres.outer_centre[base], spheres.outer_radius[base], box).all()
    arm = spheres.outer_link == 0
    angle = rng.uniform(0, 2 * np.pi, 2000)
    rho = 0.03 * np.sqrt(rng.uniform(0, 1, 2000))
    cylinder = np.c_[rho * np.cos(angle), rho * np.sin(angle), rng.uniform(0.05, 0.35, 2000)]
    surface = np.c_[0.03 * np.cos(angle), 0.03 * np.sin(angle), rng.uniform(0.05, 0.35, 2000)]
    ball = rng.normal(size=(2000, 3))
    ball = 0.05 * ball / np.linalg.norm(ball, axis=1, keepdims=True) + [0, 0, 0.4]
    t = rng.uniform(-0.05, 0.05, 2000)  # the capsule's axis is along x (pitch 1.57)
    cap = rng.normal(size=(2000, 3))
    cap = 0.02 * cap / np.linalg.norm(cap, axis=1, keepdims=True)
    capsule = np.c_[0.1 + t * np.sin(1.57), np.zeros(2000), 0.4 + t * np.cos(1.57)] + cap
    for points in (cylinder, surface, ball, capsule):
        assert covers(spheres.outer_centre[arm], spheres.outer_radius[arm], points, 1e-9).all()


def test_fit_is_cached_by_content_and_settings(tmp_path: Path) -> None:
    model = Kinematics(load_world(KUKA).robot).model
    first = load_or_fit(model, FitSettings(tolerance=0.02, limit=4), root=tmp_path)
    files = list((tmp_path / "spheres").glob("*.npz"))
    assert len(files) == 1 and first.key in files[0].name
    from motion.checkers import spheres as module

    module._MEMORY.clear()  # read it back from disk
    again = load_or_fit(model, FitSettings(tolerance=0.02, limit=4), root=tmp_path)
    assert again.key == first.key
    assert np.array_equal(again.outer_centre, first.outer_centre)
    other = load_or_fit(model, FitSettings(tolerance=0.02, limit=5), root=tmp_path)
    assert other.key != first.key and len(list((tmp_path / "spheres").glob("*.npz"))) == 2
    files[0].write_bytes(b"not a zip file")  # a corrupt file is refitted
    module._MEMORY.clear()
    assert load_or_fit(model, FitSettings(tolerance=0.02, limit=4), root=tmp_path).key == first.key


def test_sphere_backend_refuses_a_margin() -> None:
    with pytest.raises(MotionError, match="margin"):
        make_checker(load_world(KUKA), "fast", margin=0.01)


# --------------------------------------------------------------------------- differential


def differential(world: World, count: int, seed: int) -> dict[str, float]:
    """Random configurations checked by the fast (sphere) backend and the exact ones.
    Returns the counts; the test asserts that no state the fast backend calls free
    collides for fcl or pybullet."""
    rng = np.random.default_rng(seed)
    fast = make_checker(world, "fast")
    states = rng.uniform(fast.lower, fast.upper, (count, fast.dof))
    ours = fast.contact_arrays(states)
    out: dict[str, float] = {"states": count}
    for backend in ("fcl", "pybullet"):
        with make_checker(world, backend) as exact:  # type: ignore[attr-defined]
            theirs = exact.contact_arrays(states)
        free = ~ours.static
        missed = free & theirs.static
        out[f"{backend}: called free, exact collides"] = int(missed.sum())
        # a movable obstacle the exact check meets is reported here too
        out[f"{backend}: movable missed"] = int(
            np.count_nonzero(free & ~theirs.static & (theirs.movable & ~ours.movable != 0))
        )
        truly_free = ~theirs.static
        out[f"{backend}: truly free"] = int(truly_free.sum())
        out[f"{backend}: truly free called colliding"] = float(
            (ours.static & truly_free).sum() / max(1, truly_free.sum())
        )
        assert np.array_equal(ours.labels, theirs.labels)
    fast.close()
    return out


def _check(result: dict[str, float]) -> None:
    print(result)
    for backend in ("fcl", "pybullet"):
        assert result[f"{backend}: called free, exact collides"] == 0
        assert result[f"{backend}: movable missed"] == 0
        assert result[f"{backend}: truly free"] > 0
        assert result[f"{backend}: truly free called colliding"] < 0.05


@pytest.mark.parametrize("path", WORLDS, ids=_ids)
def test_fast_is_conservative_on_random_states(path: Path) -> None:
    _check(differential(load_world(path), 3000, seed=11))


@pytest.mark.slow
@pytest.mark.parametrize("path", WORLDS, ids=_ids)
def test_fast_is_conservative_on_100k_random_states(path: Path) -> None:
    _check(differential(load_world(path), 100_000, seed=12))


# --------------------------------------------------------------------------- pairs dropped


def _hard_states(checker: object, count: int, seed: int) -> np.ndarray:
    """Random states, a third of the joints at a limit (where links come closest)."""
    rng = np.random.default_rng(seed)
    lower, upper = np.asarray(checker.lower), np.asarray(checker.upper)  # type: ignore[attr-defined]
    qs = rng.uniform(lower, upper, (count, len(lower)))
    at = rng.random(qs.shape) < 0.33
    ends = np.where(rng.random(qs.shape) < 0.5, lower, upper)
    return np.where(at, ends, qs)


@pytest.mark.parametrize("path", WORLDS, ids=_ids)
def test_pairs_proved_apart_stay_apart(path: Path) -> None:
    """The self-collision pairs the backend drops, and the table cells it skips, are more
    than the self clearance apart by the exact distance at states near the joint limits."""
    from motion.checkers.sphere_backend import SELF_CLEARANCE

    checker = make_checker(load_world(path), "fast")
    assert checker.apart  # type: ignore[attr-defined]
    qs = _hard_states(checker, 400, seed=3)
    frames = checker.kin.link_transforms(qs)  # type: ignore[attr-defined]
    row = checker.row  # type: ignore[attr-defined]
    for a, c in checker.apart:  # type: ignore[attr-defined]
        for b in range(0, len(qs), 4):
            gap = checker._pair_distance(frames[b], row[a], row[c])  # type: ignore[attr-defined]
            assert gap > SELF_CLEARANCE, (a, c, qs[b])
    tables = [t for t in checker.tables if t is not None]  # type: ignore[attr-defined]
    for table in tables:
        assert 0 < table.apart.mean() < 1
        skipped = np.flatnonzero(table.lookup(qs))
        assert len(skipped)
        for b in skipped[:100]:
            gap = checker._pair_distance(frames[b], row[table.a], row[table.c])  # type: ignore[attr-defined]
            assert gap > SELF_CLEARANCE, (table.a, table.c, qs[b])
    checker.close()


def test_pair_proofs_are_cached(cache_dir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The dropped pairs and the tables are written once and read back unchanged."""
    from motion.checkers.sphere_backend import SphereChecker

    for old in (cache_dir / "spheres").glob("apart-*.json"):
        old.unlink()
    first = make_checker(load_world(KUKA), "fast")
    assert len(list((cache_dir / "spheres").glob("apart-*.json"))) == 1

    def refuse(*_args: object) -> None:
        raise AssertionError("the pair proofs were not read from the cache")

    monkeypatch.setattr(SphereChecker, "_pair_table", refuse)
    monkeypatch.setattr(SphereChecker, "_never_touching", refuse)
    second = make_checker(load_world(KUKA), "fast")
    assert second.apart == first.apart  # type: ignore[attr-defined]
    for x, y in zip(first.tables, second.tables, strict=True):  # type: ignore[attr-defined]
        assert (x is None) == (y is None)
        if x is not None:
            assert (x.a, x.c, x.cols) == (y.a, y.c, y.cols)
            assert np.array_equal(x.apart, y.apart)
    first.close()
    second.close()


@pytest.mark.parametrize("path", WORLDS, ids=_ids)
def test_fast_kinematics_match_the_model(path: Path) -> None:
    """The backend's forward kinematics give the frames of `RobotModel.fk`."""
    from motion.checkers.sphere_backend import FastKinematics

    kin = Kinematics(load_world(path).robot)
    qs = np.random.default_rng(4).uniform(kin.robot.lower, kin.robot.upper, (64, kin.dof))
    frames = kin.link_transforms(qs)
    rot, pos = FastKinematics(kin)(qs)
    assert np.allclose(rot, frames[:, :, :3, :3], atol=1e-12)
    assert np.allclose(pos, frames[:, :, :3, 3], atol=1e-12)


# --------------------------------------------------------------------------- edges


def _every_state(checker: object, vertices: np.ndarray, edges: np.ndarray, labels: np.ndarray,
                 resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(static, movable, label changes) of each edge from all its interior states at once
    (the definition `check_edges` must give, early exit or not)."""
    from motion.checkers.collision import interpolate
    from motion.roadmaps.edges import MAX_CHANGES

    paths = [interpolate(vertices[i], vertices[j], resolution)[1:-1] for i, j in edges.tolist()]
    arrays = checker.contact_arrays(np.concatenate(paths))  # type: ignore[attr-defined]
    static, movable = np.asarray(arrays.static), np.asarray(arrays.movable)
    seen = np.asarray(arrays.labels)
    out = np.zeros(len(edges), dtype=bool), np.zeros(len(edges), np.int64), np.zeros(
        len(edges), np.int64)
    start = 0
    for e, ((i, j), path) in enumerate(zip(edges.tolist(), paths, strict=True)):
        ids = slice(start, start + len(path))
        start += len(path)
        seq = [int(labels[i]), *seen[ids].tolist(), int(labels[j])]
        out[0][e] = bool(static[ids].any())
        out[1][e] = int(np.bitwise_or.reduce(movable[ids])) if len(path) else 0
        out[2][e] = min(MAX_CHANGES, sum(a != b for a, b in zip(seq, seq[1:], strict=False)))
    return out


@pytest.mark.parametrize("path", WORLDS, ids=_ids)
def test_coarse_to_fine_edge_checks_decide_as_every_state(path: Path) -> None:
    """`check_edges` (coarse to fine, an edge dropped at its first colliding state) decides
    the same edges as checking every interior state, with the same movable masks and label
    changes on the free ones; a few thousand edges between nearby free states, many of them
    colliding."""
    from motion.roadmaps.roadmap import check_edges

    world = load_world(path)
    checker = make_checker(world, "fast")
    rng = np.random.default_rng(5)
    qs = rng.uniform(checker.lower, checker.upper, (3000, checker.dof))
    arrays = checker.contact_arrays(qs)
    free = ~np.asarray(arrays.static)
    vertices, vlab, vmov = (x[free][:400] for x in (qs, np.asarray(arrays.labels),
                                                    np.asarray(arrays.movable)))
    gaps = np.linalg.norm(vertices[:, None] - vertices[None], axis=2)
    near = np.argsort(gaps, axis=1)[:, 1:6]  # five nearest and two random partners each
    far = rng.integers(0, len(vertices), (len(vertices), 2))
    pairs = np.stack([np.repeat(np.arange(len(vertices)), 7),
                      np.concatenate([near, far], axis=1).ravel()], axis=1)
    edges = np.unique(np.sort(pairs[pairs[:, 0] != pairs[:, 1]], axis=1), axis=0)
    resolution = world.roadmap.resolution
    static, movable, changes, states = check_edges(checker, vertices, edges, vlab, vmov,
                                                   resolution, workers=1)
    want_static, want_movable, want_changes = _every_state(checker, vertices, edges, vlab,
                                                           resolution)
    assert len(edges) > 1500 and states > 20_000, (len(edges), states)
    assert 0.1 < want_static.mean() < 0.9, want_static.mean()  # many of each kind
    assert np.array_equal(static, want_static)
    free = ~static
    ends = vmov[edges[:, 0]] | vmov[edges[:, 1]]
    assert np.array_equal(movable[free], (want_movable | ends)[free])
    assert np.array_equal(changes[free], want_changes[free])
    checker.close()


def test_kernel_runs_without_a_writable_cache(tmp_path: Path) -> None:
    """numba's cache cannot be written: the kernels still compile and run."""
    import os
    import subprocess
    import sys

    code = ("import numpy as np\nfrom motion.checkers import make_checker\n"
            "from motion.world import load_world\n"
            f"c = make_checker(load_world({str(KUKA)!r}), 'fast')\n"
            "qs = np.random.default_rng(3).uniform(c.lower, c.upper, (64, c.dof))\n"
            "print(''.join(str(int(s)) for s in c.contact_arrays(qs).static))\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "file" / "numba"),
               CPMP_CACHE_DIR=os.environ.get("CPMP_CACHE_DIR", str(tmp_path)))
    (tmp_path / "file").write_text("not a folder")
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    checker = make_checker(load_world(KUKA), "fast")
    qs = np.random.default_rng(3).uniform(checker.lower, checker.upper, (64, checker.dof))
    want = "".join(str(int(s)) for s in checker.contact_arrays(qs).static)
    assert "1" in want and "0" in want
    assert out.stdout.strip().splitlines()[-1] == want
