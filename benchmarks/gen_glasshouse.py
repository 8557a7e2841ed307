"""A generated glasshouse family for the factored planner: k rooms in a chain or a tree.

Room r1 is where the hand starts. Every other room ri (i >= 2) hangs off its parent room
(chain: r(i-1); tree: r(i // 2), a binary tree in heap order) behind its own door di, and
every room has a light switch si. The hand moves between neighbouring rooms through open
doors; a door is worked from either room it joins; a switch from its own room. The goals are
spread over the rooms: the switches of every second room and of the last room are on, and
with `--closed` the doors of those rooms are closed again at the end (the hand has to come
back out, so plans get longer). With `--sprinklers`, every goal room also has a sprinkler
that must have run (watered) and be off at the end, and that may run only while the room's
door is closed (the glasshouse example's state constraint, once per room).

With `--world -o DIR` it writes the same theory with `at(room)` a shared fluent, a matching
world (`world`: a hand on an x-y gantry, the rooms laid out as an icicle plot of the room
tree, doors as movable plates, walls between rooms that are not parent and child) and the
gantry's URDF.

    python benchmarks/gen_glasshouse.py 8 --shape tree            # print the theory
    python benchmarks/gen_glasshouse.py 8 --shape chain -o /tmp/g8.sc
    python benchmarks/gen_glasshouse.py 8 --shape tree --world -o /tmp/g8   # + world, URDF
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
               sprinklers: bool = False, motion: bool = False) -> str:
    """The `.sc` text of the k-room glasshouse (k >= 2). `motion=True`: `at(room)` is a
    shared fluent (the room the hand is in, labelled by `world(k, shape)`)."""
    if k < 2:
        raise ValueError("a glasshouse needs at least 2 rooms")
    rooms = [f"r{i}" for i in range(1, k + 1)]
    doors = [f"d{i}" for i in range(2, k + 1)]
    switches = [f"s{i}" for i in range(1, k + 1)]
    goals = goal_rooms(k)
    out = [
        f"% generated: glasshouse with {k} rooms in a {shape} "
        f"(benchmarks/gen_glasshouse.py{' --closed' if closed else ''}"
        f"{' --sprinklers' if sprinklers else ''}{' --world' if motion else ''})",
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
        "shared at(room)." if motion else "fluent at(room).",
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


# --------------------------------------------------------------------------- worlds

INF = 100.0  # "unbounded" in label boxes (beyond the robot's joint limits)
COLUMN = 0.5  # width (x) of a room: rooms of depth d lie in column d
LANE = 0.5  # height (y) of a leaf room's lane
THICK = 0.02  # door plates and walls
HAND = 0.05  # the robot: a sphere of this radius
Z_LOW, Z_HIGH = 0.0, 1.0  # doors and walls span this height; the robot moves at z = 0.5

Box = tuple[float, float, float, float]  # xlo, xhi, ylo, yhi (half-open; +-INF unbounded)


def depth_of(i: int, shape: str) -> int:
    d = 0
    while i > 1:
        i = parent(i, shape)
        d += 1
    return d


def rooms_layout(k: int, shape: str) -> dict[int, Box]:
    """Top view of the k-room world (an icicle plot of the room tree): room i of depth d lies
    in column d (x from d*COLUMN - COLUMN/2), across the lanes of the leaf rooms below it
    (one lane of LANE each, in depth-first order); a leaf room reaches to x = +INF, the
    outer lanes to y = +-INF. So a room touches its parent along its door face, and other
    rooms only along walls."""
    if k < 2:
        raise ValueError("a glasshouse needs at least 2 rooms")
    children: dict[int, list[int]] = {i: [] for i in range(1, k + 1)}
    for i in range(2, k + 1):
        children[parent(i, shape)].append(i)
    lanes: dict[int, tuple[int, int]] = {}
    count = 0

    def place(i: int) -> None:
        nonlocal count
        first = count
        if not children[i]:
            count += 1
        for c in children[i]:
            place(c)
        lanes[i] = (first, count)

    place(1)
    out: dict[int, Box] = {}
    for i in range(1, k + 1):
        d = depth_of(i, shape)
        lo, hi = lanes[i]
        xlo = -INF if i == 1 else d * COLUMN - COLUMN / 2
        xhi = (d + 1) * COLUMN - COLUMN / 2 if children[i] else INF
        ylo = -INF if lo == 0 else lo * LANE - count * LANE / 2
        yhi = INF if hi == count else hi * LANE - count * LANE / 2
        out[i] = (xlo, xhi, ylo, yhi)
    return out


def _face(one: Box, two: Box) -> tuple[str, float, float, float] | None:
    """The face two boxes share: ("x", x, ylo, yhi) or ("y", y, xlo, xhi), or None."""
    x1, x2, y1, y2 = one
    u1, u2, v1, v2 = two
    for xa, xb in ((x2, u1), (u2, x1)):
        if abs(xa - xb) < 1e-9 and min(y2, v2) > max(y1, v1):
            return ("x", xa, max(y1, v1), min(y2, v2))
    for ya, yb in ((y2, v1), (v2, y1)):
        if abs(ya - yb) < 1e-9 and min(x2, u2) > max(x1, u1):
            return ("y", ya, max(x1, u1), min(x2, u2))
    return None


def _num(x: float) -> str:
    return f"{x:.6g}"


def _vec(v: list[float]) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"


def _limits(rooms: dict[int, Box]) -> tuple[float, float, float, float]:
    """The robot's joint limits: inside the rooms' finite extent (HAND from the ends)."""
    xs = [x for b in rooms.values() for x in b[:2] if abs(x) < INF]
    ys = [y for b in rooms.values() for y in b[2:] if abs(y) < INF]
    x_hi = max(xs) + COLUMN - HAND
    y_hi = max(ys + [LANE / 2]) + LANE / 2 - HAND if ys else LANE / 2 - HAND
    y_lo = min(ys + [-LANE / 2]) - LANE / 2 + HAND if ys else -LANE / 2 + HAND
    return -COLUMN / 2 + HAND, x_hi, y_lo, y_hi


def _plate(face: tuple[str, float, float, float], limits: tuple[float, float, float, float]
           ) -> tuple[list[float], list[float]]:
    axis, at, lo, hi = face
    x_lo, x_hi, y_lo, y_hi = limits
    if axis == "x":
        lo, hi = max(lo, y_lo - 2 * HAND), min(hi, y_hi + 2 * HAND)
    else:
        lo, hi = max(lo, x_lo - 2 * HAND), min(hi, x_hi + 2 * HAND)
    mid, length = (lo + hi) / 2, hi - lo
    z_mid, z_len = (Z_LOW + Z_HIGH) / 2, Z_HIGH - Z_LOW
    if axis == "x":
        return [THICK, length, z_len], [at, mid, z_mid]
    return [length, THICK, z_len], [mid, at, z_mid]


def robot_urdf(limits: tuple[float, float, float, float]) -> str:
    """A hand on an x-y gantry: two prismatic joints, the hand a sphere (radius HAND)."""
    x_lo, x_hi, y_lo, y_hi = limits
    return f"""<?xml version="1.0"?>
