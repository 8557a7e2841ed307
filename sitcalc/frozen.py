"""`@frozen`: a frozen dataclass whose equality, hash and repr are shared functions.

The AST, the theory and the results are frozen dataclasses. `@dataclass(frozen=True)`
writes six methods for each class as source text and compiles each one with `exec`; on
Python 3.11 that was the larger part of what `cpmp solve` spends importing (92 classes;
`benchmarks/startup.py` measures it). Three of the six
need no code of their own: `__eq__`, `__hash__` and `__repr__` do the same for every class,
over its fields. `@frozen` is `@dataclass(frozen=True, eq=False, repr=False)` with those
three set to functions made here without `exec` (closures over the fields' names), which
read the fields as the generated methods do (`field(compare=..., hash=..., repr=...)`
included). A class gets what
`@dataclass(frozen=True)` gives it: `fields`, `replace`, `asdict`, `__match_args__`,
`FrozenInstanceError`, value equality (`NotImplemented` against another class) and a hash
that agrees with it. `__init__` stays generated. On Python 3.11 and 3.12 `__setattr__` and
`__delattr__` (which raise `FrozenInstanceError` for the class's fields) are closures made
here too: `dataclasses` makes them in `_frozen_get_del_attr`, which `frozen` replaces while
it runs `dataclass` (`_frozen_set_del` behaves as the generated pair, tests/test_frozen.py).
That halves the time a class takes to make. Python 3.13 makes all of a class's methods in
one `exec` and has no such function; there the generated pair is kept.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable, Sequence
from dataclasses import FrozenInstanceError, dataclass, fields
from operator import attrgetter
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    from typing import dataclass_transform
else:
    def dataclass_transform(**_: Any) -> Callable[[Any], Any]:
        return lambda decorator: decorator

T = TypeVar("T", bound=type)

_SHARED = ("__eq__", "__hash__", "__repr__")


def _getter(names: tuple[str, ...]) -> Callable[[Any], tuple[Any, ...]]:
    """The tuple of the attributes `names` of an object (a tuple also for one name, as the
    generated methods compare and hash)."""
    if len(names) > 1:
        return attrgetter(*names)
    if names:
        name = names[0]
        return lambda obj: (getattr(obj, name),)
    return lambda obj: ()


def _methods(compared: tuple[str, ...], hashed: tuple[str, ...], shown: tuple[str, ...]
             ) -> dict[str, Callable[..., Any]]:
    """`__eq__`, `__hash__` and `__repr__` over the fields named (closures, as fast as the
    generated methods, and made without `exec`)."""
    compare, key = _getter(compared), _getter(hashed)

    def __eq__(self: Any, other: Any) -> Any:
        if other.__class__ is self.__class__:
            return compare(self) == compare(other)
        return NotImplemented

    def __hash__(self: Any) -> int:
        return hash(key(self))

    def __repr__(self: Any) -> str:
        values = ", ".join(f"{name}={getattr(self, name)!r}" for name in shown)
        return f"{self.__class__.__qualname__}({values})"

    return {"__eq__": __eq__, "__hash__": __hash__, "__repr__": __repr__}


def _frozen_set_del(cls: type, every: Sequence[dataclasses.Field[Any]], _globals: object
                     ) -> tuple[Callable[..., None], Callable[..., None]]:
    """The `__setattr__` and `__delattr__` of a frozen dataclass, as the ones `dataclasses`
    generates: a field, or any attribute of an instance of the class itself, is read-only;
    a subclass's own attributes are not."""
    names = frozenset(f.name for f in every)
    owner: Any = cls  # for super(): the next class after it in an instance's MRO

    def __setattr__(self: Any, name: str, value: Any) -> None:
        if type(self) is cls or name in names:
            raise FrozenInstanceError(f"cannot assign to field {name!r}")
        super(owner, self).__setattr__(name, value)

    def __delattr__(self: Any, name: str) -> None:
        if type(self) is cls or name in names:
            raise FrozenInstanceError(f"cannot delete field {name!r}")
        super(owner, self).__delattr__(name)

    return __setattr__, __delattr__


# The hook of Python 3.11 and 3.12's dataclasses that makes the pair with `exec` (3.13 builds
# every method in one `exec` and calls its own function differently).
_HOOK = "_frozen_get_del_attr" if sys.version_info < (3, 13) else ""


def _make_dataclass(cls: type) -> None:
    """`dataclass(frozen=True, eq=False, repr=False)` on `cls` in place, its `__setattr__`
    and `__delattr__` made by `_frozen_set_del` where the hook exists."""
    generated = getattr(dataclasses, _HOOK, None) if _HOOK else None
    if generated is None:
        dataclass(frozen=True, eq=False, repr=False)(cls)
        return
    setattr(dataclasses, _HOOK, _frozen_set_del)
    try:
        dataclass(frozen=True, eq=False, repr=False)(cls)
    finally:
        setattr(dataclasses, _HOOK, generated)


@dataclass_transform(frozen_default=True)
def frozen(cls: T) -> T:
    """`@dataclass(frozen=True)` with the shared `__eq__`, `__hash__` and `__repr__`. A
    class that defines one of them itself is refused (use `@dataclass` for it)."""
    own = [name for name in _SHARED if name in cls.__dict__]
    if own:
        raise TypeError(f"{cls.__qualname__} defines {', '.join(own)}: @frozen sets them; "
                        "use @dataclass(frozen=True)")
    _make_dataclass(cls)  # in place: the same class, without slots
    every = fields(cls)
    methods = _methods(tuple(f.name for f in every if f.compare),
                       tuple(f.name for f in every if (f.compare if f.hash is None else f.hash)),
                       tuple(f.name for f in every if f.repr))
    for name, method in methods.items():
        setattr(cls, name, method)
    for name in (*_SHARED, "__setattr__", "__delattr__"):
        getattr(cls, name).__qualname__ = f"{cls.__qualname__}.{name}"
    return cls
