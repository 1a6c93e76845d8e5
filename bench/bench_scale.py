"""Cost growth: how planning, the exact reference and the physics loop grow with the world.

Two sweeps of the seeded random-disc worlds of ``big_world.py`` (seed 7, radii 0.10–0.25 m, start
and goal 0.2 m in from opposite corners):

* obstacles: a 100 m arena with 10, 100, 1,000 and 10,000 discs (10,000 is one per m²);
* arena: 2, 10 and 50 m squares at one disc per m² (4, 100 and 2,500 discs).

For each world: ``plan()`` cold (validity grid built) and warm (grid cached), with its length;
the visibility-graph optimum and its time; and one physics step of the whole loop (IR on, the
wander controller of bench_sim, 5 simulated seconds from the start corner). Each figure beside
the one before it gives the growth factor. The reference is skipped past ``--reference-limit``
obstacles (default 2,500; it needs about half a minute there).

    .venv/bin/python bench/bench_scale.py [--reference-limit 10000]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from big_world import random_circles  # noqa: E402
from bench_sim import wander  # noqa: E402

from sandbox import planning  # noqa: E402
from sandbox.planning_reference import shortest_path  # noqa: E402
from sandbox.sim import Simulation  # noqa: E402


def measure(size: float, count: int, reference: bool, sim_seconds: float) -> dict:
    world = random_circles(size, count=count)
    planning.footprint_checker.cache_clear()
    planning._obstacle_table.cache_clear()
    t0 = time.perf_counter()
    result = planning.plan(world)
    cold = time.perf_counter() - t0
    t0 = time.perf_counter()
    planning.plan(world)
    warm = time.perf_counter() - t0
    row = {"size": size, "count": count, "cold": cold, "warm": warm, "length": result.length,
           "solved": result.solved, "checks": result.checks, "optimum": math.nan, "reference": math.nan}
    if reference:
        t0 = time.perf_counter()
        best = shortest_path(world, result.clearance)
        row["reference"], row["optimum"] = time.perf_counter() - t0, best.length
    sim = Simulation(world, ir=True)
    obs = sim.reset(0)
    ticks = max(1, round(sim_seconds * sim.control_hz))
    t0 = time.perf_counter()
    for _ in range(ticks):
        obs = sim.step(wander(obs))
    row["loop"] = (time.perf_counter() - t0) / (ticks * sim.substeps)
    return row


def table(title: str, rows: list[dict], key: str) -> None:
    print(title)
    print(f"  {key:>8} {'plan cold':>10} {'×':>5} {'warm':>8} {'×':>5} {'checks':>8} {'length':>8} "
          f"{'optimum':>8} {'ratio':>6} {'ref s':>8} {'×':>6} {'loop µs':>8} {'×':>5}")
    prev = None
    for row in rows:
        def grow(name: str) -> str:
            if prev is None or not (math.isfinite(row[name]) and math.isfinite(prev[name])) or prev[name] <= 0:
                return ""
            return f"{row[name] / prev[name]:.1f}"
        ratio = row["length"] / row["optimum"] if math.isfinite(row["optimum"]) else math.nan
        label = f"{row[key]:g}" + (" m" if key == "size" else "")
        print(f"  {label:>8} {row['cold'] * 1e3:8.0f}ms {grow('cold'):>5} {row['warm'] * 1e3:6.0f}ms {grow('warm'):>5} "
              f"{row['checks']:8d} {row['length']:8.2f} {row['optimum']:8.2f} {ratio:6.3f} {row['reference']:8.2f} "
              f"{grow('reference'):>6} {row['loop'] * 1e6:8.2f} {grow('loop'):>5}"
              + ("" if row["solved"] else "  (no path)"), flush=True)
        prev = row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference-limit", type=int, default=2500, help="largest world given the reference")
    parser.add_argument("--quick", action="store_true", help="two small worlds: does the benchmark still work?")
    args = parser.parse_args()
    sim_seconds = 0.5 if args.quick else 5.0
    counts = (10, 40) if args.quick else (10, 100, 1000, 10000)
    sizes = (2.0, 4.0) if args.quick else (2.0, 10.0, 50.0)
    arena = 8.0 if args.quick else 100.0
    table(f"obstacles: a {arena:g} m arena", [measure(arena, n, n <= args.reference_limit, sim_seconds)
                                               for n in counts], "count")
    table("arena: one disc per m²", [measure(s, round(s * s), round(s * s) <= args.reference_limit, sim_seconds)
                                    for s in sizes], "size")
    planning.quiet_exit(0)


if __name__ == "__main__":
    main()
