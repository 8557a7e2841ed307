"""The theory's shared fluents and the world's labels for them: every ground atom of a shared
fluent needs a labeling function in the world (`[[label]]`), and each is written as an ASP atom
the same way the extraction writes labels."""

from __future__ import annotations

import itertools
from typing import Any

from motion.errors import MotionError, WorldError
from motion.extraction.extract import asp_atom


def shared_atoms(theory: Any) -> tuple[str, ...]:
    """Every ground atom of every shared fluent of a checked theory, as ASP text."""
    out: list[str] = []
    for sig in theory.shared:
        if getattr(sig, "value", None) is not None:
            raise MotionError(
                f"shared fluent {sig.name!r} is functional; labels give truth values, so only "
                "relational fluents can be shared"
            )
        for combo in itertools.product(*sig.args):
            text = sig.name if not combo else f"{sig.name}({','.join(str(x) for x in combo)})"
            out.append(asp_atom(text))
    return tuple(sorted(set(out)))


def check_coverage(theory: Any, world: Any) -> dict[str, Any]:
    """The world must label every ground shared atom; labels the theory does not share are
    reported (they are harmless: extraction ignores nothing, the planner never reads them)."""
    needed = shared_atoms(theory)
    labeled = {asp_atom(a) for a in world.label_atoms}
    missing = [a for a in needed if a not in labeled]
    extra = sorted(labeled - set(needed))
    if missing:
        raise WorldError(
            f"{world.file}: the world has no [[label]] for "
            + ", ".join(missing)
            + f" (shared in {theory.path}); every ground atom of a shared fluent needs a "
            "labeling function"
        )
    return {"theory": str(theory.path), "shared_atoms": list(needed), "unshared_labels": extra}