<robot name="gantry">
  <link name="base"/>
  <link name="carriage"/>
  <link name="hand">
    <collision><geometry><sphere radius="{HAND}"/></geometry></collision>
  </link>
  <joint name="x" type="prismatic">
    <parent link="base"/><child link="carriage"/><axis xyz="1 0 0"/>
    <limit lower="{x_lo:.6g}" upper="{x_hi:.6g}" effort="1" velocity="1"/>
  </joint>
  <joint name="y" type="prismatic">
    <parent link="carriage"/><child link="hand"/><axis xyz="0 1 0"/>
    <limit lower="{y_lo:.6g}" upper="{y_hi:.6g}" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def world(k: int, shape: str = "chain", vertices: int = 600, seed: int = 1,
          urdf: str = "gantry.urdf") -> str:
    """The world.toml text matching `glasshouse(k, shape, motion=True)` (`rooms_layout`):
    the robot is a hand on an x-y gantry (`robot_urdf`, written to `urdf` next to the
    world), starting in room r1; every room's face towards its parent is its door (a
    movable-state plate, present while the door is closed); faces between rooms that are
    not parent and child are static walls; `at(ri)` is labelled by room i's box (`hand_in`).
    A move between two rooms meets only the door between them, so the world adds no
    interaction between distant doors (the width stays that of the logic)."""
    rooms = rooms_layout(k, shape)
    out = [
        f"# generated: the k = {k} glasshouse world ({shape}; benchmarks/gen_glasshouse.py)",
        f'name = "glasshouse_{shape}_{k}"',
        "",
        "[robot]",
        f'urdf = "{urdf}"',
        'hand = "hand"',
        f"base = [0.0, 0.0, {(Z_LOW + Z_HIGH) / 2}]",
        "start = [0.0, 0.0]",
        "",
        "[roadmap]",
        'planner = "prm"',
        f"vertices = {vertices}",
        f"seed = {seed}",
        "resolution = 0.02",
        "neighbours = 10",
    ]
    limits = _limits(rooms)
    for i in range(2, k + 1):
        face = _face(rooms[i], rooms[parent(i, shape)])
        if face is None:
            raise ValueError(f"internal: room r{i} does not touch its parent")
        size, pos = _plate(face, limits)
        out += ["", "[[obstacle]]", f'name = "d{i}"', 'shape = "box"', f"size = {_vec(size)}",
                f"pos = {_vec(pos)}", f'present_while = "~door_open(d{i})"']
    for i in range(1, k + 1):
        for j in range(i + 1, k + 1):
            if parent(j, shape) == i:
                continue
            face = _face(rooms[i], rooms[j])
            if face is None:
                continue
            size, pos = _plate(face, limits)
            out += ["", "[[obstacle]]", f'name = "wall_{i}_{j}"', 'shape = "box"',
                    f"size = {_vec(size)}", f"pos = {_vec(pos)}"]
    for i in range(1, k + 1):
        x1, x2, y1, y2 = rooms[i]
        out += ["", "[[label]]", f'atom = "at(r{i})"', 'kind = "hand_in"',
                f"min = {_vec([x1, y1, -INF])}", f"max = {_vec([x2, y2, INF])}"]
    return "\n".join(out) + "\n"


