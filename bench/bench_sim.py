"""Physics loop speed: a 60 s e-puck run on the cluttered course with a trivial controller.

Prints physics steps per second for the whole loop (motors, wheel contacts, pymunk, sensors,
recording), the real-time factor, and — measured in the same run, as the reference — the cost of
one bare ``pymunk.Space.step`` of the same space.

    .venv/bin/python bench/bench_sim.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

from sandbox.sim import Simulation
from sandbox.world import load_world


def wander(obs) -> tuple[float, float]:
    """A trivial reactive controller: forward, and turn away when the front IR sees something."""
    if obs.bumped or (obs.ir and min(obs.ir[0], obs.ir[-1], obs.ir[1], obs.ir[-2]) < 0.04):
        return -2.0, 4.0
    return 5.0, 5.0


def timed_run(seconds: float, ir: bool) -> tuple[float, int]:
    sim = Simulation(load_world("cluttered"), ir=ir)
    obs = sim.reset(0)
    ticks = round(seconds * sim.control_hz)
    start = time.perf_counter()
    for _ in range(ticks):
        obs = sim.step(wander(obs))
    sim.trajectory()
    return time.perf_counter() - start, ticks * sim.substeps


def bare_step_cost(steps: int) -> float:
    sim = Simulation(load_world("cluttered"))
    sim.reset(0)
    space = sim.physics.space
    start = time.perf_counter()
    for _ in range(steps):
        space.step(sim.physics_dt)
    return (time.perf_counter() - start) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--quick", action="store_true", help="a 1 s run, once: does the benchmark still work?")
    args = parser.parse_args()
    if args.quick:
        args.repeat, args.seconds = 1, 1.0
    print(f"{args.seconds:g} s simulated e-puck run on 'cluttered', 200 Hz physics, 20 Hz control; best and median of {args.repeat}")
    for ir in (True, False):
        runs = [timed_run(args.seconds, ir) for _ in range(args.repeat)]
        walls = [w for w, _ in runs]
        steps = runs[0][1]
        bare = statistics.median(bare_step_cost(steps) for _ in range(3))
        best, median = min(walls), statistics.median(walls)
        per_step = median / steps
        print(f"  IR sensors {'on ' if ir else 'off'}: wall {median * 1000:.1f} ms (best {best * 1000:.1f}), "
              f"{steps / median:,.0f} physics steps/s, real-time factor {args.seconds / median:,.0f}×, "
              f"{per_step * 1e6:.2f} µs/step vs bare pymunk step {bare * 1e6:.2f} µs (ratio {per_step / bare:.1f}×)")


if __name__ == "__main__":
    main()
