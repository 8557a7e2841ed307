"""Roadmaps and sweeps on Ray (docs/ray.md): a real local Ray instance with two workers.

The sharded roadmap must be the local build's, array for array (compared by hash); a sweep
returns the serial run's rows; a worker killed in the middle of a case does not lose it; Ray
is never imported by `sitcalc` or `motion` unless asked for. Starting Ray takes seconds, so
one small test runs by default and the others are `slow`.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
PHONE = ROOT / "examples" / "phone" / "world.toml"


def digest(roadmap: Any) -> str:
    h = hashlib.sha256()
    for name in ("vertices", "edges", "vertex_labels", "vertex_movable", "edge_movable",
                 "edge_changes"):
        array = np.ascontiguousarray(getattr(roadmap, name))
        h.update(f"{name}{array.dtype}{array.shape}".encode())
        h.update(array.tobytes())
    h.update(repr((roadmap.label_atoms, roadmap.movable_names)).encode())
    return h.hexdigest()


def counts(roadmap: Any) -> dict[str, Any]:
    stats = roadmap.stats.to_json()
    stats.pop("seconds")
    return stats


# --------------------------------------------------------------------------- without Ray


def test_sitcalc_and_motion_never_import_ray() -> None:
    code = (
        "import importlib, pkgutil, sys\n"
        "import sitcalc, motion\n"
        "for pkg in (sitcalc, motion):\n"
        "    for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + '.'):\n"
        "        if info.name.endswith('__main__'):\n"
        "            continue\n"
        "        try:\n"
        "            importlib.import_module(info.name)\n"
        "        except ImportError:\n"
        "            pass  # an optional dependency of that module (not ray: see below)\n"
        "import sitcalc.tools.sweep, motion.roadmaps.distributed\n"
        "import motion.tools.roadmap_cli, motion.tools.plan_cli\n"
        "print(sorted(m for m in sys.modules if m == 'ray' or m.startswith('ray.')))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"


URDF_WORLD = """\
[robot]
urdf = "kuka_iiwa/model.urdf"
hand = "lbr_iiwa_link_7"
hand_offset = [0.0, 0.0, 0.05]
hand_radius = 0.03

[[obstacle]]
shape = "box"
size = [0.3, 0.6, 0.4]
pos = [0.6, 0.0, 0.4]
"""


def test_world_package_rebuilt_elsewhere(tmp_path: Path) -> None:
    """A worker on another machine gets the URDF and its meshes as bytes, writes them to a
    folder of its own, and its checker answers as the driver's does."""
    from motion.checkers import make_checker
    from motion.roadmaps.distributed import WorldPackage, materialize, world_files
    from motion.world import load_world

    (tmp_path / "w.toml").write_text(URDF_WORLD)
    world = load_world(tmp_path / "w.toml")
    package = WorldPackage.of(world, "fcl")
    assert len(package.files) == len(world_files(world)) > 1  # the URDF and its meshes
    assert materialize(package) is world  # here every file is at its path
    moved = materialize(package, tmp_path / "elsewhere", force=True)
    assert moved.robot.urdf is not None and moved.robot.urdf.startswith(str(tmp_path))
    here, there = make_checker(world, "fcl"), make_checker(moved, "fcl")
    rng = np.random.default_rng(1)
    qs = rng.uniform(here.lower, here.upper, (64, here.dof))
    a, b = here.contact_arrays(qs), there.contact_arrays(qs)
    assert np.array_equal(a.static, b.static) and np.array_equal(a.labels, b.labels)
    assert np.count_nonzero(a.static) > 0


def test_missing_ray_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    from sitcalc.tools.sweep import SweepError, run_cases

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(SweepError, match=r"cpmp\[ray\]"):
        list(run_cases(abs, [1], ray=""))
    assert list(run_cases(abs, [-1, 2])) == [(-1, 1), (2, 2)]  # serial: no Ray needed


