"""The motion facts, each predicate defined once: its name, its arguments, what it means.

The extraction (`motion.extraction.extract.Extraction.facts`), the compact abstraction
(`motion.extraction.abstraction.Abstraction.facts`) and pick and place
(`motion.pickplace.pick.layer_facts`)
write their facts through these definitions, and the vocabulary tables of
docs/motion-facts.md and docs/cpmp.md are these definitions printed
(`python -m motion.extraction.facts`; tests/test_facts.py keeps the documents equal to them). A new
fact is one `Predicate` here, the line that writes it, the rule of encodings/*.lp that reads
it, and its tests.

    REGION_LABEL.fact("r3", "touching(key1)")     # 'region_label(r3,touching(key1))'
"""

from __future__ import annotations

import sys
from typing import Any

from sitcalc.frozen import frozen


@frozen
class Predicate:
    """A motion fact: `name(args...)`; `paper` is the paper's name for it (or "")."""

    name: str
    args: tuple[str, ...]
    meaning: str
    paper: str = ""

    def fact(self, *values: object) -> str:
        """The fact's ASP text (no final period); the values are ASP terms already."""
        if len(values) != len(self.args):
            raise TypeError(f"{self.name}/{len(self.args)} takes {len(self.args)} arguments, "
                            f"not {len(values)}")
        return f"{self.name}({','.join(str(v) for v in values)})"

    def matches(self, symbol: Any) -> bool:
        """Is the clingo symbol an atom of this predicate (name and arity)?"""
        return bool(symbol.name == self.name and len(symbol.arguments) == len(self.args))

    @property
    def signature(self) -> str:
        """How the documents write it: `region_label(R, F)`."""
        return f"{self.name}({', '.join(self.args)})"


# --------------------------------------------------------------------------- the extraction

LABELED = Predicate("labeled", ("F",),
                    "the world has a labeling function for `F` (every label the world defines)")
MOVABLE = Predicate("movable", ("O",), "`O` is a movable-state obstacle")
OBSTACLE_WHEN = Predicate(
    "obstacle_when", ("O", '"text"'),
    "`O` is present while this formula over fluents holds (the world's `present_while`, as "
    'text in `.sc` syntax, e.g. `"~door_open(d1)"`). A hook: the CPMP layer compiles it into '
    "`present(O, T)`")
REGION = Predicate(
    "region", ("R",),
    "a set of roadmap vertices with one label and one blocked set, connected by stable edges "
    "(below)", "`Pstable` class")
REGION_LABEL = Predicate(
    "region_label", ("R", "F"),
    "`F` is true everywhere in `R`; an absent `region_label(R, F)` with `labeled(F)` means `F` "
    "is false in `R`", "`Pconsistent`")
REGION_BLOCKED = Predicate(
    "region_blocked", ("R", "O"),
    "the robot in `R` meets `O`: `R` is usable only in states where `O` is absent. A region "
    "with no `region_blocked` fact is free in every state", "`Pfree`")
START_REGION = Predicate("start_region", ("R",),
                         "the region of the start configuration (roadmap vertex 0)",
                         "`Pstable(c_init, ·)`")
LINK = Predicate(
    "link", ("R1", "R2", "L"),
    "same-label edges join `R1` and `R2` that cross movable obstacles; emitted in both "
    "directions with the same `L`", "`Pmove`")
LINK_NEEDS_CLEAR = Predicate(
    "link_needs_clear", ("L", "O"),
    "crossing `L` needs `O` absent (every obstacle the edges of `L` meet)",
    "`Pfree` along the edge")
TRANSITION = Predicate(
    "transition", ("X", "R1", "R2"),
    "a roadmap edge leads from `R1` to `R2` and the label changes once on the way; one fact "
    "per direction", "`Pmove` + label change")
TRANS_ON = Predicate("trans_on", ("X", "F"), "`F` is false in `R1` and true in `R2`")
TRANS_OFF = Predicate("trans_off", ("X", "F"), "`F` is true in `R1` and false in `R2`")
TRANS_NEEDS_CLEAR = Predicate("trans_needs_clear", ("X", "O"), "crossing `X` needs `O` absent")

EXTRACTION = (LABELED, MOVABLE, OBSTACLE_WHEN, REGION, REGION_LABEL, REGION_BLOCKED,
              START_REGION, LINK, LINK_NEEDS_CLEAR, TRANSITION, TRANS_ON, TRANS_OFF,
              TRANS_NEEDS_CLEAR)

