"""A full lab-4 run per built-in course: plan (OMPL) + follow (waypoint state machine) + physics.

Prints, per course and robot, the planning time, the wall time of the whole run, simulated time
and the real-time factor; no rendering.

    .venv/bin/python bench/bench_pipeline.py [--robot e-puck] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from sandbox.pipeline import plan_and_follow
from sandbox.world import list_worlds, load_world


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", action="append", help="robot preset(s); default e-puck")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="the empty course, once: does the benchmark still work?")
    args = parser.parse_args()
    robots = args.robot or ["e-puck"]
    courses = list_worlds()
    if args.quick:
        args.repeat, courses = 1, [p for p in courses if p.stem == "empty"]
    print(f"{'course':<14} {'robot':<18} {'plan ms':>8} {'run ms':>8} {'sim s':>7} {'RTF':>7}  outcome")
    for robot in robots:
        for path in courses:
            world = load_world(path).fitted_to(robot)
            walls, course = [], None
            for _ in range(args.repeat):
                start = time.perf_counter()
                course = plan_and_follow(world, seed=0)
                walls.append(time.perf_counter() - start)
            wall = statistics.median(walls)
            simulated = course.run.trajectory.duration if course.run else 0.0
            outcome = course.run.outcome if course.run else "no plan"
            print(f"{world.name:<14} {robot:<18} {course.plan.time * 1000:8.1f} {wall * 1000:8.1f} "
                  f"{simulated:7.1f} {simulated / wall:7.0f}  {outcome}, {course.run.collisions if course.run else '-'} collisions")
    os._exit(0)  # skip OMPL's nanobind leak report at interpreter exit


if __name__ == "__main__":
    main()
