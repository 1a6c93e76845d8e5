"""Lab 6 with the classic mistake: A* with the squared distance as its heuristic (the square root forgotten)."""

import heapq
import math

SQRT2 = math.sqrt(2.0)
MOVES = ((0, 1, 1.0), (1, 0, 1.0), (0, -1, 1.0), (-1, 0, 1.0),
         (1, 1, SQRT2), (1, -1, SQRT2), (-1, 1, SQRT2), (-1, -1, SQRT2))


def free(grid, row, col):
    """Is (row, col) inside the grid and not blocked?"""
    return 0 <= row < len(grid) and 0 <= col < len(grid[0]) and not grid[row][col]


def neighbours(grid, cell):
    """(next cell, cost [cells]) for every allowed move out of ``cell``."""
    row, col = cell
    for dr, dc, cost in MOVES:
        r, c = row + dr, col + dc
        if not free(grid, r, c):
            continue
        if dr and dc and not (free(grid, row, c) and free(grid, r, col)):
            continue  # the diagonal would cut the corner of a blocked cell
        yield (r, c), cost


def octile(a, b):
    """Length [cells] of the shortest 8-connected path on an empty grid: never too long, so A*
    with it still finds the shortest path."""
    dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dr, dc) + (SQRT2 - 1.0) * min(dr, dc)


def search(grid, start, goal, heuristic):
    """Best-first search from start to goal: ``heuristic`` 0 is Dijkstra, octile is A*.
    Returns (cells, expanded) or (None, expanded)."""
    start, goal = tuple(start), tuple(goal)
    if not (free(grid, *start) and free(grid, *goal)):
        return None, 0
    cost = {start: 0.0}
    parent = {start: None}
    closed = set()
    queue = [(heuristic(start, goal), 0.0, start)]
    expanded = 0
    while queue:
        _, d, cell = heapq.heappop(queue)
        if cell in closed:
            continue  # an older, longer entry for a cell already expanded
        closed.add(cell)
        expanded += 1
        if cell == goal:
            path = [cell]
            while parent[path[-1]] is not None:
                path.append(parent[path[-1]])
            return [list(c) for c in reversed(path)], expanded
        for nxt, step in neighbours(grid, cell):
            if nxt in closed:
                continue
            nd = d + step
            if nd < cost.get(nxt, math.inf):
                cost[nxt] = nd
                parent[nxt] = cell
                heapq.heappush(queue, (nd + heuristic(nxt, goal), nd, nxt))
    return None, expanded


def dijkstra(grid, start, goal):
    """Shortest 8-connected path from start to goal [row, col]: (cells, expanded) or (None, expanded)."""
    return search(grid, start, goal, lambda a, b: 0.0)


def distance(a, b):
    return (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2


def astar(grid, start, goal):
    """The same shortest path, guided by the distance to the goal."""
    return search(grid, start, goal, distance)


def line_of_sight(grid, a, b):
    """Does the straight segment between the centres of cells a and b cross only free cells?

    Walks the segment cell by cell: at each step it crosses either a row boundary or a column
    boundary, whichever comes first; exactly through a corner, both cells beside it must be free.
    """
    r, c = a
    dr, dc = b[0] - r, b[1] - c
    step_r, step_c = (1 if dr > 0 else -1), (1 if dc > 0 else -1)
    ar, ac = abs(dr), abs(dc)
    i = j = 0
    if not free(grid, r, c):
        return False
    while i < ar or j < ac:
        row_next = (2 * i + 1) * ac  # proportional to where the next row boundary is crossed
        col_next = (2 * j + 1) * ar  # ... and the next column boundary
        if j >= ac or (i < ar and row_next < col_next):
            r += step_r
            i += 1
        elif i >= ar or col_next < row_next:
            c += step_c
            j += 1
        else:
            if not (free(grid, r + step_r, c) and free(grid, r, c + step_c)):
                return False
            r += step_r
            c += step_c
            i += 1
            j += 1
        if not free(grid, r, c):
            return False
    return True


def smooth(cells, grid):
    """Shortcut the path: from each kept cell, jump to the farthest later cell in plain sight."""
    if cells is None or len(cells) < 3:
        return cells
    kept = [cells[0]]
    i = 0
    while i < len(cells) - 1:
        j = len(cells) - 1
        while j > i + 1 and not line_of_sight(grid, cells[i], cells[j]):
            j -= 1
        kept.append(cells[j])
        i = j
    return kept
