"""The occupancy grid and the grader's own grid searches (lab 6's yardsticks): a free cell keeps
the footprint clear everywhere in it, the grid optimum is the true 8-connected optimum (checked
against an independent search), no move cuts a blocked corner, and the line-of-sight walk is exact."""

from __future__ import annotations

import functools
import importlib.util
import math
from fractions import Fraction

import numpy as np
import pytest

from sandbox.gridsearch import grid_optimum, line_of_sight, octile, path_length, reachable_cells
from sandbox.labs import LABS_DIR
from sandbox.occupancy import minimum_inflation, occupancy_grid
from sandbox.world import load_world, world_from_dict


@functools.cache
def _reference():
    """Lab 6's reference solution: an independent implementation to compare with."""
    path = LABS_DIR / "lab6_shortest_paths" / "solution.py"
    spec = importlib.util.spec_from_file_location("lab6_reference", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _random_grid(rng, rows=30, cols=40, density=0.3) -> np.ndarray:
    blocked = rng.random((rows, cols)) < density
    blocked[0, 0] = blocked[-1, -1] = False
    return blocked


# --- the occupancy grid ------------------------------------------------------------------------


def test_every_point_of_a_free_cell_keeps_the_footprint_clear():
    world = load_world("cluttered")
    grid = occupancy_grid(world)
    assert grid.shape == (200, 200) and grid.resolution == 0.01
    assert grid.inflation >= minimum_inflation(world.robot.radius, grid.resolution)
    rows, cols = np.nonzero(~grid.blocked)
    rng = np.random.default_rng(0)
    pick = rng.integers(len(rows), size=4000)
    # random points anywhere inside random free cells, corners included
    offsets = rng.random((len(pick), 2))
    offsets[:50] = np.round(offsets[:50])
    x = grid.origin[0] + (cols[pick] + offsets[:, 0]) * grid.resolution
    y = grid.origin[1] + (rows[pick] + offsets[:, 1]) * grid.resolution
    assert world.clearance(np.column_stack([x, y])).min() >= world.robot.radius


def test_cells_and_points_convert_both_ways():
    world = load_world("doorway")
    grid = occupancy_grid(world, resolution=0.02)
    assert grid.shape == (60, 80)
    for cell in [(0, 0), (59, 79), (17, 42)]:
        assert grid.cell_of(grid.centre(cell)) == cell
    assert grid.cell_of((world.start.x, world.start.y)) == (15, 10)  # row from y, col from x
    assert grid.rows()[0][0] is True  # at the arena wall
    assert isinstance(grid.rows(), list) and len(grid.rows()) == 60 and len(grid.rows()[0]) == 80


def test_the_door_stays_open_and_the_walls_are_grown():
    world = load_world("doorway")  # a 12 cm door (y 0.84–0.96) for a 7 cm robot, grown by 3.5 + 1 cm each side
    grid = occupancy_grid(world)
    column = grid.cell_of((0.8, 0.9))[1]
    free_rows = [r for r in range(grid.shape[0]) if not grid.blocked[r, column]]
    assert free_rows and all(0.84 <= grid.centre((r, column))[1] <= 0.96 for r in free_rows)
    # 12 − 2 × 4.5 cm leaves y ∈ [0.885, 0.915] m for the centre; the cells at both ends (88 and 91)
    # sit exactly on the border, where rounding decides, so two to four cells of door remain
    assert {89, 90} <= set(free_rows) <= {88, 89, 90, 91}


def test_bad_resolution_is_refused():
    with pytest.raises(ValueError, match="resolution"):
        occupancy_grid(load_world("empty"), resolution=0.0)


# --- the grid optimum --------------------------------------------------------------------------


def test_the_optimum_on_an_empty_grid_is_the_octile_distance():
    blocked = np.zeros((20, 30), dtype=bool)
    result = grid_optimum(blocked, (1, 2), (15, 27))
    assert result.length == pytest.approx(octile((1, 2), (15, 27)))
    assert result.cells[0] == (1, 2) and result.cells[-1] == (15, 27)
    assert path_length(result.cells) == pytest.approx(result.length)


@pytest.mark.parametrize("seed", range(6))
def test_the_optimum_matches_an_independent_search(seed):
    reference = _reference()
    blocked = _random_grid(np.random.default_rng(seed))
    ours = grid_optimum(blocked, (0, 0), (29, 39))
    cells, _ = reference.dijkstra(blocked.tolist(), [0, 0], [29, 39])
    if cells is None:
        assert not ours.found and ours.length == math.inf
    else:
        assert ours.length == pytest.approx(path_length(cells), abs=1e-9)


def test_no_move_cuts_a_blocked_corner():
    blocked = np.array([[0, 1],
                        [1, 0]], dtype=bool)
    assert not grid_optimum(blocked, (0, 0), (1, 1)).found
    assert reachable_cells(blocked, (0, 0)) == 1


def test_a_blocked_start_or_goal_has_no_path():
    blocked = np.zeros((5, 5), dtype=bool)
    blocked[4, 4] = True
    assert not grid_optimum(blocked, (0, 0), (4, 4)).found


# --- line of sight -----------------------------------------------------------------------------


def _touches(a, b, row, col) -> bool:
    """Does the segment between the centres of cells a and b meet the closed square of (row, col)?
    Exact (Liang–Barsky in fractions): the test's slow yardstick."""
    p0 = (Fraction(int(a[1])) + Fraction(1, 2), Fraction(int(a[0])) + Fraction(1, 2))
    d = (Fraction(int(b[1] - a[1])), Fraction(int(b[0] - a[0])))
    lo, hi = Fraction(0), Fraction(1)
    for axis, (low, high) in enumerate(((col, col + 1), (row, row + 1))):
        if d[axis] == 0:
            if not low <= p0[axis] <= high:
                return False
            continue
        t0, t1 = (low - p0[axis]) / d[axis], (high - p0[axis]) / d[axis]
        lo, hi = max(lo, min(t0, t1)), min(hi, max(t0, t1))
    return lo <= hi


@pytest.mark.parametrize("seed", range(3))
def test_line_of_sight_is_exact(seed):
    rng = np.random.default_rng(seed)
    blocked = _random_grid(rng, 14, 14, density=0.1)
    free_cells = np.argwhere(~blocked)
    for _ in range(120):
        a, b = free_cells[rng.integers(len(free_cells), size=2)]
        r0, r1 = sorted((a[0], b[0]))
        c0, c1 = sorted((a[1], b[1]))
        touched = any(blocked[r, c] and _touches(a, b, r, c)
                      for r in range(r0, r1 + 1) for c in range(c0, c1 + 1))
        assert line_of_sight(blocked, a, b) == (not touched), (a, b)
        assert _reference().line_of_sight(blocked.tolist(), list(a), list(b)) == (not touched), (a, b)


def test_line_of_sight_does_not_slip_between_diagonal_blocks():
    blocked = np.array([[0, 1],
                        [1, 0]], dtype=bool)
    assert not line_of_sight(blocked, (0, 0), (1, 1))
    assert line_of_sight(np.zeros((3, 9), dtype=bool), (0, 0), (2, 8))


def test_grids_of_every_built_in_course_connect_start_and_goal():
    for name in ("cluttered", "corridor", "doorway", "maze", "slalom"):
        world = load_world(name)
        grid = occupancy_grid(world)
        assert grid_optimum(grid.blocked, grid.cell_of(world.start), grid.cell_of(world.goal)).found, name


def test_a_sealed_goal_has_no_grid_path():
    world = world_from_dict({
        "bounds": [0, 0, 1, 1], "start": {"x": 0.2, "y": 0.5, "heading_deg": 0},
        "goal": {"x": 0.7, "y": 0.5, "heading_deg": 0},
        "obstacles": [{"type": "wall", "from": [0.5, 0.2], "to": [0.5, 0.8], "thickness": 0.02},
                      {"type": "wall", "from": [0.9, 0.2], "to": [0.9, 0.8], "thickness": 0.02},
                      {"type": "wall", "from": [0.49, 0.2], "to": [0.91, 0.2], "thickness": 0.02},
                      {"type": "wall", "from": [0.49, 0.8], "to": [0.91, 0.8], "thickness": 0.02}]})
    grid = occupancy_grid(world)
    result = grid_optimum(grid.blocked, grid.cell_of(world.start), grid.cell_of(world.goal))
    assert not result.found and result.expanded == reachable_cells(grid.blocked, grid.cell_of(world.start))
