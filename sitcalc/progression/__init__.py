"""The plain-Python semantics: progression of a checked theory (no clingo) and the
breadth-first oracle that checks what clingo answers."""
