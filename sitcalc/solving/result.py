"""Results of solving and querying: status enum and frozen result objects."""

from __future__ import annotations

from dataclasses import field
from enum import StrEnum
from typing import Any

from sitcalc.frozen import frozen


class Status(StrEnum):
    PLAN_FOUND = "PLAN_FOUND"
    NO_PLAN_WITHIN_HORIZON = "NO_PLAN_WITHIN_HORIZON"
    UNSOLVABLE = "UNSOLVABLE"
    TIMEOUT = "TIMEOUT"


@frozen
class StepStats:
    """One horizon the solver tried: its grounding and solving time, the outcome, and the
    search's conflicts and choices (clasp's count of its work: with one solver thread the
    same in every run of the same program, unlike the times)."""

    horizon: int
    ground_seconds: float
    solve_seconds: float
    result: str  # "SAT" | "UNSAT" | "UNKNOWN"
    conflicts: int = 0
    choices: int = 0


@frozen
class Stats:
    """Statistics of a solve call: program size and times at the last horizon, every step tried,
    and named extras (for example `lower_bound` from `solve_pddl`)."""

    horizon: int | None = None
    ground_rules: int = 0
    atoms: int = 0
    ground_seconds: float = 0.0
    solve_seconds: float = 0.0
    total_seconds: float = 0.0
    steps: tuple[StepStats, ...] = ()
    extra: tuple[tuple[str, Any], ...] = ()

    @property
    def conflicts(self) -> int:
        """The conflicts of every step tried (the solver's work, reproducible with one
        thread)."""
        return sum(s.conflicts for s in self.steps)

    @property
    def choices(self) -> int:
        return sum(s.choices for s in self.steps)

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "horizon": self.horizon,
            "ground_rules": self.ground_rules,
            "atoms": self.atoms,
            "ground_seconds": round(self.ground_seconds, 6),
            "solve_seconds": round(self.solve_seconds, 6),
            "total_seconds": round(self.total_seconds, 6),
            "conflicts": self.conflicts,
            "choices": self.choices,
            "steps": [
                {
                    "horizon": s.horizon,
                    "ground_seconds": round(s.ground_seconds, 6),
                    "solve_seconds": round(s.solve_seconds, 6),
                    "result": s.result,
                    "conflicts": s.conflicts,
                    "choices": s.choices,
                }
                for s in self.steps
            ],
        }
        data.update(dict(self.extra))
        return data


@frozen
class Result:
    """The outcome of `sitcalc.solve`. `plans` holds one or more plans of length `horizon`,
    each a tuple of ground action terms in `.sc` syntax (`"move(d,table)"`)."""

    status: Status
    horizon: int | None = None
    plans: tuple[tuple[str, ...], ...] = ()
    stats: Stats = field(default_factory=Stats)
    reason: str = ""  # why UNSOLVABLE / NO_PLAN / TIMEOUT, in words
    # for each plan, the atoms of its model whose predicates the caller asked to keep
    # (`solve_program(..., keep_atoms=...)`), as text: e.g. a motion layer's `at(r3,2)`
    atoms: tuple[tuple[str, ...], ...] = ()

    @property
    def plan(self) -> tuple[str, ...] | None:
        return self.plans[0] if self.plans else None

    def to_json(self) -> dict[str, Any]:
        """`{"status", "horizon", "plan", "stats"}` exactly (the interface of `cpmp solve
        --json`), and `"plans"` when there are several or several were asked for
        (`models > 1`). Why there is no plan is `stats["reason"]`."""
        stats = self.stats.to_json()
        if self.reason:
            stats["reason"] = self.reason
        data: dict[str, Any] = {
            "status": self.status.value,
            "horizon": self.horizon,
            "plan": list(self.plan) if self.plan is not None else None,
            "stats": stats,
        }
        requested = dict(self.stats.extra).get("models_requested", 1)
        if len(self.plans) > 1 or (isinstance(requested, int) and requested > 1):
            data["plans"] = [list(p) for p in self.plans]
        return data


@frozen
class QueryAnswer:
    """The answer to a projection or legality query."""

    answer: bool
    kind: str  # "holds" | "legal"
    index: int | None = None  # legality: 0-based position of the first failing action
    action: str | None = None
    reason: str | None = None  # "precondition" or "constraint: <where>" etc.

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {"answer": self.answer, "query": self.kind}
        if self.index is not None:
            data["index"] = self.index
            data["action"] = self.action
            data["reason"] = self.reason
        return data
