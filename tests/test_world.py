"""World descriptions: loading, validation with positions, URDF resolution, content keys."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

from motion.errors import WorldError
from motion.world import World, load_world

ROOT = Path(__file__).resolve().parent.parent
PHONE = ROOT / "examples" / "phone"
GLASSHOUSE = ROOT / "examples" / "glasshouse" / "world.toml"

BUTTONS = ("key1", "key2", "unlock", "lock", "num_a", "num_b", "num_c", "call")

MINIMAL = """\
[robot]
joints = 3
link_lengths = [0.3, 0.4, 0.3]
link_radius = 0.02
"""


def write(tmp_path: Path, text: str, name: str = "world.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def error_of(path: Path) -> WorldError:
    with pytest.raises(WorldError) as info:
        load_world(path)
    return info.value


def line_of(text: str, needle: str) -> int:
    for number, line in enumerate(text.splitlines(), start=1):
        if needle in line:
            return number
    raise AssertionError(f"{needle!r} not in text")


# --------------------------------------------------------------------------- examples


def test_phone_world() -> None:
    world = load_world(PHONE / "world.toml")
    assert isinstance(world, World)
    assert world.robot.dof == 5
    assert world.robot.generated is not None
    assert world.robot.generated.link_lengths == (0.30, 0.35, 0.30, 0.20, 0.12)
    assert tuple(o.name for o in world.objects) == BUTTONS
    assert world.label_atoms == tuple(f"touching({b})" for b in BUTTONS)
    assert all(label.kind == "hand_near" and label.distance == 0.02 for label in world.labels)
    assert world.movable_names == ()
    assert world.roadmap.planner == "prm"
    assert world.roadmap.vertices == 80000
    assert world.robot.lower == (-math.pi,) * 5


@pytest.mark.parametrize("joints", range(2, 10))
def test_phone_variants(joints: int) -> None:
    world = load_world(PHONE / f"world_j{joints}.toml")
    arm = world.robot.generated
    assert arm is not None and arm.joints == joints == world.robot.dof
    assert len(arm.link_lengths) == len(arm.link_radii) == joints
    if joints > 2:
        assert arm.reach == pytest.approx(0.97, abs=1e-3)
    # everything but the robot comes from world.toml
    assert tuple(o.name for o in world.objects) == BUTTONS
    assert world.roadmap.vertices == 80000
    assert world.name == f"phone_j{joints}"


def test_out_of_reach_variant() -> None:
    world = load_world(PHONE / "world_out_of_reach.toml")
    assert world.label_atoms[-1] == "touching(out_of_reach)"
    assert len(world.objects) == 9
    button = world.object("out_of_reach")
    arm = world.robot.generated
    assert arm is not None
    shoulder = (0.0, 0.0, arm.link_lengths[0])
    distance = math.dist(shoulder, button.pose.xyz)
    assert distance > arm.reach + world.robot.hand_radius + world.labels[-1].distance + 0.1


def test_glasshouse_world() -> None:
    world = load_world(GLASSHOUSE)
    assert world.movable_names == ("d1", "d2")
    d1 = next(o for o in world.obstacles if o.name == "d1")
    assert d1.movable and d1.condition_text == "~door_open(d1)"
    assert world.label_atoms == ("hand_in(main)", "hand_in(small)", "hand_in(bean)")
    assert {o.name for o in world.objects} == {"light_switch", "shower_switch"}
    assert all(label.kind == "hand_in" for label in world.labels)


def test_theory_atoms_match_glasshouse_world() -> None:
    """The glasshouse theory's shared fluent is hand_in(room); the world labels every room."""
    text = (ROOT / "examples" / "glasshouse" / "glasshouse.sc").read_text(encoding="utf-8")
    assert "shared hand_in(room)" in text
    world = load_world(GLASSHOUSE)
    rooms = {"main", "small", "bean"}
    assert set(world.label_atoms) == {f"hand_in({r})" for r in rooms}


# --------------------------------------------------------------------------- errors


def test_bad_type_names_key_and_line(tmp_path: Path) -> None:
    text = MINIMAL.replace("joints = 3", 'joints = "three"')
    err = error_of(write(tmp_path, text))
    assert err.pos is not None and err.pos.line == line_of(text, "joints =")
    assert "'joints'" in err.message and "integer" in err.message
    assert err.pos.file.endswith("world.toml")
    assert "joints" in err.render()  # the offending line is shown