def write(k: int, shape: str, directory: str | Path, **options: bool) -> Path:
    """Write the theory to `directory/glasshouse_<shape>_<k>.sc` and return the path."""
    motion = bool(options.get("motion"))
    path = Path(directory) / f"glasshouse_{shape}_{k}{'_motion' if motion else ''}.sc"
    path.write_text(glasshouse(k, shape, **options), encoding="utf-8")
    return path


def write_world(k: int, shape: str, directory: str | Path, vertices: int = 600,
                seed: int = 1) -> tuple[Path, Path]:
    """Write the motion theory, its world and the world's robot; return (theory path,
    world path)."""
    theory = write(k, shape, directory, motion=True)
    urdf = f"gantry_{shape}_{k}.urdf"
    (Path(directory) / urdf).write_text(robot_urdf(_limits(rooms_layout(k, shape))),
                                        encoding="utf-8")
    path = Path(directory) / f"glasshouse_{shape}_{k}.toml"
    path.write_text(world(k, shape, vertices, seed, urdf), encoding="utf-8")
    return theory, path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("k", type=int, help="number of rooms (>= 2)")
    parser.add_argument("--shape", choices=SHAPES, default="chain")
    parser.add_argument("--closed", action="store_true",
                        help="the goal rooms' doors must be closed at the end")
    parser.add_argument("--sprinklers", action="store_true",
                        help="a sprinkler per goal room, only while its door is closed")
    parser.add_argument("--world", action="store_true",
                        help="the shared-fluent theory, its world and robot, into -o DIR")
    parser.add_argument("--vertices", type=int, default=600, help="the world's roadmap size")
    parser.add_argument("-o", "--output", help="write here instead of stdout (--world: a "
                        "directory)")
    args = parser.parse_args(argv)
    if args.world:
        if not args.output:
            parser.error("--world writes three files: name a directory with -o DIR")
        Path(args.output).mkdir(parents=True, exist_ok=True)
        theory, world_path = write_world(args.k, args.shape, args.output, args.vertices)
        print(theory)
        print(world_path)
        return 0
    text = glasshouse(args.k, args.shape, args.closed, args.sprinklers)
    if args.output:
        Path(args.output).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
