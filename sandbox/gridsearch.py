"""The grader's own searches and measures on an occupancy grid (lab 6's yardsticks).

Moves are 8-connected: the four neighbours cost 1 cell, the four diagonals √2 cells, and a
diagonal is allowed only when both cells beside it are free (a move never cuts the corner of a
blocked cell). :func:`grid_optimum` is A* with the octile distance, which never overestimates
on such a grid and is consistent, so the first time the goal is taken from the queue its cost
is the optimum. Pure Python on flat indices (a 2 m × 2 m course at 1 cm is 40 000 cells, a few
tenths of a second).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["GridPath", "SQRT2", "STEPS", "grid_optimum", "line_of_sight", "octile", "path_length", "reachable_cells"]

SQRT2 = math.sqrt(2.0)
STEPS = ((0, 1, 1.0), (1, 0, 1.0), (0, -1, 1.0), (-1, 0, 1.0),
         (1, 1, SQRT2), (1, -1, SQRT2), (-1, 1, SQRT2), (-1, -1, SQRT2))


@dataclass(frozen=True)
class GridPath:
    """A path of (row, col) cells, start to goal, and its length in cells; no path: ``cells`` None."""

    cells: tuple[tuple[int, int], ...] | None
    length: float  # [cells]; inf without a path
    expanded: int  # cells taken from the queue

    @property
    def found(self) -> bool:
        return self.cells is not None


def octile(a: Sequence[int], b: Sequence[int]) -> float:
    """The 8-connected distance [cells] between two cells on an empty grid."""
    dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dr, dc) + (SQRT2 - 1.0) * min(dr, dc)


def grid_optimum(blocked: np.ndarray, start: Sequence[int], goal: Sequence[int]) -> GridPath:
    """The shortest 8-connected path between two free cells (A*, octile heuristic, no corner cutting)."""
    rows, cols = blocked.shape
    free = (~np.asarray(blocked, dtype=bool)).ravel().tolist()
    s, g = start[0] * cols + start[1], goal[0] * cols + goal[1]
    if not (free[s] and free[g]):
        return GridPath(None, math.inf, 0)
    gr, gc = goal
    cost = {s: 0.0}
    parent = {s: -1}
    done = bytearray(rows * cols)
    queue = [(octile(start, goal), 0.0, s)]
    expanded = 0
    k = SQRT2 - 1.0
    while queue:
        _, d, u = heapq.heappop(queue)
        if done[u]:
            continue
        done[u] = 1
        expanded += 1
        if u == g:
            break
        r, c = divmod(u, cols)
        for dr, dc, step in STEPS:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < rows and 0 <= nc < cols):
                continue
            v = nr * cols + nc
            if not free[v] or done[v]:
                continue
            if dr and dc and not (free[r * cols + nc] and free[nr * cols + c]):
                continue  # the diagonal would cut a blocked cell's corner
            nd = d + step
            if nd < cost.get(v, math.inf):
                cost[v] = nd
                parent[v] = u
                ar, ac = abs(nr - gr), abs(nc - gc)
                heapq.heappush(queue, (nd + (ar if ar > ac else ac) + k * (ac if ar > ac else ar), nd, v))
    if g not in cost or not done[g]:
        return GridPath(None, math.inf, expanded)
    order = [g]
    while parent[order[-1]] != -1:
        order.append(parent[order[-1]])
    return GridPath(tuple(divmod(v, cols) for v in reversed(order)), cost[g], expanded)


def path_length(cells: Sequence[Sequence[int]]) -> float:
    """Length [cells] of the polyline through the cells' centres."""
    if len(cells) < 2:
        return 0.0
    a = np.asarray(cells, dtype=float)
    return float(np.hypot(*np.diff(a, axis=0).T).sum())


def reachable_cells(blocked: np.ndarray, start: Sequence[int]) -> int:
    """How many free cells an 8-connected search from ``start`` can reach (no corner cutting)."""
    rows, cols = blocked.shape
    free = (~np.asarray(blocked, dtype=bool)).ravel().tolist()
    s = start[0] * cols + start[1]
    if not free[s]:
        return 0
    seen = bytearray(rows * cols)
    seen[s] = 1
    stack, count = [s], 1
    while stack:
        u = stack.pop()
        r, c = divmod(u, cols)
        for dr, dc, _ in STEPS:
            nr, nc = r + dr, c + dc
            if 0 <= nr < rows and 0 <= nc < cols:
                v = nr * cols + nc
                if free[v] and not seen[v] and (not (dr and dc) or (free[r * cols + nc] and free[nr * cols + c])):
                    seen[v] = 1
                    count += 1
                    stack.append(v)
    return count


def line_of_sight(blocked: np.ndarray, a: Sequence[int], b: Sequence[int]) -> bool:
    """Is every cell the segment between two cells' centres passes through free?

    Exact, not sampled: the segment is walked cell by cell (a supercover), so it cannot slip
    through the corner between two blocked cells.
    """
    rows, cols = blocked.shape
    for r, c in _supercover(a, b):
        if not (0 <= r < rows and 0 <= c < cols) or blocked[r, c]:
            return False
    return True


def _supercover(a: Sequence[int], b: Sequence[int]):
    """Cells met by the segment between the centres of cells a and b, in order (Amanatides–Woo
    traversal; at an exact corner crossing, both cells beside the corner too)."""
    r, c = int(a[0]), int(a[1])
    r1, c1 = int(b[0]), int(b[1])
    dr, dc = r1 - r, c1 - c
    step_r, step_c = (1 if dr > 0 else -1), (1 if dc > 0 else -1)
    ar, ac = abs(dr), abs(dc)
    yield r, c
    # in units where a cell is 1: the segment starts at a centre; next boundary is 0.5 away
    # compare crossings with integers: t_r = (2i+1)/(2ar), t_c = (2j+1)/(2ac)
    i = j = 0
    while i < ar or j < ac:
        lhs = (2 * i + 1) * ac  # ∝ t of the next row boundary
        rhs = (2 * j + 1) * ar  # ∝ t of the next column boundary
        if j >= ac or (i < ar and lhs < rhs):
            r += step_r
            i += 1
        elif i >= ar or rhs < lhs:
            c += step_c
            j += 1
        else:  # through the corner exactly: the two cells beside it count too
            yield r + step_r, c
            yield r, c + step_c
            r += step_r
            c += step_c
            i += 1
            j += 1
        yield r, c
