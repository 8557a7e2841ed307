"""PDDL front end: a domain and a problem file in, a readable `.sc` theory out.

    text = translate("domain.pddl", "problem.pddl")       # the .sc theory as text
    theory = load_pddl("domain.pddl", "problem.pddl")     # parsed and checked Theory
    plan_to_ipc(result.plan, theory)                      # ["(pick-up a)", "(stack a b)"]

Supported: `:strips :typing :negative-preconditions :equality :disjunctive-preconditions
:existential-preconditions :universal-preconditions :quantified-preconditions
:conditional-effects :adl` and domain constants. `:action-costs` is read and ignored with a
warning (plans are shortest by step count). Every other requirement, and every construct that
needs one (numeric fluents, durative actions, derived predicates, timed initial literals,
preferences, constraints, non-determinism), is refused before anything else is done, with
`file:line:column` and the requirement's name.

One module a stage (docs/pddl.md has the details of each):

    read       the PDDL text -> `Task` (model.py), refusing what is not supported
    simplify   static predicates -> rigid facts, static guards -> parameter sorts
    relaxed    relaxed-reachability grounding (what can ever fire), shared by:
      invariants   mutex groups proved by induction -> `always` statements
      noops        parameter equalities that make an action change nothing
      relevance    the ground actions that can help reach the goal (the others left out)
      lmcut        LM-cut: a lower bound on plan length and disjoint action landmarks
      commute      which ground actions commute: one order of adjacent independent steps
    names      `.sc` names for PDDL names, and back (`NameMap`)
    write      the `.sc` theory text (write_symmetry, write_guards, write_invariants: its
               symmetry clauses, instance guards and `always` statements)
    load       `translate`, `load_pddl` (text -> parse -> check), plans back to PDDL
    solve      `solve_pddl`: compile, add landmarks, solve from the LM-cut value (in two
               passes where a solve call is hard)

Mapping:
* types -> sorts (a supertype is the union of its subtypes), objects and constants -> members;
* predicates no action changes (static) -> `rigid` with facts; the others -> relational fluents;
* a parameter guarded by a positive static atom (`(truck ?t)`, `(in-city ?l ?c)`) ranges only
  over the objects that can satisfy it (the untyped IPC domains use such "type predicates");
  a guard that this makes always true is dropped;
* argument sorts of fluents and rigids are the union of what actually fills the position, so
  a variable's range is never narrowed by the predicates it appears in;
* actions -> `action` + `poss` axiom + effect axioms (`when` -> `if`, `forall` -> free
  variables), init -> `initially`, goal -> `goal`.
"""

from __future__ import annotations

from sitcalc.pddl.lmcut import Landmarks, landmarks, lower_bound
from sitcalc.pddl.load import (
    load_pddl,
    name_map_of,
    plan_to_ipc,
    sc_file_name,
    translate,
    translate_full,
)
from sitcalc.pddl.model import (
    FALSE,
    TRUE,
    ActionDef,
    CondEffect,
    FAnd,
    FAtom,
    FEq,
    FFalse,
    FImply,
    FNot,
    FOr,
    Formula,
    FQuant,
    FTrue,
    Literal,
    PredicateDef,
    Task,
    Term,
)
from sitcalc.pddl.names import NameMap
from sitcalc.pddl.noops import noop_cases
from sitcalc.pddl.read import (
    IGNORED_REQUIREMENTS,
    KNOWN_UNSUPPORTED,
    SUPPORTED_REQUIREMENTS,
    is_pddl,
    read_sexprs,
    read_task,
)
from sitcalc.pddl.solve import (
    LANDMARK_SECONDS,
    LANDMARK_SLACK,
    MAX_HORIZON,
    commute_program,
    landmark_facts,
    landmark_program,
    named_cuts,
    solve_pddl,
)
from sitcalc.pddl.write import Translation

__all__ = [
    "FALSE",
    "IGNORED_REQUIREMENTS",
    "KNOWN_UNSUPPORTED",
    "LANDMARK_SECONDS",
    "LANDMARK_SLACK",
    "MAX_HORIZON",
    "SUPPORTED_REQUIREMENTS",
    "TRUE",
    "ActionDef",
    "CondEffect",
    "FAnd",
    "FAtom",
    "FEq",
    "FFalse",
    "FImply",
    "FNot",
    "FOr",
    "FQuant",
    "FTrue",
    "Formula",
    "Landmarks",
    "Literal",
    "NameMap",
    "PredicateDef",
    "Task",
    "Term",
    "Translation",
    "commute_program",
    "is_pddl",
    "landmark_facts",
    "landmark_program",
    "landmarks",
    "load_pddl",
    "lower_bound",
    "name_map_of",
    "named_cuts",
    "noop_cases",
    "plan_to_ipc",
    "read_sexprs",
    "read_task",
    "sc_file_name",
    "solve_pddl",
    "translate",
    "translate_full",
]
