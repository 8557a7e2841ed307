"""`@frozen`: a frozen dataclass whose equality, hash and repr are shared functions.

The AST, the theory and the results are frozen dataclasses. `@dataclass(frozen=True)`
writes six methods for each class as source text and compiles each one with `exec`; on
Python 3.11 that was the larger part of what `cpmp solve` spends importing (92 classes,
36 ms of a 0.11 s run on the smallest IPC task, `benchmarks/startup.py`). Three of the six
need no code of their own: `__eq__`, `__hash__` and `__repr__` do the same for every class,
over its fields. `@frozen` is `@dataclass(frozen=True, eq=False, repr=False)` with those
three set to functions made here without `exec` (closures over the fields' names), which
read the fields as the generated methods do (`field(compare=..., hash=..., repr=...)`
included). A class gets what
`@dataclass(frozen=True)` gives it: `fields`, `replace`, `asdict`, `__match_args__`,
`FrozenInstanceError`, value equality (`NotImplemented` against another class) and a hash
that agrees with it. `__init__`, `__setattr__` and `__delattr__` stay generated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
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


def _eq_hash(compare: Callable[[Any], tuple[Any, ...]], hashed: Callable[[Any], tuple[Any, ...]]
             ) -> tuple[Callable[[Any, Any], Any], Callable[[Any], int]]:
    """`__eq__` and `__hash__` over the fields `compare` and `hashed` read (closures, as
    fast as the generated methods, and made without `exec`)."""

    def __eq__(self: Any, other: Any) -> Any:
        if other.__class__ is self.__class__:
            return compare(self) == compare(other)
        return NotImplemented

    def __hash__(self: Any) -> int:
        return hash(hashed(self))

    return __eq__, __hash__


def _repr(self: Any) -> str:
    values = self.__class__.__frozen_repr__(self)
    shown = ", ".join(f"{name}={value!r}"
                      for name, value in zip(self.__class__.__frozen_names__, values,
                                             strict=True))
    return f"{self.__class__.__qualname__}({shown})"


@dataclass_transform(frozen_default=True)
def frozen(cls: T) -> T:
    """`@dataclass(frozen=True)` with the shared `__eq__`, `__hash__` and `__repr__`. A
    class that defines one of them itself is refused (use `@dataclass` for it)."""
    own = [name for name in _SHARED if name in cls.__dict__]
    if own:
        raise TypeError(f"{cls.__qualname__} defines {', '.join(own)}: @frozen sets them; "
                        "use @dataclass(frozen=True)")
    cls = dataclass(frozen=True, eq=False, repr=False)(cls)
    every = fields(cls)
    shown = tuple(f.name for f in every if f.repr)
    eq, hash_ = _eq_hash(_getter(tuple(f.name for f in every if f.compare)),
                         _getter(tuple(f.name for f in every
                                       if (f.compare if f.hash is None else f.hash))))
    cls.__frozen_names__ = shown
    cls.__frozen_repr__ = _getter(shown)
    for name, method in (("__eq__", eq), ("__hash__", hash_)):
        method.__qualname__ = f"{cls.__qualname__}.{name}"
    cls.__eq__ = eq
    cls.__hash__ = hash_
    cls.__repr__ = _repr
    return cls
