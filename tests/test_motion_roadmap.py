"""The roadmap builder (motion/roadmaps/roadmap.py) and the `cpmp roadmap` command
(motion/tools/roadmap_cli.py).

Most tests use a fake 2-DOF checker (a point in the unit square with a disk obstacle, a door
strip and two label boxes) so they exercise the builder, not the geometry.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from motion.checkers.collision import CheckerBase, ContactArrays
from motion.errors import MotionError
from motion.roadmaps import edges
from motion.roadmaps import roadmap as rm
from motion.roadmaps.roadmap import Settings, build_roadmap, check_edges
from motion.world import RoadmapSettings

ROOT = Path(__file__).resolve().parent.parent


class FakeChecker(CheckerBase):
    """A point robot in [0, 1]^2: a static disk, a door strip, two label boxes."""

    dof = 2
    lower = (0.0, 0.0)
    upper = (1.0, 1.0)
    movable_names = ("door",)
    label_atoms = ("touching(b1)", "touching(b2)")

    def __init__(self) -> None:
        self.calls = 0

    def contact_arrays(self, qs: np.ndarray) -> ContactArrays:
        qs = self._as_batch(qs)
        self.calls += 1
        x, y = qs[:, 0], qs[:, 1]
        static = self.limits_violated(qs) | ((x - 0.5) ** 2 + (y - 0.5) ** 2 < 0.15**2)
        door = (x > 0.75) & (x < 0.8) & (y > 0.3)
        b1 = (x < 0.12) & (y < 0.12)
        b2 = (x < 0.2) & (y > 0.88)
        labels = b1.astype(np.int64) | (b2.astype(np.int64) << 1)
        return ContactArrays(static, door.astype(np.int64), labels, self.movable_names,
                             self.label_atoms)


@dataclass(frozen=True)
class FakeObstacle:
    name: str
    condition_text: str


@dataclass(frozen=True)
class FakeRobot:
    lower: tuple[float, ...] = (0.0, 0.0)
    upper: tuple[float, ...] = (1.0, 1.0)
    start: tuple[float, ...] = (0.3, 0.2)


@dataclass(frozen=True)
class FakeWorld:
    roadmap: RoadmapSettings = RoadmapSettings(vertices=300, seed=4, resolution=0.02)
    robot: FakeRobot = field(default_factory=FakeRobot)
    file: str = "fake.toml"
    name: str = "fake"
    label_atoms: tuple[str, ...] = FakeChecker.label_atoms
    movable_obstacles: tuple[FakeObstacle, ...] = (FakeObstacle("door", "~door_open"),)

    def content_key(self) -> str:
        return "fake-world-1"


def mask(names: frozenset[str], table: tuple[str, ...]) -> int:
    return sum(1 << table.index(n) for n in names)


def changes_of(seq: list[int]) -> int:
    return min(2, sum(1 for a, b in zip(seq, seq[1:], strict=False) if a != b))


@pytest.fixture(scope="module")
def fake_roadmap() -> rm.Roadmap:
    return build_roadmap(FakeWorld(), FakeChecker(), progress=False)


def test_vertices_are_valid_and_labeled(fake_roadmap: rm.Roadmap) -> None:
    r = fake_roadmap
    assert r.num_vertices == 300 + r.stats.split_vertices
    assert np.allclose(r.vertices[0], (0.3, 0.2))
    arrays = FakeChecker().contact_arrays(r.vertices)
    assert not arrays.static.any()
    assert np.array_equal(arrays.labels, r.vertex_labels)
    assert np.array_equal(arrays.movable, r.vertex_movable)
    assert r.labels_of(0) == frozenset()
    assert {int(m) for m in r.vertex_labels} >= {0, 1, 2}  # both buttons sampled
    assert r.vertex_movable.any()  # some vertices stand in the door


def test_edges_match_the_checkers_edge_contacts(fake_roadmap: rm.Roadmap) -> None:
    r = fake_roadmap
    checker = FakeChecker()
    assert len(r.edges) > 300
    assert np.all(r.edges[:, 0] < r.edges[:, 1])
    keys = r.edges[:, 0] * r.num_vertices + r.edges[:, 1]
    assert np.all(np.diff(keys) > 0)  # sorted, no duplicates
    for e, (i, j) in enumerate(r.edges.tolist()):
        contact = checker.edge_contacts(r.vertices[i], r.vertices[j], 0.02)
        assert not contact.static
        assert int(r.edge_movable[e]) == mask(contact.movable, checker.movable_names)
        seq = [mask(s, checker.label_atoms) for s in contact.labels_seen]
        assert int(r.edge_changes[e]) == changes_of(seq)


def test_split_edges_leave_no_edge_with_two_label_changes(fake_roadmap: rm.Roadmap) -> None:
    r = fake_roadmap
    plain = build_roadmap(FakeWorld(), FakeChecker(), progress=False, split=False)
    assert (plain.edge_changes >= 2).any(), "the fixture should brush a label"
    assert r.stats.split_edges == int(np.count_nonzero(plain.edge_changes >= 2))
    assert r.stats.split_vertices >= r.stats.split_edges
    assert np.array_equal(r.vertices[:300], plain.vertices)
    assert np.count_nonzero(r.edge_changes >= 2) < np.count_nonzero(plain.edge_changes >= 2)


def test_deferred_edge_checks_give_the_inline_graph() -> None:
    world = FakeWorld()
    inline = build_roadmap(world, FakeChecker(), progress=False, edge_check="inline",
                           split=False)
    deferred = build_roadmap(world, FakeChecker(), progress=False, split=False)
    assert np.array_equal(inline.vertices, deferred.vertices)
    assert np.array_equal(inline.edges, deferred.edges)
    assert np.array_equal(inline.edge_movable, deferred.edge_movable)
    assert inline.stats.rejected_edges == 0 < deferred.stats.rejected_edges


def test_reproducible_for_a_seed(fake_roadmap: rm.Roadmap) -> None:
    again = build_roadmap(FakeWorld(), FakeChecker(), progress=False)
    assert np.array_equal(again.vertices, fake_roadmap.vertices)
    assert np.array_equal(again.edges, fake_roadmap.edges)
    assert np.array_equal(again.edge_changes, fake_roadmap.edge_changes)
    other = build_roadmap(FakeWorld(), FakeChecker(),
                          Settings(vertices=300, seed=5, resolution=0.02), progress=False)
    assert not np.array_equal(other.vertices[1:50], fake_roadmap.vertices[1:50])


def test_lazyprm_checks_everything_afterwards() -> None:
    settings = Settings(planner="lazyprm", vertices=300, seed=4, resolution=0.02)
    lazy = build_roadmap(FakeWorld(), FakeChecker(), settings, progress=False)
    sampled = lazy.num_vertices - lazy.stats.split_vertices
    assert sampled == 300 - lazy.stats.rejected_samples
    assert lazy.stats.rejected_samples > 0
    assert not FakeChecker().contact_arrays(lazy.vertices).static.any()
    for i, j in lazy.edges.tolist()[:200]:
        assert not FakeChecker().edge_contacts(lazy.vertices[i], lazy.vertices[j], 0.02).static


def test_prmstar_connects_more_neighbours() -> None:
    prm = build_roadmap(FakeWorld(), FakeChecker(), Settings(vertices=300, seed=4),
                        progress=False, split=False)
    star = build_roadmap(FakeWorld(), FakeChecker(),
                         Settings(planner="prmstar", vertices=300, seed=4), progress=False,
                         split=False)
    assert star.stats.attempted_edges > prm.stats.attempted_edges


def test_start_in_collision_is_an_error() -> None:
    with pytest.raises(MotionError, match="start configuration"):
        build_roadmap(FakeWorld(robot=FakeRobot(start=(0.5, 0.5))), FakeChecker(),
                      progress=False)


def test_settings_are_validated() -> None:
    assert Settings.from_world(FakeWorld(), vertices=50).vertices == 50
    with pytest.raises(MotionError):
        Settings(planner="rrt").validate()
    with pytest.raises(MotionError):
        Settings(vertices=0).validate()


def test_parallel_edge_checks_equal_serial(fake_roadmap: rm.Roadmap,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    r = fake_roadmap
    monkeypatch.setattr(edges, "EDGE_BATCH_STATES", 500)  # many chunks
    args = (FakeChecker(), r.vertices, r.edges, r.vertex_labels, r.vertex_movable, 0.01)
    serial = check_edges(*args, workers=1)
    forked = check_edges(*args, workers=2)
    for a, b in zip(serial, forked, strict=True):
        assert np.array_equal(np.asarray(a), np.asarray(b))


def test_adjacency_and_edge_index(fake_roadmap: rm.Roadmap) -> None:
    r = fake_roadmap
    indptr, neighbour, edge_id = r.adjacency()
    i, j = (int(x) for x in r.edges[7])
    assert r.edge_index(i, j) == r.edge_index(j, i) == 7
    assert j in neighbour[indptr[i]:indptr[i + 1]].tolist()
    assert 7 in edge_id[indptr[j]:indptr[j + 1]].tolist()
    assert indptr[-1] == 2 * r.num_edges
    assert r.edge_index(0, 0) == -1


def test_progress_only_when_asked(capsys: pytest.CaptureFixture[str]) -> None:
    small = Settings(vertices=60, seed=1, resolution=0.05)
    build_roadmap(FakeWorld(), FakeChecker(), small, progress=None)  # stderr is no tty
    assert capsys.readouterr().err == ""
    build_roadmap(FakeWorld(), FakeChecker(), small, progress=True)
    assert "roadmap" in capsys.readouterr().err


# --------------------------------------------------------------------------- real worlds

SMALL_WORLD = """\
name = "buttons3"
[robot]
joints = 3
link_lengths = [0.3, 0.3, 0.25]
link_radius = 0.03
hand_radius = 0.03
[roadmap]
vertices = 300
seed = 3
resolution = 0.05
[[obstacle]]
name = "floor"
shape = "box"
size = [3.0, 3.0, 0.1]
pos = [0.0, 0.0, -0.1]
[[object]]
name = "b1"
pos = [0.44, -0.15, 0.35]
size = [0.02, 0.1, 0.1]
normal = [-1.0, 0.0, 0.0]
[[label]]
atom = "touching(b1)"
object = "b1"
distance = 0.05
"""

THEORY = """\
sort button = {b1, b2}.
fluent pressed(button).
shared touching(button).
action push(button).
push(B) causes pressed(B).
goal pressed(b1).
"""


def test_no_ompl_leak_warnings_at_exit(tmp_path: Path) -> None:
    world = tmp_path / "w.toml"
    world.write_text(SMALL_WORLD, encoding="utf-8")
    code = (
        "from motion.world import load_world\n"
        "from motion.checkers import make_checker\n"
        "from motion.roadmaps.roadmap import build_roadmap, Settings\n"
        f"w = load_world({str(world)!r})\n"
        "c = make_checker(w, 'fast')\n"
        "real, calls = c.contact_arrays, []\n"
        "def failing(qs):\n"
        "    calls.append(1)\n"
        "    if len(calls) > 2:\n"
        "        raise RuntimeError('checker broke')\n"
        "    return real(qs)\n"
        "c.contact_arrays = failing\n"
        "try:\n"
        "    build_roadmap(w, c, Settings(vertices=5000, seed=2), edge_check='inline')\n"
        "except RuntimeError as error:\n"
        "    print('failed:', error)\n"
        "r = build_roadmap(w, make_checker(w, 'fast'), Settings(vertices=80, seed=2))\n"
        "print(r.num_vertices)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "leak" not in done.stderr.lower()
    assert "failed: checker broke" in done.stdout  # an error inside OMPL's growth...
    assert int(done.stdout.split()[-1]) >= 80  # ...and a build after it: no leak either


class _Entry:
    name = "roadmap"

    def load(self):  # noqa: ANN201
        from motion.tools.roadmap_cli import register

        return register


def _cpmp(monkeypatch: pytest.MonkeyPatch, *argv: str) -> int:
    import sitcalc.tools.cli as cli

    original = cli.entry_points
    monkeypatch.setattr(
        cli, "entry_points",
        lambda group: [_Entry()] if group == "cpmp.commands" else original(group=group),
    )
    return cli.main(list(argv))


def test_cli_json_and_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                            capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("CPMP_CACHE_DIR", str(tmp_path / "cache"))
    world = tmp_path / "w.toml"
    world.write_text(SMALL_WORLD, encoding="utf-8")
    facts = tmp_path / "facts.lp"
    assert _cpmp(monkeypatch, "roadmap", str(world), "--json", "--facts", str(facts),
                 "--efspace", "0.05") == 0
    first = json.loads(capsys.readouterr().out)
    assert first["cache"]["status"] == "built"
    assert first["vertices"] >= 300 and first["edges"] > 0
    assert first["transitions_per_atom"]["touching(b1)"] > 0
    assert first["efspace"]["nodes"] <= first["vertices"]
    assert first["efspace"]["regions_before"] == first["efspace"]["regions_after"]
    assert {"build", "label", "contract", "emit"} <= set(first["seconds"])
    assert "start_region(r0)." in facts.read_text(encoding="utf-8")
    assert _cpmp(monkeypatch, "roadmap", str(world), "--json") == 0
    second = json.loads(capsys.readouterr().out)
    assert second["cache"]["status"] == "hit"
    assert "load" in second["seconds"]
    assert (second["vertices"], second["edges"], second["transitions"]) == (
        first["vertices"], first["edges"], first["transitions"])
    assert _cpmp(monkeypatch, "roadmap", str(world)) == 0
    text = capsys.readouterr().out
    assert "regions:" in text and "touching(b1):" in text


def test_cli_theory_coverage(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                             capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("CPMP_CACHE_DIR", str(tmp_path / "cache"))
    world = tmp_path / "w.toml"
    world.write_text(SMALL_WORLD, encoding="utf-8")
    theory = tmp_path / "t.sc"
    theory.write_text(THEORY, encoding="utf-8")
    assert _cpmp(monkeypatch, "roadmap", str(world), "--theory", str(theory)) == 2
    err = capsys.readouterr().err
    assert "touching(b2)" in err and "Traceback" not in err
    theory.write_text(THEORY.replace("{b1, b2}", "{b1}"), encoding="utf-8")
    assert _cpmp(monkeypatch, "roadmap", str(world), "--theory", str(theory), "--json",
                 "--no-cache", "--vertices", "50", "--no-split") == 0
    report = json.loads(capsys.readouterr().out)
    assert report["settings"]["split"] is False and report["build"]["split_vertices"] == 0
    assert report["theory"]["shared_atoms"] == ["touching(b1)"]
    assert report["cache"]["status"] == "off"


def test_cli_errors_exit_2_without_traceback(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    assert _cpmp(monkeypatch, "roadmap", str(tmp_path / "missing.toml")) == 2
    assert "missing.toml" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL_WORLD.replace("joints = 3", "joints = 12"), encoding="utf-8")
    assert _cpmp(monkeypatch, "roadmap", str(bad)) == 2
    err = capsys.readouterr().err
    assert "joints" in err and "Traceback" not in err
    assert _cpmp(monkeypatch, "roadmap", str(bad), "--efspace", "-1") == 2


@pytest.mark.parametrize("top", [2, 300, 1 << 40])
def test_interning_masks_matches_a_sort(top: int) -> None:
    # small masks go through a table, large ones through np.unique: the same answer
    from motion.roadmaps.roadmap import _intern

    rng = np.random.default_rng(top)
    for n in (0, 1, 50, 5000):
        a, b = rng.integers(0, top, n), rng.integers(0, top, 3 * n)
        masks, ia, ib = _intern(a, b)
        expected, inverse = np.unique(np.concatenate([[0], a, b]), return_inverse=True)
        assert masks.tolist() == expected.tolist()
        assert ia.tolist() == inverse[1 : 1 + n].tolist()
        assert ib.tolist() == inverse[1 + n :].tolist()


def test_bisection_ranks_order_every_interior_state_once() -> None:
    """Coarse to fine: each edge's interior states ranked once, the middle one first, and
    every state ranked after the two neighbours that bracket it at a coarser level."""
    ranks = edges.bisection_ranks(np.array([1, 2, 3, 8, 13]))
    for n in (2, 3, 8, 13):
        assert sorted(ranks[n, 1:n].tolist()) == list(range(n - 1))
        assert ranks[n, n // 2] == 0
    assert ranks[8, 1:8].tolist() == [3, 1, 4, 0, 5, 2, 6]


def test_colliding_edges_stop_early() -> None:
    """An edge through the fake checker's disk is found static after fewer state checks than
    it has states (its middle state collides first), and the result equals checking all."""
    vertices = np.array([[0.1, 0.5], [0.9, 0.5], [0.1, 0.8], [0.9, 0.8]])
    edges = np.array([[0, 1], [2, 3]])
    labels = np.zeros(4, dtype=np.int64)

    class Counting(FakeChecker):
        def __init__(self) -> None:
            super().__init__()
            self.states = 0

        def contact_arrays(self, qs: np.ndarray) -> ContactArrays:
            self.states += len(self._as_batch(qs))
            return super().contact_arrays(qs)

    checker = Counting()
    static, movable, _changes, states = check_edges(checker, vertices, edges, labels, labels,
                                                    0.02, workers=1)
    assert static.tolist() == [True, False]
    assert movable.tolist() == [0, 1]  # the free edge crosses the door strip
    assert states == 2 * 39 and checker.states == 39 + 1  # the first edge: its middle only
