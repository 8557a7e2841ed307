"""Small theories that several test files solve (imported like `strategies.py`)."""

# two lamps, each toggled on: exactly two shortest plans of length 2
LIGHTS = """\
sort lamp = {l1, l2}.
fluent on(lamp).
action toggle(lamp).
toggle(L) causes on(L) if ~on(L).
toggle(L) causes ~on(L) if on(L).
initially ~on(L).
goal on(l1) & on(l2).
"""
