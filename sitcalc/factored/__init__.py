"""Factored planning (Choi & Amir, Algorithms 2 and 4; Amir & Engelhardt 2003), logic level.

* `partition(theory)` -- PartitionKBtoTree: the ground model (`model`), the tree
  decomposition of its interaction graph (`tree`), printed as a `Partition`
  (`partitioning`).
* `solve_factored(theory)` -- FactoredPlan: each node's sub-theory (`node`, with the
  parent's interference from `env`), its behaviours (`search`, with the explicit search of
  `explicit`), the root's plan expanded into ground actions and validated (`solve`).

The modules work on typed ground formulas (`formulas`), made from checked formulas by
partial evaluation (`grounding`). docs/factored.md describes the method, its limits and
its measurements. The factored plan is NOT necessarily a shortest plan, and the search is
incomplete (depth bound, a cap on behaviours per node, one plan per signature): when it
finds no plan the result is NO_PLAN_WITHIN_HORIZON with the reason (or, with
`fallback=True`, the monolithic solve's result, saying so in `stats.extra`). It is
UNSOLVABLE only when the ground goal is false given the rigid facts and the fluents no
action can change. A theory the search cannot take on at all (`Options.ground_limit`,
`Options.valuation_limit`) is refused, not searched: without `fallback` that is a
`FactoredRefusal` error (`cpmp solve --factored` exits 2), since no horizon would change it.
"""

from __future__ import annotations

from sitcalc.factored.formulas import (
    FALSE,
    GF,
    TRUE,
    Key,
    g_and,
    g_atoms,
    g_not,
    g_or,
    g_show,
    g_subst,
)
from sitcalc.factored.grounding import Grounder
from sitcalc.factored.model import GroundAction, GroundModel, ground_model
from sitcalc.factored.options import DEFAULT, HEURISTICS, GiveUp, Options
from sitcalc.factored.partitioning import MotionHook, Partition, PartNode, partition
from sitcalc.factored.solve import solve_factored
from sitcalc.factored.tree import Tree, decompose

__all__ = [
    "DEFAULT",
    "FALSE",
    "GF",
    "HEURISTICS",
    "TRUE",
    "GiveUp",
    "GroundAction",
    "GroundModel",
    "Grounder",
    "Key",
    "MotionHook",
    "Options",
    "PartNode",
    "Partition",
    "Tree",
    "decompose",
    "g_and",
    "g_atoms",
    "g_not",
    "g_or",
    "g_show",
    "g_subst",
    "ground_model",
    "partition",
    "solve_factored",
]
