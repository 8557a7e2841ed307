"""The grounding API: an ASP program in the parts `base`, `step(t)`, `check(t)`, `loop(t)`.

A `Program` is immutable; `add` returns a new program with rules appended to one part, so the
motion layer can extend a compiled theory with roadmap facts before solving:

    program = sitcalc.compile_program(theory)
    program = program.add("base", "region(r1). region(r2).")
    program = program.add("step", ":- occurs(A, t), needs_motion(A), not realized(A, t).")
    result = sitcalc.solve_program(program, theory)

Rules in `step`, `check` and `loop` may use the parameter `t` (see docs/asp.md). `loop(t)`
holds the loop-freedom rules of step `t`, which only the solver's termination test reads: the
solver grounds it with each step, or, searching for plans of at most t steps (`idle_end`),
only once that test first runs (docs/asp.md).
"""

from __future__ import annotations

from collections.abc import Iterable

from sitcalc.frozen import frozen

PARTS = ("base", "step", "check", "loop")
PARAMS = {"base": "", "step": "(t)", "check": "(t)", "loop": "(t)"}


@frozen
class Program:
    """An ASP program in the four parts the solver grounds: `base` once, `step(t)` and
    `check(t)` per horizon, `loop(t)` for the loop-free test (docs/asp.md)."""

    base: tuple[str, ...] = ()
    step: tuple[str, ...] = ()
    check: tuple[str, ...] = ()
    loop: tuple[str, ...] = ()

    def add(self, part: str, text: str | Iterable[str]) -> Program:
        """Append rules (one text, or several) to `part` ("base", "step", "check" or
        "loop")."""
        if part not in PARTS:
            raise ValueError(f"unknown program part {part!r}; expected one of {PARTS}")
        chunks = (text,) if isinstance(text, str) else tuple(text)
        current: tuple[str, ...] = getattr(self, part)
        fields = {name: getattr(self, name) for name in PARTS}
        fields[part] = current + tuple(c for c in chunks if c.strip())
        return Program(**fields)

    def add_facts(self, part: str, facts: Iterable[str]) -> Program:
        """Append facts given as ground atoms without the final period (`"region(r1)"`)."""
        return self.add(part, "\n".join(f"{fact}." for fact in facts))

    def merge(self, other: Program) -> Program:
        return Program(*(getattr(self, p) + getattr(other, p) for p in PARTS))

    def part_text(self, part: str) -> str:
        return "\n".join(chunk.rstrip("\n") for chunk in getattr(self, part))

    def text(self) -> str:
        """The whole program, with `#program` headers, as clingo reads it (`loop(t)` only
        when it has rules)."""
        sections = []
        for part in PARTS:
            body = self.part_text(part)
            if part == "loop" and not body.strip():
                continue
            sections.append(f"#program {part}{PARAMS[part]}.\n{body}\n")
        return "\n".join(sections)
