"""The roadmap cache (motion/roadmaps/cache.py): hits, keys, and corrupt files rebuilt with a
warning."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from motion.checkers import make_checker
from motion.extraction import derived
from motion.extraction.extract import Extraction, extract
from motion.roadmaps import cache
from motion.roadmaps.roadmap import Roadmap, Settings
from motion.world import World, load_world

WORLD = """\
name = "cache-test"
[robot]
joints = 3
link_lengths = [0.3, 0.3, 0.25]
link_radius = 0.03
[roadmap]
vertices = 150
seed = 2
resolution = 0.08
[[obstacle]]
name = "floor"
shape = "box"
size = [3.0, 3.0, 0.1]
pos = [0.0, 0.0, -0.1]
[[obstacle]]
name = "door"
shape = "box"
size = [0.05, 1.0, 1.0]
pos = [0.4, 0.0, 0.5]
present_while = "~door_open"
[[object]]
name = "b1"
pos = [0.0, -0.5, 0.35]
size = [0.1, 0.02, 0.1]
normal = [0.0, 1.0, 0.0]
[[label]]
atom = "touching(b1)"
object = "b1"
distance = 0.05
"""


@pytest.fixture()
def world(tmp_path: Path) -> World:
    path = tmp_path / "world.toml"
    path.write_text(WORLD, encoding="utf-8")
    return load_world(path)


class Counter:
    def __init__(self, world: World) -> None:
        self.world = world
        self.builds = 0

    def __call__(self) -> object:
        self.builds += 1
        return make_checker(self.world, "fast")


def same(a: Roadmap, b: Roadmap) -> bool:
    return (
        np.array_equal(a.vertices, b.vertices)
        and np.array_equal(a.edges, b.edges)
        and np.array_equal(a.vertex_labels, b.vertex_labels)
        and np.array_equal(a.vertex_movable, b.vertex_movable)
        and np.array_equal(a.edge_movable, b.edge_movable)
        and np.array_equal(a.edge_changes, b.edge_changes)
        and a.label_atoms == b.label_atoms
        and a.movable_names == b.movable_names
        and a.settings == b.settings
        and replace(a.stats, seconds=()) == replace(b.stats, seconds=())
    )


def test_second_run_loads(world: World, tmp_path: Path) -> None:
    make = Counter(world)
    first, info1 = cache.load_or_build(world, make, root=tmp_path)
    second, info2 = cache.load_or_build(world, make, root=tmp_path)
    assert (info1.status, info2.status) == ("built", "hit")
    assert make.builds == 1
    assert info1.path == info2.path and Path(info2.path).is_file()
    assert Path(info2.path).with_suffix(".json").is_file()
    assert same(first, second)
    assert first.movable_names == ("door",) and first.vertex_movable.any()


def test_default_directory_follows_the_environment(world: World, tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CPMP_CACHE_DIR", str(tmp_path / "here"))
    _, info = cache.load_or_build(world, Counter(world))
    assert info.path is not None and info.path.startswith(str(tmp_path / "here" / "roadmaps"))


def _corrupt_truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _corrupt_flip(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


def _corrupt_sidecar(path: Path) -> None:
    path.with_suffix(".json").unlink()


def _corrupt_zip_with_matching_checksum(path: Path) -> None:
    # a broken archive whose sidecar was (wrongly) rewritten to match: the zip error is caught
    import hashlib
    import json

    path.write_bytes(b"PK\x03\x04 not really a zip")
    side = path.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta.update(size=path.stat().st_size, sha256=hashlib.sha256(path.read_bytes()).hexdigest())
    side.write_text(json.dumps(meta))


@pytest.mark.parametrize("damage", [_corrupt_truncate, _corrupt_flip, _corrupt_sidecar,
                                    _corrupt_zip_with_matching_checksum])
def test_corrupt_file_is_rebuilt_with_a_warning(world: World, tmp_path: Path, damage: object,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    make = Counter(world)
    original, info = cache.load_or_build(world, make, root=tmp_path)
    damage(Path(info.path))  # type: ignore[operator]
    capsys.readouterr()
    rebuilt, info2 = cache.load_or_build(world, make, root=tmp_path)
    err = capsys.readouterr().err
    assert info2.status == "rebuilt" and make.builds == 2
    assert "warning" in err and "rebuilding" in err and str(info.path) in err
    assert same(original, rebuilt)
    _, info3 = cache.load_or_build(world, make, root=tmp_path)
    assert info3.status == "hit" and make.builds == 2
    assert capsys.readouterr().err == ""


def test_key_depends_on_settings_backend_and_world(world: World, tmp_path: Path) -> None:
    base = Settings.from_world(world)
    key = cache.cache_key(world, base, "fast")
    assert key == cache.cache_key(world, Settings.from_world(world), "fast")
    assert key != cache.cache_key(world, Settings.from_world(world, seed=3), "fast")
    assert key != cache.cache_key(world, Settings.from_world(world, vertices=151), "fast")
    assert key != cache.cache_key(world, base, "fcl")
    moved = tmp_path / "moved.toml"
    moved.write_text(WORLD.replace("pos = [0.4, 0.0, 0.5]", "pos = [0.45, 0.0, 0.5]"))
    assert key != cache.cache_key(load_world(moved), base, "fast")
    renamed = tmp_path / "comments.toml"  # comments and the file name are not content
    renamed.write_text("# a comment\n" + WORLD)
    assert key == cache.cache_key(load_world(renamed), base, "fast")


def test_no_cache_builds_and_writes_nothing(world: World, tmp_path: Path) -> None:
    make = Counter(world)
    _, info = cache.load_or_build(world, make, use_cache=False, root=tmp_path)
    _, info2 = cache.load_or_build(world, make, use_cache=False, root=tmp_path)
    assert (info.status, info2.status, make.builds) == ("off", "off", 2)
    assert info.path is None and not (tmp_path / "roadmaps").exists()


def test_unwritable_cache_is_a_warning(world: World, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    roadmap, info = cache.load_or_build(world, Counter(world), root=blocker)
    assert roadmap.num_vertices >= 150 and info.path is None
    assert "cannot write the roadmap cache" in capsys.readouterr().err


# --------------------------------------------------------------------------- the extraction


def same_extraction(a: Extraction, b: Extraction) -> bool:
    ma, mb = a.map, b.map
    return (
        a == b  # regions, links, transitions, start region, atoms, obstacles
        and ma.region_ids == mb.region_ids
        and np.array_equal(ma.vertex_region, mb.vertex_region)
        and dict(ma.link_edges) == dict(mb.link_edges)
        and dict(ma.transition_edges) == dict(mb.transition_edges)
        and dict(ma.transition_arcs) == dict(mb.transition_arcs)
        and replace(a.stats, seconds=()) == replace(b.stats, seconds=())
        and a.facts() == b.facts()
    )


def _extract_inputs(world: World) -> tuple[list[tuple[str, str]], tuple[str, ...]]:
    return [(o.name, o.condition_text or "") for o in world.movable_obstacles], world.label_atoms


def test_extraction_from_the_cache_equals_the_computed_one(world: World, tmp_path: Path) -> None:
    roadmap, info = cache.load_or_build(world, Counter(world), root=tmp_path)
    obstacles, atoms = _extract_inputs(world)
    fresh = extract(roadmap.graph(), obstacles, atoms)
    first, status1 = derived.cached_extract(roadmap.graph(), info, obstacles, atoms, tmp_path)
    second, status2 = derived.cached_extract(roadmap.graph(), info, obstacles, atoms, tmp_path)
    assert (status1, status2) == ("built", "hit")
    assert fresh.links and fresh.transitions  # the door's link, the button's transitions
    assert same_extraction(fresh, first) and same_extraction(fresh, second)
    assert [name for name, _ in second.stats.seconds] == ["cache"]
    # caching off: computed, nothing written
    off, status = derived.cached_extract(roadmap.graph(), replace(info, key=None), obstacles,
                                         atoms, tmp_path / "elsewhere")
    assert status == "off" and same_extraction(fresh, off)
    assert not (tmp_path / "elsewhere").exists()


def test_extraction_key_follows_its_inputs(world: World, tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    obstacles, atoms = _extract_inputs(world)
    key = derived.extraction_key("k", obstacles, atoms)
    assert derived.extraction_key("k", obstacles, atoms) == key
    assert derived.extraction_key("other roadmap", obstacles, atoms) != key
    assert derived.extraction_key("k", [("door", "door_open")], atoms) != key
    assert derived.extraction_key("k", obstacles, ("touching(b2)",)) != key
    monkeypatch.setattr(derived, "FORMAT", derived.FORMAT + 1)
    derived._code.cache_clear()
    try:
        assert derived.extraction_key("k", obstacles, atoms) != key
    finally:
        monkeypatch.undo()
        derived._code.cache_clear()


@pytest.mark.parametrize("damage", [_corrupt_truncate, _corrupt_flip, _corrupt_sidecar,
                                    _corrupt_zip_with_matching_checksum])
def test_corrupt_extraction_is_recomputed_with_a_warning(
        world: World, tmp_path: Path, damage: object,
        capsys: pytest.CaptureFixture[str]) -> None:
    roadmap, info = cache.load_or_build(world, Counter(world), root=tmp_path)
    obstacles, atoms = _extract_inputs(world)
    fresh, _ = derived.cached_extract(roadmap.graph(), info, obstacles, atoms, tmp_path)
    npz, _ = derived.paths_for(derived.extraction_key(info.key, obstacles, atoms), tmp_path)
    damage(npz)  # type: ignore[operator]
    capsys.readouterr()
    again, status = derived.cached_extract(roadmap.graph(), info, obstacles, atoms, tmp_path)
    err = capsys.readouterr().err
    assert status == "rebuilt" and "warning" in err and str(npz) in err
    assert same_extraction(fresh, again)
    _, status = derived.cached_extract(roadmap.graph(), info, obstacles, atoms, tmp_path)
    assert status == "hit" and capsys.readouterr().err == ""
