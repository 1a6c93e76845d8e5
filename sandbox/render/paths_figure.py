"""Lab 6's figure: the student's grid path, its smoothed version, OMPL's plan and the shortest
path on one map, over the occupancy grid they were planned on, each with its length."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .frame import COLORS, draw_world

__all__ = ["cell_points", "paths_figure", "run_paths", "save_paths_figure"]

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..occupancy import OccupancyGrid

#: (label, colour, line style, width) of each path drawn, in drawing order.
_STYLES = {
    "grid path": ("#8c8c8c", "-", 0.9),
    "smoothed": ("#d62728", "-", 2.0),
    "OMPL plan": (COLORS["path"], (0, (4, 2.5)), 1.3),
    "shortest": ("#2ca02c", (0, (1, 1.5)), 1.8),
}


def _length(points: np.ndarray) -> float:
    return float(np.hypot(*np.diff(points, axis=0).T).sum()) if len(points) >= 2 else 0.0


def paths_figure(grid: "OccupancyGrid", paths: dict[str, np.ndarray | None], title: str = "",
                 *, width: float = 6.0, dpi: int = 100) -> "Figure":
    """The map with every path of ``paths`` (label → N×2 world points [m], or None when there is
    none); labels are those of :data:`_STYLES`. The blocked cells are shaded."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    world = grid.world
    ww, wh = world.size
    map_w = width if wh <= ww else width * ww / wh
    map_h = map_w * wh / ww
    left, right, bottom, top = 0.7, 0.25, 1.15, 0.55  # [in]
    fig_w, fig_h = map_w + left + right, map_h + bottom + top
    fig = Figure(figsize=(fig_w, fig_h), dpi=dpi, facecolor="white")
    FigureCanvasAgg(fig)
    ax = fig.add_axes((left / fig_w, bottom / fig_h, map_w / fig_w, map_h / fig_h))
    draw_world(ax, world)
    xmin, ymin, xmax, ymax = world.bounds
    rows, cols = grid.shape
    extent = (grid.origin[0], grid.origin[0] + cols * grid.resolution,
              grid.origin[1], grid.origin[1] + rows * grid.resolution)
    shade = np.zeros((rows, cols, 4))
    shade[grid.blocked] = (0.55, 0.55, 0.7, 0.28)
    ax.imshow(shade, origin="lower", extent=extent, interpolation="nearest", zorder=1.5)
    for label, (color, style, lw) in _STYLES.items():
        points = paths.get(label)
        if points is None:
            continue
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        ax.plot(points[:, 0], points[:, 1], color=color, linestyle=style, linewidth=lw, zorder=3,
                label=f"{label}: {_length(points):.3f} m")
        if label == "smoothed":
            ax.plot(points[:, 0], points[:, 1], "o", color=color, markersize=3.5, zorder=3.1)
    ax.set_xlim(xmin - 0.02, xmax + 0.02)
    ax.set_ylim(ymin - 0.02, ymax + 0.02)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.tick_params(labelsize=7)
    fig.text(left / fig_w, 1 - 0.28 / fig_h, title or world.name, fontsize=11, fontweight="bold",
             color=COLORS["text"], va="center")
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(0.0, -0.42 / map_h), ncol=2, fontsize=7.5,
                  frameon=False)
    return fig


def save_paths_figure(grid: "OccupancyGrid", paths: dict[str, np.ndarray | None], out_path: str | Path,
                      title: str = "", *, dpi: int = 100) -> Path:
    """:func:`paths_figure` written to a PNG; returns its path."""
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    paths_figure(grid, paths, title, dpi=dpi).savefig(out, dpi=dpi)
    return out


def cell_points(grid: "OccupancyGrid", cells: Sequence[Sequence[int]] | None) -> np.ndarray | None:
    """World points [m] of a cell path's centres (None stays None)."""
    return None if cells is None else grid.centres(cells)


def run_paths(run) -> dict[str, np.ndarray | None]:
    """The four paths of a lab 6 run (a ``LabRun`` of a map course): the student's grid path and
    its smoothed version (those that were driven), OMPL's plan (RRTConnect, seed 0) and the
    shortest path for the inflation radius (visibility graph)."""
    from ..planning import PlanningError, plan
    from ..planning_reference import shortest_path

    answers = run.answers
    grid = answers.course.grid
    world = grid.world
    found = [a.cells for name, a in sorted(answers.searches.items(), key=lambda item: item[0] != answers.driven_by)
             if a.ok and a.cells]
    raw = found[0] if found else None  # the search that was driven, else any that gave a path
    try:
        planned = plan(world, seed=0)
        ompl = planned.path if planned.solved else None
    except PlanningError:
        ompl = None
    best = shortest_path(world, grid.inflation, include_movable=grid.include_movable)
    return {"grid path": cell_points(grid, raw), "smoothed": cell_points(grid, answers.driven),
            "OMPL plan": ompl, "shortest": best.path if best.solved else None}