class InlineShards:
    """`Shards` that answer here, in the order opposite to the asking and a few at a time:
    the build that streams its checks to shards, without Ray."""

    window = 3

    def __init__(self, checker: Any) -> None:
        self.checker = checker
        self.answers: dict[int, Any] = {}
        self.asked = 0

    def _keep(self, answer: Any) -> int:
        self.asked += 1
        self.answers[self.asked] = answer
        return self.asked

    def submit_samples(self, state: Any, lower: Any, upper: Any, count: int) -> int:
        from motion.roadmaps import roadmap as R

        return self._keep(R.contact_columns(self.checker, R.draw_from(state, lower, upper,
                                                                      count)))

    def submit_states(self, states: Any) -> int:
        from motion.roadmaps import roadmap as R

        return self._keep(R.contact_columns(self.checker, states))

    def submit_edges(self, part: Any) -> int:
        from motion.roadmaps.edges import check_piece

        return self._keep(check_piece(self.checker, part))

    def share(self, rows: Any, labels: Any, movable: Any) -> Any:
        return rows.copy(), labels.copy(), movable.copy()

    def submit_graph(self, shared: list[Any], piece: Any, states: int) -> int:
        from motion.roadmaps.feed import check_graph_piece

        points, labels, movable = (np.concatenate([run[i] for run in shared]) for i in range(3))
        assert len(points) >= piece.stop
        return self._keep(check_graph_piece(self.checker, points, labels, movable, piece))

    def states_result(self, handle: int) -> Any:
        return self.answers.pop(handle)

    edges_result = graph_result = states_result

    def ready(self, handles: list[int], wait: bool) -> list[int]:
        return sorted(handles, reverse=True)[:2]

    def close(self) -> None:
        self.answers.clear()


@pytest.mark.parametrize(("planner", "split"), [("prm", True), ("prmstar", True),
                                                ("prm", False)])
