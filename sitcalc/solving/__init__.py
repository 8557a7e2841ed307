"""Solving: clingo's multi-shot incremental horizon over the compiled program, the
queries (plans, projection, legality), answer sets decoded, the result types."""
