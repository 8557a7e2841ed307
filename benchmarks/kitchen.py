"""How a held layer of the kitchen is checked (docs/pick.md): the choice, measured.

    python benchmarks/kitchen.py [--vertices N]

The kitchen's layers (examples/kitchen/world.toml) are built without the cache once with each
`held_check` of `motion.pickplace.layers.build_layers`: "full" (what `cpmp plan` uses: the robot
with the object attached, re-checked exactly) and "attached" (the attached object alone against the
scene, the robot's own contacts taken from the free layer). Printed: seconds of the held
layers, wall and CPU seconds of the whole build, and the edges each layer keeps (what
"attached" keeps more: edges where the held object meets the arm). Results go to
benchmarks/results/kitchen_layers.json. The kitchen's `cpmp plan` runs, beside PDDLStream's
anchor, are cases of benchmarks/cpmp.py (`--cases kitchen,kitchen_three`).
No assertions: numbers to read.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT))

from results import record  # noqa: E402

WORLD = ROOT / "examples" / "kitchen" / "world.toml"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vertices", type=int, default=None,
                        help="roadmap vertices (default: the world's)")
    args = parser.parse_args(argv)
    from motion.pickplace.layers import HELD_CHECKS, build_layers
    from motion.pickplace.world import load_pick_world
    from motion.roadmaps.roadmap import Settings

    pick = load_pick_world(WORLD)
    settings = Settings.from_world(pick.world, vertices=args.vertices)
    rows = []
    for mode in HELD_CHECKS:
        with tempfile.TemporaryDirectory(prefix="cpmp-layers-") as tmp:
            os.environ["CPMP_CACHE_DIR"] = tmp
            t0, c0 = time.perf_counter(), time.process_time()
            built = build_layers(pick, settings, use_cache=False, progress=False,
                                 held_check=mode)
            rows.append({"held_check": mode, "wall": round(time.perf_counter() - t0, 2),
                         "cpu": round(time.process_time() - c0, 2),
                         "held_layers_s": round(dict(built.seconds)["held_roadmaps"], 2),
                         "free_roadmap_s": round(dict(built.seconds)["free_roadmap"], 2),
                         "edges": [lr.roadmap.num_edges for lr in built.layers]})
    print(f"{'held_check':10} {'held layers s':>13} {'free s':>7} {'wall s':>7} {'cpu s':>6}"
          "  edges per layer")
    for r in rows:
        print(f"{r['held_check']:10} {r['held_layers_s']:>13.2f} {r['free_roadmap_s']:>7.2f} "
              f"{r['wall']:>7.2f} {r['cpu']:>6.2f}  {r['edges']}")
    path = record("kitchen_layers", rows, settings={"vertices": settings.vertices})
    print(f"written {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
