"""The REPL's world plug-in (`cpmp.repl_world`, docs/repl.md): `:world WORLD.toml` makes
every `?- GOAL.` plan with motion (motion/planning/cpmp.py), the roadmap loaded from the cache
or built once.

Entry point: `world = "motion.tools.repl_world:open_world"` in the group `cpmp.repl_world`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from motion.errors import WorldError
from motion.planning.cpmp import CpmpProblem, CpmpResult, Diagnostics, diagnose, make_problem, plan
from sitcalc.check.theory import Theory
from sitcalc.language.ast import Formula
from sitcalc.solving.result import Result


class MotionWorld:
    """A theory joined to a world's roadmap; `plan` answers the REPL's plan queries."""

    def __init__(self, problem: CpmpProblem, diagnostics: Diagnostics) -> None:
        self.problem = problem
        self.diagnostics = diagnostics
        self.last: CpmpResult | None = None

    def plan(self, goal: Formula, **options: Any) -> Result:
        keep = {k: v for k, v in options.items()
                if k in ("max_horizon", "min_horizon", "timeout", "models", "clingo_args",
                         "threads")}
        self.last = plan(self.problem, goal, diagnostics=self.diagnostics, **keep)
        return self.last.result

    def describe(self) -> str:
        p = self.problem
        s = p.roadmap_stats()
        lines = [
            f"world: {p.world.file} ({p.world.name})",
            f"roadmap: {s['vertices']} vertices, {s['edges']} edges, {s['regions']} regions, "
            f"{s['links']} links, {s['transitions']} transitions (cache {s['cache']})",
        ]
        if self.diagnostics.invalidated:
            lines.append("actions no transition can realize: "
                         + ", ".join(a.action for a in self.diagnostics.invalidated))
        if self.diagnostics.never_switched:
            lines.append("shared atoms no transition switches: "
                         + ", ".join(self.diagnostics.never_switched))
        return "\n".join(lines)


def open_world(theory: Theory, path: str) -> MotionWorld:
    """Load `path`, build or load its roadmap, and join it to `theory`."""
    from motion.world import load_world

    if not Path(path).is_file():
        raise WorldError(f"no world file {path!r}")
    world = load_world(path)
    problem = make_problem(theory, world)
    return MotionWorld(problem, diagnose(problem))
