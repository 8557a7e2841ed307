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


@dataclass_transform(frozen_default=True)
def frozen(cls: T) -> T:
    """`@dataclass(frozen=True)` with the shared `__eq__`, `__hash__` and `__repr__`. A
    class that defines one of them itself is refused (use `@dataclass` for it)."""
    own = [name for name in _SHARED if name in cls.__dict__]
    if own:
        raise TypeError(f"{cls.__qualname__} defines {', '.join(own)}: @frozen sets them; "
                        "use @dataclass(frozen=True)")
    dataclass(frozen=True, eq=False, repr=False)(cls)  # in place: the same class, without slots
    every = fields(cls)
    methods = _methods(tuple(f.name for f in every if f.compare),
                       tuple(f.name for f in every if (f.compare if f.hash is None else f.hash)),
                       tuple(f.name for f in every if f.repr))
    for name, method in methods.items():
        method.__qualname__ = f"{cls.__qualname__}.{name}"
        setattr(cls, name, method)
    return cls
