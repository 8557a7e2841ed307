"""`sitcalc.frozen`: a class made with `@frozen` behaves as with `@dataclass(frozen=True)`."""

from __future__ import annotations

import dataclasses
import pickle
from dataclasses import dataclass, field

import pytest

from sitcalc.frozen import frozen
from sitcalc.language import ast


@frozen
class Point:
    x: int
    y: int = 0
    label: str = field(default="", compare=False)
    cache: tuple[int, ...] = field(default=(), repr=False)
    note: str = field(default="", hash=False)


@dataclass(frozen=True)
class PointDC:
    x: int
    y: int = 0
    label: str = field(default="", compare=False)
    cache: tuple[int, ...] = field(default=(), repr=False)
    note: str = field(default="", hash=False)


@frozen
class One:
    value: object


@dataclass(frozen=True)
class OneDC:
    value: object


@frozen
class Empty:
    pass


@frozen
class Point3(Point):
    z: int = 0


SAMPLES = [(1, 2, "a", (1,), "n"), (1, 2, "b", (1,), "m"), (1, 3, "a", (), "n"),
           (2, 2, "a", (1,), "n"), (1, 2, "a", (2,), "n")]


def test_equality_and_hash_agree_with_dataclass() -> None:
    ours = [Point(*s) for s in SAMPLES]
    theirs = [PointDC(*s) for s in SAMPLES]
    for i, (a, a_dc) in enumerate(zip(ours, theirs, strict=True)):
        for b, b_dc in zip(ours, theirs, strict=True):
            assert (a == b) == (a_dc == b_dc)
            assert (a != b) == (a_dc != b_dc)
        assert hash(a) == hash(theirs[i])  # the same tuple of fields is hashed
    # compare=False leaves `label` out of both; hash=False leaves `note` out of the hash
    assert Point(1, 2, "a") == Point(1, 2, "b")
    assert Point(1, 2, note="p") != Point(1, 2, note="q")
    assert hash(Point(1, 2, note="p")) == hash(Point(1, 2, note="q"))


def test_one_field_compares_as_a_tuple() -> None:
    nan = float("nan")
    assert One(nan) == One(nan)  # same object inside a tuple, as the generated __eq__
    assert (One(nan) == One(nan)) == (OneDC(nan) == OneDC(nan))
    assert hash(One(3)) == hash(OneDC(3))
    assert Empty() == Empty() and hash(Empty()) == hash(())


def test_other_classes_are_not_equal() -> None:
    assert Point(1, 2) != PointDC(1, 2)
    assert Point.__eq__(Point(1), PointDC(1)) is NotImplemented
    assert Point3(1, 2, z=0) != Point(1, 2)  # a subclass is another class
    assert Point3(1, 2, z=1) != Point3(1, 2, z=2)
    assert Point3(1, 2, z=1) == Point3(1, 2, z=1)


def test_repr_is_the_dataclass_repr() -> None:
    for s in SAMPLES:
        assert repr(Point(*s)) == repr(PointDC(*s)).replace("PointDC(", "Point(")
    assert repr(Point3(1, z=5)) == "Point3(x=1, y=0, label='', note='', z=5)"
    assert repr(Empty()) == "Empty()"
    var = ast.Var("X", domain=("a",))
    assert repr(var) == ("Var(name='X', pos=Pos(file='<none>', line=0, column=0), "
                         "domain=('a',), kind='object')")


def test_frozen_fields_replace_match_and_pickle() -> None:
    p = Point(1, 2, "a")
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.x = 5  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        del p.y  # type: ignore[misc]
    assert [f.name for f in dataclasses.fields(p)] == ["x", "y", "label", "cache", "note"]
    assert dataclasses.replace(p, y=7) == Point(1, 7)
    assert dataclasses.asdict(p)["label"] == "a"
    match p:
        case Point(x, y):
            assert (x, y) == (1, 2)
        case _:
            raise AssertionError("no match")
    assert pickle.loads(pickle.dumps(p)) == p
    assert {Point(1, 2, "a"), Point(1, 2, "b")} == {Point(1, 2)}


def test_a_class_with_its_own_method_is_refused() -> None:
    with pytest.raises(TypeError, match="defines __repr__"):
        @frozen
        class Own:
            x: int

            def __repr__(self) -> str:
                return "own"


def test_ast_nodes_ignore_positions() -> None:
    here = ast.Pos("a.sc", 1, 2)
    there = ast.Pos("b.sc", 3, 4)
    assert ast.Var("X", here) == ast.Var("X", there)
    assert hash(ast.Var("X", here)) == hash(ast.Var("X", there))
    assert ast.Var("X") != ast.Var("Y")
    assert ast.Var.__eq__.__qualname__ == "Var.__eq__"


class Plain(Point):
    """A subclass that is not a dataclass: its own attributes may be set, its fields not."""


def test_setattr_and_delattr_agree_with_dataclass() -> None:
    @dataclass(frozen=True)
    class BaseDC:
        x: int

    class PlainDC(BaseDC):
        pass

    for ours, theirs in ((Point(1), BaseDC(1)), (Plain(1), PlainDC(1))):
        for obj in (ours, theirs):
            with pytest.raises(dataclasses.FrozenInstanceError, match="cannot assign to field 'x'"):
                obj.x = 2  # type: ignore[misc]
            with pytest.raises(dataclasses.FrozenInstanceError, match="cannot delete field 'x'"):
                del obj.x  # type: ignore[misc]
    for obj in (Point(1), BaseDC(1)):  # an instance of the class itself: nothing can be set
        with pytest.raises(dataclasses.FrozenInstanceError, match="'other'"):
            obj.other = 1  # type: ignore[attr-defined]
    for obj in (Plain(1), PlainDC(1)):  # a plain subclass's own attributes can
        obj.other = 1  # type: ignore[attr-defined]
        assert obj.other == 1  # type: ignore[attr-defined]
        del obj.other  # type: ignore[attr-defined]
        assert not hasattr(obj, "other")
    assert Point.__setattr__.__qualname__ == "Point.__setattr__"
    assert Point3.__delattr__.__qualname__ == "Point3.__delattr__"


def test_the_dataclasses_hook_is_put_back() -> None:
    import sys

    from sitcalc import frozen as module

    if sys.version_info < (3, 13):
        # made here, without exec: the closure's code is frozen.py's
        assert Point.__setattr__.__code__.co_filename == module.__file__
        assert dataclasses._frozen_get_del_attr is not module._frozen_set_del  # type: ignore[attr-defined]

    @dataclass(frozen=True)
    class After:
        x: int

    assert After.__setattr__.__code__.co_filename != module.__file__
