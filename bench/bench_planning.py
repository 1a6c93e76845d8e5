"""Planning speed and quality: per built-in world and planner, the planning time, the path length and
its ratio to the true shortest path (a visibility graph over the grown obstacles), and the
validity checks per second; then the raw speed of the validity checker.

    .venv/bin/python bench/bench_planning.py                       # every world, every planner
    .venv/bin/python bench/bench_planning.py --planners RRTConnect --repeat 21
    .venv/bin/python bench/bench_planning.py --space se2 --worlds maze,corridor
    .venv/bin/python bench/bench_planning.py --planners RRTConnect --big 10,50   # the scale goals

Times are wall clock (median and 90th percentile over seeds 0…repeat−1): they depend on what
else the machine runs. "time" is the search plus simplification; the validity grid (built once
per world and clearance, then cached) is shown apart as "grid". Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

sys.path.insert(0, str(REPO / "bench"))

from big_world import random_circles  # noqa: E402

from sandbox import planning  # noqa: E402
from sandbox.planning_reference import shortest_path  # noqa: E402
from sandbox.world import World, list_worlds, load_world  # noqa: E402


def _percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else math.nan


def bench_planner(world: World, planner: str, space: str, repeat: int, optimum: float, prm_time: float) -> str:
    """One table row: `repeat` seeds of one planner on one world."""
    times, lengths, checks, rates, waypoints, clearances = [], [], [], [], [], []
    solved = 0
    for seed in range(repeat):
        result = planning.plan(world, planner=planner, space=space, seed=seed,
                               time_limit=prm_time if planner == "PRMstar" else None)
        times.append(result.time)
        checks.append(result.checks)
        rates.append(result.checks / result.time if result.time > 0 else math.nan)
        if result.solved:
            solved += 1
            lengths.append(result.length)
            waypoints.append(len(result.waypoints))
            clearances.append(result.min_clearance)
    length = statistics.median(lengths) if lengths else math.nan
    ratio = length / optimum if math.isfinite(optimum) and lengths else math.nan
    worst = max(lengths) / optimum if math.isfinite(optimum) and lengths else math.nan
    return (f"{world.name:10s} {planner:16s} {solved:>2d}/{repeat:<2d} {statistics.median(times) * 1e3:9.1f} "
            f"{_percentile(times, 90) * 1e3:9.1f} {length:8.3f} {ratio:7.3f} {worst:7.3f} "
            f"{statistics.median(waypoints) if waypoints else math.nan:5.0f} {statistics.median(checks):9.0f} "
            f"{statistics.median(rates) / 1e6:7.2f} {min(clearances) * 1e3 if clearances else math.nan:8.1f}")


def bench_checker(world: World, clearance: float, n: int = 100_000) -> str:
    """Raw checker speed on one world: grid build, the Python point test, the exact vectorised test,
    and points walked per second along random motions inside OMPL."""
    planning.footprint_checker.cache_clear()
    t0 = time.perf_counter()
    checker = planning.footprint_checker(world, clearance)
    build = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    xmin, ymin, xmax, ymax = world.bounds
    points = rng.uniform((xmin, ymin), (xmax, ymax), size=(n, 2))
    test = planning._point_test(checker)
    xs, ys = points[:, 0].tolist(), points[:, 1].tolist()
    t0 = time.perf_counter()
    for x, y in zip(xs, ys):
        test(x, y)
    python_rate = n / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    checker.free(points)
    exact_rate = n / (time.perf_counter() - t0)
    o = planning._ompl()
    tick = itertools.count().__next__
    state_space = planning._make_space(o, "plane", checker.box, None)
    si = o.ob.SpaceInformation(state_space)
    state_check, motion_check = planning._validity_callbacks(checker, "plane", tick)
    si.setStateValidityChecker(state_check)
    si.setMotionValidator(planning._walking_validator_class()(si, motion_check))
    si.setup()
    a, b = state_space.allocState(), state_space.allocState()
    inside = points[checker.free(points)][:4000]
    pairs = list(zip(inside[::2].tolist(), inside[1::2].tolist()))
    t0 = time.perf_counter()
    for (ax, ay), (bx, by) in pairs:
        a[0], a[1], b[0], b[1] = ax, ay, bx, by
        si.checkMotion(a, b)
    elapsed = time.perf_counter() - t0
    walked = tick()
    del si, state_space, a, b
    return (f"{world.name:10s} {build * 1e3:8.1f} {checker.boundary_fraction * 100:8.2f} {python_rate / 1e6:9.2f} "
            f"{exact_rate / 1e6:9.2f} {len(pairs) / elapsed / 1e3:10.1f} {walked / len(pairs):8.1f} "
            f"{walked / elapsed / 1e6:9.2f}")


def bench_big(size: float) -> str:
    """One row for a seeded random-disc world: plan() cold (grid built) and warm, against the
    visibility-graph optimum computed here (and its time)."""
    world = random_circles(size)
    planning.footprint_checker.cache_clear()
    planning._obstacle_table.cache_clear()
    t0 = time.perf_counter()
    result = planning.plan(world)
    cold = time.perf_counter() - t0
    warm, lengths = [], []
    for seed in range(3):
        t0 = time.perf_counter()
        lengths.append(planning.plan(world, seed=seed).length)
        warm.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    best = shortest_path(world, result.clearance)
    reference = time.perf_counter() - t0
    return (f"{world.name:16s} {len(world.obstacles):6d} {cold * 1e3:9.0f} {statistics.median(warm) * 1e3:9.0f} "
            f"{result.setup_time * 1e3:8.0f} {result.checks:9d} {result.length:8.2f} {best.length:8.2f} "
            f"{result.length / best.length:7.3f} {max(lengths) / best.length:7.3f} {reference:8.2f} "
            f"{best.vertices:8d} {best.edges:8d}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", default=",".join(p.stem for p in list_worlds()))
    parser.add_argument("--planners", default=",".join(planning.PLANNER_NAMES))
    parser.add_argument("--space", default="plane", choices=planning.SPACES)
    parser.add_argument("--repeat", type=int, default=5, help="seeds per world and planner (default 5)")
    parser.add_argument("--prm-time", type=float, default=planning.DEFAULT_PRM_TIME, help="PRMstar's time limit [s]")
    parser.add_argument("--big", default="10,50", help="sizes [m] of the seeded random-disc worlds (one disc per m²)")
    parser.add_argument("--quick", action="store_true",
                        help="RRTConnect on the empty course, one seed: does the benchmark still work?")
    args = parser.parse_args(argv)
    if args.quick:
        args.worlds, args.planners, args.repeat, args.big = "empty", "RRTConnect", 1, "4"
    worlds = [load_world(name) for name in args.worlds.split(",")]
    planners = [planning.resolve_planner(p) for p in args.planners.split(",")]

    print(f"planning on {len(worlds)} worlds, space {args.space}, seeds 0…{args.repeat - 1}; default budgets "
          f"{dict(planning.DEFAULT_ITERATIONS[args.space])}, PRMstar {args.prm_time:g} s")
    print("ratio: median length / visibility-graph optimum (worst: longest / optimum); times in ms; "
          "checks/s in millions; clearance = min footprint clearance [mm]")
    header = (f"{'world':10s} {'planner':16s} {'ok':>5s} {'time':>9s} {'p90':>9s} {'length':>8s} {'ratio':>7s} "
              f"{'worst':>7s} {'wp':>5s} {'checks':>9s} {'M/s':>7s} {'clr mm':>8s}")
    print(header)
    print("-" * len(header))
    for world in worlds:
        clearance = world.robot.radius + world.settings.safety_margin
        optimum = shortest_path(world, clearance, include_movable=not world.settings.plan_through_boxes).length
        for planner in planners:
            if planner == "PRMstar" and args.space == "dubins":
                continue
            print(bench_planner(world, planner, args.space, args.repeat, optimum, args.prm_time), flush=True)
        print(f"{world.name:10s} {'(optimum)':16s} {'':5s} {'':9s} {'':9s} {optimum:8.3f}")

    print()
    print("validity checker: grid build [ms], boundary squares [%], Python point test [M/s], exact vectorised "
          "World.clearance [M/s], random motions checked in OMPL [k/s], points walked per motion, and per second [M/s]")
    header = (f"{'world':10s} {'grid ms':>8s} {'bnd %':>8s} {'py M/s':>9s} {'np M/s':>9s} {'motions k/s':>10s} "
              f"{'pts/mot':>8s} {'pts M/s':>9s}")
    print(header)
    print("-" * len(header))
    for world in worlds:
        print(bench_checker(world, world.robot.radius + world.settings.safety_margin), flush=True)

    sizes = [float(s) for s in args.big.split(",") if s.strip()]
    if sizes:
        print()
        print("big worlds (bench/big_world.py, seed 7): the default plan() (RRTConnect, then the BFMT* pass) cold "
              "(validity grid built) and warm (median of seeds 0-2) [ms], grid set-up [ms], its length, the "
              "visibility-graph optimum, their ratio (worst: the longest of seeds 0-2), the reference's time [s], "
              "vertices and tested edges")
        header = (f"{'world':16s} {'discs':>6s} {'cold ms':>9s} {'warm ms':>9s} {'grid ms':>8s} {'checks':>9s} "
                  f"{'length':>8s} {'optimum':>8s} {'ratio':>7s} {'worst':>7s} {'ref s':>8s} {'vertices':>8s} "
                  f"{'edges':>8s}")
        print(header)
        print("-" * len(header))
        for size in sizes:
            print(bench_big(size), flush=True)
    return 0


if __name__ == "__main__":
    status = main()
    planning.quiet_exit(status)
