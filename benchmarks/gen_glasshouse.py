"""A generated glasshouse family for the factored planner: k rooms in a chain or a tree.

Room r1 is where the arm starts. Every other room ri (i >= 2) hangs off its parent room
(chain: r(i-1); tree: r(i // 2), a binary tree in heap order) behind its own door di, and
every room has a light switch si. The hand moves between neighbouring rooms through open
doors; a door is worked from either room it joins; a switch from its own room. The goals are
spread over the rooms: the switches of every second room and of the last room are on, and
with `--closed` the doors of those rooms are closed again at the end (the hand has to come
back out, so plans get longer). With `--sprinklers`, every goal room also has a sprinkler
that must have run (watered) and be off at the end, and that may run only while the room's
door is closed (the glasshouse example's state constraint, once per room).

    python benchmarks/gen_glasshouse.py 8 --shape tree            # print the theory
    python benchmarks/gen_glasshouse.py 8 --shape chain -o /tmp/g8.sc
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

SHAPES = ("chain", "tree")


def parent(i: int, shape: str) -> int:
    if shape == "chain":
        return i - 1
    if shape == "tree":
        return i // 2
    raise ValueError(f"unknown shape {shape!r}; expected chain or tree")


def goal_rooms(k: int) -> list[int]:
    return sorted({i for i in range(2, k + 1) if i % 2 == 0} | {k})


def glasshouse(k: int, shape: str = "chain", closed: bool = False,
               sprinklers: bool = False) -> str:
    """The `.sc` text of the k-room glasshouse (k >= 2)."""
    if k < 2:
        raise ValueError("a glasshouse needs at least 2 rooms")
    rooms = [f"r{i}" for i in range(1, k + 1)]
    doors = [f"d{i}" for i in range(2, k + 1)]
    switches = [f"s{i}" for i in range(1, k + 1)]
    goals = goal_rooms(k)
    out = [
        f"% generated: glasshouse with {k} rooms in a {shape} "
        f"(benchmarks/gen_glasshouse.py{' --closed' if closed else ''}"
        f"{' --sprinklers' if sprinklers else ''})",
        f"sort room = {{{', '.join(rooms)}}}.",
        f"sort door = {{{', '.join(doors)}}}.",
        f"sort switch = {{{', '.join(switches)}}}.",
        "rigid door_between(door, room, room).",
        "rigid switch_in(switch, room).",
    ]
    for i in range(2, k + 1):
        p = parent(i, shape)
        out.append(f"door_between(d{i}, r{p}, r{i}). door_between(d{i}, r{i}, r{p}).")
    out.append(" ".join(f"switch_in(s{i}, r{i})." for i in range(1, k + 1)))
    out += [
        "fluent at(room).",
        "fluent door_open(door).",
        "fluent on(switch).",
        "action go(room).",
        "action open(door).",
        "action close(door).",
        "action switch_on(switch).",
        "action switch_off(switch).",
        "poss(go(R), S) <-> ~at(R) & exists Q: room, D: door. "
        "at(Q) & door_between(D, Q, R) & door_open(D).",
        "go(R) causes at(R).",
        "go(R) causes ~at(Q) if at(Q) & exists D: door. door_between(D, Q, R).",
        "poss(open(D), S) <-> ~door_open(D) & exists R, Q: room. "
        "at(R) & door_between(D, R, Q).",
        "poss(close(D), S) <-> door_open(D) & exists R, Q: room. "
        "at(R) & door_between(D, R, Q).",
        "poss(switch_on(W), S) <-> ~on(W) & exists R: room. at(R) & switch_in(W, R).",
        "poss(switch_off(W), S) <-> on(W) & exists R: room. at(R) & switch_in(W, R).",
        "open(D) causes door_open(D).",
        "close(D) causes ~door_open(D).",
        "switch_on(W) causes on(W).",
        "switch_off(W) causes ~on(W).",
    ]
    if sprinklers:
        wet = [f"w{i}" for i in goals]
        out += [
            f"sort sprinkler = {{{', '.join(wet)}}}.",
            "rigid sprinkler_in(sprinkler, room, door).",
            " ".join(f"sprinkler_in(w{i}, r{i}, d{i})." for i in goals),
            "fluent running(sprinkler).",
            "fluent watered(sprinkler).",
            "action start(sprinkler).",
            "action stop(sprinkler).",
            "poss(start(W), S) <-> ~running(W) & exists R: room, D: door. "
            "at(R) & sprinkler_in(W, R, D).",
            "poss(stop(W), S) <-> running(W) & exists R: room, D: door. "
            "at(R) & sprinkler_in(W, R, D).",
            "start(W) causes running(W) & watered(W).",
            "stop(W) causes ~running(W).",
            "always ~(running(W) & exists R: room, D: door. "
            "sprinkler_in(W, R, D) & door_open(D)).",
        ]
    out.append("initially at(r1).")
    parts = [f"on(s{i})" for i in goals]
    if closed:
        parts += [f"~door_open(d{i})" for i in goals]
    if sprinklers:
        parts += [f"watered(w{i}) & ~running(w{i})" for i in goals]
    out.append(f"goal {' & '.join(parts)}.")
    return "\n".join(out) + "\n"


def write(k: int, shape: str, directory: str | Path, **options: bool) -> Path:
    """Write the theory to `directory/glasshouse_<shape>_<k>.sc` and return the path."""
    path = Path(directory) / f"glasshouse_{shape}_{k}.sc"
    path.write_text(glasshouse(k, shape, **options), encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("k", type=int, help="number of rooms (>= 2)")
    parser.add_argument("--shape", choices=SHAPES, default="chain")
    parser.add_argument("--closed", action="store_true",
                        help="the goal rooms' doors must be closed at the end")
    parser.add_argument("--sprinklers", action="store_true",
                        help="a sprinkler per goal room, only while its door is closed")
    parser.add_argument("-o", "--output", help="write here instead of stdout")
    args = parser.parse_args(argv)
    text = glasshouse(args.k, args.shape, args.closed, args.sprinklers)
    if args.output:
        Path(args.output).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