def test_missing_key_names_table_header(tmp_path: Path) -> None:
    text = "# a comment\n\n" + MINIMAL.replace("link_lengths = [0.3, 0.4, 0.3]\n", "")
    err = error_of(write(tmp_path, text))
    assert "missing key 'link_lengths'" in err.message
    assert err.pos is not None and err.pos.line == line_of(text, "[robot]")


def test_unknown_planner(tmp_path: Path) -> None:
    text = MINIMAL + '\n[roadmap]\nvertices = 10\nplanner = "rrt"\n'
    err = error_of(write(tmp_path, text))
    assert "unknown planner 'rrt'" in err.message and "lazyprm" in err.message
    assert err.pos is not None and err.pos.line == line_of(text, "planner")


@pytest.mark.parametrize("joints", [1, 10])
def test_joints_out_of_range(tmp_path: Path, joints: int) -> None:
    lengths = ", ".join(["0.3"] * joints)
    text = f"[robot]\njoints = {joints}\nlink_lengths = [{lengths}]\n"
    err = error_of(write(tmp_path, text))
    assert "between 2 and 9" in err.message
    assert err.pos is not None and err.pos.line == 2


def test_bad_urdf_path(tmp_path: Path) -> None:
    text = '[robot]\n\nurdf = "no/such/robot.urdf"\nhand = "tool"\n'
    err = error_of(write(tmp_path, text))
    assert "no/such/robot.urdf" in err.message and "not found" in err.message
    assert err.pos is not None and (err.pos.line, err.pos.column) == (3, 1)


def test_unknown_hand_link(tmp_path: Path) -> None:
    text = '[robot]\nurdf = "kuka_iiwa/model.urdf"\nhand = "gripper"\n'
    err = error_of(write(tmp_path, text))
    assert "no link 'gripper'" in err.message and err.pos is not None and err.pos.line == 3


def test_unknown_key(tmp_path: Path) -> None:
    text = MINIMAL + "link_colour = 3\n"
    err = error_of(write(tmp_path, text))
    assert "unknown key 'link_colour'" in err.message
    assert err.pos is not None and err.pos.line == 5


def test_toml_syntax_error_position(tmp_path: Path) -> None:
    text = MINIMAL + "[[obstacle]\n"
    err = error_of(write(tmp_path, text))
    assert err.message.startswith("invalid TOML")
    assert err.pos is not None and err.pos.line == 5


def test_errors_in_arrays_of_tables_name_the_right_entry(tmp_path: Path) -> None:
    text = (
        MINIMAL
        + '\n[[obstacle]]\nshape = "box"\nsize = [1, 1, 1]\n'
        + '\n[[obstacle]]\nshape = "box"\nsize = [1, -1, 1]\n'
    )
    err = error_of(write(tmp_path, text))
    assert "[[obstacle]] #2" in err.message and "positive" in err.message
    assert err.pos is not None and err.pos.line == len(text.splitlines())


def test_unknown_shape(tmp_path: Path) -> None:
    text = MINIMAL + '[[obstacle]]\nshape = "cone"\n'
    err = error_of(write(tmp_path, text))
    assert "unknown shape 'cone'" in err.message and err.pos is not None and err.pos.line == 6


def test_movable_obstacle_needs_name(tmp_path: Path) -> None:
    text = MINIMAL + '[[obstacle]]\nshape = "sphere"\nradius = 1\npresent_while = "~open"\n'
    err = error_of(write(tmp_path, text))
    assert "needs a 'name'" in err.message and err.pos is not None and err.pos.line == 5


def test_label_names_unknown_object(tmp_path: Path) -> None:
    text = MINIMAL + '[[label]]\natom = "touching(b1)"\nobject = "b1"\n'
    err = error_of(write(tmp_path, text))
    assert "no [[object]] named 'b1'" in err.message
    assert err.pos is not None and err.pos.line == 7


def test_label_atom_must_be_ground(tmp_path: Path) -> None:
    text = MINIMAL + '[[label]]\natom = "touching(B)"\nobject = "b1"\n'
    err = error_of(write(tmp_path, text))
    assert "ground atom" in err.message and err.pos is not None and err.pos.line == 6


def test_duplicate_label(tmp_path: Path) -> None:
    obj = '[[object]]\nname = "b"\npos = [1, 0, 0]\nsize = [0.1, 0.1, 0.1]\nnormal = [-1, 0, 0]\n'
    label = '[[label]]\natom = "touching(b)"\nobject = "b"\n'
    text = MINIMAL + obj + label + label
    err = error_of(write(tmp_path, text))
    assert "two labels" in err.message
    assert err.pos is not None and err.pos.line == len(text.splitlines()) - 1


