"""The factored planner's limits and switches (one value passed down, no module globals),
and the two reasons it stops early."""

from __future__ import annotations

from sitcalc.frozen import frozen

__all__ = ["GiveUp", "NodeTimeout", "Options", "HEURISTICS", "DEFAULT"]

HEURISTICS = ("min-fill", "min-degree")


@frozen
class Options:
    """How the factored planner partitions and searches (the defaults are what `cpmp` runs;
    the other settings are for the tests and the measurements in docs/factored.md)."""

    ground_limit: int = 200_000  # ground actions x ground fluents above which we refuse
    valuation_limit: int = 64  # valuations of a node's shared fluents (env actions) accepted
    behaviour_limit: int = 200  # behaviours (signatures) kept per node
    state_limit: int = 300_000  # (state, signature) pairs the explicit search visits
    sink_bags: bool = True  # re-hang bags as deep as their interface allows (`tree.sink`)
    # an env step may also leave the shared fluents as they are (a sibling acts in between);
    # measured: no shorter plans at depth 1, twice the behaviours (docs/factored.md)
    pauses: bool = False
    check_transients: bool = True  # a parent checks its constraints inside child segments


DEFAULT = Options()


class GiveUp(Exception):
    """The factored planner cannot handle this theory or node (the reason, in words)."""


class NodeTimeout(Exception):
    """The deadline passed while a node was solved (where, in words)."""
