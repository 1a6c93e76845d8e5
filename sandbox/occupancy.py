"""Occupancy grids of a course: the map lab 6 plans on.

A grid covers the arena with square cells of ``resolution`` [m]. Cell (row, col) is the square
x ∈ [x0 + col·h, x0 + (col + 1)·h), y ∈ [y0 + row·h, y0 + (row + 1)·h): row 0 is the bottom
edge (y up, as in the world), col 0 the left edge. A cell is *blocked* when its centre is nearer
than ``inflation`` [m] to an obstacle or an arena wall (``World.clearance``, the same exact
geometry the physics is built from), so a free cell is a place the robot's centre may be.

Why the inflation is the footprint radius plus at least h/√2: every point of a cell is within
h/√2 of its centre and the clearance is 1-Lipschitz, so *any* point of a free cell keeps at least
``inflation − h/√2`` ≥ the footprint radius from every obstacle. A path that stays inside free
cells — cell centres joined by straight segments that cross only free cells — never touches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .world import World

__all__ = ["DEFAULT_RESOLUTION", "OccupancyGrid", "minimum_inflation", "occupancy_grid"]

DEFAULT_RESOLUTION = 0.01  # [m] per cell


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """``blocked`` is rows × cols (bool); ``origin`` the world point [m] of the corner of cell (0, 0)."""

    blocked: np.ndarray
    resolution: float  # [m] per cell
    origin: tuple[float, float]  # [m]
    inflation: float  # [m] obstacles were grown by this
    world: World
    include_movable: bool = True  # the movable boxes are obstacles on this grid

    @property
    def shape(self) -> tuple[int, int]:
        return self.blocked.shape  # type: ignore[return-value]

    def rows(self) -> list[list[bool]]:
        """The grid as the student receives it: a list of rows of booleans (True = blocked)."""
        return self.blocked.tolist()

    def cell_of(self, point) -> tuple[int, int]:
        """(row, col) of the cell holding a world point (x, y) [m], clipped to the grid."""
        rows, cols = self.shape
        col = int(math.floor((point[0] - self.origin[0]) / self.resolution))
        row = int(math.floor((point[1] - self.origin[1]) / self.resolution))
        return min(max(row, 0), rows - 1), min(max(col, 0), cols - 1)

    def centre(self, cell) -> tuple[float, float]:
        """World point (x, y) [m] of a cell's centre."""
        row, col = cell
        return (self.origin[0] + (col + 0.5) * self.resolution, self.origin[1] + (row + 0.5) * self.resolution)

    def centres(self, cells) -> np.ndarray:
        """N×2 world points [m] of the centres of N (row, col) cells."""
        c = np.asarray(cells, dtype=float).reshape(-1, 2)
        return np.column_stack([self.origin[0] + (c[:, 1] + 0.5) * self.resolution,
                                self.origin[1] + (c[:, 0] + 0.5) * self.resolution])

    def is_free(self, cell) -> bool:
        rows, cols = self.shape
        row, col = cell
        return 0 <= row < rows and 0 <= col < cols and not bool(self.blocked[row, col])


def minimum_inflation(radius: float, resolution: float) -> float:
    """The smallest inflation [m] that keeps a footprint of ``radius`` [m] clear anywhere in a free
    cell (see the module notes): radius + h/√2, a hair more for rounding."""
    return radius + resolution * math.sqrt(0.5) * (1.0 + 1e-9)


def occupancy_grid(world: World, radius: float | None = None, resolution: float = DEFAULT_RESOLUTION,
                   margin: float | None = None, include_movable: bool | None = None) -> OccupancyGrid:
    """The grid of ``world`` for a disc of ``radius`` [m] (default: the world's robot), obstacles
    grown by radius + ``margin`` [m] (default: the world's safety margin), and never by less than
    :func:`minimum_inflation`. Movable boxes are obstacles unless ``include_movable`` is False
    (default: as the planner takes them, by the world's ``plan_through_boxes``)."""
    if not (math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution: expected a positive number of metres per cell, got {resolution!r}")
    if include_movable is None:
        include_movable = not world.settings.plan_through_boxes
    radius = world.robot.radius if radius is None else float(radius)
    margin = world.settings.safety_margin if margin is None else float(margin)
    inflation = max(radius + margin, minimum_inflation(radius, resolution))
    xmin, ymin, xmax, ymax = world.bounds
    cols = max(1, math.ceil((xmax - xmin) / resolution - 1e-9))
    rows = max(1, math.ceil((ymax - ymin) / resolution - 1e-9))
    xs = xmin + (np.arange(cols) + 0.5) * resolution
    ys = ymin + (np.arange(rows) + 0.5) * resolution
    gx, gy = np.meshgrid(xs, ys)
    clearance = world.clearance(np.column_stack([gx.ravel(), gy.ravel()]), include_movable=include_movable)
    blocked = (clearance < inflation).reshape(rows, cols)
    blocked.setflags(write=False)
    return OccupancyGrid(blocked, float(resolution), (xmin, ymin), inflation, world, include_movable)