def test_object_normal_must_be_a_face_normal(tmp_path: Path) -> None:
    obj = '[[object]]\nname = "b"\npos = [1, 0, 0]\nsize = [0.1, 0.1, 0.1]\nnormal = [-1, 1, 0]\n'
    err = error_of(write(tmp_path, MINIMAL + obj))
    assert "'normal'" in err.message and err.pos is not None and err.pos.line == 9


def test_duplicate_names(tmp_path: Path) -> None:
    text = MINIMAL + (
        '[[obstacle]]\nname = "b"\nshape = "sphere"\nradius = 1\n'
        '[[object]]\nname = "b"\npos = [1, 0, 0]\nsize = [0.1, 0.1, 0.1]\nnormal = [-1, 0, 0]\n'
    )
    err = error_of(write(tmp_path, text))
    assert "used twice" in err.message and err.pos is not None and err.pos.line == 10


def test_wrong_list_length(tmp_path: Path) -> None:
    text = MINIMAL.replace("[0.3, 0.4, 0.3]", "[0.3, 0.4]")
    err = error_of(write(tmp_path, text))
    assert "3 entries" in err.message and err.pos is not None and err.pos.line == 3


def test_link_too_short_for_neighbours(tmp_path: Path) -> None:
    text = MINIMAL.replace("[0.3, 0.4, 0.3]", "[0.3, 0.03, 0.3]")
    err = error_of(write(tmp_path, text))
    assert "always collide" in err.message and err.pos is not None and err.pos.line == 3


def test_start_outside_limits(tmp_path: Path) -> None:
    text = MINIMAL + "upper = 1.0\nstart = [0.0, 2.0, 0.0]\n"
    err = error_of(write(tmp_path, text))
    assert "'start'" in err.message and err.pos is not None and err.pos.line == 6


def test_missing_robot_table(tmp_path: Path) -> None:
    err = error_of(write(tmp_path, "[roadmap]\nvertices = 3\n"))
    assert "missing table [robot]" in err.message


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(WorldError, match="no world file"):
        load_world(tmp_path / "absent.toml")


def test_extends_errors_name_the_extending_file(tmp_path: Path) -> None:
    write(tmp_path, MINIMAL, "base.toml")
    text = 'extends = "base.toml"\n\n[robot]\njoints = 11\n'
    err = error_of(write(tmp_path, text, "child.toml"))
    assert err.pos is not None and err.pos.file.endswith("child.toml") and err.pos.line == 4


def test_extends_merges_and_appends(tmp_path: Path) -> None:
    base = MINIMAL + '[[obstacle]]\nname = "a"\nshape = "sphere"\nradius = 1\npos = [5, 0, 0]\n'
    write(tmp_path, base, "base.toml")
    child = (
        'extends = "base.toml"\n[robot]\nlink_radius = 0.01\n'
        '[[obstacle]]\nname = "b"\nshape = "sphere"\nradius = 2\npos = [-5, 0, 0]\n'
    )
    world = load_world(write(tmp_path, child, "child.toml"))
    assert [o.name for o in world.obstacles] == ["a", "b"]
    assert world.robot.generated is not None
    assert world.robot.generated.link_radii == (0.01,) * 3
    assert world.robot.generated.link_lengths == (0.3, 0.4, 0.3)


def test_extends_cycle(tmp_path: Path) -> None:
    write(tmp_path, 'extends = "b.toml"\n' + MINIMAL, "a.toml")
    write(tmp_path, 'extends = "a.toml"\n', "b.toml")
    err = error_of(tmp_path / "a.toml")
    assert "cycle" in err.message


# --------------------------------------------------------------------------- URDF robots


def test_urdf_from_pybullet_data(tmp_path: Path) -> None:
    text = '[robot]\nurdf = "kuka_iiwa/model.urdf"\nhand = "lbr_iiwa_link_7"\n'
    world = load_world(write(tmp_path, text))
    assert world.robot.urdf is not None and world.robot.urdf.endswith("kuka_iiwa/model.urdf")
    assert Path(world.robot.urdf).is_file()
    assert world.robot.dof == 7
    assert world.robot.lower[0] == pytest.approx(-2.96705972839)


