"""The tools over the pipeline: the `cpmp` command line, the REPL, progress lines
and the sweeps (serial or on Ray)."""