# --------------------------------------------------------------------------- the compact one

LABEL = Predicate("label", ("V",), "`V` is one of the distinct labels of the classes")
LABEL_ATOM = Predicate("label_atom", ("V", "F"),
                       "`F` is true in label `V` (false when absent, with `labeled(F)`)")
CLASS = Predicate("class", ("C",),
                  "a class of entry regions no plan can tell apart (the exact quotient, "
                  "simulation-reduced)")
CLASS_LABEL = Predicate("class_label", ("C", "V"), "every region of `C` has label `V`")
CLASS_BLOCKED = Predicate("class_blocked", ("C", "O"),
                          "the robot in `C` meets `O`: `C` is usable only while `O` is absent")
START_CLASS = Predicate("start_class", ("C",), "the class of the start region")
MOVE = Predicate("move", ("M", "C1", "C2"),
                 "from class `C1`, through links, over a transition into class `C2`: what "
                 "one action that changes the label does")
MOVE_BEFORE = Predicate("move_before", ("M", "O"),
                        "`M` needs `O` absent in the state before (its way and transition)")
MOVE_AFTER = Predicate("move_after", ("M", "O"), "`M` needs `O` absent in the state after")

COMPACT = (LABELED, LABEL, LABEL_ATOM, CLASS, CLASS_LABEL, CLASS_BLOCKED, START_CLASS, MOVE,
           MOVE_BEFORE, MOVE_AFTER)

# --------------------------------------------------------------------------- pick and place

POSE_OF = Predicate("pose_of", ("B", "P"), "object `B` may rest at pose `P`")
MOVE_TAG = Predicate(
    "move_tag", ("M", "grasp(B,P,pick|place)"),
    "move `M` grasps object `B` at pose `P` (`pick`: into `B`'s held layer) or releases it "
    "there (`place`)")

PICK = (POSE_OF, MOVE_TAG)


# --------------------------------------------------------------------------- the answer

AT = Predicate("at", ("R", "T"), "the robot is in region (class) `R` in state `T`",
               "`Prealize`")
USE = Predicate("use", ("X", "T"), "the action of step `T` is realized by transition (move) `X`")
PRESENT = Predicate("present", ("O", "T"), "movable obstacle `O` is present in state `T`")
SVAL = Predicate("sval", ("F", "T"), "the shared atom `F` is true in state `T`")

ANSWER = (AT, USE, PRESENT, SVAL)  # what decoding reads of a plan's model
DECODE_ATOMS = frozenset({"occurs", *(p.name for p in ANSWER)})  # the atoms a solve keeps


# Written for whoever reads the facts (`cpmp roadmap --facts`), read by no encoding:
# motion.planning.cpmp.present_rules compiles `obstacle_when` into `present/2` rules itself, the
# classes are named by their `class_label`, and the extraction's vocabulary (the paper's
# motion facts) is what the compact abstraction clingo reads is computed from (pick and
# place's layers included: encodings/pick.lp reads the abstraction too).
UNREAD = (MOVABLE, OBSTACLE_WHEN, CLASS, REGION, REGION_LABEL, REGION_BLOCKED, START_REGION,
          LINK, LINK_NEEDS_CLEAR, TRANSITION, TRANS_ON, TRANS_OFF, TRANS_NEEDS_CLEAR)


def table(predicates: tuple[Predicate, ...], paper: bool = True) -> str:
    """The Markdown table of the documents."""
    if paper:
        rows = ["| fact | paper | meaning |", "|---|---|---|"]
        rows += [f"| `{p.signature}` | {p.paper + ' ' if p.paper else ''}| {p.meaning} |"
                 for p in predicates]
    else:
        rows = ["| fact | meaning |", "|---|---|"]
        rows += [f"| `{p.signature}` | {p.meaning} |" for p in predicates]
    return "\n".join(rows) + "\n"


def main() -> int:
    """Print the vocabulary tables (what docs/motion-facts.md, docs/cpmp.md and docs/pick.md
    show)."""
    sys.stdout.write("extraction (docs/motion-facts.md):\n\n" + table(EXTRACTION))
    sys.stdout.write("\ncompact abstraction (docs/cpmp.md):\n\n" + table(COMPACT, paper=False))
    sys.stdout.write("\npick and place (docs/pick.md):\n\n" + table(PICK, paper=False))
    sys.stdout.write("\nthe answer (docs/cpmp.md):\n\n" + table(ANSWER))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
