"""Lab 6: shortest paths on a map — your solution.

Fill in dijkstra, astar and smooth. Plain Python only: `math` and `heapq` (and `numpy` if you
like); do not import `sandbox`.

The map is an occupancy grid: `grid[row][col]` is True where the cell is blocked. It is already
grown by the robot's footprint, so a free cell is a place the robot's centre may be. Row 0 is the
bottom edge of the arena (y grows with the row), column 0 the left edge; a cell is [row, col].
Moves go to the 8 neighbours: 1 cell straight, √2 cells diagonally.

Try it:   sandbox lab run 6 --solution template.py
Check it: sandbox lab check 6 --solution template.py
"""

import heapq
import math


def dijkstra(grid, start, goal):
    """The shortest path from start to goal ([row, col] each).

    Returns (cells, expanded): cells is the path as a list of [row, col] from start to goal, or
    None when there is no path; expanded is how many cells you took from the queue and expanded.
    """
    raise NotImplementedError("dijkstra: your code here")


def astar(grid, start, goal):
    """The same shortest path, with a heuristic that guides the search towards the goal.
    Returns (cells, expanded) or (None, expanded), as dijkstra does."""
    raise NotImplementedError("astar: your code here")


def smooth(cells, grid):
    """Fewer cells for the same way: drop every cell you can skip with a straight line that
    crosses only free cells. Returns the shorter list of [row, col], from start to goal."""
    raise NotImplementedError("smooth: your code here")
