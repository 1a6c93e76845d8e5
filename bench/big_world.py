"""The seeded big worlds of the scale benchmarks: a square arena strewn with random discs.

``random_circles(size)`` is a ``size`` × ``size`` metre arena with ``density`` discs per m² (2,500
at 50 m, 100 at 10 m), radii uniform in 0.10–0.25 m, each inside the arena and kept 0.3 m clear of
the start and the goal, which sit 0.2 m in from opposite corners. Discs may overlap one another.
One seed gives one world (numpy's PCG64), so every benchmark run measures the same course.

    from big_world import random_circles
    world = random_circles(50.0)               # 2,500 discs, seed 7
    world = random_circles(10.0, count=1000)   # a denser course of the same size
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from sandbox.world import World, world_from_dict  # noqa: E402

SEED = 7
RADII = (0.10, 0.25)  # [m]
KEEP_CLEAR = 0.3  # [m] from the start and the goal to the nearest disc's edge
CORNER_INSET = 0.2  # [m] start and goal from the arena's corners


def random_circles(size: float, count: int | None = None, seed: int = SEED, density: float = 1.0) -> World:
    """A ``size`` m square world with ``count`` discs (default ``density`` per m²), seeded."""
    n = round(density * size * size) if count is None else int(count)
    start = (CORNER_INSET, CORNER_INSET)
    goal = (size - CORNER_INSET, size - CORNER_INSET)
    rng = np.random.default_rng(seed)
    circles: list[tuple[float, float, float]] = []
    while len(circles) < n:
        r = float(rng.uniform(*RADII))
        x, y = (float(v) for v in rng.uniform(r, size - r, size=2))
        if min(math.dist((x, y), start), math.dist((x, y), goal)) - r >= KEEP_CLEAR:
            circles.append((x, y, r))
    heading = math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
    return world_from_dict({
        "name": f"circles{size:g}m_{n}",
        "description": f"{n} random discs in a {size:g} m square (seed {seed})",
        "bounds": [0.0, 0.0, size, size],
        "start": {"x": start[0], "y": start[1], "heading_deg": heading},
        "goal": {"x": goal[0], "y": goal[1], "heading_deg": heading},
        "obstacles": [{"type": "circle", "center": [x, y], "radius": r} for x, y, r in circles],
    }, source=f"<random_circles({size:g}, {n}, seed={seed})>")
