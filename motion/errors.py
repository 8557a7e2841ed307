"""The motion layer's errors.

Each subclasses sitcalc's `CpmpError`, so whatever catches `CpmpError` (the CLI, the REPL)
catches them too; `WorldError` is a `SourceError`: it names the file, line and column, or the
key."""

from __future__ import annotations

from sitcalc.errors import CpmpError, SourceError

__all__ = ["MotionError", "ValidationError", "WorldError"]


class WorldError(SourceError):
    """A world description is invalid (names the key and the line)."""


class MotionError(CpmpError):
    """The motion layer failed (robot model, collision backend, roadmap cache)."""


class ValidationError(CpmpError):
    """A trajectory failed validation by replay (names the step and the waypoint)."""
