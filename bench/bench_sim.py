"""Physics loop speed: the whole loop against the bare pymunk step of the same states.

Two runs of an e-puck (200 Hz physics, 20 Hz control), each with IR on and off:

* wander: 60 s on the cluttered course with a trivial reactive controller (it rarely touches
  anything);
* push: the go-to-pose feedback controller driving from start to goal on the push course, straight
  through a box it shoves ahead (a contact nearly every step), 20 s.

Prints the cost of one physics step of the whole loop (motors, wheel contacts, pymunk, contact
callbacks, sensors, controller, recording) and, measured on the very same states, the cost of the
bare ``pymunk.Space.step``: the run is repeated with each step timed and our contact callbacks
removed (they only read impulses, so the trajectory is bit-identical: checked), and their ratio.

    .venv/bin/python bench/bench_sim.py [--repeat 5] [--seconds 60]
"""

from __future__ import annotations

import argparse
import statistics
import time

from sandbox.controllers.feedback import GoToPose
from sandbox.physics import ARENA_WALL, FIRST_OBSTACLE_TYPE, ROBOT_TYPE
from sandbox.sim import Simulation
from sandbox.world import load_world


def wander(obs) -> tuple[float, float]:
    """A trivial reactive controller: forward, and turn away when the front IR sees something."""
    if obs.bumped or (obs.ir and min(obs.ir[0], obs.ir[-1], obs.ir[1], obs.ir[-2]) < 0.04):
        return -2.0, 4.0
    return 5.0, 5.0


def _run(course: str, seconds: float, ir: bool, timed: bool) -> tuple[float, int, float, object]:
    """(loop wall [s], physics steps, time inside Space.step [s] or NaN, last pose)."""
    world = load_world(course)
    sim = Simulation(world, ir=ir)
    obs = sim.reset(0)
    inside = [0.0]
    if timed:
        space = sim.physics.space
        for index in range(ARENA_WALL, len(world.obstacles)):  # bare: without our contact callbacks
            space.on_collision(ROBOT_TYPE, FIRST_OBSTACLE_TYPE + 1 + index)
        bare = type(space).step
        clock = time.perf_counter

        def step(dt: float) -> None:
            t0 = clock()
            bare(space, dt)
            inside[0] += clock() - t0

        space.step = step  # the loop looks the method up once per control tick
    controller = GoToPose(sim.robot, world.goal) if course == "push" else None
    ticks = round(seconds * sim.control_hz)
    start = time.perf_counter()
    for _ in range(ticks):
        obs = sim.step(controller.step(obs) if controller else wander(obs))
    sim.trajectory()
    wall = time.perf_counter() - start
    return wall, ticks * sim.substeps, inside[0] if timed else float("nan"), sim.true_pose


def bench(course: str, seconds: float, ir: bool, repeat: int) -> str:
    walls, bares, steps, pose = [], [], 0, None
    for _ in range(repeat):
        wall, steps, _, pose = _run(course, seconds, ir, timed=False)
        _, _, inside, timed_pose = _run(course, seconds, ir, timed=True)
        if timed_pose != pose:
            raise SystemExit(f"{course}: the timed run left the robot elsewhere ({timed_pose} vs {pose})")
        walls.append(wall)
        bares.append(inside)
    wall, bare = statistics.median(walls), statistics.median(bares)
    per_step, bare_step = wall / steps, bare / steps
    return (f"  {course:<7} IR {'on ' if ir else 'off'}: {per_step * 1e6:6.2f} µs/step (best {min(walls) / steps * 1e6:.2f}), "
            f"bare pymunk step {bare_step * 1e6:5.2f} µs → {per_step / bare_step:4.1f}×;  "
            f"{steps / wall:,.0f} steps/s, real-time factor {seconds / wall:,.0f}×")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=60.0, help="simulated time of the wander run [s]")
    parser.add_argument("--quick", action="store_true", help="1 s runs, once: does the benchmark still work?")
    args = parser.parse_args()
    if args.quick:
        args.repeat, args.seconds = 1, 1.0
    push_seconds = min(20.0, args.seconds)
    print(f"e-puck, 200 Hz physics, 20 Hz control; median (and best) of {args.repeat}; wander {args.seconds:g} s on "
          f"'cluttered', push {push_seconds:g} s on 'push' (go-to-pose through a box)")
    for course, seconds in (("wander", args.seconds), ("push", push_seconds)):
        for ir in (True, False):
            print(bench("cluttered" if course == "wander" else "push", seconds, ir, args.repeat).replace(
                "cluttered", "wander "), flush=True)


if __name__ == "__main__":
    main()