def test_streamed_build_equals_local(planner: str, split: bool,
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """On shards the graph is computed and checked block by block as the samples come in,
    in pieces of vertices (the splits of their edges planned there too), answered out of
    order; the arrays are the same."""
    from motion.checkers import make_checker
    from motion.roadmaps import edges
    from motion.roadmaps import roadmap as R
    from motion.world import load_world

    monkeypatch.setattr(R, "SAMPLE_BATCH", 512)
    monkeypatch.setattr(edges, "EDGE_BATCH_STATES", 3000)
    world = load_world(PHONE)
    checker = make_checker(world, "fast")
    settings = R.Settings.from_world(world, vertices=1500, planner=planner, seed=5,
                                     split=split)
    local = R.build_roadmap(world, checker, settings, progress=False, workers=1)
    shards = InlineShards(checker)
    streamed = R.build_roadmap(world, checker, settings, progress=False, shards=shards)
    # every answer taken but a sample batch or two drawn ahead and not needed
    assert shards.asked > 20 and len(shards.answers) <= 2
    assert local.stats.rejected_edges > 0 and (local.stats.split_edges > 0) == split
    assert digest(streamed) == digest(local)
    assert counts(streamed) == counts(local)


def test_splits_planned_in_pieces_are_the_splits_planned_at_once() -> None:
    """Each piece plans the splits of its own edges; joined and put in edge order they are
    the splits of all the edges planned together (so `apply_splits` gives one graph)."""
    from motion.checkers import make_checker
    from motion.roadmaps import roadmap as R
    from motion.roadmaps.edges import MAX_CHANGES, Splits, plan_splits
    from motion.world import load_world

    world = load_world(PHONE)
    checker = make_checker(world, "fast")
    settings = R.Settings.from_world(world, vertices=1500, seed=5, split=False)
    rm = R.build_roadmap(world, checker, settings, progress=False, workers=1)
    pairs = rm.edges[rm.edge_changes >= MAX_CHANGES]
    assert len(pairs) > 4

    def plan(some: np.ndarray) -> Splits:
        return plan_splits(checker, rm.vertices, rm.vertex_labels, rm.vertex_movable, some,
                           settings.resolution)

    whole = plan(pairs)
    ids = np.concatenate([np.arange(1, len(pairs), 2), np.arange(0, len(pairs), 2)])
    joined = Splits.join([plan(pairs[1::2]), plan(pairs[0::2])], rm.dof)
    ordered = joined.select(np.argsort(ids))
    assert int(whole.count.sum()) > len(pairs) - 1
    for name in ("count", "states", "labels", "movable", "bad", "static", "emov", "changes"):
        assert np.array_equal(getattr(ordered, name), getattr(whole, name)), name


# --------------------------------------------------------------------------- with Ray


@pytest.fixture(scope="module")
def ray_cluster() -> Iterator[str]:
    """A local Ray instance with two worker CPUs; yields its address."""
    ray = pytest.importorskip("ray")
    from sitcalc.tools.sweep import connect

    if ray.is_initialized():
        ray.shutdown()
    connect("", workers=2)
    try:
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()


def test_sharded_roadmap_equals_local(ray_cluster: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """Small batches and chunks, so that many tasks run (out of order) on both workers."""
    from motion.checkers import make_checker
    from motion.roadmaps import edges
    from motion.roadmaps import roadmap as R
    from motion.roadmaps.distributed import RayShards
    from motion.world import load_world

    monkeypatch.setattr(R, "SAMPLE_BATCH", 512)
    monkeypatch.setattr(R, "LABEL_BATCH", 256)
    monkeypatch.setattr(edges, "EDGE_BATCH_STATES", 4096)
    world = load_world(PHONE)
    checker = make_checker(world, "fast")
    settings = R.Settings.from_world(world, vertices=1200)
    local = R.build_roadmap(world, checker, settings, progress=False, workers=1)
    shards = RayShards(world, "fast")
    assert shards.cpus == 2
    remote = R.build_roadmap(world, checker, settings, progress=False, shards=shards)
    assert remote.num_edges > 5000 and remote.stats.edge_states > 10 * 4096
    assert digest(remote) == digest(local)
    assert counts(remote) == counts(local)


@pytest.mark.slow
def test_a_checker_killed_mid_build_loses_nothing(ray_cluster: str,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """A `Checker` actor killed while it has checks waiting is started again by Ray and its
    checks run again: the roadmap is the local build's, and the killed actor answered."""
    import ray

    from motion.checkers import make_checker
    from motion.roadmaps import edges
    from motion.roadmaps import roadmap as R
    from motion.roadmaps.distributed import RayShards
    from motion.world import load_world

    monkeypatch.setattr(R, "SAMPLE_BATCH", 512)
    monkeypatch.setattr(edges, "EDGE_BATCH_STATES", 4096)
    world = load_world(PHONE)
    checker = make_checker(world, "fast")
    settings = R.Settings.from_world(world, vertices=1200, seed=2)
    local = R.build_roadmap(world, checker, settings, progress=False, workers=1)
    shards = RayShards(world, "fast")
    submit, sent = shards.submit_graph, []

    def submit_then_kill(shared: Any, piece: Any, states: int) -> Any:
        sent.append(submit(shared, piece, states))
        if len(sent) == 3:  # the first actor has pieces waiting: kill it (Ray restarts it,
            ray.kill(shards.actors[0], no_restart=False)  # it fetches the vertices again)
        return sent[-1]

    monkeypatch.setattr(shards, "submit_graph", submit_then_kill)
    remote = R.build_roadmap(world, checker, settings, progress=False, shards=shards)
    assert len(sent) > 6
    assert digest(remote) == digest(local) and counts(remote) == counts(local)
    pid = ray.get(shards.actors[0].__ray_call__.remote(lambda self: os.getpid()))
    assert isinstance(pid, int)  # the restarted actor is alive and answers


@pytest.mark.slow
def test_sharded_lazyprm_equals_local(ray_cluster: str) -> None:
    from motion.checkers import make_checker
    from motion.roadmaps import roadmap as R
    from motion.roadmaps.distributed import ray_roadmaps
    from motion.world import load_world

    world = load_world(PHONE)
    checker = make_checker(world, "fast")
    settings = R.Settings.from_world(world, vertices=2000, planner="lazyprm", seed=3)
    local = R.build_roadmap(world, checker, settings, progress=False, workers=1)
    os.environ["CPMP_RAY_MIN_VERTICES"] = "0"  # a small roadmap: send it to Ray anyway
    try:
        with ray_roadmaps():  # joins the instance this process is connected to
            remote = R.build_roadmap(world, checker, settings, progress=False)
    finally:
        del os.environ["CPMP_RAY_MIN_VERTICES"]
    assert digest(remote) == digest(local) and counts(remote) == counts(local)


def _cpmp(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    env = {**env, "CPMP_RAY_MIN_VERTICES": env.get("CPMP_RAY_MIN_VERTICES", "0")}
    return subprocess.run([sys.executable, "-m", "sitcalc", *args], capture_output=True,
                          text=True, cwd=ROOT, env=env, timeout=600)


def _processes_mentioning(text: str) -> list[str]:
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            words = cmdline.read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:  # the process ended meanwhile
            continue
        if text in words:
            found.append(words)
    return found


@pytest.mark.slow
def test_cli_with_its_own_ray_instance_leaves_nothing_running(tmp_path: Path) -> None:
    """`cpmp roadmap --ray` without an address starts a local Ray instance; the process
    leaves at once after the command (cli._leave_ray), but only after Ray's shutdown, so
    its output is whole and none of the instance's processes outlives it."""
    pytest.importorskip("ray")
    root = Path(tempfile.mkdtemp(prefix="cr", dir="/tmp"))  # short: Ray's socket paths
    try:
        env = {**os.environ, "CPMP_CACHE_DIR": str(tmp_path / "cache"), "RAY_TMPDIR": str(root)}
        env.pop("RAY_ADDRESS", None)
        done = _cpmp("roadmap", str(PHONE), "--vertices", "300", "--no-cache", "--json", "-q",
                     "--ray", "--ray-workers", "1", env=env)
        assert done.returncode == 0, done.stderr
        report = json.loads(done.stdout)
        assert report["ray"]["used"] and report["ray_cpus"] == 1
        deadline = time.monotonic() + 30
        while _processes_mentioning(str(root)) and time.monotonic() < deadline:
            time.sleep(0.5)
        assert _processes_mentioning(str(root)) == []
    finally:
        shutil.rmtree(root, ignore_errors=True)


def test_a_small_roadmap_with_ray_is_built_here_without_ray(tmp_path: Path) -> None:
    """Below CPMP_RAY_MIN_VERTICES (default 10,000) --ray builds as without it: Ray is not
    even started (and need not be reachable: the address is never used)."""
    env = {**os.environ, "CPMP_CACHE_DIR": str(tmp_path), "CPMP_RAY_MIN_VERTICES": ""}
    env.pop("RAY_ADDRESS", None)
    done = _cpmp("roadmap", str(PHONE), "--vertices", "300", "--no-cache", "--json", "-q",
                 "--ray=203.0.113.1:1", env=env)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["ray_cpus"] is None
    assert report["ray"] == {"used": False, "reason": "300 vertices < 10000 "
                             "(CPMP_RAY_MIN_VERTICES): built here"}


@pytest.mark.slow
def test_cli_roadmap_on_the_cluster_writes_the_cache_once(ray_cluster: str,
                                                          tmp_path: Path) -> None:
    """`cpmp roadmap --ray ADDRESS` joins the cluster; the driver writes one cache entry,
    the same arrays as a local build's; a second run loads it without Ray."""
    from motion.checkers import make_checker
    from motion.roadmaps.cache import load
    from motion.roadmaps.roadmap import Settings, build_roadmap
    from motion.world import load_world

    env = {**os.environ, "CPMP_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("RAY_ADDRESS", None)
    done = _cpmp("roadmap", str(PHONE), "--vertices", "900", "--json", "-q",
                 "--ray", ray_cluster, env=env)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["cache"]["status"] == "built" and report["ray_cpus"] == 2
    assert report["ray"]["used"] and report["ray"]["tasks"] > 0
    files = sorted((tmp_path / "cache").rglob("*.npz"))
    assert len(files) == 1
    world = load_world(PHONE)
    settings = Settings.from_world(world, vertices=900)
    local = build_roadmap(world, make_checker(world, "fast"), settings, backend="fast",
                          progress=False)
    cached = load(files[0].stem, tmp_path / "cache")
    assert cached is not None and digest(cached) == digest(local)
    again = _cpmp("roadmap", str(PHONE), "--vertices", "900", "--json", "-q", "--ray",
                  ray_cluster, env=env)
    assert json.loads(again.stdout)["cache"]["status"] == "hit"
    assert json.loads(again.stdout)["ray_cpus"] is None  # a hit never connects


def _case_killed_once(case: tuple[str, int]) -> int:
    """A case that kills its own worker process the first time it runs."""
    marker, value = Path(case[0]), case[1]
    if value == 3 and not marker.exists():
        marker.write_text("killed")
        os.kill(os.getpid(), signal.SIGKILL)
    return value * value


@pytest.mark.slow
def test_a_killed_worker_does_not_lose_its_case(ray_cluster: str, tmp_path: Path,
                                                capfd: pytest.CaptureFixture[str]) -> None:
    from ray import cloudpickle

    from sitcalc.tools.sweep import run_cases

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    cases = [(str(tmp_path / "marker"), k) for k in range(6)]
    rows = list(run_cases(_case_killed_once, cases, ray=ray_cluster, label="test"))
    assert rows == [(c, c[1] * c[1]) for c in cases]
    assert (tmp_path / "marker").exists()
    err = capfd.readouterr().err
    assert "failed" in err and "retrying it" in err and "6/6 cases done" in err


@pytest.mark.slow
def test_factored_sweep_on_ray_has_the_serial_rows(ray_cluster: str,
                                                   monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """benchmarks/factored.py --ray: every (shape, k) a task, the serial run's rows (all
    but the seconds), in the same order."""
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    import factored

    recorded: dict[str, list[dict[str, Any]]] = {}

    def record(name: str, rows: list[dict[str, Any]], settings: Any = None) -> Path:
        recorded[str(settings.get("ray"))] = rows
        return Path("not-written")

    monkeypatch.setattr(factored, "record", record)
    argv = ["--k", "2", "3", "4", "--shape", "chain", "--timeout", "60", "--json"]
    assert factored.main(argv) == 0
    assert factored.main([*argv, "--ray", ray_cluster]) == 0
    capsys.readouterr()

    def strip(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [{k: v for k, v in r.items() if not k.endswith("seconds")} for r in rows]

    serial, remote = recorded["None"], recorded[ray_cluster]
    assert [r["k"] for r in serial] == [2, 3, 4]
    assert strip(remote) == strip(serial)


def _case_always_fails(value: int) -> int:
    if value == 2:
        raise ValueError(f"case {value} cannot be measured")
    return value


@pytest.mark.slow
def test_a_case_failing_every_time_stops_the_sweep_naming_it(
        ray_cluster: str, capfd: pytest.CaptureFixture[str]) -> None:
    from ray import cloudpickle

    from sitcalc.tools.sweep import SweepError, run_cases

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    with pytest.raises(SweepError, match=r"case 2 failed 3 times; last: ValueError: case 2"):
        list(run_cases(_case_always_fails, [1, 2, 3], ray=ray_cluster, retries=2))
    assert capfd.readouterr().err.count("retrying it") == 2


@pytest.mark.slow
def test_cli_plan_with_ray_has_the_local_roadmap(ray_cluster: str, tmp_path: Path) -> None:
    env = {**os.environ, "CPMP_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("RAY_ADDRESS", None)
    base = ["plan", "examples/phone/phone_motion.sc", str(PHONE), "--vertices", "700",
            "--no-cache", "--json", "-q", "--max-horizon", "4"]
    local = _cpmp(*base, env=env)
    remote = _cpmp(*base, "--ray", ray_cluster, env=env)
    assert local.returncode == remote.returncode and local.returncode in (0, 1), remote.stderr
    a, b = json.loads(local.stdout)["roadmap"], json.loads(remote.stdout)["roadmap"]
    assert a["vertices"] == b["vertices"] and a["edges"] == b["edges"]
    assert a["transitions"] == b["transitions"] and a["regions"] == b["regions"]