def test_franka_panda(tmp_path: Path) -> None:
    text = '[robot]\nurdf = "franka_panda/panda.urdf"\nhand = "panda_hand"\n'
    world = load_world(write(tmp_path, text))
    assert world.robot.dof == 9  # 7 arm joints and two fingers
    assert world.robot.joint_names[-1] == "panda_finger_joint2"
    assert world.robot.upper[3] == 0.0


def test_urdf_relative_to_world_file(tmp_path: Path) -> None:
    import pybullet_data

    source = Path(pybullet_data.getDataPath()) / "kuka_iiwa"
    shutil.copytree(source, tmp_path / "robots" / "kuka")
    sub = tmp_path / "worlds"
    sub.mkdir()
    text = '[robot]\nurdf = "../robots/kuka/model.urdf"\nhand = "lbr_iiwa_link_7"\n'
    world = load_world(write(sub, text))
    assert world.robot.urdf == str((tmp_path / "robots" / "kuka" / "model.urdf").resolve())


def test_urdf_limit_override(tmp_path: Path) -> None:
    text = '[robot]\nurdf = "kuka_iiwa/model.urdf"\nhand = "lbr_iiwa_link_7"\nlower = -1.0\n'
    world = load_world(write(tmp_path, text))
    assert world.robot.lower == (-1.0,) * 7


# --------------------------------------------------------------------------- content key


def test_content_key_ignores_comments_and_roadmap(tmp_path: Path) -> None:
    a = load_world(write(tmp_path, MINIMAL, "a.toml"))
    b = load_world(write(tmp_path, "# hello\n" + MINIMAL + "[roadmap]\nvertices = 5\n", "b.toml"))
    assert a.content_key() == b.content_key()
    c = load_world(write(tmp_path, MINIMAL.replace("0.02", "0.025"), "c.toml"))
    assert c.content_key() != a.content_key()


def test_content_key_covers_urdf_bytes(tmp_path: Path) -> None:
    import pybullet_data

    shutil.copytree(Path(pybullet_data.getDataPath()) / "kuka_iiwa", tmp_path / "kuka")
    text = '[robot]\nurdf = "kuka/model.urdf"\nhand = "lbr_iiwa_link_7"\n'
    path = write(tmp_path, text)
    first = load_world(path).content_key()
    assert load_world(path).content_key() == first
    urdf = tmp_path / "kuka" / "model.urdf"
    urdf.write_text(urdf.read_text().replace('velocity="10"', 'velocity="11"', 1))
    assert load_world(path).content_key() != first


def test_example_keys_differ() -> None:
    keys = {load_world(PHONE / f"world_j{n}.toml").content_key() for n in range(2, 10)}
    assert len(keys) == 8
    assert (
        load_world(PHONE / "world_j5.toml").content_key()
        == load_world(PHONE / "world.toml").content_key()
    )


def test_present_while_is_parsed_with_world_positions() -> None:
    world = load_world(GLASSHOUSE)
    d1 = next(o for o in world.obstacles if o.name == "d1")
    text = GLASSHOUSE.read_text(encoding="utf-8")
    line = line_of(text, 'present_while = "~door_open(d1)"')
    assert d1.condition is not None
    assert d1.condition.pos.line == line
    assert d1.condition.pos.column == text.splitlines()[line - 1].index("~") + 1


def test_present_while_syntax_error(tmp_path: Path) -> None:
    text = MINIMAL + (
        '[[obstacle]]\nname = "d"\nshape = "sphere"\nradius = 1\n'
        'present_while = "~door_open(d1) &"\n'
    )
    err = error_of(write(tmp_path, text))
    assert "'present_while' is not a formula" in err.message
    assert err.pos is not None and err.pos.line == len(text.splitlines())
    assert err.pos.column == len('present_while = "~door_open(d1) &') + 1


def test_motion_errors_are_cpmp_errors_that_callers_catching_cpmp_error_still_catch(
    tmp_path: Path,
) -> None:
    """motion/errors.py's classes subclass sitcalc's: `except CpmpError` (the CLI, the REPL)
    and `except SourceError` catch a bad world, with its position."""
    from motion.errors import MotionError, ValidationError
    from sitcalc.errors import CpmpError, SourceError

    assert issubclass(MotionError, CpmpError) and issubclass(ValidationError, CpmpError)
    path = write(tmp_path, MINIMAL.replace("joints = 3", "joints = -3"))
    with pytest.raises(CpmpError) as info:
        load_world(path)
    assert isinstance(info.value, WorldError) and isinstance(info.value, SourceError)
    assert info.value.pos is not None and info.value.pos.line == 2
