"""`cpmp roadmap --ray` against the local build: scaling with workers, and the overhead.

    python benchmarks/ray_roadmap.py                    # 80,000 and 3,000 vertices
    python benchmarks/ray_roadmap.py --vertices 20000 --small 3000 --repeat 1

Every run is the installed `cpmp roadmap examples/phone/world.toml --no-cache --json -q` as a
whole process (`python -m compileall` first), one after the other on the same machine:

1. the big roadmap (`--vertices`, default the world's 80,000): today's local build (the edge
   checks over forked processes, `CPMP_WORKERS` unset), then `--ray ADDRESS` joining a Ray
   head with 1 worker CPU and one with 2 (`ray start --head --block --num-cpus N`, started
   by this script and stopped at the end: Ray's own start-up is measured in 2);
2. the small one (`--small`, default 3,000): the local build; `--ray` (below
   `CPMP_RAY_MIN_VERTICES`, 10,000, it builds here without starting Ray); and, forced onto
   Ray with `CPMP_RAY_MIN_VERTICES=0`, `--ray` starting its own local instance and `--ray
   ADDRESS` joining a Ray head this script starts: the overhead of `--ray` as it is, and of
   Ray itself with and without its start-up.

Per run: the process's wall time, the build's stages (`sample`, `label`, `edges`, `split`;
they exclude Ray's start-up, which happens before the first stage), the roadmap's size and
the load average. Ratios: 1 worker / 2 workers and local / 2 workers on the build stages and
on the whole process. From the shard times of the 2-worker build (the CPU seconds
of every task, summed, and the driver's CPU seconds during the build: drawing, sharing the
vertices, talking to Ray, assembling; the PRM graph and the split edges are planned on the
workers) it projects the build's time with N worker CPUs of a core each:
between `max(driver, tasks / N)` (the driver works while the workers check) and `driver +
tasks / N`; it also fits `T(N) = S + P / N` to the 1- and 2-worker wall times (meaningful on
a quiet machine only). Written to benchmarks/results/ray_roadmap.json (results.py).
With `--repeat N` each run is made N times, round after round, and the median kept.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from results import record  # noqa: E402

PHONE = ROOT / "examples" / "phone" / "world.toml"
STAGES = ("sample", "label", "edges", "split")


def cpmp_command() -> list[str]:
    found = shutil.which("cpmp", path=str(Path(sys.executable).parent))
    return [found] if found else [sys.executable, "-m", "sitcalc"]


def run(vertices: int, extra: list[str], env: dict[str, str]) -> dict[str, Any]:
    cmd = [*cpmp_command(), "roadmap", str(PHONE), "--vertices", str(vertices), "--no-cache",
           "--json", "-q", *extra]
    load = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stderr}")
    report = json.loads(done.stdout)
    seconds = report["seconds"]
    stages = {s: seconds.get(f"build.{s}", 0.0) for s in STAGES}
    return {
        "wall": wall,
        "build": seconds["build"],
        "stages": stages,
        "checks": sum(stages.values()),
        "vertices": report["vertices"],
        "edges": report["edges"],
        "regions": report["regions"],
        "transitions": report["transitions"],
        "ray_cpus": report.get("ray_cpus"),
        "ray": report.get("ray"),  # shard times: tasks, their CPU seconds, the driver's
        "process_cpu": cpu,  # the cpmp process and the processes it waited for
        "load": load,
    }


def median(runs: list[dict[str, Any]]) -> dict[str, Any]:
    best = sorted(runs, key=lambda r: r["checks"])[len(runs) // 2]
    return {**best, "repeats": [round(r["checks"], 2) for r in runs]}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_head(cpus: int) -> tuple[subprocess.Popen[bytes], str]:
    ray = shutil.which("ray", path=str(Path(sys.executable).parent)) or "ray"
    port = free_port()
    address = f"127.0.0.1:{port}"
    temp = tempfile.mkdtemp(prefix="cpmp-ray-bench-")
    log = open(Path(temp) / "head.log", "wb")  # noqa: SIM115 - the head writes it while it runs
    head = subprocess.Popen(
        [ray, "start", "--head", "--block", f"--port={port}", f"--num-cpus={cpus}",
         "--include-dashboard=false", "--disable-usage-stats", f"--temp-dir={temp}"],
        stdout=subprocess.DEVNULL, stderr=log, start_new_session=True)
    probe = [sys.executable, "-c",
             f"import ray; ray.init(address={address!r}, logging_level='ERROR'); "
             "print(ray.cluster_resources().get('CPU'))"]
    deadline = time.time() + 180
    while time.time() < deadline:
        if head.poll() is not None:  # the head stopped: say why instead of probing on
            reason = (Path(temp) / "head.log").read_text(errors="replace").strip()
            raise SystemExit(f"`ray start --head` failed:\n{reason[-2000:]}")
        try:
            done = subprocess.run(probe, capture_output=True, text=True, timeout=60)
        except subprocess.TimeoutExpired:
            continue
        if done.returncode == 0:
            return head, address
        time.sleep(2)
    stop_head(head)
    raise SystemExit(f"the Ray head at {address} did not come up")


def stop_head(head: subprocess.Popen[bytes]) -> None:
    try:
        os.killpg(head.pid, signal.SIGTERM)  # the head and the processes it started
        head.wait(timeout=60)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(head.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def fit(one: float, two: float) -> tuple[float, float]:
    """S, P of T(N) = S + P / N through T(1) = one and T(2) = two."""
    parallel = max(0.0, 2 * (one - two))
    return max(0.0, one - parallel), parallel


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--vertices", type=int, default=80000)
    parser.add_argument("--small", type=int, default=3000)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--skip-big", action="store_true")
    parser.add_argument("--skip-small", action="store_true")
    args = parser.parse_args()
    subprocess.run([sys.executable, "-m", "compileall", "-q", "sitcalc", "motion"], cwd=ROOT,
                   check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("RAY_ADDRESS", "CPMP_WORKERS")}
    rows: list[dict[str, Any]] = []

    def measure(name: str, vertices: int, extra: list[str] | int,
                runs: dict[str, list[Any]]) -> None:
        # "forced": every build on Ray, however small (CPMP_RAY_MIN_VERTICES=0)
        here = {**env, "CPMP_RAY_MIN_VERTICES": "0"} if "forced" in name else env
        if isinstance(extra, int):  # join a head with that many worker CPUs, started for it
            head, address = start_head(extra)
            try:
                result = run(vertices, ["--ray", address], here)
            finally:
                stop_head(head)
        else:
            result = run(vertices, extra, here)
        runs.setdefault(name, []).append(result)
        print(f"  {name}: {result['checks']:.1f} s build stages, {result['wall']:.1f} s "
              f"process (load {result['load']:.1f})", file=sys.stderr, flush=True)

    def table(vertices: int, cases: dict[str, list[str] | int], head: str = ""
              ) -> dict[str, Any]:
        runs: dict[str, list[Any]] = {}
        for _ in range(args.repeat):
            for name, extra in cases.items():
                measure(name, vertices, extra, runs)
        out = {name: median(r) for name, r in runs.items()}
        sizes = {(r["vertices"], r["edges"], r["regions"], r["transitions"])
                 for r in out.values()}
        print(f"\nphone world, {vertices} vertices asked{head}:")
        print(f"{'run':<28} {'stages s':>9} {'sample':>7} {'edges':>7} {'process s':>10} "
              f"{'load':>5}")
        for name, r in out.items():
            print(f"{name:<28} {r['checks']:>9.1f} {r['stages']['sample']:>7.1f} "
                  f"{r['stages']['edges']:>7.1f} {r['wall']:>10.1f} {r['load']:>5.1f}")
            rows.append({"vertices_asked": vertices, "run": name, **r})
        print("same roadmap (vertices, edges, regions, transitions) in every run: "
              f"{'yes' if len(sizes) == 1 else 'NO: ' + str(sizes)}")
        return out

    if not args.skip_big:
        big = table(args.vertices, {
            "local (forked edge checks)": [],
            "--ray, 1 worker": 1,
            "--ray, 2 workers": 2,
        })
        local, one, two = (big[k] for k in ("local (forked edge checks)", "--ray, 1 worker",
                                             "--ray, 2 workers"))
        print(f"1 worker / 2 workers: {one['checks'] / two['checks']:.2f}x build stages, "
              f"{one['wall'] / two['wall']:.2f}x process (target >= 1.7x)")
        print(f"local forked / 2 workers: {local['checks'] / two['checks']:.2f}x build stages, "
              f"{local['wall'] / two['wall']:.2f}x process (target >= 1.0x)")
        serial, parallel = fit(one["checks"], two["checks"])
        print(f"wall-time fit T(N) = S + P/N: S = {serial:.1f} s, P = {parallel:.1f} s")
        shard = two["ray"] or {}
        driver, tasks = shard.get("driver_cpu_seconds", 0.0), shard.get("task_cpu_seconds", 0.0)
        print(f"shard times (2 workers): {shard.get('tasks')} tasks, {tasks:.1f} CPU s on the "
              f"workers, {driver:.1f} CPU s on the driver; the local build: "
              f"{local['process_cpu']:.1f} CPU s in all")
        # the driver's work runs while the workers check (the build streams its checks):
        # with a core per worker T(N) lies between max(driver, tasks / N) and their sum
        projection = {n: (max(driver, tasks / n), driver + tasks / n)
                      for n in (1, 2, 4, 8, 16, 32, 64)}
        print("projection max(driver, tasks/N) .. driver + tasks/N (a core each, no network):"
              + "".join(f"  N={n}: {lo:.1f}-{hi:.1f} s" for n, (lo, hi) in projection.items()))
        rows.append({"vertices_asked": args.vertices, "run": "fit", "serial": serial,
                     "parallel": parallel, "driver_cpu": driver, "task_cpu": tasks,
                     "projection": projection,
                     "speedup_1_to_2": one["checks"] / two["checks"],
                     "local_over_2": local["checks"] / two["checks"]})
    if not args.skip_small:
        small = table(args.small, {
            "local": [],
            "--ray": ["--ray", "--ray-workers", "2"],
            "--ray, forced, starts Ray": ["--ray", "--ray-workers", "2"],
            "--ray ADDRESS, forced, joins": 2,
        }, head=" (overhead)")
        base = small["local"]
        for name in ("--ray", "--ray, forced, starts Ray", "--ray ADDRESS, forced, joins"):
            r = small[name]
            print(f"overhead of {name}: {r['wall'] - base['wall']:+.1f} s process, "
                  f"{r['checks'] - base['checks']:+.1f} s build stages (target < 3 s)")
    path = record("ray_roadmap", rows, {"vertices": args.vertices, "small": args.small,
                                        "repeat": args.repeat, "cpus": os.cpu_count()})
    print(f"written to {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
