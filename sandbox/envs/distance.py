"""The geodesic distance to a goal around the obstacles: the shaped reward of ``distance="geodesic"``."""

from __future__ import annotations

import heapq
import math
from typing import Sequence

import numpy as np

from ..world import World

__all__ = ["DistanceField"]


class DistanceField:
    """Length [m] of the shortest obstacle-free route from any point to a goal.

    The arena is cut into square-ish cells (about 20 000, at least 5 mm); a cell is passable when
    its centre is at least ``radius`` − half a cell from every static obstacle and wall (movable
    boxes are ignored); an 8-connected Dijkstra from the goal gives each cell its route length.
    A point's value is the least of (cell value + straight distance to that cell's centre) over
    the 4×4 nearest cells, and the straight distance within three cells of the goal, so it is
    never below the straight-line distance and equals it near the goal. Where no passable cell is
    near (or the goal is cut off), the straight-line distance is returned.
    """

    def __init__(self, world: World, goal: Sequence[float], radius: float, cells: int = 20_000):
        xmin, ymin, xmax, ymax = world.bounds
        w, h = world.size
        cell = max(0.005, math.sqrt(w * h / cells))
        nx, ny = max(2, math.ceil(w / cell)), max(2, math.ceil(h / cell))
        self.hx, self.hy = w / nx, h / ny
        self.origin = (xmin, ymin)
        self.shape = (ny, nx)
        self.goal = (float(goal[0]), float(goal[1]))
        self.near = 3.0 * max(self.hx, self.hy)
        xs = xmin + (np.arange(nx) + 0.5) * self.hx
        ys = ymin + (np.arange(ny) + 0.5) * self.hy
        self.xs, self.ys = xs.tolist(), ys.tolist()
        gx, gy = np.meshgrid(xs, ys)
        centres = np.column_stack([gx.ravel(), gy.ravel()])
        clear = world.clearance(centres, include_movable=False)
        passable = (clear >= radius - 0.5 * max(self.hx, self.hy)).tolist()
        dist = [math.inf] * (nx * ny)
        d_goal = np.hypot(centres[:, 0] - self.goal[0], centres[:, 1] - self.goal[1])
        heap = [(float(d_goal[i]), int(i)) for i in np.flatnonzero(d_goal <= self.near) if passable[i]]
        for d, i in heap:
            dist[i] = d
        heapq.heapify(heap)
        diag = math.hypot(self.hx, self.hy)
        steps = [(-1, -1, diag), (-1, 0, self.hy), (-1, 1, diag), (0, -1, self.hx),
                 (0, 1, self.hx), (1, -1, diag), (1, 0, self.hy), (1, 1, diag)]
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            d, i = pop(heap)
            if d > dist[i]:
                continue
            r, c = divmod(i, nx)
            for dr, dc, cost in steps:
                rr, cc = r + dr, c + dc
                if 0 <= rr < ny and 0 <= cc < nx:
                    j = rr * nx + cc
                    nd = d + cost
                    if passable[j] and nd < dist[j]:
                        dist[j] = nd
                        push(heap, (nd, j))
        self.dist = dist

    def __call__(self, x: float, y: float) -> float:
        """Route length [m] from (x, y) to the goal."""
        gx, gy = self.goal
        rho = math.hypot(x - gx, y - gy)
        ny, nx = self.shape
        c0 = math.floor((x - self.origin[0]) / self.hx - 0.5)
        r0 = math.floor((y - self.origin[1]) / self.hy - 0.5)
        best = rho if rho <= self.near else math.inf
        dist, xs, ys = self.dist, self.xs, self.ys
        for r in range(max(0, r0 - 1), min(ny, r0 + 3)):
            for c in range(max(0, c0 - 1), min(nx, c0 + 3)):
                d = dist[r * nx + c]
                if d < best:
                    best = min(best, d + math.hypot(x - xs[c], y - ys[r]))
        return best if math.isfinite(best) else rho
