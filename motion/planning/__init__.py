"""The combined solve: a theory joined to a world's roadmap facts, T(ATM, BAT),
solved by clingo, monolithic or factored."""
